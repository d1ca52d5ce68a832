"""Gait chain kernels -> generated/gait/ (written by `python3 -m codegen model`).

`gait_point(u, out)`: the per-grid-point chain of codegen/gait.py (50 values);
`gait_point_jac(u, jac)`: its Jacobian d out / d u, structural nonzeros only
in column-compressed order, with the pattern as `GAIT_POINT_JAC_JAC_ROWS` /
`_COLS`.
`gait_curv_ssp` / `gait_curv_dsp(u, w, h, scratch)`: the lower triangle of
`sum_o w_o d^2 out_o / du^2` w.r.t. the inputs the curves move in each phase
(codegen/gait.py), emitted in parts (codegen/emit_chunked.py) so that rustc
compiles them, with CasADi's own values at one check point for the tests.
"""

import math
import os
import sys
import time

import casadi as ca

from .emit_chunked import emit_chunked
from .errors import CodegenError
from .emit_rust import emit_function, literal, prepare
from .gait import CURVATURE_PHASES, N_IN, N_OUT, build_gait_curvature, build_gait_point
from .stamp import header
from .urdf import foot_extent


def generate(robot, urdf_name, out_dir, regen, generator_sha256, verbose=True):
    t0 = time.time()
    u, out = build_gait_point(robot, foot_extent(robot, "r_sole"))
    jac = ca.jacobian(out, u)
    fv = prepare("gait_point", [u], [out])
    fj = prepare("gait_point_jac", [u], [jac])
    doc_v = (
        "Chain of one OCP grid point: u = [trunk pose and derivatives 0..4 (15), right sole\n"
        "pose and derivatives 0..4 (15), alpha, alphad, alphadd] -> out = [y, yd, ydd (27),\n"
        "tau, taud, taudd (18), W (3), right heel and toe height (2)] (codegen/gait.py)."
    )
    doc_j = "d out / d u of `gait_point` (50 x 33): structural nonzeros only, column-compressed."
    src_v = emit_function(fv, "gait_point", doc_v, in_names=["u"], out_names=["out"])
    src_j = emit_function(fj, "gait_point_jac", doc_j, dense=False, in_names=["u"], out_names=["jac"])
    src_c, consts_c, counts_c = _curvature(u, out, fv, robot.path)
    gdir = os.path.join(out_dir, "gait")
    os.makedirs(gdir, exist_ok=True)
    hdr = header(f"the URDF '{urdf_name}'", robot.sha256, regen, generator_sha256)
    files = {
        "point.rs": hdr + "// Gait chain kernels (included by mod.rs).\n\n" + src_v + "\n" + src_j,
        "curvature.rs": hdr + "// Gait curvature kernels (included by mod.rs).\n\n" + src_c,
        "mod.rs": hdr
        + "//! Per-grid-point chain kernels of the gait OCP (see codegen/gait.py).\n\n"
        + 'include!("point.rs");\ninclude!("curvature.rs");\n\n'
        + f'/// SHA-256 of the URDF these kernels were generated from.\npub const URDF_SHA256: &str = "{robot.sha256}";\n'
        + f'/// Combined SHA-256 of the generator sources (as generated/model\'s `GENERATOR_SHA256`).\npub const GENERATOR_SHA256: &str = "{generator_sha256}";\n'
        + f"/// Inputs of `gait_point`.\npub const N_IN: usize = {N_IN};\n"
        + f"/// Outputs of `gait_point`.\npub const N_OUT: usize = {N_OUT};\n"
        + f"/// Structural nonzeros of `gait_point_jac`.\npub const JAC_NNZ: usize = {jac.nnz()};\n"
        + f"/// CasADi instructions of (`gait_point`, `gait_point_jac`).\npub const INSTRUCTIONS: (usize, usize) = ({fv.n_instructions()}, {fj.n_instructions()});\n"
        + consts_c,
    }
    from .gen_model import write_files

    write_files(gdir, files)
    if verbose:
        print(
            f"  gait_point {fv.n_instructions()} / gait_point_jac {fj.n_instructions()} instructions "
            f"({jac.nnz()} nonzeros), curvature {counts_c}, {time.time() - t0:.1f} s",
            file=sys.stderr,
        )


# Statements per generated part of a curvature kernel (emit_chunked).
CURVATURE_PART = 4000


def _check_point(fv, path):
    """A kernel input where the chain is defined (both knees bent): trunk
    upright over the stance foot, swing sole 0.1 m ahead and 5 cm up,
    small smooth derivatives; and base-output weights. Deterministic."""
    for zc in [0.3 + 0.01 * i for i in range(150)]:
        u = [0.02 * math.sin(1.3 * i + 0.4) for i in range(N_IN)]
        u[0:3], u[15:18], u[30:33] = [0.01, zc, 0.02], [0.1, 0.05, 0.03], [0.7, -1.1, 2.3]
        y = [float(v) for v in fv(ca.DM(u)).full().ravel()]
        knees = (y[4], y[7])
        if all(math.isfinite(v) for v in y) and min(abs(k) for k in knees) > 0.3:
            return u, [math.cos(0.7 * i + 0.2) for i in range(N_OUT)]
    raise CodegenError(path, "gait curvature check point", "no trunk height where both knees bend")


def _curvature(u, out, fv, path):
    """Source, mod.rs constants and instruction counts of both curvature kernels."""
    cu, cw = _check_point(fv, path)
    srcs, consts, counts = [], [], {}
    consts.append(f"/// Check point of the curvature kernels: input.\npub const CURV_CHECK_U: [f64; {N_IN}] = [{', '.join(map(literal, cu))}];\n")
    consts.append(f"/// Check point of the curvature kernels: weights.\npub const CURV_CHECK_W: [f64; {N_OUT}] = [{', '.join(map(literal, cw))}];\n")
    for phase, (_, _, n_free) in CURVATURE_PHASES.items():
        w, h = build_gait_curvature(u, out, phase)
        fn = prepare(f"gait_curv_{phase}", [u, w], [h])
        doc = (
            f"Lower triangle of sum_o w_o d^2 out_o / du^2 of `gait_point` w.r.t. u[0..{n_free}]\n"
            f"in the {phase.upper()} (codegen/gait.py, CURVATURE_PHASES), column-compressed nonzeros;\n"
            "`s`: scratch."
        )
        srcs.append(emit_chunked(fn, f"gait_curv_{phase}", doc, CURVATURE_PART, ["u", "w"], "h"))
        ref = [float(v) for v in fn(ca.DM(cu), ca.DM(cw)).nonzeros()]
        name = phase.upper()
        consts.append(f"/// Free inputs of `gait_curv_{phase}` (u[0..N]).\npub const CURV_{name}_N: usize = {n_free};\n")
        consts.append(f"/// Nonzeros of `gait_curv_{phase}`.\npub const CURV_{name}_NNZ: usize = {fn.sparsity_out(0).nnz()};\n")
        consts.append(f"/// CasADi instructions of `gait_curv_{phase}`.\npub const CURV_{name}_INSTRUCTIONS: usize = {fn.n_instructions()};\n")
        consts.append(f"/// CasADi's values of `gait_curv_{phase}` at the check point.\npub const CURV_{name}_CHECK: [f64; {len(ref)}] = [{', '.join(map(literal, ref))}];\n")
        counts[phase] = fn.n_instructions()
    return "\n".join(srcs), "".join(consts), counts
