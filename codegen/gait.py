"""Per-grid-point chain kernel of the gait OCP (Sec. IV), as CasADi SX.

Decision curves (see docs/gait.md): the trunk pose P = (x, z, phi) and the
right (swing) sole pose S = (x_s, z_s, phi_s) are B-splines; the left sole
stands at the world origin, flat. Both legs' joints follow by closed-form
planar inverse kinematics (hip -> knee -> ankle -> sole, knee-flexion
branch), so the stance contact (8) and the step kinematics (12)-(13) hold
exactly, not only on the grid.

Kernel inputs are the curves' time derivatives at one time point,
u = [P, Pd, ..., P'''' (15), S, ..., S'''' (15), alpha, alphad, alphadd (3)].
Time derivatives of any expression f(u) follow by forward AD along the
trajectory, d/dt f = jtimes(f, u_low, u_high), with the next-higher
derivative as the seed (docs/architecture.md).

Wrench resolution, for both phases in one formula: the total wrench W acts
through the alpha-weighted sole Jacobian, O = [0; tau] + J_a^T W with
J_a = alpha J_l + (1 - alpha) J_r (alpha = 1 in single support), i.e. the
left foot carries alpha W and the right foot (1 - alpha) W, each in its own
world-aligned sole frame (same CoP). The three base rows give W (their 3x3
block is unit upper-triangular, always invertible), the joint rows tau.
taud and taudd are the exact time derivatives of that resolution (11).

Outputs (50): y, yd, ydd (27); tau, taud, taudd (18); W (3); the heights of
the right foot's heel and toe above the ground (2). The Jacobian kernel is
d out / d u (50 x 33), only its structural nonzeros.
"""

import casadi as ca

from .errors import CodegenError
from .model import NQ, PlanarModel

N_IN = 33
N_OUT = 50
LEGS = (("l_hip", "l_knee", "l_ankle", "l_sole"), ("r_hip", "r_knee", "r_ankle", "r_sole"))


def _ang(wx, wz):
    """Angle a with w = |w| (cos a, -sin a): the rotation about +y that takes
    the x axis to w (model.py's convention R(th) (a, b) = (c a + s b, -s a + c b))."""
    return ca.atan2(-wz, wx)


def _rot(th, a, b):
    c, s = ca.cos(th), ca.sin(th)
    return c * a + s * b, -s * a + c * b


def leg_ik(robot, leg, trunk, sole):
    """Joint angles (hip, knee, ankle) of one leg from the trunk pose and its sole pose."""
    hip, knee, ankle, sole_name = (robot.joint(leg[0]), robot.joint(leg[1]), robot.joint(leg[2]), robot.parent_joint(leg[3]))
    if hip.parent != robot.root or knee.parent != hip.child or ankle.parent != knee.child or sole_name.parent != ankle.child:
        raise CodegenError(robot.path, f"joint '{leg[0]}'", "the gait IK needs the chain root -> hip -> knee -> ankle -> sole")
    x, z, phi = trunk
    xs, zs, ths = sole
    # hip axis in the world
    dx, dz = _rot(phi, hip.ox, hip.oz)
    hx, hz = x + dx, z + dz
    # ankle from the sole pose
    th_foot = ths - sole_name.pitch
    dx, dz = _rot(th_foot, sole_name.ox, sole_name.oz)
    ax, az = xs - dx, zs - dz
    l1 = (knee.ox**2 + knee.oz**2) ** 0.5
    l2 = (ankle.ox**2 + ankle.oz**2) ** 0.5
    b1 = float(ca.atan2(-knee.oz, knee.ox))  # Ang of the knee offset in the thigh frame
    b2 = float(ca.atan2(-ankle.oz, ankle.ox))
    Dx, Dz = ax - hx, az - hz
    c = (Dx**2 + Dz**2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    delta = knee.axis_sign * ca.acos(c)  # a2 - a1, flexion branch
    a1 = _ang(Dx, Dz) - ca.atan2(l2 * ca.sin(delta), l1 + l2 * ca.cos(delta))
    a2 = a1 + delta
    th1 = a1 - b1
    th2 = a2 - b2
    q_h = hip.axis_sign * (th1 - phi - hip.pitch)
    q_k = knee.axis_sign * (th2 - th1 - knee.pitch)
    q_a = ankle.axis_sign * (th_foot - th2 - ankle.pitch)
    return [q_h, q_k, q_a]


def build_gait_point(robot, heel_toe_r):
    """(inputs u, outputs) of the per-grid-point chain kernel (module doc)."""
    u = ca.SX.sym("u", N_IN)
    P = [u[3 * k : 3 * k + 3] for k in range(5)]
    S = [u[15 + 3 * k : 15 + 3 * k + 3] for k in range(5)]
    A = [u[30 + k] for k in range(3)]
    low = ca.vertcat(*P[:4], *S[:4], A[0], A[1])
    high = ca.vertcat(*P[1:], *S[1:], A[1], A[2])

    def D(f):
        return ca.jtimes(f, low, high)

    zero = ca.SX.zeros(1)
    left_sole = [zero, zero, zero]
    trunk = [P[0][0], P[0][1], P[0][2]]
    q = leg_ik(robot, LEGS[0], trunk, left_sole) + leg_ik(robot, LEGS[1], trunk, [S[0][0], S[0][1], S[0][2]])
    y = ca.vertcat(*trunk, *q)
    ys = [y]
    for _ in range(4):
        ys.append(D(ys[-1]))
    yv, ydv, yddv = ys[0], ys[1], ys[2]
    # Dynamics in terms of plain symbols, then substituted (keeps the model code unchanged).
    ysym, ydsym, yddsym = ca.SX.sym("y", NQ), ca.SX.sym("yd", NQ), ca.SX.sym("ydd", NQ)
    mdl = PlanarModel(robot, ysym, ydsym)
    M = mdl.mass_matrix()
    O = ca.mtimes(M, yddsym) + mdl.coriolis_times_yd(M) + mdl.gravity()
    Jl = ca.jacobian(mdl.sole_pose("l_sole"), ysym)
    Jr = ca.jacobian(mdl.sole_pose("r_sole"), ysym)
    O, Jl, Jr = ca.substitute([O, Jl, Jr], [ysym, ydsym, yddsym], [yv, ydv, yddv])
    Ja = A[0] * Jl + (1 - A[0]) * Jr
    Jb = Ja[:, :3].T  # 3x3, unit upper-triangular
    W = ca.solve(Jb, O[:3])
    tau = O[3:] - ca.mtimes(Ja[:, 3:].T, W)
    taud = D(tau)
    taudd = D(taud)
    # right foot heel and toe heights (z of sole-frame points (heel, 0), (toe, 0))
    heel, toe = heel_toe_r
    zs, ths = S[0][1], S[0][2]
    zh = zs - ca.sin(ths) * heel
    zt = zs - ca.sin(ths) * toe
    out = ca.vertcat(yv, ydv, yddv, tau, taud, taudd, W, zh, zt)
    assert out.shape[0] == N_OUT
    return u, out


# Inputs the curvature kernels differentiate in each phase: in the SSP
# alpha = 1 (alphad = alphadd = 0) and the trunk and swing sole move; in the
# DSP the swing sole stands (its derivatives are 0) and only the trunk moves.
CURVATURE_PHASES = {"ssp": (range(30, 33), [1.0, 0.0, 0.0], 30), "dsp": (range(18, 30), [0.0] * 12, 15)}


def build_gait_curvature(u, out, phase):
    """(weights w, lower triangle of C = sum_o w_o d^2 out_o / du^2) of one
    phase (CURVATURE_PHASES): the exact second-order term of the Lagrangian
    Hessian at a grid point, w.r.t. the inputs the decision curves move."""
    fixed, values, n_free = CURVATURE_PHASES[phase]
    w = ca.SX.sym("w", N_OUT)
    idx = list(fixed)
    outp = ca.substitute(out, u[idx[0] : idx[-1] + 1], ca.DM(values))
    hess, _ = ca.hessian(ca.dot(w, outp), u[:n_free])
    return w, ca.tril(hess)
