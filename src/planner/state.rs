//! The planner's input: where the robot is in its gait and its CoM state.
use super::PlannerError;
use serde::{Deserialize, Serialize};

/// Gait phase at the moment of planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Single support on the stance foot; the other foot swings.
    Ssp,
    /// Double support: the load moves from the rear foot (`previous_x`) to
    /// the front foot (`stance_x`).
    Dsp,
}

/// Measured state handed to the planner (the `seawalk plan --state` file).
///
/// World x forward [m]. In SSP `stance_x` is the stance sole and
/// `previous_x` the sole the swing foot lifted off from; in DSP `stance_x`
/// is the front sole (stance foot of the next SSP) and `previous_x` the
/// rear sole that lifts off at the end of the DSP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerState {
    /// Current phase.
    pub phase: Phase,
    /// Time since the phase began [s], in `[0, duration)`.
    pub t_in_phase: f64,
    /// CoM x, xd, xdd [m, m/s, m/s^2].
    pub com: [f64; 3],
    /// Stance sole x [m].
    pub stance_x: f64,
    /// Previous (rear or swing-origin) sole x [m].
    pub previous_x: f64,
    /// Desired walking speed [m/s]; (15) aims at `x + v_des t_p` and `v_des`.
    pub v_des: f64,
    /// CoM height [m]; the planner's setting when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_z: Option<f64>,
}

impl PlannerState {
    /// The nominal state of walking at `v_des` [m/s] with step length
    /// `v_des (t_ssp + t_dsp)`: CoM at constant velocity, over the middle of
    /// the CoP range at mid-SSP, stance sole at x = 0. `t` [s] is the time
    /// since the SSP began, in `[0, t_ssp + t_dsp)` (beyond `t_ssp` the state
    /// is in the following DSP, stance sole being the new front foot).
    pub fn nominal(s: &super::PlannerSettings, v_des: f64, t: f64) -> Self {
        let l = v_des * s.step_period();
        let mid = 0.5 * (s.foot.heel + s.foot.toe);
        let x = mid + v_des * (t - 0.5 * s.t_ssp);
        let (phase, t_in_phase, stance_x, previous_x) = if t < s.t_ssp {
            (Phase::Ssp, t, 0.0, -l)
        } else {
            (Phase::Dsp, t - s.t_ssp, l, 0.0)
        };
        PlannerState {
            phase,
            t_in_phase,
            com: [x, v_des, 0.0],
            stance_x,
            previous_x,
            v_des,
            com_z: None,
        }
    }

    /// Read a state from JSON text; `file` names the source in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Self, PlannerError> {
        serde_json::from_str(text).map_err(|e| PlannerError::Parse {
            file: file.into(),
            line: e.line(),
            column: e.column(),
            reason: e.to_string(),
        })
    }

    /// Check the fields against the gait timing (`t_ssp`, `t_dsp` [s]).
    pub fn validate(&self, t_ssp: f64, t_dsp: f64, file: &str) -> Result<(), PlannerError> {
        let Some((field, value)) = self.first_problem(t_ssp, t_dsp) else {
            return Ok(());
        };
        let reason = match field {
            "t_in_phase" => {
                let dur = if self.phase == Phase::Ssp {
                    t_ssp
                } else {
                    t_dsp
                };
                format!("{value} is not in [0, {dur}) s for this phase")
            }
            "com_z" => format!("{value} is not a height in (0, 10) m"),
            _ => format!("{value} is not a finite value below 1e3 in magnitude"),
        };
        Err(PlannerError::BadState {
            file: file.into(),
            field,
            reason,
        })
    }

    /// The first field out of range and its value (allocation-free; the
    /// planner's per-solve check).
    pub fn first_problem(&self, t_ssp: f64, t_dsp: f64) -> Option<(&'static str, f64)> {
        let dur = match self.phase {
            Phase::Ssp => t_ssp,
            Phase::Dsp => t_dsp,
        };
        if !(self.t_in_phase.is_finite() && self.t_in_phase >= 0.0 && self.t_in_phase < dur) {
            return Some(("t_in_phase", self.t_in_phase));
        }
        let fields = [
            ("com", self.com[0]),
            ("com", self.com[1]),
            ("com", self.com[2]),
            ("stance_x", self.stance_x),
            ("previous_x", self.previous_x),
            ("v_des", self.v_des),
        ];
        if let Some(&bad) = fields
            .iter()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= 1e3))
        {
            return Some(bad);
        }
        match self.com_z {
            Some(z) if !(z.is_finite() && z > 0.0 && z < 10.0) => Some(("com_z", z)),
            _ => None,
        }
    }
}
