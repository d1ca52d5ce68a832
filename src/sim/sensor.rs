//! Sensor noise: white Gaussian noise on the base state estimate and on
//! the joint and motor encoders, drawn from the deterministic
//! [`Rng`] so a scene replays exactly.
use super::controller::Sensed;
use crate::util::Rng;

/// Standard deviations of the sensor noise (scene `\[noise\]`), all zero by
/// default.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Seed of the noise generator.
    #[serde(default)]
    pub seed: u64,
    /// Base position `x, z` \[m\].
    #[serde(default)]
    pub base_pos: f64,
    /// Base pitch `phi` \[rad\].
    #[serde(default)]
    pub base_angle: f64,
    /// Base linear velocity \[m/s\].
    #[serde(default)]
    pub base_vel: f64,
    /// Base pitch rate \[rad/s\].
    #[serde(default)]
    pub base_rate: f64,
    /// Link-side joint encoders `q` \[rad\].
    #[serde(default)]
    pub joint_pos: f64,
    /// Joint velocities `q̇` \[rad/s\].
    #[serde(default)]
    pub joint_vel: f64,
    /// Motor encoders `θ` \[rad\].
    #[serde(default)]
    pub motor_pos: f64,
    /// Motor velocities `θ̇` \[rad/s\].
    #[serde(default)]
    pub motor_vel: f64,
    /// Link torque sensing \[N m\].
    #[serde(default)]
    pub torque: f64,
}

impl NoiseSpec {
    /// The offending field if any deviation is negative or not finite.
    pub fn validate(&self) -> Result<(), &'static str> {
        let fields = [
            ("base_pos", self.base_pos),
            ("base_angle", self.base_angle),
            ("base_vel", self.base_vel),
            ("base_rate", self.base_rate),
            ("joint_pos", self.joint_pos),
            ("joint_vel", self.joint_vel),
            ("motor_pos", self.motor_pos),
            ("motor_vel", self.motor_vel),
            ("torque", self.torque),
        ];
        for (name, x) in fields {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(name);
            }
        }
        Ok(())
    }

    /// `true` if every deviation is zero.
    pub fn is_zero(&self) -> bool {
        let z = NoiseSpec {
            seed: self.seed,
            ..Default::default()
        };
        *self == z
    }

    /// Adds noise to `s` in place.
    pub fn apply(&self, rng: &mut Rng, s: &mut Sensed) {
        if self.is_zero() {
            return;
        }
        let mut n = |sd: f64| if sd > 0.0 { sd * rng.normal() } else { 0.0 };
        for i in 0..2 {
            s.y[i] += n(self.base_pos);
            s.yd[i] += n(self.base_vel);
        }
        s.y[2] += n(self.base_angle);
        s.yd[2] += n(self.base_rate);
        for i in 0..6 {
            s.y[3 + i] += n(self.joint_pos);
            s.yd[3 + i] += n(self.joint_vel);
            s.theta[i] += n(self.motor_pos);
            s.thetad[i] += n(self.motor_vel);
            s.tau[i] += n(self.torque);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Vec6, Vec9};

    #[test]
    fn noise_has_the_requested_deviation() {
        let spec = NoiseSpec {
            joint_pos: 0.01,
            ..Default::default()
        };
        let mut rng = Rng::new(1);
        let mut sum2 = 0.0;
        let n = 20_000;
        for _ in 0..n {
            let mut s = Sensed {
                t: 0.0,
                y: Vec9::zeros(),
                yd: Vec9::zeros(),
                theta: Vec6::zeros(),
                thetad: Vec6::zeros(),
                tau: Vec6::zeros(),
                contact_fz: [0.0; 2],
                contact_extent: [None; 2],
            };
            spec.apply(&mut rng, &mut s);
            assert_eq!(s.y[0], 0.0, "base untouched");
            sum2 += s.y[3] * s.y[3];
        }
        let sd = (sum2 / n as f64).sqrt();
        assert!((sd - 0.01).abs() < 0.0005, "sd {sd}");
        assert_eq!(
            NoiseSpec {
                base_vel: -1.0,
                ..Default::default()
            }
            .validate(),
            Err("base_vel")
        );
    }
}
