"""The gait chain kernel regenerated for another robot (a scratch copy of the
URDF with heavier links and longer shanks and thighs, one leg longer than the
other), checked against Pinocchio on that URDF and against its own time
derivatives; and the Rust side refusing the scratch URDF while its kernels
were generated from the bundled one.

What it covers: the codegen's gait graph (`build_gait_point`, the graph that
`python3 -m codegen model` emits as generated/gait) for a URDF it was not
tuned on -- the closed-form leg IK (sole poses, velocities and accelerations
from Pinocchio's kinematics), the inverse dynamics and the DSP wrench split
(Pinocchio's RNEA and frame Jacobians), taud and taudd (central differences
along a polynomial trajectory), the swing heel and toe heights. Compiling
the regenerated Rust and solving the OCP for another robot is
scripts/checks/regen_urdf.sh.
"""

import math
import re
import sys

import casadi as ca
import numpy as np

from common import ROOT, URDF, perm, pinocchio_model, seawalk, to_pin

sys.path.insert(0, ROOT)
from codegen.gait import build_gait_point  # noqa: E402
from codegen.urdf import foot_extent, read_urdf  # noqa: E402


def scratch_urdf(tmp_path):
    text = open(URDF).read()
    # every mass x 1.2; left shank 0.46 m, right shank 0.45 m, both thighs 0.45 m
    text, n = re.subn(r'<mass value="([0-9.]+)"/>', lambda m: f'<mass value="{1.2 * float(m.group(1)):.6f}"/>', text)
    assert n == 7
    parts = text.split('<origin xyz="0.0 0.0 -0.44" rpy="0 0 0"/>')
    assert len(parts) == 5  # l_knee, l_ankle, r_knee, r_ankle
    lengths = ["-0.45", "-0.46", "-0.45", "-0.45"]
    text = parts[0] + "".join(f'<origin xyz="0.0 0.0 {l}" rpy="0 0 0"/>' + p for l, p in zip(lengths, parts[1:]))
    p = tmp_path / "scratch.urdf"
    p.write_text(text)
    return p


def kernel(path):
    robot = read_urdf(str(path))
    heel_toe = foot_extent(robot, "r_sole")
    u, out = build_gait_point(robot, heel_toe)
    return ca.Function("gait_point", [u], [out]), heel_toe


def poly_u(c, t):
    """Kernel input at t for polynomial curves: c[a] are the Taylor
    coefficients (value, 1st, ..., 6th derivative at 0) of curve a (trunk
    x, z, phi, sole x, z, phi), alpha quadratic (c[6])."""
    u = np.zeros(33)
    for a in range(6):
        for k in range(5):
            u[(0 if a < 3 else 15) + 3 * k + a % 3] = sum(c[a][k + i] * t**i / math.factorial(i) for i in range(len(c[a]) - k))
    a0, a1, a2 = c[6]
    u[30:33] = [a0 + a1 * t + 0.5 * a2 * t * t, a1 + a2 * t, a2]
    return u


def random_curves(rng, z_trunk):
    c = []
    for base in ([0.02, z_trunk, 0.05], [-0.15, 0.06, 0.1]):
        for v in base:
            c.append([v] + list(rng.normal(0.0, 0.3, 6)))
    c.append([rng.uniform(0.2, 0.8), rng.normal(0, 1), rng.normal(0, 3)])
    return c


def test_gait_kernel_for_a_scratch_urdf_agrees_with_pinocchio(tmp_path):
    import pinocchio as pin

    path = scratch_urdf(tmp_path)
    f, (heel, toe) = kernel(path)
    model = pinocchio_model(str(path))
    data = model.createData()
    p = perm(model)
    fid = {s: model.getFrameId(f"{s}_sole") for s in ("l", "r")}
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(7)
    checked = 0
    worst = {}

    def note(k, v):
        worst[k] = max(worst.get(k, 0.0), float(np.max(np.abs(v))))

    while checked < 15:
        c = random_curves(rng, rng.uniform(0.80, 0.92))
        t = rng.uniform(-0.05, 0.05)
        u = poly_u(c, t)
        o = np.array(f(u)).ravel()
        if not np.all(np.isfinite(o)) or min(o[4], o[7]) < 0.1:  # unreachable or knee nearly straight
            continue
        checked += 1
        y, yd, ydd = o[0:9], o[9:18], o[18:27]
        tau, taud, taudd, W = o[27:33], o[33:39], o[39:45], o[45:48]
        q, v, a = to_pin(model, y), to_pin(model, yd), to_pin(model, ydd)
        pin.forwardKinematics(model, data, q, v, a)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q)
        S = [u[15 + 3 * k : 18 + 3 * k] for k in range(3)]
        J = {}
        for s, goal in (("l", [np.zeros(3)] * 3), ("r", S)):
            T = data.oMf[fid[s]]
            pose = np.array([T.translation[0], T.translation[2], np.arctan2(T.rotation[0, 2], T.rotation[0, 0])])
            vel = pin.getFrameVelocity(model, data, fid[s], lwa)
            acc = pin.getFrameClassicalAcceleration(model, data, fid[s], lwa)
            note("sole pose", pose - goal[0])
            note("sole velocity", np.array([vel.linear[0], vel.linear[2], vel.angular[1]]) - goal[1])
            note("sole acceleration", np.array([acc.linear[0], acc.linear[2], acc.angular[1]]) - goal[2])
            J[s] = pin.getFrameJacobian(model, data, fid[s], lwa)[[0, 2, 4], :][:, p]
            if s == "r":
                for x, zi in ((heel, 48), (toe, 49)):
                    note("heel/toe height", (T.translation + T.rotation @ np.array([x, 0.0, 0.0]))[2] - o[zi])
        # O(y, yd, ydd) = [0; tau] + (alpha J_l + (1 - alpha) J_r)^T W
        O = pin.rnea(model, data, q, v, a)[p]
        Ja = u[30] * J["l"] + (1 - u[30]) * J["r"]
        rhs = Ja.T @ W
        rhs[3:] += tau
        note("inverse dynamics", (O - rhs) / (1.0 + np.max(np.abs(O))))
        # taud, taudd: 4th-order central differences in time along the same curves
        h = 1e-3
        outs = [np.array(f(poly_u(c, t + s * h))).ravel() for s in (-2, -1, 1, 2)]
        d = lambda i: (outs[0][i] - 8 * outs[1][i] + 8 * outs[2][i] - outs[3][i]) / (12 * h)
        note("taud", (d(slice(27, 33)) - taud) / (1.0 + np.max(np.abs(taud))))
        note("taudd", (d(slice(33, 39)) - taudd) / (1.0 + np.max(np.abs(taudd))))
        note("yd, ydd", np.concatenate([d(slice(0, 9)) - yd, d(slice(9, 18)) - ydd]) / (1.0 + np.max(np.abs(ydd))))
    # Negative control: the bundled robot's kernel does not place the scratch robot's sole.
    f0, _ = kernel(URDF)
    q0 = to_pin(model, np.array(f0(u)).ravel()[0:9])
    pin.framesForwardKinematics(model, data, q0)
    T = data.oMf[fid["r"]]
    assert np.hypot(T.translation[0] - S[0][0], T.translation[2] - S[0][1]) > 1e-3
    print("worst per check:", worst)
    tol = {"taud": 1e-6, "taudd": 1e-6, "yd, ydd": 1e-6}
    bad = {k: v for k, v in worst.items() if not v < tol.get(k, 1e-9)}
    assert not bad, f"scratch-URDF gait kernel disagrees: {bad}"


def test_rust_side_rejects_the_scratch_urdf_as_stale(tmp_path):
    path = scratch_urdf(tmp_path)
    r = seawalk("model", "check", "--urdf", str(path), check=False)
    assert r.returncode != 0, r.stdout
    msg = r.stderr + r.stdout
    assert "python3 -m codegen model" in msg, msg
