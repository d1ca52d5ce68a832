"""After a URDF change (a mass and a link length), regeneration changes the
kernels accordingly: the regenerated Rust, compiled on its own, agrees with
Pinocchio on the changed URDF and no longer with the original one."""

import os
import subprocess
import sys

import numpy as np

from common import ROOT, URDF, pinocchio_eval, pinocchio_model, rel_err

MAIN_RS = r"""
mod model;
use std::io::Read;
fn main() {
    let mut s = String::new();
    std::io::stdin().read_to_string(&mut s).unwrap();
    let v: Vec<f64> = s.split_whitespace().map(|t| t.parse().unwrap()).collect();
    for c in v.chunks(18) {
        let y: [f64; 9] = c[0..9].try_into().unwrap();
        let yd: [f64; 9] = c[9..18].try_into().unwrap();
        let (mut m, mut h, mut jl, mut jr) = ([0.0; 81], [0.0; 9], [0.0; 27], [0.0; 27]);
        model::mass_bias_sole_jacobians(&y, &yd, &mut m, &mut h, &mut jl, &mut jr);
        let mut com = [0.0; 2];
        model::com(&y, &mut com);
        let all: Vec<String> = m.iter().chain(&h).chain(&jl).chain(&com).map(|x| format!("{x:e}")).collect();
        println!("{} {}", model::TOTAL_MASS, all.join(" "));
    }
}
"""


def test_regenerated_kernels_follow_the_urdf(tmp_path):
    text = open(URDF).read()
    changed = text.replace('<mass value="37.0"/>', '<mass value="41.5"/>')
    changed = changed.replace('<origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>', '<origin xyz="0.0 0.0 -0.47" rpy="0 0 0"/>', 1)
    assert changed.count("41.5") == 1 and changed.count("-0.47") == 1
    urdf = tmp_path / "changed.urdf"
    urdf.write_text(changed)
    crate = tmp_path / "crate"
    (crate / "src").mkdir(parents=True)
    r = subprocess.run(
        [sys.executable, "-m", "codegen", "model", "--urdf", str(urdf), "--out", str(crate / "src"), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "source-sha256" in (crate / "src" / "model" / "mod.rs").read_text()
    (crate / "Cargo.toml").write_text(
        '[package]\nname = "regen_check"\nversion = "0.0.0"\nedition = "2021"\n\n[workspace]\n\n'
        "[profile.dev]\nopt-level = 1\ndebug = false\n"
    )
    (crate / "src" / "main.rs").write_text("#![allow(unused, clippy::all)]\n" + MAIN_RS)
    env = dict(os.environ, RUST_MIN_STACK="268435456")
    rng = np.random.default_rng(2)
    states = []
    for _ in range(20):
        y = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.8, 0.8, 6)])
        states.append((y, rng.uniform(-2, 2, 9)))
    inp = "\n".join(" ".join(repr(float(v)) for v in np.concatenate(s)) for s in states)
    r = subprocess.run(
        ["cargo", "run", "-q", "--manifest-path", str(crate / "Cargo.toml")],
        input=inp,
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    new_model, old_model = pinocchio_model(str(urdf)), pinocchio_model()
    rows = [list(map(float, l.split())) for l in r.stdout.splitlines()]
    assert len(rows) == len(states)
    for (y, yd), row in zip(states, rows):
        assert abs(row[0] - (67.0 + 4.5)) < 1e-12, "total mass follows the URDF"
        v = np.array(row[1:])
        M, h, jl, com = v[:81].reshape(9, 9, order="F"), v[81:90], v[90:117].reshape(3, 9, order="F"), v[117:119]
        ref = pinocchio_eval(new_model, y, yd, np.zeros(9))
        old = pinocchio_eval(old_model, y, yd, np.zeros(9))
        for name, ours in (("M", M), ("h", h), ("J_l", jl), ("com", com)):
            assert rel_err(ours, ref[name]) < 1e-9, (name, rel_err(ours, ref[name]))
        assert rel_err(M, old["M"]) > 1e-3, "M changed with the URDF"
        assert rel_err(jl, old["J_l"]) > 1e-3, "the leg Jacobian follows the new link length"
