//! SEA relations (3)-(4) along a trajectory, and the single-support torque
//! chain (2), (11) that feeds them.
//!
//! With `tau = K (theta - q)` and `B thetadd = tau_m - tau`:
//! `theta = q + K^-1 tau`, `thetad = qd + K^-1 taud`,
//! `thetadd = qdd + K^-1 taudd`, `tau_m = B thetadd + tau` (10). The motor
//! torque therefore needs y up to its 4th and the wrenches up to their 2nd
//! derivative.
use super::{Foot, Mat9, Model, Vec6, Vec9};
use nalgebra::Vector3;

/// Link-side joint trajectory sample with torque derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaSample {
    /// Joint angles q [rad].
    pub q: Vec6,
    /// qd [rad/s].
    pub qd: Vec6,
    /// qdd [rad/s^2].
    pub qdd: Vec6,
    /// Link torque tau [Nm].
    pub tau: Vec6,
    /// taud [Nm/s].
    pub taud: Vec6,
    /// taudd [Nm/s^2].
    pub taudd: Vec6,
}

/// Motor-side state implied by a [`SeaSample`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaState {
    /// Motor position theta [rad].
    pub theta: Vec6,
    /// Motor speed thetad [rad/s].
    pub thetad: Vec6,
    /// Motor acceleration thetadd [rad/s^2].
    pub thetadd: Vec6,
    /// Motor torque tau_m [Nm].
    pub tau_m: Vec6,
}

/// Torques and the stance wrench (at the sole, world-aligned) with their
/// first two time derivatives, from the single-support dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceTorques {
    /// tau, taud, taudd [Nm, Nm/s, Nm/s^2].
    pub tau: [Vec6; 3],
    /// W, Wd, Wdd of the stance foot.
    pub wrench: [Vector3<f64>; 3],
}

impl Model {
    /// Motor state from a link-side sample: the SEA relations (3)-(4) of
    /// docs/architecture.md with this model's K and B.
    pub fn sea_state(&self, s: &SeaSample) -> SeaState {
        let ki = self.k_inv();
        let theta = s.q + ki * s.tau;
        let thetad = s.qd + ki * s.taud;
        let thetadd = s.qdd + ki * s.taudd;
        SeaState {
            theta,
            thetad,
            thetadd,
            tau_m: self.sea().B * thetadd + s.tau,
        }
    }

    /// Resolve (2) in single support on `stance`: `O = [0; tau] + J^T W` is 9
    /// equations in tau (6) and W (3). Differentiating twice gives (11):
    /// `Od = A x' + Ad x`, `Odd = A x'' + 2 Ad x' + Add x` with
    /// `A = [[0; I], J^T]`, `x = [tau; W]`. `None` if A is singular (the
    /// stance foot Jacobian loses rank).
    pub fn single_support_torques(&self, stance: Foot, d: &[Vec9; 5]) -> Option<StanceTorques> {
        let [y, yd, ydd, yddd, ydddd] = d;
        let o = self.inverse_dynamics(y, yd, ydd);
        let od = self.inverse_dynamics_d(y, yd, ydd, yddd);
        let odd = self.inverse_dynamics_dd(y, yd, ydd, yddd, ydddd);
        let j = self.sole_jacobian(stance, y);
        let jd = self.sole_jd(stance, y, yd);
        let jdd = self.sole_jdd(stance, y, yd, ydd);
        let mut a = Mat9::zeros();
        for i in 0..6 {
            a[(3 + i, i)] = 1.0;
        }
        a.fixed_view_mut::<9, 3>(0, 6).copy_from(&j.transpose());
        let lu = a.lu();
        // Ad x only involves the wrench columns.
        let ad_x = |x: &Vec9, jm: &super::Mat3x9| jm.transpose() * x.fixed_rows::<3>(6);
        let x0 = lu.solve(&o)?;
        let x1 = lu.solve(&(od - ad_x(&x0, &jd)))?;
        let x2 = lu.solve(&(odd - 2.0 * ad_x(&x1, &jd) - ad_x(&x0, &jdd)))?;
        if !(x0.iter().chain(x1.iter()).chain(x2.iter())).all(|v| v.is_finite()) {
            return None;
        }
        let split = |x: &Vec9| {
            (
                x.fixed_rows::<6>(0).into_owned(),
                x.fixed_rows::<3>(6).into_owned(),
            )
        };
        let (t0, w0) = split(&x0);
        let (t1, w1) = split(&x1);
        let (t2, w2) = split(&x2);
        Some(StanceTorques {
            tau: [t0, t1, t2],
            wrench: [w0, w1, w2],
        })
    }
}
