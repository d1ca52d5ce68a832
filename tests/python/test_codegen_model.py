"""The symbolic model's two forms of C(y, yd) yd agree (d'Alembert per body
vs the Lagrangian Mdot yd - 1/2 d/dy(yd^T M yd)), and the emitter refuses
what it cannot translate."""

import casadi as ca
import numpy as np
import pytest

from common import ROOT, URDF

import sys

sys.path.insert(0, ROOT)
from codegen.emit_rust import EmitError, emit_function, prepare  # noqa: E402
from codegen.model import PlanarModel  # noqa: E402
from codegen.urdf import read_urdf  # noqa: E402


def test_coriolis_forms_agree():
    r = read_urdf(URDF)
    y, yd = ca.SX.sym("y", 9), ca.SX.sym("yd", 9)
    m = PlanarModel(r, y, yd)
    M = m.mass_matrix()
    f = ca.Function("d", [y, yd], [m.coriolis_times_yd() - m.coriolis_times_yd_lagrange(M)])
    rng = np.random.default_rng(0)
    for _ in range(20):
        d = np.array(f(rng.uniform(-2, 2, 9), rng.uniform(-3, 3, 9))).ravel()
        assert np.max(np.abs(d)) < 1e-10


def test_unknown_opcode_is_an_error():
    x = ca.SX.sym("x")
    fn = prepare("f", [x], [ca.erf(x)])
    with pytest.raises(EmitError, match="unsupported CasADi opcode"):
        emit_function(fn, "f", "erf is not emitted")


def test_structural_zeros_are_stored_not_computed():
    x = ca.SX.sym("x", 2)
    fn = prepare("f", [x], [ca.vertcat(ca.sin(x[0]), 0, x[1] * 0, x[0] * x[1])])
    src = emit_function(fn, "f", "sparse output")
    assert fn.nnz_out(0) == 2, "0 and x*0 are structural zeros"
    lines = [l.strip() for l in src.splitlines()]
    for z in (1, 2):
        assert lines.count(f"o0[{z}] = 0.0;") == 1, src
        assert not any(l.startswith(f"o0[{z}] = w") for l in lines), src
    assert any(l.startswith("o0[0] = w") for l in lines) and any(l.startswith("o0[3] = w") for l in lines)
