//! The walking controller's own fall detector: what the robot can tell from
//! its sensors alone (no terrain map), so that an experiment can stop and a
//! real robot could switch to a safe mode. The simulator's ground-truth
//! fall check (`sim::scene::FallSpec`) stays the judge of a run.
use crate::model::Vec9;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// Thresholds of [`FallDetector`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FallLimits {
    /// Largest trunk pitch \[rad\] (default 0.5).
    pub max_pitch: f64,
    /// Smallest hip height above the lower sole \[m\] (default 0.6).
    pub min_hip_height: f64,
    /// Largest horizontal CoM tracking error \[m\] (default 0.25).
    pub max_com_error: f64,
}

impl Default for FallLimits {
    fn default() -> Self {
        FallLimits {
            max_pitch: 0.5,
            min_hip_height: 0.6,
            max_com_error: 0.25,
        }
    }
}

/// Why the detector says the robot is falling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FallState {
    /// Upright and tracking.
    Ok,
    /// Trunk pitch beyond the limit.
    Pitch {
        /// Pitch \[rad\].
        pitch_rad: f64,
    },
    /// Hip too low above the lower sole.
    Low {
        /// Height \[m\].
        hip_height_m: f64,
    },
    /// CoM too far from its reference.
    ComError {
        /// Horizontal error \[m\].
        error_m: f64,
    },
}

impl FallState {
    /// Anything but `Ok`.
    pub fn is_fall(&self) -> bool {
        !matches!(self, FallState::Ok)
    }
}

/// Latches the first fall state it sees.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FallDetector {
    /// Thresholds.
    pub limits: FallLimits,
    first: Option<FallState>,
}

impl FallDetector {
    /// Checks one tick (sensed `y`, sole poses, measured and desired CoM).
    pub fn update(
        &mut self,
        y: &Vec9,
        soles: &[Vector3<f64>; 2],
        com: Vector2<f64>,
        com_desired: Vector2<f64>,
    ) -> FallState {
        let l = &self.limits;
        let ground = soles[0].y.min(soles[1].y);
        let e = (com[0] - com_desired[0]).abs();
        let s = if y[2].abs() > l.max_pitch {
            FallState::Pitch { pitch_rad: y[2] }
        } else if y[1] - ground < l.min_hip_height {
            FallState::Low {
                hip_height_m: y[1] - ground,
            }
        } else if e > l.max_com_error || e.is_nan() {
            FallState::ComError { error_m: e }
        } else {
            FallState::Ok
        };
        if s.is_fall() && self.first.is_none() {
            self.first = Some(s);
        }
        s
    }

    /// The first fall state seen, if any.
    pub fn first(&self) -> Option<FallState> {
        self.first
    }
}
