//! The CoM velocity step adaptation reads, without the share of the whole
//! body's angular momentum.
//!
//! With the centroidal dynamics `m h ẍ = m g (x - p) - L̇` (`L` about the
//! CoM, positive pitching forward) a trunk swinging back and forth trades
//! `L` for CoM velocity: `ẋ` moves by `-ΔL / (m h)` and back again while
//! nothing changes where the robot has to step. `ẋ + L / (m h)` is blind
//! to that exchange (its rate is `ω² (x - p)` whatever `L` does), so the
//! heuristic (17) and the planner read it instead of `ẋ`. Traced after a
//! DSP backward push, a 0.2-0.3 rad trunk oscillation per step moved `ẋ`
//! from 0.24 to -0.13 m/s within 0.15 s and the heuristic shortened the
//! next step to 1.5 cm.
//!
//! The reference's `L` is the nominal primitive's at the same primitive
//! time, tabulated once: a translation carries no angular momentum about
//! the CoM, so the planner's trunk offsets leave it unchanged (the swing
//! target's offsets change it a little, which this ignores).
use super::reference::{StepFrame, StepReference};
use crate::control::capture::centroidal_angular_momentum;
use crate::model::{Foot, Model};

/// `L(σ)` of the nominal primitive on a uniform grid (linear in between).
#[derive(Debug, Clone)]
pub struct NominalMomentum {
    dt: f64,
    values: Vec<f64>,
}

impl NominalMomentum {
    /// Samples the primitive `r` every `dt` \[s\] over its step (left
    /// stance; the mirrored step of symmetric legs has the same sagittal
    /// `L`). Allocates; [`Self::at`] does not.
    pub fn new(model: &Model, r: &StepReference, dt: f64) -> NominalMomentum {
        let f = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
        let n = (r.duration() / dt).ceil() as usize + 1;
        let values = (0..n)
            .map(|k| {
                let s = r.sample(&f, [(k as f64 * dt).min(r.duration()), 1.0, 0.0]);
                let m = model.mass_matrix(&s.y);
                centroidal_angular_momentum(&m, &s.y, &s.yd, &model.com(&s.y))
            })
            .collect();
        NominalMomentum { dt, values }
    }

    /// `L` \[N m s\] at primitive time `sigma` (clamped to the step).
    pub fn at(&self, sigma: f64) -> f64 {
        let last = self.values.len() - 1;
        let u = (sigma / self.dt).clamp(0.0, last as f64);
        let k = (u.floor() as usize).min(last.saturating_sub(1));
        let w = u - k as f64;
        let next = self.values[(k + 1).min(last)];
        self.values[k] + w * (next - self.values[k])
    }
}

/// The CoM velocity share `L / (m h)` \[m/s\] of angular momentum `l`
/// \[N m s\] for mass `m` \[kg\] and CoM height `h` \[m\].
pub fn momentum_velocity(l: f64, m: f64, h: f64) -> f64 {
    l / (m * h)
}
