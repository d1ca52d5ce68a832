//! Cost of transport of a primitive (the definitions of docs/architecture.md,
//! "Cost of transport").
//!
//! With `m g d` the weight times the distance travelled in the step
//! (`d = |L|`):
//! - link side, positive work summed per joint: `∫ Σ_i max(qd_i tau_i, 0) dt / (m g d)`
//!   (the net link work `∫ qd^T tau dt` of a cyclic step on flat ground is 0);
//! - link side, absolute work: `∫ Σ_i |qd_i tau_i| dt / (m g d)`;
//! - mechanical (motor side, including the motor inertia (4)): `∫ |thetad^T tau_m| dt / (m g d)`;
//! - electrical: `∫ max(P_el, 0) dt / (m g d)` with the [`PowerModel`]:
//!   `P_el = (thetad^T tau_m + Σ_i tau_m,i^2 / k_m^2) / eta` — copper losses of
//!   a motor of constant `k_m` seen at the joint through the gear, the joints
//!   on one bus (one joint's braking feeds another), a driver of efficiency
//!   `eta`, and no recuperation into the supply (negative bus power is lost).
use crate::gait::{PowerModel, Sample, TAU, YD};
use serde::{Deserialize, Serialize};

/// The paper's cost of transport at 0.175 m/s (Sec. VIII): link, mechanical, electrical.
pub const PAPER_COT: [f64; 3] = [0.13, 1.21, 3.16];
/// Walking speed of the paper's measurement [m/s].
pub const PAPER_COT_SPEED: f64 = 0.175;

/// Cost of transport of one step (dimensionless), and the speed it walks at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CostOfTransport {
    /// Walking speed `|L| / (t_ssp + t_dsp)` [m/s].
    pub speed: f64,
    /// Positive link-side work summed per joint over `m g d`.
    pub link_positive: f64,
    /// Absolute link-side work over `m g d`.
    pub link_absolute: f64,
    /// `∫ |thetad^T tau_m| dt / (m g d)`.
    pub mechanical: f64,
    /// Electrical energy (module doc) over `m g d`.
    pub electrical: f64,
}

/// Cost of transport of a step sampled at `samples` (uniform or not; the
/// integrals use the trapezoid rule), of length `step_length` [m]. `None`
/// for a step in place (d = 0: the cost of transport is undefined).
pub fn cost_of_transport(
    samples: &[Sample],
    step_length: f64,
    mass: f64,
    gravity: f64,
    power: &PowerModel,
) -> Option<CostOfTransport> {
    let d = step_length.abs();
    if d < 1e-9 || samples.len() < 2 {
        return None;
    }
    let parts = |s: &Sample| -> [f64; 4] {
        let p = power.joint_powers(
            &s.out[YD + 3..YD + 9],
            &s.out[TAU..TAU + 6],
            &s.thetad,
            &s.tau_m,
        );
        [
            p.link_positive,
            p.link_absolute,
            p.mech.abs(),
            p.elec.max(0.0),
        ]
    };
    let mut e = [0.0; 4];
    for w in samples.windows(2) {
        let (a, b) = (parts(&w[0]), parts(&w[1]));
        let dt = w[1].t - w[0].t;
        for k in 0..4 {
            e[k] += 0.5 * dt * (a[k] + b[k]);
        }
    }
    let duration = samples[samples.len() - 1].t - samples[0].t;
    let mgd = mass * gravity * d;
    Some(CostOfTransport {
        speed: d / duration,
        link_positive: e[0] / mgd,
        link_absolute: e[1] / mgd,
        mechanical: e[2] / mgd,
        electrical: e[3] / mgd,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::N_OUT;

    /// A sample at `t` with joint 0 doing +2 W and joint 1 -3 W of link
    /// work, and the motors `thetad = (1, 1)`, `tau_m = (2, -3)`.
    fn sample(t: f64) -> Sample {
        let mut out = [0.0; N_OUT];
        out[YD + 3] = 1.0;
        out[YD + 4] = 1.0;
        out[TAU] = 2.0;
        out[TAU + 1] = -3.0;
        let mut s = Sample {
            t,
            out,
            theta: [0.0; 6],
            thetad: [0.0; 6],
            tau_m: [0.0; 6],
            alpha: 1.0,
        };
        s.thetad[..2].copy_from_slice(&[1.0, 1.0]);
        s.tau_m[..2].copy_from_slice(&[2.0, -3.0]);
        s
    }

    #[test]
    fn constant_powers_give_the_hand_computed_costs_of_transport() {
        let samples: Vec<Sample> = [0.0, 0.25, 1.0].map(sample).to_vec();
        let pm = PowerModel { k_m: 3.0, eta: 0.9 };
        // m g d = 10 kg * 10 m/s^2 * 0.5 m = 50 J over 1 s.
        let c = cost_of_transport(&samples, -0.5, 10.0, 10.0, &pm).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(c.speed, 0.5));
        // Positive work per joint: 2 W (the -3 W joint adds nothing), absolute 5 W.
        assert!(close(c.link_positive, 2.0 / 50.0), "{c:?}");
        assert!(close(c.link_absolute, 5.0 / 50.0), "{c:?}");
        // |thetad^T tau_m| = |2 - 3| = 1 W.
        assert!(close(c.mechanical, 1.0 / 50.0), "{c:?}");
        // (mech + copper (4 + 9) / 3^2) / 0.9, positive so all of it counts.
        assert!(
            close(c.electrical, (13.0 / 9.0 - 1.0) / 0.9 / 50.0),
            "{c:?}"
        );
        assert!(cost_of_transport(&samples, 0.0, 10.0, 10.0, &pm).is_none());
    }
}
