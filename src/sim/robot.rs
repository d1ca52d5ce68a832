//! The simulated SEA biped as a [`Multibody`]: link side (2), springs (3),
//! motor side (4) with friction and saturation, in one set of 15
//! coordinates `q = \[y (9), θ (6)\]`, `v = \[ẏ, θ̇\]`.
//!
//! ```text
//! M(y) ÿ = -h(y, ẏ) + [0; τ] + J_pushᵀ F_push + Σ J_iᵀ W_i
//! B θ̈    = sat(τ_m) - τ - friction(θ̇),    τ = K (θ - q) + D (θ̇ - q̇)
//! ```
//!
//! `M` and `h` may come from mass-scaled links (model mismatch: the plant
//! differs from the controller's model). The joints have mechanical hard
//! stops at the URDF limits ([`JointStops`], on by default: a joint driven
//! past its limit meets a stiff one-sided spring-damper). The SEA spring,
//! the parallel damper, the stops and the motor friction are handed to the
//! integrator as stiff terms.
use super::actuator::ActuatorParams;
use super::body::{Energy, Multibody, Segment};
use super::joint_stop::JointStops;
use crate::model::{Foot, Mat3x9, Mat9, Model, Vec6, Vec9, N_LINKS};
use nalgebra::{Vector2, Vector3};
use std::cell::Cell;

/// Coordinates of the robot body.
pub const NDOF: usize = 15;

/// The robot body: model, actuator data and the current inputs.
#[derive(Debug, Clone)]
pub struct RobotBody {
    model: Model,
    act: ActuatorParams,
    has_damper: bool,
    scale: Option<[f64; N_LINKS]>,
    stops: Option<JointStops>,
    segs: [Segment; 2],
    tau_m_cmd: Vec6,
    push: Vector2<f64>,
    push_offset: f64,
    // Sole Jacobians of the last `dynamics` call, reused by `frame`.
    cache: Cell<Option<(Vec9, [Mat3x9; 2])>>,
    // Set by `keep_next_mass_matrix`: the next `dynamics` call keeps its
    // mass matrix in `kept_mass` (for the logged energy of that state).
    keep_mass: Cell<bool>,
    kept_mass: Cell<Option<(Vec9, Mat9)>>,
}

/// Link side of a robot state.
#[inline]
pub fn split(q: &[f64]) -> (Vec9, Vec6) {
    (
        Vec9::from_column_slice(&q[..9]),
        Vec6::from_column_slice(&q[9..15]),
    )
}

impl RobotBody {
    /// A robot with `points` contact points per foot; `scale` scales every
    /// link's mass and inertia of the plant (None: exact model).
    pub fn new(
        model: Model,
        act: ActuatorParams,
        scale: Option<[f64; N_LINKS]>,
        points: usize,
    ) -> RobotBody {
        let seg = |frame, f: Foot| {
            let g = model.foot_of(f);
            Segment {
                frame,
                u0: g.heel,
                u1: g.toe,
                w: 0.0,
                points,
            }
        };
        let segs = [seg(0, Foot::Left), seg(1, Foot::Right)];
        let (lo, hi) = model.joint_limits();
        RobotBody {
            stops: Some(JointStops::at_limits(lo, hi)),
            model,
            has_damper: act.damper.iter().any(|x| *x != 0.0),
            act,
            scale,
            segs,
            tau_m_cmd: Vec6::zeros(),
            push: Vector2::zeros(),
            push_offset: 0.0,
            cache: Cell::new(None),
            keep_mass: Cell::new(false),
            kept_mass: Cell::new(None),
        }
    }
    /// The plant's model (unscaled kinematics).
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Actuator data.
    pub fn actuator(&self) -> &ActuatorParams {
        &self.act
    }
    /// Replaces the joint stops (`None`: joints free past their limits, as
    /// the energy checks of the free-floating robot need).
    pub fn set_joint_stops(&mut self, stops: Option<JointStops>) {
        self.stops = stops;
    }
    /// The joint stops, if any.
    pub fn joint_stops(&self) -> Option<&JointStops> {
        self.stops.as_ref()
    }
    /// Sets the commanded motor torques (held until the next call).
    pub fn set_motor_command(&mut self, tau_m: Vec6) {
        self.tau_m_cmd = tau_m;
    }
    /// The commanded motor torques \[N m\] (before saturation).
    pub fn motor_command(&self) -> &Vec6 {
        &self.tau_m_cmd
    }
    /// Sets the push force `(f_x, f_z)` \[N\] at the trunk, `offset` \[m\] above
    /// the hip axis along the trunk.
    pub fn set_push(&mut self, force: Vector2<f64>, offset: f64) {
        self.push = force;
        self.push_offset = offset;
    }
    /// Link torque `τ = K (θ - q) + D (θ̇ - q̇)` \[N m\].
    pub fn link_torque(&self, q: &[f64], v: &[f64]) -> Vec6 {
        let (y, th) = split(q);
        let (yd, thd) = split(v);
        let qj = y.fixed_rows::<6>(3);
        let qdj = yd.fixed_rows::<6>(3);
        self.model.sea().K * (th - qj) + self.act.damper * (thd - qdj)
    }
    /// Motor torque the driver applies (after saturation) \[N m\].
    pub fn applied_motor_torque(&self, v: &[f64]) -> Vec6 {
        Vec6::from_fn(|i, _| self.act.saturate(self.tau_m_cmd[i], v[9 + i]).0)
    }
    /// Power dissipated by motor friction, the parallel damper and the
    /// joint stops \[W\].
    pub fn dissipation(&self, q: &[f64], v: &[f64]) -> f64 {
        let (yd, thd) = split(v);
        let rel = thd - yd.fixed_rows::<6>(3);
        let damper = rel.dot(&(self.act.damper * rel));
        let fric: f64 = (0..6).map(|i| thd[i] * self.act.friction(thd[i]).0).sum();
        let stops = self
            .stops
            .as_ref()
            .map_or(0.0, |s| s.dissipation(&q[3..9], &v[3..9]));
        damper + fric + stops
    }

    fn mh(&self, y: &Vec9, yd: &Vec9) -> (Mat9, Vec9) {
        let (m, h) = match &self.scale {
            None => {
                let (m, h, j) = self.model.mass_bias_sole_jacobians(y, yd);
                self.cache.set(Some((*y, j)));
                (m, h)
            }
            Some(s) => (
                self.model.mass_matrix_scaled(y, s),
                self.model.bias_scaled(y, yd, s),
            ),
        };
        if self.keep_mass.replace(false) {
            self.kept_mass.set(Some((*y, m)));
        }
        (m, h)
    }

    /// Asks the next dynamics evaluation to keep its mass matrix, so that
    /// [`RobotBody::energy_with_com`] of that state costs no second
    /// evaluation (the recorder logs the energy of every pre-step state,
    /// and the step evaluates the dynamics there anyway).
    pub fn keep_next_mass_matrix(&self) {
        self.keep_mass.set(true);
    }

    /// Energy at `(q, v)` given the CoM of `q` (`com_z` \[m\], from
    /// [`Model::com`]): the same numbers as [`Multibody::energy`], with the
    /// kept mass matrix when it was evaluated at exactly this configuration.
    pub fn energy_with_com(&self, q: &[f64], v: &[f64], com_z: f64) -> Energy {
        let (y, th) = split(q);
        let (yd, thd) = split(v);
        let same = |c: &Vec9| {
            c.iter()
                .zip(y.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let mm = match self.kept_mass.take() {
            Some((c, m)) if same(&c) => m,
            _ => self.mh(&y, &yd).0,
        };
        let sea = self.model.sea();
        let stretch = th - y.fixed_rows::<6>(3);
        // Gravity potential from the CoM: exact for a uniform mass scale.
        let s = self
            .scale
            .map(|s| s.iter().sum::<f64>() / N_LINKS as f64)
            .unwrap_or(1.0);
        let g = self.model.gravity_accel();
        Energy {
            kinetic: 0.5 * yd.dot(&(mm * yd)) + 0.5 * thd.dot(&(sea.B * thd)),
            gravity: s * self.model.total_mass() * g * com_z,
            elastic: 0.5 * stretch.dot(&(sea.K * stretch))
                + self.stops.as_ref().map_or(0.0, |s| s.energy(&q[3..9])),
        }
    }
}

impl Multibody for RobotBody {
    fn ndof(&self) -> usize {
        NDOF
    }
    fn n_frames(&self) -> usize {
        2
    }
    fn dynamics(&self, q: &[f64], v: &[f64], m: &mut [f64], f: &mut [f64]) {
        let (y, th) = split(q);
        let (yd, thd) = split(v);
        let (mm, h) = self.mh(&y, &yd);
        for i in 0..9 {
            for j in 0..9 {
                m[i * NDOF + j] = mm[(i, j)];
            }
            f[i] = -h[i];
        }
        let b = &self.model.sea().B;
        for i in 0..6 {
            for j in 0..6 {
                m[(9 + i) * NDOF + 9 + j] = b[(i, j)];
            }
        }
        let mut tau = self.model.sea().K * (th - y.fixed_rows::<6>(3));
        if self.has_damper {
            tau += self.act.damper * (thd - yd.fixed_rows::<6>(3));
        }
        for i in 0..6 {
            f[3 + i] += tau[i];
            let tm = self.act.saturate(self.tau_m_cmd[i], thd[i]).0;
            f[9 + i] = tm - tau[i] - self.act.friction(thd[i]).0;
        }
        if let Some(s) = &self.stops {
            for i in 0..6 {
                f[3 + i] += s.torque(i, q[3 + i], v[3 + i]).torque;
            }
        }
        // Push at a point `offset` up the trunk axis: p = (x + d sin φ, z + d cos φ).
        if self.push != Vector2::zeros() {
            let (s, c) = y[2].sin_cos();
            let d = self.push_offset;
            f[0] += self.push.x;
            f[1] += self.push.y;
            f[2] += d * (self.push.x * c - self.push.y * s);
        }
    }
    fn add_stiff_terms(&self, q: &[f64], v: &[f64], dt: f64, a: &mut [f64], kv: &mut [f64]) {
        let kk = &self.model.sea().K;
        let dd = &self.act.damper;
        let (dt2, damped) = (dt * dt, self.has_damper);
        for i in 0..6 {
            let (qi, ti) = (3 + i, 9 + i);
            let mut kvi = 0.0;
            for j in 0..6 {
                // [q_j, θ] blocks [[K, -K], [-K, K]], same for D.
                let (qj, tj) = (3 + j, 9 + j);
                let x = if damped {
                    dt * dd[(i, j)] + dt2 * kk[(i, j)]
                } else {
                    dt2 * kk[(i, j)]
                };
                a[qi * NDOF + qj] += x;
                a[ti * NDOF + tj] += x;
                a[qi * NDOF + tj] -= x;
                a[ti * NDOF + qj] -= x;
                kvi += kk[(i, j)] * (v[qj] - v[tj]);
            }
            kv[qi] += kvi;
            kv[ti] -= kvi;
            let thd = v[ti];
            let slope = self.act.friction(thd).1 + self.act.saturate(self.tau_m_cmd[i], thd).1;
            a[ti * NDOF + ti] += dt * slope;
        }
        if let Some(s) = &self.stops {
            for i in 0..6 {
                let qi = 3 + i;
                let t = s.torque(i, q[qi], v[qi]);
                a[qi * NDOF + qi] += dt * t.damping + dt2 * t.stiffness;
                kv[qi] += t.stiffness * v[qi];
            }
        }
    }
    fn frame(&self, id: usize, q: &[f64], pose: &mut Vector3<f64>, jac: &mut [f64]) {
        let (y, _) = split(q);
        let foot = if id == 0 { Foot::Left } else { Foot::Right };
        let j = match self.cache.get() {
            Some((yc, j)) if yc == y => j[id.min(1)],
            _ => self.model.sole_jacobian(foot, &y),
        };
        *pose = self.model.sole_pose(foot, &y);
        for r in 0..3 {
            for c in 0..9 {
                jac[r * NDOF + c] = j[(r, c)];
            }
            for c in 9..NDOF {
                jac[r * NDOF + c] = 0.0;
            }
        }
    }
    fn segments(&self) -> &[Segment] {
        &self.segs
    }
    fn energy(&self, q: &[f64], v: &[f64]) -> Energy {
        let (y, _) = split(q);
        self.energy_with_com(q, v, self.model.com(&y).y)
    }
}
