//! Foot-placement heuristic (17): during SSP the swing-foot target moves
//! with the CoM error, `x_target' = x_target + b0 dx_c + b1 dxd_c`,
//! bounded by the step limits.
use super::{PlannerError, PlannerSettings};

/// The heuristic's gains and bounds. Called every control tick by the
/// pattern generator; allocation-free and branch-light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootPlacement {
    /// b0: target shift per metre of CoM position error [-] (default 1).
    pub b0: f64,
    /// b1: target shift per m/s of CoM velocity error [s] (default
    /// `sqrt(h / g)`, about 0.31 s: with b0 = 1 the target moves with the
    /// error of the capture point `x + xd / omega`, `omega = sqrt(g / h)`).
    pub b1: f64,
    /// Shortest step relative to the stance sole [m].
    pub step_min: f64,
    /// Longest step relative to the stance sole [m].
    pub step_max: f64,
}

impl FootPlacement {
    /// Gains from the planner's CoM height and step bounds.
    pub fn new(s: &PlannerSettings) -> Self {
        FootPlacement {
            b0: 1.0,
            b1: (s.com_height / s.gravity).sqrt(),
            step_min: s.step_min,
            step_max: s.step_max,
        }
    }

    /// Check the fields.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let bad = |field, value, reason| {
            Err(PlannerError::BadSetting {
                field,
                value,
                reason,
            })
        };
        if !(self.b0.is_finite() && self.b0 >= 0.0) {
            return bad("b0", self.b0, "must be finite and non-negative");
        }
        if !(self.b1.is_finite() && self.b1 >= 0.0) {
            return bad("b1", self.b1, "must be finite and non-negative [s]");
        }
        if !(self.step_min.is_finite()
            && self.step_max.is_finite()
            && self.step_min < self.step_max)
        {
            return bad(
                "step_min",
                self.step_min,
                "must be finite and below step_max [m]",
            );
        }
        Ok(())
    }

    /// Swing-foot target x [m] given the planned target `planned_x`, the
    /// stance sole `stance_x` and the CoM error `[x - x_plan, xd - xd_plan]`
    /// [m, m/s]: `planned_x + b0 dx + b1 dxd`, with the step from the
    /// stance sole clamped to `[step_min, step_max]`. Non-finite errors
    /// leave the planned target (clamped).
    pub fn target(&self, planned_x: f64, stance_x: f64, com_error: [f64; 2]) -> f64 {
        let shift = self.b0 * com_error[0] + self.b1 * com_error[1];
        let shift = if shift.is_finite() { shift } else { 0.0 };
        stance_x + (planned_x + shift - stance_x).clamp(self.step_min, self.step_max)
    }
}
