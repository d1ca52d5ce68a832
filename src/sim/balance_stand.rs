//! The balancing controller of `src/control` (18)-(22) with the SEA motor
//! position control (30)-(31), driven through the simulator's
//! [`Controller`] trait to hold a posture: the desired sample is constant
//! (reference posture, zero velocity and acceleration, the static
//! minimum-norm wrench split, both feet in balancing mode).
use super::controller::{static_balance, Controller, Sensed};
use crate::control::balance::{BalanceController, BalanceSettings, DesiredSample, SensedState};
use crate::control::ControlError;
use crate::model::{Model, Vec6, Vec9};

/// Standing under the balancing controller (scene `kind = "balance"`).
pub struct BalanceStand {
    ctl: BalanceController,
    desired: DesiredSample,
    last: Vec6,
    failures: usize,
}

impl BalanceStand {
    /// A balancing controller holding `y_ref` with default settings, except
    /// the torque-derivative feedforward (cut-off, and whether the second
    /// derivative feeds the SEA) when given.
    pub fn new(
        model: &Model,
        y_ref: &Vec9,
        torque_derivative_cutoff_hz: Option<f64>,
        torque_second_derivative: Option<bool>,
    ) -> Result<BalanceStand, ControlError> {
        let mut settings = BalanceSettings::default();
        if let Some(fc) = torque_derivative_cutoff_hz {
            settings.torque_derivative_cutoff_hz = fc;
        }
        if let Some(second) = torque_second_derivative {
            settings.torque_second_derivative = second;
        }
        let ctl = BalanceController::new(model, settings)?;
        let (_, wrench) = static_balance(model, y_ref);
        Ok(BalanceStand {
            ctl,
            desired: DesiredSample {
                y: *y_ref,
                yd: Vec9::zeros(),
                ydd: Vec9::zeros(),
                wrench,
                contact: [true, true],
            },
            last: Vec6::zeros(),
            failures: 0,
        })
    }
    /// Ticks the controller refused (non-finite input); the last command
    /// was held for them.
    pub fn failures(&self) -> usize {
        self.failures
    }
}

impl Controller for BalanceStand {
    fn name(&self) -> &str {
        "balance"
    }
    fn tick(&mut self, s: &Sensed) -> Vec6 {
        match self.ctl.tick(&SensedState::from(s), &self.desired) {
            Ok(out) => self.last = out.tau_m,
            Err(_) => self.failures += 1,
        }
        self.last
    }
}

/// The balancing controller's view of the simulator's sensors.
impl From<&Sensed> for SensedState {
    fn from(s: &Sensed) -> SensedState {
        SensedState {
            y: s.y,
            yd: s.yd,
            theta: s.theta,
            thetad: s.thetad,
        }
    }
}
