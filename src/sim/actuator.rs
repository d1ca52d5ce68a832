//! The motor side of the SEA (3)-(4) as the plant sees it: motor friction,
//! torque and speed saturation, and the optional link-side damper in
//! parallel with the spring (the paper's future-work remedy, its ref. \[19\]).
//!
//! Per joint `i`, with `τ = K (θ - q) + D (θ̇ - q̇)` the link torque:
//!
//! ```text
//! B θ̈ = sat(τ_m,cmd, θ̇) - τ - τ_f(θ̇)
//! ```
//!
//! with the friction law `τ_f` of [`crate::model::motor_friction`] (the
//! controller's motor model uses the same). The driver
//! clips the commanded torque to `±τ_m,max`; at the speed limit the bound
//! in the direction of motion falls linearly from `τ_m,max` at `θ̇_max` to
//! `-τ_m,max` (braking) at `θ̇_max + 2 w`, so the speed settles within `w`
//! of the limit under any load the motor can hold.
use super::super::model::{motor_friction, Mat6, SeaParams, COULOMB_SPEED};

/// Actuator parameters of the simulated robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorParams {
    /// Motor-side viscous friction `b` \[N m s/rad\]. Default from the model.
    pub viscous: f64,
    /// Motor-side Coulomb friction `τ_c` \[N m\]. Default from the model.
    pub coulomb: f64,
    /// Coulomb regularisation speed `ε` \[rad/s\]. Default 0.01.
    pub coulomb_speed: f64,
    /// Link-side damper `D` in parallel with the spring \[N m s/rad\].
    /// Default zero (the paper's robot has none).
    pub damper: Mat6,
    /// Apply torque and speed saturation. Default true.
    pub saturate: bool,
    /// Motor torque limit \[N m\]. Default 400 (model).
    pub tau_m_max: f64,
    /// Motor speed limit \[rad/s\]. Default 5.2 (model).
    pub thetad_max: f64,
    /// Width `w` of the speed-limit band \[rad/s\]. Default 5 % of the limit.
    pub speed_band: f64,
}

impl ActuatorParams {
    /// Defaults from the model's SEA data.
    pub fn from_sea(sea: &SeaParams) -> ActuatorParams {
        ActuatorParams {
            viscous: sea.motor_viscous,
            coulomb: sea.motor_coulomb,
            coulomb_speed: COULOMB_SPEED,
            damper: Mat6::zeros(),
            saturate: true,
            tau_m_max: sea.tau_m_max,
            thetad_max: sea.thetad_max,
            speed_band: 0.05 * sea.thetad_max,
        }
    }

    /// The model's actuators with no motor friction and no saturation: an
    /// ideal drive, for the plant's energy checks.
    pub fn frictionless(sea: &SeaParams) -> ActuatorParams {
        ActuatorParams {
            viscous: 0.0,
            coulomb: 0.0,
            saturate: false,
            ..ActuatorParams::from_sea(sea)
        }
    }

    /// Checks the numbers: the offending field and reason.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        let nonneg = |x: f64| x >= 0.0 && x.is_finite();
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !nonneg(self.viscous) {
            return Err(("motor_viscous", "must be >= 0"));
        }
        if !nonneg(self.coulomb) {
            return Err(("motor_coulomb", "must be >= 0"));
        }
        if !pos(self.coulomb_speed) {
            return Err(("coulomb_speed", "must be > 0"));
        }
        if !pos(self.tau_m_max) || !pos(self.thetad_max) || !pos(self.speed_band) {
            return Err(("limits", "torque limit, speed limit and band must be > 0"));
        }
        if self.damper.iter().any(|x| !x.is_finite())
            || (self.damper - self.damper.transpose()).amax() > 1e-12
        {
            return Err(("damping", "must be finite and symmetric"));
        }
        if self.damper.symmetric_eigenvalues().min() < -1e-12 {
            return Err(("damping", "must be positive semi-definite"));
        }
        Ok(())
    }

    /// Friction torque opposing the motor \[N m\] and its slope `∂/∂θ̇`.
    #[inline]
    pub fn friction(&self, thetad: f64) -> (f64, f64) {
        motor_friction(self.viscous, self.coulomb, self.coulomb_speed, thetad)
    }

    /// The torque the driver applies for command `cmd` at speed `thetad`,
    /// and its slope `-∂/∂θ̇` when a speed bound is active (else 0).
    #[inline]
    pub fn saturate(&self, cmd: f64, thetad: f64) -> (f64, f64) {
        if !self.saturate {
            return (cmd, 0.0);
        }
        let t = self.tau_m_max;
        let bound = |v: f64| {
            // Upper bound for motion at speed v (> 0 towards the limit).
            let over = (v - self.thetad_max) / self.speed_band;
            if over <= 0.0 {
                (t, 0.0)
            } else if over >= 2.0 {
                (-t, 0.0)
            } else {
                (t * (1.0 - over), t / self.speed_band)
            }
        };
        let (hi, shi) = bound(thetad);
        let (lo_neg, slo) = bound(-thetad);
        let lo = -lo_neg;
        if cmd > hi {
            (hi, shi)
        } else if cmd < lo {
            (lo, slo)
        } else {
            (cmd, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ActuatorParams {
        ActuatorParams::from_sea(&SeaParams::bundled())
    }

    #[test]
    fn friction_dissipates_and_its_slope_matches_finite_differences() {
        let p = params();
        for v in [-1.0, -0.005, 0.0, 0.003, 0.2] {
            let (f, s) = p.friction(v);
            assert!(f * v >= 0.0);
            let e = 1e-7;
            let fd = (p.friction(v + e).0 - p.friction(v - e).0) / (2.0 * e);
            assert!((fd - s).abs() < 1e-4 * s.abs().max(1.0), "v={v}");
        }
    }

    #[test]
    fn saturation_clips_torque_and_brakes_above_the_speed_limit() {
        let p = params();
        assert_eq!(p.saturate(1000.0, 0.0).0, 400.0);
        assert_eq!(p.saturate(-1000.0, 0.0).0, -400.0);
        assert_eq!(p.saturate(123.0, 1.0).0, 123.0);
        // At the limit plus one band: no torque along the motion.
        let v = 5.2 + p.speed_band;
        assert!(p.saturate(1000.0, v).0.abs() < 1e-9);
        // Beyond two bands: full braking, even against the command.
        assert_eq!(p.saturate(1000.0, 5.2 + 3.0 * p.speed_band).0, -400.0);
        // Moving backwards fast: the lower bound brakes symmetrically.
        assert_eq!(p.saturate(-1000.0, -5.2 - 3.0 * p.speed_band).0, 400.0);
        let off = ActuatorParams {
            saturate: false,
            ..params()
        };
        assert_eq!(off.saturate(1000.0, 9.0).0, 1000.0);
    }
}
