"""The list of model kernels: name, inputs, outputs, doc (specs first).

Every kernel is a pure function of fixed-size dense inputs. Matrices are
emitted column-major (nalgebra's layout). Jacobian kernels `*_jac` are
d vec(out) / d [inputs stacked], so their FD checks in Rust are direct.
"""

from dataclasses import dataclass

import casadi as ca

from .model import NQ, PlanarModel
from .urdf import SOLE_FRAMES


@dataclass
class KernelSpec:
    name: str  # Rust function name
    group: str  # output file (generated/model/<group>.rs)
    inputs: list  # [(name, SX column)]
    outputs: list  # [(name, SX)]
    doc: str


def _jac(expr, inputs):
    return ca.jacobian(ca.vec(expr), ca.vertcat(*inputs))


def build_specs(robot):
    y = ca.SX.sym("y", NQ)
    yd = ca.SX.sym("yd", NQ)
    ydd = ca.SX.sym("ydd", NQ)
    yddd = ca.SX.sym("yddd", NQ)
    ydddd = ca.SX.sym("ydddd", NQ)
    mdl = PlanarModel(robot, y, yd)
    nb = len(mdl.bodies)
    scale = ca.SX.sym("scale", nb)
    scaled = PlanarModel(robot, y, yd, scale=[scale[i] for i in range(nb)])

    M = mdl.mass_matrix()
    g = mdl.gravity()
    h = mdl.coriolis_times_yd(M) + g
    com = mdl.com()
    Jcom = ca.jacobian(com, y)
    O = ca.mtimes(M, ydd) + h
    Od = ca.jtimes(O, ca.vertcat(y, yd, ydd), ca.vertcat(yd, ydd, yddd))
    Odd = ca.jtimes(Od, ca.vertcat(y, yd, ydd, yddd), ca.vertcat(yd, ydd, yddd, ydddd))
    Ms = scaled.mass_matrix()
    hs = scaled.coriolis_times_yd(Ms) + scaled.gravity()
    poses = ca.vertcat(*[mdl.link_pose(n) for n in mdl.bodies])

    Y = [("y", y)]
    YD = Y + [("yd", yd)]
    YDD = YD + [("ydd", ydd)]
    Y3 = YDD + [("yddd", yddd)]
    Y4 = Y3 + [("ydddd", ydddd)]
    sym = lambda ins: [s for _, s in ins]

    specs = [
        KernelSpec("mass_matrix", "dynamics", Y, [("M", M)], "Joint-space inertia M(y) (9x9, column-major)."),
        KernelSpec("bias", "dynamics", YD, [("h", h)], "Bias h(y, yd) = C(y, yd) yd + g(y)."),
        KernelSpec("gravity", "dynamics", Y, [("g", g)], "Gravity torques g(y) = dV/dy."),
        KernelSpec(
            "coriolis_matrix", "dynamics", YD, [("C", mdl.coriolis_matrix())],
            "Coriolis matrix C(y, yd) = sum m Jc^T Jdc (C yd = h - g, Mdot - 2C skew-symmetric).",
        ),
        KernelSpec(
            "coriolis_product", "dynamics", YD + [("v", ydd)], [("Cv", mdl.coriolis_product(ydd))],
            "C(y, yd) v without forming C: the PD+ feedforward term C(y, yd) yd_d.",
        ),
        KernelSpec("inverse_dynamics", "dynamics", YDD, [("O", O)], "O(y, yd, ydd) = M ydd + h (left side of (2))."),
        KernelSpec("inverse_dynamics_d", "dynamics", Y3, [("Od", Od)], "dO/dt along the trajectory: Od(y, yd, ydd, yddd)."),
        KernelSpec("inverse_dynamics_dd", "dynamics", Y4, [("Odd", Odd)], "d2O/dt2 along the trajectory: Odd(y, ..., ydddd), as in (11)."),
        KernelSpec(
            "mass_matrix_scaled", "dynamics", Y + [("scale", scale)], [("M", Ms)],
            "M(y) with every body's mass and inertia multiplied by scale[i] (model mismatch).",
        ),
        KernelSpec(
            "bias_scaled", "dynamics", YD + [("scale", scale)], [("h", hs)],
            "h(y, yd) with every body's mass and inertia multiplied by scale[i] (model mismatch).",
        ),
        KernelSpec("com", "kinematics", Y, [("com", com)], "Centre of mass (x, z) in the world [m]."),
        KernelSpec("com_jacobian", "kinematics", Y, [("Jcom", Jcom)], "CoM Jacobian d com / dy (2x9)."),
        KernelSpec("link_poses", "kinematics", Y, [("poses", poses)], "(x, z, phi) of every body frame, LINK_NAMES order."),
    ]
    fused_out = [("M", M), ("h", h)]
    for sole in SOLE_FRAMES:
        s = sole[0]  # 'l' or 'r'
        P = mdl.sole_pose(sole)
        J = ca.jacobian(P, y)
        Jd = ca.jtimes(J, y, yd)
        Jdyd = ca.mtimes(Jd, yd)
        Jdd = ca.jtimes(Jd, ca.vertcat(y, yd), ca.vertcat(yd, ydd))
        fused_out.append((f"J_{s}", J))
        specs += [
            KernelSpec(f"sole_pose_{s}", "kinematics", Y, [("pose", P)], f"Pose (x, z, phi) of {sole} in the world."),
            KernelSpec(f"sole_jacobian_{s}", "kinematics", Y, [("J", J)], f"Jacobian of the {sole} pose (3x9)."),
            KernelSpec(f"sole_jd_yd_{s}", "kinematics", YD, [("Jdyd", Jdyd)], f"Jd(y, yd) yd of {sole}."),
            KernelSpec(f"sole_jd_{s}", "kinematics", YD, [("Jd", Jd)], f"Time derivative of the {sole} Jacobian, Jd(y, yd)."),
            KernelSpec(f"sole_jdd_{s}", "kinematics", YDD, [("Jdd", Jdd)], f"Second time derivative of the {sole} Jacobian, Jdd(y, yd, ydd)."),
            KernelSpec(f"sole_jacobian_{s}_jac", "jacobians", Y, [("dJ", _jac(J, sym(Y)))], f"d vec(J_{s}) / dy (27x9)."),
            KernelSpec(f"sole_jd_yd_{s}_jac", "jacobians", YD, [("dJdyd", _jac(Jdyd, sym(YD)))], f"d (Jd yd)_{s} / d[y, yd] (3x18)."),
            KernelSpec(f"sole_jd_{s}_jac", "jacobians", YD, [("dJd", _jac(Jd, sym(YD)))], f"d vec(Jd_{s}) / d[y, yd] (27x18)."),
            KernelSpec(f"sole_jdd_{s}_jac", "jacobians", YDD, [("dJdd", _jac(Jdd, sym(YDD)))], f"d vec(Jdd_{s}) / d[y, yd, ydd] (27x27)."),
        ]
    specs += [
        KernelSpec("mass_matrix_jac", "jacobians", Y, [("dM", _jac(M, [y]))], "d vec(M) / dy (81x9)."),
        KernelSpec("bias_jac", "jacobians", YD, [("dh", _jac(h, sym(YD)))], "dh / d[y, yd] (9x18)."),
        KernelSpec("gravity_jac", "jacobians", Y, [("dg", _jac(g, [y]))], "dg / dy (9x9)."),
        KernelSpec("com_jacobian_jac", "jacobians", Y, [("dJcom", _jac(Jcom, [y]))], "d vec(Jcom) / dy (18x9)."),
        KernelSpec("inverse_dynamics_jac", "jacobians", YDD, [("dO", _jac(O, sym(YDD)))], "dO / d[y, yd, ydd] (9x27)."),
        KernelSpec("inverse_dynamics_d_jac", "jacobians", Y3, [("dOd", _jac(Od, sym(Y3)))], "dOd / d[y, ..., yddd] (9x36)."),
        KernelSpec("inverse_dynamics_dd_jac", "jacobians", Y4, [("dOdd", _jac(Odd, sym(Y4)))], "dOdd / d[y, ..., ydddd] (9x45)."),
        KernelSpec(
            "mass_bias_sole_jacobians", "fused", YD, fused_out,
            "M, h and both sole Jacobians in one pass (shared subexpressions): the controller's and the benchmark's hot call.",
        ),
    ]
    return mdl, specs
