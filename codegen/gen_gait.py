"""Gait chain kernels -> generated/gait/ (written by `python3 -m codegen model`).

`gait_point(u, out)`: the per-grid-point chain of codegen/gait.py (50 values);
`gait_point_jac(u, jac)`: its Jacobian d out / d u, structural nonzeros only
in column-compressed order, with the pattern as `GAIT_POINT_JAC_JAC_ROWS` /
`_COLS`.
"""

import os
import sys
import time

import casadi as ca

from .emit_rust import emit_function, prepare
from .gait import N_IN, N_OUT, build_gait_point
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
    gdir = os.path.join(out_dir, "gait")
    os.makedirs(gdir, exist_ok=True)
    hdr = header(f"the URDF '{urdf_name}'", robot.sha256, regen, generator_sha256)
    files = {
        "point.rs": hdr + "// Gait chain kernels (included by mod.rs).\n\n" + src_v + "\n" + src_j,
        "mod.rs": hdr
        + "//! Per-grid-point chain kernels of the gait OCP (see codegen/gait.py).\n\n"
        + 'include!("point.rs");\n\n'
        + f'/// SHA-256 of the URDF these kernels were generated from.\npub const URDF_SHA256: &str = "{robot.sha256}";\n'
        + f'/// Combined SHA-256 of the generator sources (as generated/model\'s `GENERATOR_SHA256`).\npub const GENERATOR_SHA256: &str = "{generator_sha256}";\n'
        + f"/// Inputs of `gait_point`.\npub const N_IN: usize = {N_IN};\n"
        + f"/// Outputs of `gait_point`.\npub const N_OUT: usize = {N_OUT};\n"
        + f"/// Structural nonzeros of `gait_point_jac`.\npub const JAC_NNZ: usize = {jac.nnz()};\n"
        + f"/// CasADi instructions of (`gait_point`, `gait_point_jac`).\npub const INSTRUCTIONS: (usize, usize) = ({fv.n_instructions()}, {fj.n_instructions()});\n",
    }
    from .gen_model import write_files

    write_files(gdir, files)
    if verbose:
        print(
            f"  gait_point {fv.n_instructions()} / gait_point_jac {fj.n_instructions()} instructions "
            f"({jac.nnz()} nonzeros), {time.time() - t0:.1f} s",
            file=sys.stderr,
        )
