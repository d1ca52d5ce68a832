//! The motor-side friction law of the SEA model (4), shared by the
//! simulator's actuator (`sim::actuator`) and the controller's stand-alone
//! motor model (`control::motor_model`), so both plants lose energy alike:
//!
//! ```text
//! τ_f(θ̇) = b θ̇ + τ_c σ(θ̇ / ε),   σ(x) = x / √(1 + x²)
//! ```
//!
//! `b` viscous \[N m s/rad\], `τ_c` Coulomb \[N m\] regularised over `ε`
//! \[rad/s\] by the smooth sign `σ` (dissipative for every `θ̇`:
//! `θ̇ σ(θ̇/ε) ≥ 0`; algebraic, cheaper than `tanh` in the hot loop).

/// Coulomb regularisation speed `ε` used unless a scene sets another \[rad/s\].
pub const COULOMB_SPEED: f64 = 0.01;

/// Friction torque opposing the motor \[N m\] at speed `thetad` \[rad/s\],
/// and its slope `∂τ_f/∂θ̇` \[N m s/rad\] (for implicit integration), for
/// viscous `b`, Coulomb `tau_c` and regularisation speed `eps` (> 0).
#[inline]
pub fn motor_friction(b: f64, tau_c: f64, eps: f64, thetad: f64) -> (f64, f64) {
    let x = thetad / eps;
    let r = 1.0 / (1.0 + x * x).sqrt();
    (b * thetad + tau_c * x * r, b + tau_c / eps * r * r * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dissipative_odd_and_its_slope_matches_finite_differences() {
        for v in [-3.0, -0.02, -1e-4, 0.0, 1e-4, 0.005, 0.3, 4.0] {
            let (f, s) = motor_friction(2.0, 3.0, COULOMB_SPEED, v);
            assert!(f * v >= 0.0);
            assert_eq!(motor_friction(2.0, 3.0, COULOMB_SPEED, -v).0, -f);
            let e = 1e-7;
            let fd = (motor_friction(2.0, 3.0, COULOMB_SPEED, v + e).0
                - motor_friction(2.0, 3.0, COULOMB_SPEED, v - e).0)
                / (2.0 * e);
            assert!(
                (fd - s).abs() < 1e-5 * s.abs().max(1.0),
                "v {v}: {fd} vs {s}"
            );
        }
        // Far from zero speed the Coulomb part saturates at tau_c.
        let (f, _) = motor_friction(0.0, 3.0, COULOMB_SPEED, 10.0);
        assert!((f - 3.0).abs() < 1e-5);
    }
}
