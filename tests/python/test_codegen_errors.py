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
