//! Cost of transport, accumulated sample by sample, the same way for the
//! simulated walk and for a primitive's own trajectory (docs/architecture.md,
//! "Cost of transport"; the powers from [`PowerModel::joint_powers`]):
//!
//! - link: positive link work summed per joint, `∫ Σ max(q̇_i τ_i, 0) dt / (m g d)`
//!   (the net link work of a cyclic gait on flat ground is zero);
//! - mechanical: `∫ |θ̇ᵀ τ_m| dt / (m g d)`;
//! - electrical: `∫ max((θ̇ᵀ τ_m + Σ τ_m,i² / k_m²) / η, 0) dt / (m g d)` with the
//!   motor model of [`PowerModel`] (copper losses, driver efficiency, no
//!   recuperation).
use crate::gait::PowerModel;
use crate::model::Vec6;
use serde::Serialize;

/// Running integrals of the three powers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CotAccumulator {
    link_j: f64,
    mech_j: f64,
    elec_j: f64,
    power: PowerModel,
}

/// Cost of transport figures (dimensionless) with the work behind them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cot {
    /// Link side (positive work per joint).
    pub cot_link: f64,
    /// Motor mechanical.
    pub cot_mech: f64,
    /// Electrical.
    pub cot_elec: f64,
    /// Positive link work \[J\].
    pub link_work_j: f64,
    /// Absolute motor work \[J\].
    pub mech_work_j: f64,
    /// Electrical energy \[J\].
    pub elec_energy_j: f64,
    /// Distance \[m\].
    pub distance_m: f64,
}

impl CotAccumulator {
    /// With the motor model `power`.
    pub fn new(power: PowerModel) -> CotAccumulator {
        CotAccumulator {
            power,
            ..Default::default()
        }
    }

    /// Adds `dt` seconds at link velocity `qd`, link torque `tau`, motor
    /// velocity `thetad` and motor torque `tau_m`.
    pub fn add(&mut self, dt: f64, qd: &Vec6, tau: &Vec6, thetad: &Vec6, tau_m: &Vec6) {
        let p = self.power.joint_powers(
            qd.as_slice(),
            tau.as_slice(),
            thetad.as_slice(),
            tau_m.as_slice(),
        );
        self.link_j += dt * p.link_positive;
        self.mech_j += dt * p.mech.abs();
        self.elec_j += dt * p.elec.max(0.0);
    }

    /// The figures for `distance` \[m\] walked by `mass` \[kg\] under `g` \[m/s²\].
    pub fn cot(&self, mass: f64, g: f64, distance: f64) -> Cot {
        let d = mass * g * distance;
        Cot {
            cot_link: self.link_j / d,
            cot_mech: self.mech_j / d,
            cot_elec: self.elec_j / d,
            link_work_j: self.link_j,
            mech_work_j: self.mech_j,
            elec_energy_j: self.elec_j,
            distance_m: distance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_powers_integrate_exactly() {
        let mut a = CotAccumulator::new(PowerModel { k_m: 2.0, eta: 0.5 });
        let qd = Vec6::from_element(1.0);
        let mut tau = Vec6::from_element(2.0);
        tau[0] = -2.0; // negative link power is not counted
        let thetad = Vec6::from_element(0.5);
        let tau_m = Vec6::from_element(4.0);
        for _ in 0..1000 {
            a.add(0.001, &qd, &tau, &thetad, &tau_m);
        }
        let c = a.cot(10.0, 10.0, 2.0);
        assert!((c.link_work_j - 10.0).abs() < 1e-9);
        assert!((c.mech_work_j - 12.0).abs() < 1e-9);
        // copper 6 * 16 / 4 = 24 W, (12 + 24) / 0.5 = 72 W.
        assert!((c.elec_energy_j - 72.0).abs() < 1e-9);
        assert!((c.cot_mech - 12.0 / 200.0).abs() < 1e-12);
    }
}
