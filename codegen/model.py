"""Planar floating-base symbolic model (CasADi SX) of a URDF biped.

y = [x, z, phi, q_lh, q_lk, q_la, q_rh, q_rk, q_ra]: (x, z) is the root
link's origin, phi its rotation about world +y. A rotation th about +y maps a
link-frame vector (a, b) in the x-z plane to (cos th a + sin th b,
-sin th a + cos th b). Dynamics follow from the Lagrangian
T = sum 1/2 m |v_c|^2 + 1/2 I_yy w^2, V = sum m g z_c.
"""

from dataclasses import dataclass

import casadi as ca

from .urdf import JOINT_ORDER, SOLE_FRAMES

GRAVITY = 9.81
NQ = 9


def _rotate(th, a, b):
    c, s = ca.cos(th), ca.sin(th)
    return c * a + s * b, -s * a + c * b


@dataclass
class Pose:
    x: object
    z: object
    th: object


class PlanarModel:
    """Symbolic kinematics and dynamics; `scale` (per body) models mass mismatch."""

    def __init__(self, robot, y, yd, scale=None):
        self.robot = robot
        self.y = y
        self.yd = yd
        self.bodies = [n for n, l in robot.links.items() if l.inertial is not None]
        self.scale = scale if scale is not None else [1.0] * len(self.bodies)
        self.poses = self._forward_kinematics()

    # --- kinematics -------------------------------------------------------
    def _forward_kinematics(self):
        r = self.robot
        poses = {r.root: Pose(self.y[0], self.y[1], self.y[2])}
        pending = list(r.joints)
        while pending:
            progressed = False
            for j in list(pending):
                if j.parent not in poses:
                    continue
                p = poses[j.parent]
                dx, dz = _rotate(p.th, j.ox, j.oz)
                th = p.th + j.pitch
                if j.kind != "fixed":
                    th = th + j.axis_sign * self.y[3 + JOINT_ORDER.index(j.name)]
                poses[j.child] = Pose(p.x + dx, p.z + dz, th)
                pending.remove(j)
                progressed = True
            if not progressed:
                raise RuntimeError("joint tree is not connected")  # read_urdf rules this out
        return poses

    def link_pose(self, name):
        p = self.poses[name]
        return ca.vertcat(p.x, p.z, p.th)

    def sole_pose(self, sole):
        assert sole in SOLE_FRAMES
        return self.link_pose(sole)

    def body_com(self, name):
        p = self.poses[name]
        i = self.robot.links[name].inertial
        dx, dz = _rotate(p.th, i.com_x, i.com_z)
        return p.x + dx, p.z + dz

    def total_mass(self):
        return sum(s * self.robot.links[b].inertial.mass for s, b in zip(self.scale, self.bodies))

    def com(self):
        m = self.total_mass()
        cx = sum(s * self.robot.links[b].inertial.mass * self.body_com(b)[0] for s, b in zip(self.scale, self.bodies))
        cz = sum(s * self.robot.links[b].inertial.mass * self.body_com(b)[1] for s, b in zip(self.scale, self.bodies))
        return ca.vertcat(cx / m, cz / m)

    # --- dynamics ---------------------------------------------------------
    def mass_matrix(self):
        y = self.y
        M = ca.SX.zeros(NQ, NQ)
        for s, b in zip(self.scale, self.bodies):
            i = self.robot.links[b].inertial
            c = ca.vertcat(*self.body_com(b))
            Jc = ca.jacobian(c, y)
            Jw = ca.jacobian(self.poses[b].th, y)
            M += s * (i.mass * ca.mtimes(Jc.T, Jc) + i.iyy * ca.mtimes(Jw.T, Jw))
        return M

    def potential(self):
        return sum(s * self.robot.links[b].inertial.mass * GRAVITY * self.body_com(b)[1] for s, b in zip(self.scale, self.bodies))

    def gravity(self):
        return ca.gradient(self.potential(), self.y)

    def coriolis_times_yd(self, M=None):
        """C(y, yd) yd = sum_b m_b Jc_b^T (Jd_c,b yd).

        By d'Alembert, the Lagrangian's velocity terms are the generalized
        forces of each body's velocity-product acceleration: its CoM
        acceleration at ydd = 0, a_c = d/dt (Jc yd) = Jdc yd, and its angular
        one, which is zero in the plane (w is a fixed sum of angle rates).
        This is far cheaper than Mdot yd - 1/2 d/dy (yd^T M yd), which the
        tests check it against.
        """
        y, yd = self.y, self.yd
        out = ca.SX.zeros(NQ, 1)
        for s, b in zip(self.scale, self.bodies):
            i = self.robot.links[b].inertial
            c = ca.vertcat(*self.body_com(b))
            Jc = ca.jacobian(c, y)
            ac = ca.jtimes(ca.mtimes(Jc, yd), y, yd)
            out += s * i.mass * ca.mtimes(Jc.T, ac)
        return out

    def _body_jacobians(self):
        for s, b in zip(self.scale, self.bodies):
            i = self.robot.links[b].inertial
            Jc = ca.jacobian(ca.vertcat(*self.body_com(b)), self.y)
            yield s * i.mass, Jc, ca.jtimes(Jc, self.y, self.yd)

    def coriolis_matrix(self):
        """C(y, yd) = sum_b m_b Jc_b^T Jdc_b: the body-Jacobian factorization.

        C yd equals `coriolis_times_yd`, and Mdot - 2C = sum m (Jdc^T Jc -
        Jc^T Jdc) is skew-symmetric (the property PD+ needs); the angular
        terms vanish in the plane. It is not the Christoffel C, which the
        tests do not require."""
        return sum((m * ca.mtimes(Jc.T, Jdc) for m, Jc, Jdc in self._body_jacobians()), ca.SX.zeros(NQ, NQ))

    def coriolis_product(self, v):
        """C(y, yd) v without forming C (the PD+ feedforward C yd_d)."""
        return sum((m * ca.mtimes(Jc.T, ca.mtimes(Jdc, v)) for m, Jc, Jdc in self._body_jacobians()), ca.SX.zeros(NQ, 1))

    def coriolis_times_yd_lagrange(self, M):
        """Reference form: C yd = Mdot yd - 1/2 d/dy (yd^T M yd)."""
        y, yd = self.y, self.yd
        Mdot = ca.jtimes(M, y, yd)
        return ca.mtimes(Mdot, yd) - 0.5 * ca.gradient(ca.mtimes([yd.T, M, yd]), y)
