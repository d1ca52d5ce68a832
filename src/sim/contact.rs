//! The contact law at one quadrature point of a segment.
//!
//! Normal: Hunt–Crossley, `f_n = max(0, k w δⁿ (1 + c δ̇))` with
//! penetration `δ` \[m\], its rate `δ̇` \[m/s\], the point's quadrature weight
//! `w` \[m\] (so `k` is a stiffness per unit length of sole, a distributed
//! patch), exponent `n ≥ 1` and damping `c` \[s/m\]. The force is zero at
//! first touch (no impact spike) and is clipped at zero when the surfaces
//! separate fast, so the ground never pulls (no sticking).
//!
//! Tangential: regularised Coulomb friction with a stick spring-damper
//! (an elasto-plastic bristle). Each point in contact keeps an anchor on
//! the surface; the trial force `-k_t w s - d_t w v_t` (`s` the tangential
//! stretch from the anchor, `v_t` the slip rate) is used while it lies in
//! the friction cone `|f_t| ≤ μ f_n` (stick: no drift, only a
//! micrometre-scale elastic deflection), otherwise it is saturated to
//! `μ f_n` (slip: exact Coulomb force) and the anchor is dragged so that
//! the spring stretch never exceeds the cone.
use thiserror::Error;

/// Contact model parameters (shared by all segment–surface pairs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ContactParams {
    /// Normal stiffness `k` per unit length of segment [N/m per m of sole
    /// with `n = 1`]. Default 2e6: a 67 kg robot on two 0.25 m soles sinks
    /// about 0.7 mm. Higher is stiffer but needs a smaller step.
    pub stiffness: f64,
    /// Hunt–Crossley exponent `n` (1 linear, 1.5 Hertz). Default 1.
    pub exponent: f64,
    /// Hunt–Crossley damping `c` \[s/m\]. Default 3: impacts at 0.3 m/s lose
    /// most of their energy, rest is reached within ~0.1 s.
    pub damping: f64,
    /// Coulomb friction coefficient `μ`. Default 0.8 (rubber sole).
    pub friction: f64,
    /// Stick spring `k_t` per unit length \[N/m per m\]. Default 2e6.
    pub stick_stiffness: f64,
    /// Stick damper `d_t` per unit length \[N s/m per m\]. Default 4e3.
    pub stick_damping: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            stiffness: 2e6,
            exponent: 1.0,
            damping: 3.0,
            friction: 0.8,
            stick_stiffness: 2e6,
            stick_damping: 4e3,
        }
    }
}

/// An invalid contact parameter: the field name and why.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("contact.{field} = {value}: {reason}")]
pub struct ContactParamError {
    /// Field name.
    pub field: &'static str,
    /// Offending value.
    pub value: f64,
    /// What is required.
    pub reason: &'static str,
}

impl ContactParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ContactParamError> {
        let check = |field, value: f64, ok: bool, reason| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ContactParamError {
                    field,
                    value,
                    reason,
                })
            }
        };
        check(
            "stiffness",
            self.stiffness,
            self.stiffness > 0.0,
            "must be > 0",
        )?;
        check(
            "exponent",
            self.exponent,
            (1.0..=3.0).contains(&self.exponent),
            "must be in [1, 3] (a smaller exponent has an infinite stiffness at touch-down)",
        )?;
        check("damping", self.damping, self.damping >= 0.0, "must be >= 0")?;
        check(
            "friction",
            self.friction,
            self.friction >= 0.0,
            "must be >= 0",
        )?;
        check(
            "stick_stiffness",
            self.stick_stiffness,
            self.stick_stiffness > 0.0,
            "must be > 0",
        )?;
        check(
            "stick_damping",
            self.stick_damping,
            self.stick_damping >= 0.0,
            "must be >= 0",
        )
    }

    /// Normal force \[N\] and its partial derivatives `∂f/∂δ` \[N/m\],
    /// `∂f/∂δ̇` \[N s/m\] at penetration `depth` > 0, rate `rate` and weight
    /// `weight` \[m\].
    #[inline]
    pub fn normal(&self, depth: f64, rate: f64, weight: f64) -> (f64, f64, f64) {
        let kw = self.stiffness * weight;
        let dn = if self.exponent == 1.0 {
            depth
        } else {
            depth.powf(self.exponent)
        };
        let damp = 1.0 + self.damping * rate;
        if damp <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let f = kw * dn * damp;
        let dfdd = kw * self.exponent * dn / depth * damp;
        let dfdr = kw * dn * self.damping;
        (f, dfdd, dfdr)
    }

    /// Friction force \[N\] along the tangent for spring stretch `stretch`
    /// \[m\], slip rate `rate` \[m/s\], normal force `f_n` and weight `weight`;
    /// with the stick stiffness and damping to linearise (zero in slip).
    #[inline]
    pub fn friction(&self, stretch: f64, rate: f64, f_n: f64, weight: f64) -> (f64, f64, f64) {
        let kt = self.stick_stiffness * weight;
        let dt = self.stick_damping * weight;
        let trial = -kt * stretch - dt * rate;
        let cap = self.friction * f_n;
        if trial.abs() <= cap {
            (trial, kt, dt)
        } else {
            (cap * trial.signum(), 0.0, 0.0)
        }
    }

    /// Largest stretch \[m\] the stick spring may hold under normal force
    /// `f_n`: the anchor is dragged to keep `|s|` at or below it.
    #[inline]
    pub fn max_stretch(&self, f_n: f64, weight: f64) -> f64 {
        self.friction * f_n / (self.stick_stiffness * weight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_law_derivatives_match_finite_differences() {
        for exponent in [1.0, 1.5] {
            let p = ContactParams {
                exponent,
                ..Default::default()
            };
            let (d, r, w) = (1e-3, 0.05, 0.02);
            let (_, dfdd, dfdr) = p.normal(d, r, w);
            let e = 1e-8;
            let fd_d = (p.normal(d + e, r, w).0 - p.normal(d - e, r, w).0) / (2.0 * e);
            let fd_r = (p.normal(d, r + e, w).0 - p.normal(d, r - e, w).0) / (2.0 * e);
            assert!((fd_d - dfdd).abs() < 1e-6 * dfdd.abs());
            assert!((fd_r - dfdr).abs() < 1e-6 * dfdr.abs());
        }
    }

    #[test]
    fn ground_never_pulls() {
        let p = ContactParams::default();
        // Fast separation: 1 + c δ̇ < 0.
        assert_eq!(p.normal(1e-3, -1.0, 0.02).0, 0.0);
        assert!(p.normal(1e-3, -0.1, 0.02).0 > 0.0);
    }

    #[test]
    fn friction_sticks_inside_the_cone_and_saturates_outside() {
        let p = ContactParams::default();
        let (f, kt, _) = p.friction(1e-6, 0.0, 100.0, 0.02);
        assert!((f + 2e6 * 0.02 * 1e-6).abs() < 1e-12 && kt > 0.0);
        let (f, kt, dt) = p.friction(1.0, 0.0, 100.0, 0.02);
        assert_eq!((f, kt, dt), (-80.0, 0.0, 0.0));
        assert!((p.max_stretch(100.0, 0.02) * 2e6 * 0.02 - 80.0).abs() < 1e-9);
    }

    #[test]
    fn validation_names_the_field() {
        let p = ContactParams {
            exponent: 0.5,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "exponent");
        let p = ContactParams {
            friction: f64::NAN,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "friction");
    }
}
