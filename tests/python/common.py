"""Helpers shared by the Python checks: paths, the seawalk binary, Pinocchio."""

import json
import os
import subprocess

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
URDF = os.path.join(ROOT, "urdf", "c_runner.urdf")
JOINTS = ["l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"]


def seawalk(*args, check=True):
    """Run the seawalk CLI (debug build, built by `cargo test`)."""
    cmd = ["cargo", "run", "-q", "--bin", "seawalk", "--"] + list(args)
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"{' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r


def pinocchio_model(urdf_path=URDF, xml=None):
    import pinocchio as pin

    root = pin.JointModelComposite()
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPZ())
    root.addJoint(pin.JointModelRY())
    m = pin.buildModelFromXML(xml, root) if xml is not None else pin.buildModelFromUrdf(urdf_path, root)
    return m


def to_pin(model, y):
    """seawalk y (base + joints in JOINTS order) -> Pinocchio q (same for v, a)."""
    q = np.zeros(model.nq)
    q[0:3] = y[0:3]
    for i, j in enumerate(JOINTS):
        q[model.joints[model.getJointId(j)].idx_q] = y[3 + i]
    return q


def perm(model):
    """Index map: seawalk coordinate i -> Pinocchio velocity index."""
    p = [0, 1, 2] + [model.joints[model.getJointId(j)].idx_v for j in JOINTS]
    return np.array(p)


def pinocchio_eval(model, y, yd, ydd):
    """M, h, g, O, com, J_com, sole poses/Jacobians in seawalk's ordering."""
    import pinocchio as pin

    d = model.createData()
    q, v, a = to_pin(model, y), to_pin(model, yd), to_pin(model, ydd)
    p = perm(model)
    M = pin.crba(model, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    out = {
        "M": M[np.ix_(p, p)],
        "h": pin.nonLinearEffects(model, d, q, v)[p],
        "g": pin.computeGeneralizedGravity(model, d, q)[p],
        "O": pin.rnea(model, d, q, v, a)[p],
    }
    c = pin.centerOfMass(model, d, q)
    out["com"] = np.array([c[0], c[2]])
    Jc = pin.jacobianCenterOfMass(model, d, q)
    out["J_com"] = Jc[[0, 2], :][:, p]
    pin.computeJointJacobians(model, d, q)
    pin.framesForwardKinematics(model, d, q)
    for s in ("l", "r"):
        fid = model.getFrameId(f"{s}_sole")
        T = d.oMf[fid]
        R = T.rotation
        out[f"sole_{s}"] = np.array([T.translation[0], T.translation[2], np.arctan2(R[0, 2], R[0, 0])])
        J = pin.getFrameJacobian(model, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        out[f"J_{s}"] = J[[0, 2, 4], :][:, p]
    return out


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi
