"""Issue 14: fixed joints are merged into their parent body (as Pinocchio
does), keeping only the sole frames. A URDF with 50 extra fixed sensor
links, each with a small mass, generates kernels of about the same size as
without (before merging: 1.0 MB -> 8.1 MB), and its dynamics still agree
with Pinocchio on that URDF."""

import os
import subprocess
import sys

import casadi as ca
import numpy as np

from common import ROOT, URDF, pinocchio_eval, pinocchio_model, rel_err

sys.path.insert(0, ROOT)
from codegen.model import PlanarModel  # noqa: E402
from codegen.urdf import read_urdf  # noqa: E402

PARENTS = ["trunk", "l_thigh", "l_shank", "l_foot", "r_thigh", "r_shank", "r_foot"]


def sensor_urdf(n=50):
    """The bundled URDF plus `n` fixed sensor links (small masses, offsets and pitches)."""
    text = open(URDF).read()
    extra = []
    for i in range(n):
        parent = PARENTS[i % len(PARENTS)]
        # Every fifth sensor hangs on the previous one: chains of fixed joints.
        if i % 5 == 4:
            parent = f"sensor_{i - 1}"
        x, z, p = 0.01 * (i % 7) - 0.03, -0.02 * (i % 5), 0.1 * (i % 3)
        extra.append(
            f'<link name="sensor_{i}"><inertial><origin xyz="{0.005 * (i % 4)} 0 {0.003 * (i % 3)}" rpy="0 0 0"/>'
            f'<mass value="{0.02 + 0.001 * i}"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="{2e-5 + 1e-7 * i}" iyz="0" izz="2e-5"/>'
            f"</inertial></link>\n"
            f'<joint name="sensor_{i}_fixed" type="fixed"><parent link="{parent}"/><child link="sensor_{i}"/>'
            f'<origin xyz="{x} 0 {z}" rpy="0 {p} 0"/></joint>\n'
            # a massless frame too, as real URDFs carry (IMU, camera optical frames)
            f'<link name="frame_{i}"/><joint name="frame_{i}_fixed" type="fixed"><parent link="sensor_{i}"/>'
            f'<child link="frame_{i}"/><origin xyz="0.01 0 0" rpy="0 0 0"/></joint>\n'
        )
    return text.replace("</robot>", "".join(extra) + "</robot>")


def generate(urdf, out):
    r = subprocess.run(
        [sys.executable, "-m", "codegen", "model", "--urdf", str(urdf), "--out", str(out), "--quiet"],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    d = out / "model"
    return sum(os.path.getsize(d / f) for f in os.listdir(d))


def test_fixed_sensor_links_cost_no_kernel_size(tmp_path):
    sensors = tmp_path / "sensors.urdf"
    sensors.write_text(sensor_urdf())
    base = generate(URDF, tmp_path / "base")
    more = generate(sensors, tmp_path / "more")
    # Not identical: the merged masses move each body's CoM off its axis,
    # which adds terms (measured 1.13x); one body per sensor gave 8x.
    assert more < 1.25 * base, (base, more)
    r = read_urdf(sensors)
    assert [n for n, l in r.links.items() if l.inertial] == PARENTS
    assert "l_sole" in r.links and "r_sole" in r.links
    assert not any(n.startswith(("sensor_", "frame_")) for n in r.links)


def test_merged_dynamics_agree_with_pinocchio(tmp_path):
    text = sensor_urdf()
    path = tmp_path / "sensors.urdf"
    path.write_text(text)
    robot = read_urdf(path)
    y, yd = ca.SX.sym("y", 9), ca.SX.sym("yd", 9)
    m = PlanarModel(robot, y, yd)
    M = m.mass_matrix()
    fn = ca.Function("dyn", [y, yd], [M, m.coriolis_times_yd() + m.gravity(), m.com()])
    pm = pinocchio_model(xml=text)
    base_mass = sum(l.inertial.mass for l in read_urdf(URDF).links.values() if l.inertial)
    assert abs(robot.total_mass() - base_mass - sum(0.02 + 0.001 * i for i in range(50))) < 1e-12
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(20):
        yv, ydv = rng.uniform(-1, 1, 9), rng.uniform(-2, 2, 9)
        Mv, hv, cv = (np.array(v) for v in fn(yv, ydv))
        ref = pinocchio_eval(pm, yv, ydv, np.zeros(9))
        worst = max(worst, rel_err(Mv, ref["M"]), rel_err(hv.ravel(), ref["h"]), rel_err(cv.ravel(), ref["com"]))
    assert worst < 1e-9, worst
