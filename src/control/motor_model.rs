//! Motor-side model (4) `B thetadd = tau_m - tau - tau_f(thetad)` with the
//! spring (3) `tau = K (theta - q)`, for testing the SEA cascade without the
//! robot. The link side is either locked or a free inertia per joint.
use crate::model::{motor_friction, COULOMB_SPEED};
use nalgebra::{Matrix6, Vector6};

/// What the spring drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkLoad {
    /// Link held at `q = 0` (torque-sensor test bench).
    Locked,
    /// Free link inertia per joint [kg m^2] driven by `tau` alone.
    Inertia([f64; 6]),
}

/// Six SEAs integrated with a fixed substep (semi-implicit Euler).
#[derive(Debug, Clone)]
pub struct SeaPlant {
    /// Spring stiffness `K` [Nm/rad].
    pub k: Matrix6<f64>,
    /// Motor inertia `B` [kg m^2] (diagonal used).
    pub b: Matrix6<f64>,
    /// Motor viscous friction [Nm s/rad] (unknown to the controller).
    pub viscous: f64,
    /// Motor Coulomb friction [Nm], smoothed over `model::COULOMB_SPEED`
    /// (the simulator's law, `model::motor_friction`).
    pub coulomb: f64,
    /// Link side.
    pub load: LinkLoad,
    /// Motor position [rad].
    pub theta: Vector6<f64>,
    /// Motor velocity [rad/s].
    pub thetad: Vector6<f64>,
    /// Link position [rad].
    pub q: Vector6<f64>,
    /// Link velocity [rad/s].
    pub qd: Vector6<f64>,
    /// Link acceleration of the last substep [rad/s^2].
    pub qdd: Vector6<f64>,
}

impl SeaPlant {
    /// At rest, springs relaxed.
    pub fn new(k: Matrix6<f64>, b: Matrix6<f64>, load: LinkLoad) -> Self {
        SeaPlant {
            k,
            b,
            viscous: 0.0,
            coulomb: 0.0,
            load,
            theta: Vector6::zeros(),
            thetad: Vector6::zeros(),
            q: Vector6::zeros(),
            qd: Vector6::zeros(),
            qdd: Vector6::zeros(),
        }
    }

    /// Spring torque (3) [Nm].
    pub fn tau(&self) -> Vector6<f64> {
        self.k * (self.theta - self.q)
    }

    /// Advance `dt` [s] under constant `tau_m` using `substeps` substeps.
    pub fn advance(&mut self, tau_m: &Vector6<f64>, dt: f64, substeps: usize) {
        let h = dt / substeps.max(1) as f64;
        for _ in 0..substeps.max(1) {
            let tau = self.tau();
            for i in 0..6 {
                let (fr, _) =
                    motor_friction(self.viscous, self.coulomb, COULOMB_SPEED, self.thetad[i]);
                let acc = (tau_m[i] - tau[i] - fr) / self.b[(i, i)];
                self.thetad[i] += h * acc;
                self.theta[i] += h * self.thetad[i];
                match self.load {
                    LinkLoad::Locked => {
                        self.qdd[i] = 0.0;
                    }
                    LinkLoad::Inertia(j) => {
                        self.qdd[i] = tau[i] / j[i];
                        self.qd[i] += h * self.qdd[i];
                        self.q[i] += h * self.qd[i];
                    }
                }
            }
        }
    }
}
