//! One control tick: impedance (18), force distribution (20)-(21), torque
//! mapping (22), SEA cascade (30)-(31).
//!
//! Formulation in the model's base coordinates `y = [x, z, phi, q]`. The
//! desired closed loop is the robot driven by the feedforward
//! `F_ff = M(y) ydd_d + C(y, yd) yd_d + g(y)` plus the virtual wrenches `W_x` on the task
//! `[x_com, z_com, phi]` and `W_int` on each swing sole:
//!
//! ```text
//! [0; tau] + sum_bal J_i^T W_i = F_ff + J_X^T W_x + sum_int J_i^T W_int,i =: F
//! ```
//!
//! The three base rows contain no `tau` (they are the unactuated rows of
//! (19)); multiplied by `J_X,b^-T` they become (21) in CoM/trunk
//! coordinates: `sum_i G_i W_i = b` with `G_i = J_X,b^-T J_i,b^T`,
//! `b = J_X,b^-T F_b` (= `W_x` + gravity + feedforward + swing terms).
//! The joint rows give (22): `tau = F_q - sum_bal J_i,q^T W_i`.
//!
//! The feedforward is PD+'s `M ydd_d + C(y, yd) yd_d + g`, evaluated as
//! `h + C(y, yd) (yd_d - yd)` with the model's skew-consistent factorization
//! `C = sum m Jc^T Jdc` (one small kernel call on top of the fused `M, h, J`).
use super::io::{ControlOutput, DesiredSample, OutputFlags, SensedState};
use super::ramp::ContactRamp;
use super::settings::{BalanceSettings, TaskStiffness};
use crate::control::damping::damping_design;
use crate::control::distribution::{
    Distribution, DistributionStatus, FootInput, ForceDistribution, TorqueRows,
};
use crate::control::error::ControlError;
use crate::control::intrinsic::{task_jacobian, task_position};
use crate::control::sea::{SeaController, SeaGains, SeaInput, SeaLimits};
use crate::control::stiffness::{
    cartesian_mass, closed_chain_mass, projected_stiffness, stance_map, Mat3x6,
};
use crate::model::{Foot, Mat6, Model, Vec6, Vec9};
use nalgebra::{Matrix3, Vector3};

/// The balancing controller with all its workspace.
#[derive(Debug, Clone)]
pub struct BalanceController {
    model: Model,
    settings: BalanceSettings,
    k_inv: Mat6,
    tau_max: f64,
    /// Model weight `m g` [N].
    weight: f64,
    ramp: ContactRamp,
    dist: ForceDistribution,
    sea: SeaController,
    k_com: Matrix3<f64>,
    d_com: Matrix3<f64>,
    k_sf: Matrix3<f64>,
    d_sf: Matrix3<f64>,
    tau_prev: Vec6,
    taud: Vec6,
    taudd: Vec6,
    ticks: u64,
    /// CoP range `[heel, toe]` of each foot along its sole \[m\]: the
    /// foot's geometry unless [`Self::set_support`] narrowed it.
    support: [[f64; 2]; 2],
}

/// Kinematics and dynamics at the sensed state, shared by a tick's steps.
struct Sensed {
    /// Task Jacobian `J_X` (CoM x, z, trunk angle).
    jx: crate::control::stiffness::Mat3x9,
    /// Mass matrix.
    m: crate::model::Mat9,
    /// Bias forces.
    h: Vec9,
    /// Sole Jacobians, left and right.
    js: [crate::model::Mat3x9; 2],
}

impl BalanceController {
    /// A controller for `model` (its K, B, motor gains and limits).
    pub fn new(model: &Model, settings: BalanceSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        let sp = model.sea();
        let k_inv = crate::control::sea::spd_inverse("joint stiffness K", &sp.K)?;
        let sea = SeaController::new(
            &sp.K,
            &sp.B,
            SeaGains {
                kp: sp.kp,
                kvi: sp.kvi,
                kvp: sp.kvp,
            },
            SeaLimits {
                tau_m_max: sp.tau_m_max,
                thetad_max: sp.thetad_max,
            },
            settings.dt,
        )?;
        let kf = Matrix3::from_diagonal(&settings.fallback_stiffness);
        let df = Matrix3::from_diagonal(&settings.fallback_damping);
        Ok(BalanceController {
            model: model.clone(),
            settings,
            k_inv,
            tau_max: sp.tau_max,
            weight: model.total_mass() * model.gravity_accel(),
            ramp: ContactRamp::new(settings.ramp_time, settings.dt),
            dist: ForceDistribution::new(settings.distribution)?,
            sea,
            k_com: kf,
            d_com: df,
            k_sf: kf,
            d_sf: df,
            tau_prev: Vec6::zeros(),
            taud: Vec6::zeros(),
            taudd: Vec6::zeros(),
            ticks: 0,
            support: Foot::ALL.map(|f| {
                let g = model.foot_of(f);
                [g.heel, g.toe]
            }),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &BalanceSettings {
        &self.settings
    }

    /// The CoP range `[lo, hi]` foot `i` (0 left) may use from the next
    /// tick on, clipped to the foot's heel..toe: the part of the sole that
    /// is actually supported (a foot overhanging an edge).
    pub fn set_support(&mut self, i: usize, range: [f64; 2]) {
        let g = self.model.foot_of(Foot::ALL[i]);
        let lo = range[0].clamp(g.heel, g.toe);
        self.support[i] = [lo, range[1].clamp(lo, g.toe)];
    }

    /// The force-distribution workspace (its last QP).
    pub fn distribution(&self) -> &ForceDistribution {
        &self.dist
    }

    /// Forget ramps, filters and the SEA integrator (e.g. after a pause).
    pub fn reset(&mut self) {
        self.ramp.reset();
        self.sea.reset();
        self.ticks = 0;
        self.taud = Vec6::zeros();
        self.taudd = Vec6::zeros();
    }

    /// One tick. Allocation-free. Non-finite input returns a typed error and
    /// leaves the controller state unchanged; otherwise the output is always
    /// finite (see [`OutputFlags`] and [`DistributionStatus`] for fallbacks).
    pub fn tick(
        &mut self,
        s: &SensedState,
        d: &DesiredSample,
    ) -> Result<ControlOutput, ControlError> {
        s.check()?;
        d.check()?;
        let mut flags = OutputFlags::default();
        let w = self.ramp.update(d.contact);

        // Kinematics and dynamics at the sensed state.
        let (m, h, js) = self.model.mass_bias_sole_jacobians(&s.y, &s.yd);
        let base_momentum = m.fixed_rows::<3>(0) * s.yd;
        let k = Sensed {
            jx: task_jacobian(&self.model, &s.y),
            m,
            h,
            js,
        };
        let (w_x, w_int, any_contact) = self.task_wrenches(s, d, &k, &w, &mut flags);
        let f = self.closed_loop_force(s, d, &k, &w_x, &w_int);
        let dist = self.distribute(s, d, &k, &w, &f);
        flags.torque_limited = dist.torque_limited;
        flags.torque_rows_dropped = dist.torque_rows_dropped;
        let tau = self.joint_torque(&k, &f, &dist.w, &mut flags);
        self.filter_torque_derivatives(&tau);
        let sea_out = self.sea.step(&SeaInput {
            tau_d: tau,
            taud_d: self.taud,
            taudd_d: if self.settings.torque_second_derivative {
                self.taudd
            } else {
                Vec6::zeros()
            },
            q: s.y.fixed_rows::<6>(3).into_owned(),
            qd: s.yd.fixed_rows::<6>(3).into_owned(),
            qdd: d.ydd.fixed_rows::<6>(3).into_owned(),
            theta: s.theta,
            thetad: s.thetad,
        })?;
        flags.sea_saturated = sea_out.saturated;
        self.tau_prev = tau;
        self.ticks += 1;

        Ok(ControlOutput {
            tau_d: tau,
            tau_m: sea_out.tau_m,
            theta_d: sea_out.theta_d,
            w_bal: dist.w,
            w_int,
            w_x,
            contact_weight: w,
            k_com: self.k_com,
            d_com: self.d_com,
            distribution: if any_contact {
                dist.status
            } else {
                DistributionStatus::NoContact
            },
            residual_21: dist.residual,
            flags,
            base_momentum,
        })
    }

    /// The impedance (18): the CoM/trunk wrench `W_x` and each swing sole's
    /// interaction wrench (weight 1 - s), after the intrinsic stiffness and
    /// damping of the primary stance foot (the most loaded one) and the
    /// swing soles are updated; also whether any foot is in contact.
    fn task_wrenches(
        &mut self,
        s: &SensedState,
        d: &DesiredSample,
        k: &Sensed,
        w: &[f64; 2],
        flags: &mut OutputFlags,
    ) -> (Vector3<f64>, [Vector3<f64>; 2], bool) {
        let (jx, js) = (&k.jx, &k.js);
        let jx_d = task_jacobian(&self.model, &d.y);
        let dx = task_position(&self.model, &d.y) - task_position(&self.model, &s.y);
        let dv = jx_d * d.yd - jx * s.yd;
        let primary = if w[0] >= w[1] { 0 } else { 1 };
        let any_contact = w[primary] > 0.0;
        let mut t_primary = None;
        if any_contact {
            match self.intrinsic_com(js, jx, &k.m, w, primary) {
                Ok(t) => t_primary = Some(t),
                Err(_) => flags.stiffness_held = true,
            }
        }
        let w_x = self.k_com * dx + self.d_com * dv;
        let mut w_int = [Vector3::zeros(); 2];
        for (i, foot) in Foot::ALL.into_iter().enumerate() {
            let a = 1.0 - w[i];
            if a <= 0.0 {
                continue;
            }
            if let Some(t) = t_primary.as_ref().filter(|_| i != primary) {
                if self.swing_impedance(&js[i], t, &k.m).is_err() {
                    flags.stiffness_held = true;
                }
            }
            let e = self.model.sole_pose(foot, &d.y) - self.model.sole_pose(foot, &s.y);
            let ev = self.model.sole_jacobian(foot, &d.y) * d.yd - js[i] * s.yd;
            w_int[i] = (self.k_sf * e + self.d_sf * ev) * a;
        }
        (w_x, w_int, any_contact)
    }

    /// The generalized force `F` the closed loop asks for (module doc).
    fn closed_loop_force(
        &self,
        s: &SensedState,
        d: &DesiredSample,
        k: &Sensed,
        w_x: &Vector3<f64>,
        w_int: &[Vector3<f64>; 2],
    ) -> Vec9 {
        let c_dyd = self.model.coriolis_product(&s.y, &s.yd, &(d.yd - s.yd));
        let mut f: Vec9 = k.m * d.ydd + k.h + c_dyd + k.jx.transpose() * w_x;
        for (j, w_i) in k.js.iter().zip(w_int.iter()) {
            f += j.transpose() * w_i;
        }
        f
    }

    /// (20)-(21) in CoM/trunk coordinates: the balancing wrenches of the
    /// loaded feet.
    fn distribute(
        &mut self,
        s: &SensedState,
        d: &DesiredSample,
        k: &Sensed,
        w: &[f64; 2],
        f: &Vec9,
    ) -> Distribution {
        let a_inv_t =
            k.jx.fixed_view::<3, 3>(0, 0)
                .into_owned()
                .try_inverse()
                .map(|a| a.transpose())
                .unwrap_or_else(Matrix3::identity);
        let mut b = a_inv_t * f.fixed_rows::<3>(0);
        // The ground cannot pull: a negative vertical demand (the CoM
        // rebounding faster than the vertical impedance allows) is the
        // residual of (21) anyway; asking for zero keeps the L1 problem from
        // trading it against the other two rows.
        b[1] = b[1].max(0.0);
        // Each foot may carry at most 1.25 times the vertical load (row 2 of
        // (21) is exactly the sum of normal forces), scaled by its weight:
        // a foot being released unloads over most of its ramp.
        // The cap never falls below a quarter of the weight: a vanishing
        // vertical demand would pinch f_z between f_z,min and the cap.
        let fz_cap = 1.25 * b[1].max(0.25 * self.weight);
        let feet: [FootInput; 2] = std::array::from_fn(|i| FootInput {
            weight: w[i],
            g: a_inv_t * k.js[i].fixed_view::<3, 3>(0, 0).transpose(),
            w_des: d.wrench[i],
            heel: self.support[i][0],
            toe: self.support[i][1],
            fz_cap,
            torque: self.torque_rows(i, &k.js[i], f, &s.yd),
        });
        self.dist.solve(&feet, &b)
    }

    /// (22): the joint rows of `F` less the balancing wrenches, clamped to
    /// the torque limit.
    fn joint_torque(
        &self,
        k: &Sensed,
        f: &Vec9,
        w_bal: &[Vector3<f64>; 2],
        flags: &mut OutputFlags,
    ) -> Vec6 {
        let mut tau: Vec6 = f.fixed_rows::<6>(3).into_owned();
        for (j, w_i) in k.js.iter().zip(w_bal.iter()) {
            tau -= j.fixed_view::<3, 6>(0, 3).transpose() * w_i;
        }
        for t in tau.iter_mut() {
            if t.abs() > self.tau_max {
                *t = t.clamp(-self.tau_max, self.tau_max);
                flags.torque_clamped = true;
            }
        }
        tau
    }

    /// Filtered first and second derivatives of tau_d for the SEA feedforward.
    fn filter_torque_derivatives(&mut self, tau: &Vec6) {
        let fc = self.settings.torque_derivative_cutoff_hz;
        if fc > 0.0 && self.ticks > 0 {
            let dt = self.settings.dt;
            let al = (-std::f64::consts::TAU * fc * dt).exp();
            let v = (tau - self.tau_prev) / dt;
            let v_new = self.taud * al + v * (1.0 - al);
            self.taudd = self.taudd * al + (v_new - self.taud) / dt * (1.0 - al);
            self.taud = v_new;
        }
    }

    /// Link-torque bounds of leg `i` for the next tick: `|tau| <= tau_max`
    /// and, once a previous torque exists, the rate at which the motor can
    /// follow: `thetad_d = qd + K^-1 taud` must stay within `+-c
    /// thetad_max` (diagonal of `K`), i.e. `taud in K_jj [-c v - qd,
    /// c v - qd]`, widened to contain 0 (holding the torque is always
    /// allowed).
    fn torque_rows(&self, i: usize, j: &crate::model::Mat3x9, f: &Vec9, yd: &Vec9) -> TorqueRows {
        let mut t = TorqueRows::none();
        let c = self.settings.torque_rate_speed_fraction;
        let vmax = self.model.sea().thetad_max * c;
        let dt = self.settings.dt;
        for jj in 0..3 {
            let q = 3 * i + jj;
            for r in 0..3 {
                t.a[(jj, r)] = -j[(r, 3 + q)];
            }
            t.tau0[jj] = f[3 + q];
            let (mut lo, mut hi) = (-self.tau_max, self.tau_max);
            if c > 0.0 && self.ticks > 0 {
                let k = self.model.sea().K[(q, q)];
                let qd = yd[3 + q];
                let r_lo = (k * (-vmax - qd)).min(0.0);
                let r_hi = (k * (vmax - qd)).max(0.0);
                lo = lo.max(self.tau_prev[q] + dt * r_lo);
                hi = hi.min(self.tau_prev[q] + dt * r_hi);
            }
            t.lo[jj] = lo;
            t.hi[jj] = hi;
        }
        t
    }

    /// Update `K_CoM` ((25), weighted DSP sum (26)) and `D_CoM` (29 +
    /// damping design); returns the stance map of the primary foot.
    fn intrinsic_com(
        &mut self,
        js: &[crate::model::Mat3x9; 2],
        jx: &crate::control::stiffness::Mat3x9,
        m: &crate::model::Mat9,
        w: &[f64; 2],
        primary: usize,
    ) -> Result<crate::control::stiffness::Mat9x6, ControlError> {
        let t = stance_map(&js[primary])?;
        let jc: Mat3x6 = jx * t;
        let k = match self.settings.com_stiffness {
            TaskStiffness::Fixed(k) => k,
            TaskStiffness::Intrinsic => {
                let mut k = projected_stiffness(&jc, &self.k_inv)? * w[primary];
                if w[1 - primary] > 0.0 {
                    let o = 1 - primary;
                    let jo = jx * stance_map(&js[o])?;
                    k += projected_stiffness(&jo, &self.k_inv)? * w[o];
                }
                k
            }
        };
        // Cartesian mass (29); in double support blended towards the exact
        // closed-chain mass by the other foot's weight (continuous in ramps).
        let mut mc = cartesian_mass(&jc, m, &t)?;
        let o = 1 - primary;
        if w[o] > 0.0 {
            let m2 = closed_chain_mass(&jc, &(js[o] * t), m, &t)?;
            mc = mc * (1.0 - w[o]) + m2 * w[o];
        }
        let dm = damping_design(&k, &mc, self.settings.xi)?;
        self.k_com = k;
        self.d_com = dm;
        Ok(t)
    }

    /// Update `K_SF` (28) and `D_SF` relative to the primary stance foot.
    fn swing_impedance(
        &mut self,
        j_sw: &crate::model::Mat3x9,
        t: &crate::control::stiffness::Mat9x6,
        m: &crate::model::Mat9,
    ) -> Result<(), ControlError> {
        let jc: Mat3x6 = j_sw * t;
        let k = match self.settings.swing_stiffness {
            TaskStiffness::Fixed(k) => k,
            TaskStiffness::Intrinsic => projected_stiffness(&jc, &self.k_inv)?,
        };
        let mc = cartesian_mass(&jc, m, t)?;
        self.d_sf = damping_design(&k, &mc, self.settings.xi)?;
        self.k_sf = k;
        Ok(())
    }
}
