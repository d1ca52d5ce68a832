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
