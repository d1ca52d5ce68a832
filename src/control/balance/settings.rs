//! Settings of the balancing controller.
use crate::control::damping::XI_DEFAULT;
use crate::control::distribution::DistributionSettings;
use crate::control::error::{check_finite, check_range, ControlError};
use crate::control::stiffness::invert_compliance;
use nalgebra::{Matrix3, Vector3};

/// Where a task stiffness comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskStiffness {
    /// Replicate the intrinsic stiffness of the SEA springs at the current
    /// posture: (25)/(26) for the CoM, (28) for the swing sole.
    Intrinsic,
    /// A fixed symmetric positive definite matrix (e.g. a designed
    /// `K_CoM,var` (35)).
    Fixed(Matrix3<f64>),
}

/// Settings (pub fields, `Default`, [`BalanceSettings::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceSettings {
    /// Control period [s] (default 0.001, the 1 kHz loop).
    pub dt: f64,
    /// CoM/trunk stiffness `K_CoM` (default intrinsic, the paper's choice).
    pub com_stiffness: TaskStiffness,
    /// Swing-sole stiffness `K_SF` (default intrinsic (28)).
    pub swing_stiffness: TaskStiffness,
    /// Damping ratio of every generalized mode (default 0.3).
    pub xi: f64,
    /// Time over which a foot moves between interaction and balancing mode
    /// after its contact flag changes [s] (default 0.05; must fit in the
    /// 0.2 s DSP). 0 switches at once.
    pub ramp_time: f64,
    /// Force distribution (QP weights, contact limits, soft fallback).
    pub distribution: DistributionSettings,
    /// Cutoff of the filtered differentiator that feeds `taud_d`,
    /// `taudd_d` to the SEA cascade [Hz] (default 30). 0 disables the
    /// derivative feedforward.
    pub torque_derivative_cutoff_hz: f64,
    /// Feed the filtered second derivative `taudd_d` to the SEA cascade as
    /// well (default true; its motor-inertia term `B K^-1 taudd_d` is the
    /// one that amplifies sensor noise: with the noise of
    /// `scenes/push.toml` it alone drives the motors into +-400 Nm
    /// chatter, while `taud_d` alone keeps the SEA's phase lead; see
    /// `docs/control.md`).
    pub torque_second_derivative: bool,
    /// Fraction of the motor speed limit the commanded torque rate may use
    /// (default 0.8): the force distribution keeps `thetad_d = qd + K^-1
    /// taud_d` within this fraction of `thetad_max`. 0 disables the rate
    /// rows (the link-torque bound stays).
    pub torque_rate_speed_fraction: f64,
    /// Stiffness used until the first valid intrinsic value, and the
    /// diagonal fallback when a posture is singular [N/m, N/m, Nm/rad]
    /// (default `[700, 5000, 500]`).
    pub fallback_stiffness: Vector3<f64>,
    /// Damping used with the fallback stiffness [N s/m, N s/m, Nm s/rad]
    /// (default `[150, 400, 60]`).
    pub fallback_damping: Vector3<f64>,
}

impl Default for BalanceSettings {
    fn default() -> Self {
        BalanceSettings {
            dt: 0.001,
            com_stiffness: TaskStiffness::Intrinsic,
            swing_stiffness: TaskStiffness::Intrinsic,
            xi: XI_DEFAULT,
            ramp_time: 0.05,
            distribution: DistributionSettings::default(),
            torque_derivative_cutoff_hz: 30.0,
            torque_second_derivative: true,
            torque_rate_speed_fraction: 0.8,
            fallback_stiffness: Vector3::new(700.0, 5000.0, 500.0),
            fallback_damping: Vector3::new(150.0, 400.0, 60.0),
        }
    }
}

impl BalanceSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_range(
            "dt",
            self.dt,
            1e-5,
            0.05,
            "control period in [10 us, 50 ms]",
        )?;
        check_range("xi", self.xi, 0.0, 10.0, "damping ratio in [0, 10]")?;
        check_range(
            "torque_rate_speed_fraction",
            self.torque_rate_speed_fraction,
            0.0,
            1.0,
            "in [0, 1]",
        )?;
        check_range("ramp_time", self.ramp_time, 0.0, 10.0, "in [0, 10] s")?;
        check_range(
            "torque_derivative_cutoff_hz",
            self.torque_derivative_cutoff_hz,
            0.0,
            0.5 / self.dt,
            "in [0, Nyquist]",
        )?;
        for (what, s) in [
            ("com_stiffness", self.com_stiffness),
            ("swing_stiffness", self.swing_stiffness),
        ] {
            if let TaskStiffness::Fixed(k) = s {
                check_finite(what, k.as_slice())?;
                invert_compliance(what, &k)?;
            }
        }
        for v in self
            .fallback_stiffness
            .iter()
            .chain(self.fallback_damping.iter())
        {
            check_range("fallback stiffness/damping", *v, 0.0, 1e7, "in [0, 1e7]")?;
        }
        self.distribution.validate()
    }
}
