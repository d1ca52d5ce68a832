//! Inputs and outputs of one control tick.
use crate::control::distribution::DistributionStatus;
use crate::control::error::{check_finite, ControlError};
use crate::model::{Vec6, Vec9};
use nalgebra::{Matrix3, Vector3};

/// Sensed robot state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensedState {
    /// Configuration `y` [m, m, rad, rad x6].
    pub y: Vec9,
    /// Velocity `yd`.
    pub yd: Vec9,
    /// Motor positions `theta` [rad].
    pub theta: Vec6,
    /// Motor velocities [rad/s].
    pub thetad: Vec6,
}

impl SensedState {
    /// From plain slices, with typed errors for wrong lengths.
    pub fn from_slices(
        y: &[f64],
        yd: &[f64],
        theta: &[f64],
        thetad: &[f64],
    ) -> Result<Self, ControlError> {
        Ok(SensedState {
            y: Vec9::from_column_slice(sized("y", y, 9)?),
            yd: Vec9::from_column_slice(sized("yd", yd, 9)?),
            theta: Vec6::from_column_slice(sized("theta", theta, 6)?),
            thetad: Vec6::from_column_slice(sized("thetad", thetad, 6)?),
        })
    }

    /// `Err(NonFinite)` naming the first bad entry.
    pub fn check(&self) -> Result<(), ControlError> {
        check_finite("sensed y", self.y.as_slice())?;
        check_finite("sensed yd", self.yd.as_slice())?;
        check_finite("sensed theta", self.theta.as_slice())?;
        check_finite("sensed thetad", self.thetad.as_slice())
    }
}

/// One sample of the desired trajectory with its plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesiredSample {
    /// Desired configuration.
    pub y: Vec9,
    /// Desired velocity.
    pub yd: Vec9,
    /// Desired acceleration (feedforward).
    pub ydd: Vec9,
    /// Planned wrench per foot `[f_x, f_z, tau_y]` (left, right), the
    /// target `W^d` of (20).
    pub wrench: [Vector3<f64>; 2],
    /// Planned contact per foot (left, right): true = balancing mode.
    pub contact: [bool; 2],
}

impl DesiredSample {
    /// `Err(NonFinite)` naming the first bad entry.
    pub fn check(&self) -> Result<(), ControlError> {
        check_finite("desired y", self.y.as_slice())?;
        check_finite("desired yd", self.yd.as_slice())?;
        check_finite("desired ydd", self.ydd.as_slice())?;
        check_finite("planned wrench left", self.wrench[0].as_slice())?;
        check_finite("planned wrench right", self.wrench[1].as_slice())
    }
}

/// What happened in a tick besides the nominal path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OutputFlags {
    /// Some `|tau_d|` exceeded the link torque limit and was clamped.
    pub torque_clamped: bool,
    /// The intrinsic stiffness or damping was singular at this posture: the
    /// last valid (or fallback) value was used.
    pub stiffness_held: bool,
    /// A link-torque row of the force distribution was active: the wrenches
    /// were shaped so that `tau_d` stays within `tau_max` and the torque
    /// rate the motor speed allows.
    pub torque_limited: bool,
    /// The torque rows conflicted with a foot's contact rows (a foot being
    /// lifted or set down) and were dropped for this tick.
    pub torque_rows_dropped: bool,
    /// Bit per joint: the SEA cascade hit a motor torque or speed limit.
    pub sea_saturated: u8,
}

/// Result of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Desired link torque `tau_d` (22) [Nm].
    pub tau_d: Vec6,
    /// Motor torque command `tau_m` (30) [Nm].
    pub tau_m: Vec6,
    /// Desired motor position `theta_d` (31) [rad].
    pub theta_d: Vec6,
    /// Balancing wrenches `W_bal` per foot (zero in interaction mode).
    pub w_bal: [Vector3<f64>; 2],
    /// Interaction (swing) wrenches `W_int` per foot.
    pub w_int: [Vector3<f64>; 2],
    /// CoM/trunk compliance wrench `W_x = K_CoM dx + D_CoM dv` [N, N, Nm].
    pub w_x: Vector3<f64>,
    /// Contact weights `s` (1 = balancing).
    pub contact_weight: [f64; 2],
    /// `K_CoM` used [N/m, N/rad, Nm/rad].
    pub k_com: Matrix3<f64>,
    /// `D_CoM` used.
    pub d_com: Matrix3<f64>,
    /// How the force distribution ended.
    pub distribution: DistributionStatus,
    /// Residual of (21) in CoM/trunk coordinates [N, N, Nm].
    pub residual_21: Vector3<f64>,
    /// Exceptional events.
    pub flags: OutputFlags,
    /// Base rows of the generalized momentum `M(y) ẏ` at the sensed state:
    /// the linear momentum `(x, z)` [kg m/s] and the angular momentum about
    /// the base origin [N m s] (from the mass matrix the tick computes
    /// anyway; `capture::centroidal_angular_momentum` takes it to the CoM).
    pub base_momentum: Vector3<f64>,
}

fn sized<'a>(field: &'static str, v: &'a [f64], n: usize) -> Result<&'a [f64], ControlError> {
    if v.len() == n {
        Ok(v)
    } else {
        Err(ControlError::WrongSize {
            field,
            expected: n,
            got: v.len(),
        })
    }
}
