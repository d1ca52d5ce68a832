"""Bad URDFs get one clear line naming the file and element, exit code 2."""

import os
import subprocess
import sys

import pytest

from common import ROOT, URDF

BASE = open(URDF).read()

CASES = {
    "non_y_axis": (
        lambda s: s.replace('<axis xyz="0 1 0"/>\n    <limit lower="-0.05"', '<axis xyz="1 0 0"/>\n    <limit lower="-0.05"', 1),
        ["joint 'l_knee'", "axis"],
    ),
    "missing_foot_frame": (
        lambda s: s.replace('<link name="l_sole"/>', "").replace('<child link="l_sole"/>', '<child link="l_sole_x"/>'),
        ["l_sole"],
    ),
    "negative_mass": (lambda s: s.replace('<mass value="1.2"/>', '<mass value="-1.2"/>', 1), ["link 'l_foot'", "mass"]),
    "non_spd_inertia": (
        lambda s: s.replace('iyy="0.22"', 'iyy="-0.22"', 1),
        ["link 'l_thigh'", "positive definite"],
    ),
    "missing_joint": (lambda s: s.replace('name="r_ankle"', 'name="r_ankle_renamed"'), ["r_ankle"]),
    "malformed_xml": (lambda s: s[: len(s) // 2], ["XML", "malformed"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_urdf_one_clear_line(case, tmp_path):
    mutate, needles = CASES[case]
    text = mutate(BASE)
    assert text != BASE, "mutation did not apply"
    bad = tmp_path / f"{case}.urdf"
    bad.write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "codegen", "model", "--urdf", str(bad), "--out", str(tmp_path / "out"), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert str(bad) in lines[0], lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert not (tmp_path / "out" / "model").exists(), "nothing is written for a bad URDF"


# --- issue 14: an extended corpus of malformed inputs -------------------------
# Every case: exit code 2, exactly one short line on stderr, no traceback,
# and the output directory exactly as it was before the run.

GOOD_NLP = """
import casadi as ca
x = ca.SX.sym("x", 2)
f = (x[0] - 1) ** 2 + (x[1] - 2) ** 2
lbx = [-10, -10]
ubx = [10, 10]
x0 = [0, 0]
f_opt = 0.0
doc = {doc}
"""

NLP_CASES = {
    # file name, body, needles
    "free_symbol": ("free.py", 'import casadi as ca\nx = ca.SX.sym("x", 2)\ny = ca.SX.sym("y")\nf = x[0] ** 2 + y\nlbx = [-1, -1]\nubx = [1, 1]\nx0 = [0, 0]\n', ["free.py", "f", "neither x nor p", "y"]),
    "unsupported_op": ("erf.py", 'import casadi as ca\nx = ca.SX.sym("x", 1)\nf = ca.erf(x[0])\nlbx = [-1]\nubx = [1]\nx0 = [0]\n', ["erf.py", "unsupported CasADi opcode"]),
    "hyphen": ("my-problem.py", GOOD_NLP.format(doc='"d"'), ["my-problem.py", "file name", "not usable"]),
    "keyword": ("type.py", GOOD_NLP.format(doc='"d"'), ["type.py", "reserved"]),
    "digit_first": ("1abc.py", GOOD_NLP.format(doc='"d"'), ["1abc.py", "file name"]),
    "syntax_error": ("broken.py", "x = (\n", ["broken.py", "module", "failed to run"]),
    "raises": ("raises.py", "raise ValueError('boom')\n", ["raises.py", "ValueError", "boom"]),
    "missing_x": ("nox.py", "f = 1\n", ["nox.py", "missing"]),
    "x_not_sx": ("xlist.py", "x = [1, 2]\nf = 1\nlbx = [0, 0]\nubx = [1, 1]\nx0 = [0, 0]\n", ["xlist.py", "x"]),
    "bounds_length": ("blen.py", GOOD_NLP.format(doc='"d"').replace("lbx = [-10, -10]", "lbx = [-10, -10, -10]"), ["blen.py", "lbx", "expected 2"]),
    "crossed_bounds": ("cross.py", GOOD_NLP.format(doc='"d"').replace("lbx = [-10, -10]", "lbx = [20, -10]"), ["cross.py", "lbx[0]", "exceeds"]),
    "nan_start": ("nanstart.py", GOOD_NLP.format(doc='"d"').replace("x0 = [0, 0]", "x0 = [float('nan'), 0]"), ["nanstart.py", "x0[0]", "NaN"]),
    "vector_f": ("vecf.py", GOOD_NLP.format(doc='"d"').replace("f = (x[0] - 1) ** 2 + (x[1] - 2) ** 2", "f = x"), ["vecf.py", "f", "scalar"]),
    "f_opt_text": ("fopt.py", GOOD_NLP.format(doc='"d"').replace("f_opt = 0.0", "f_opt = 'zero'"), ["fopt.py", "f_opt", "number"]),
    "huge_message": ("huge.py", "raise ValueError('" + "x" * 1_000_000 + "')\n", ["huge.py", "characters"]),
}


def _snapshot(d):
    if not d.exists():
        return None
    return {p.name: p.read_bytes() for p in sorted(d.iterdir())}


def _run(args, tmp_path):
    return subprocess.run([sys.executable, "-m", "codegen"] + args, cwd=ROOT, capture_output=True, text=True)


def _assert_one_short_line(r, needles):
    assert r.returncode == 2, (r.returncode, r.stderr[:2000])
    assert "Traceback" not in r.stderr, r.stderr[:2000]
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, r.stderr[:2000]
    assert len(lines[0]) < 1200, len(lines[0])
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.mark.parametrize("case", sorted(NLP_CASES))
def test_bad_nlp_one_short_line_and_output_untouched(case, tmp_path):
    name, body, needles = NLP_CASES[case]
    good = tmp_path / "good.py"
    good.write_text(GOOD_NLP.format(doc='"fine"'))
    bad = tmp_path / name
    bad.write_text(body)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.rs").write_text("// an earlier run\n")
    before = _snapshot(out)
    # A multi-file run with one bad file: nothing is written.
    r = _run(["nlp", str(good), str(bad), "--out", str(out)], tmp_path)
    _assert_one_short_line(r, needles)
    assert _snapshot(out) == before, "the output directory changed"


def test_docs_with_quotes_and_newlines_are_escaped(tmp_path):
    good = tmp_path / "quoted.py"
    doc = 'a "quoted" doc \\\\ with a backslash\\nand a second line'
    good.write_text(GOOD_NLP.format(doc=repr(doc)))
    out = tmp_path / "out"
    r = _run(["nlp", str(good), "--out", str(out)], tmp_path)
    assert r.returncode == 0, r.stderr
    text = (out / "quoted.rs").read_text()
    sys.path.insert(0, ROOT)
    from codegen.emit_rust import rust_str

    want = eval(repr(doc))
    assert f"doc: {rust_str(want)}," in text
    assert "//! a \"quoted\" doc" in text and "\n//! and" not in text


def test_bad_out_is_one_line(tmp_path):
    good = tmp_path / "good.py"
    good.write_text(GOOD_NLP.format(doc='"fine"'))
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for out, needle in ((a_file, "not a directory"), (a_file / "sub", "cannot create")):
        r = _run(["nlp", str(good), "--out", str(out)], tmp_path)
        _assert_one_short_line(r, [str(out), needle])
        r = _run(["model", "--urdf", URDF, "--out", str(out), "--quiet"], tmp_path)
        _assert_one_short_line(r, ["--out"])


def test_huge_urdf_attribute_gives_a_short_error(tmp_path):
    text = BASE.replace('<mass value="1.2"/>', '<mass value="' + "x" * 1_000_000 + '"/>', 1)
    bad = tmp_path / "huge.urdf"
    bad.write_text(text)
    r = _run(["model", "--urdf", str(bad), "--out", str(tmp_path / "out"), "--quiet"], tmp_path)
    _assert_one_short_line(r, ["huge.urdf", "mass", "characters"])
    assert not (tmp_path / "out" / "model").exists()


def test_quoted_robot_and_link_names_are_escaped(tmp_path):
    text = BASE.replace('<robot name="c_runner"', '<robot name="c &quot;runner&quot; \\ v2"', 1)
    assert text != BASE
    urdf = tmp_path / "quoted.urdf"
    urdf.write_text(text)
    r = _run(["model", "--urdf", str(urdf), "--out", str(tmp_path / "out"), "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    mod = (tmp_path / "out" / "model" / "mod.rs").read_text()
    assert 'pub const ROBOT_NAME: &str = "c \\"runner\\" \\\\ v2";' in mod
