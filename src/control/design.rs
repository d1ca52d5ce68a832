//! Stiffness design (33)-(34): the horizontal CoM stiffness that maximises
//! the energy a push must bring to tip the robot over.
//!
//! A horizontal push on a CoM spring `K_x` shifts the CoP by
//! `h F_x / (m g)`; the robot tips when the CoP leaves the remaining support
//! `s_rem`. The energy stored at that point is (34)
//! `W_max(K_x) = K_x / 2 [m g s_rem / (h K_x + m g)]^2`, and
//! `dW_max/dK_x = 0` gives `K_x,opt = m g / h`, independent of `s_rem`.
use super::error::{check_range, ControlError};

/// Inputs of (33)-(34).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushModel {
    /// Robot mass `m` [kg].
    pub mass: f64,
    /// Gravity `g` [m/s^2].
    pub gravity: f64,
    /// CoM height `h` above the sole [m].
    pub com_height: f64,
    /// Remaining support polygon `s_rem` in the push direction [m].
    pub s_rem: f64,
}

impl PushModel {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_range("mass", self.mass, 1e-6, 1e6, "positive [kg]")?;
        check_range("gravity", self.gravity, 1e-6, 1e3, "positive [m/s^2]")?;
        check_range("com_height", self.com_height, 1e-6, 1e3, "positive [m]")?;
        check_range("s_rem", self.s_rem, 0.0, 1e3, "non-negative [m]")
    }
    /// (33): largest horizontal force before the CoP leaves the support [N].
    pub fn f_x_max(&self) -> f64 {
        self.mass * self.gravity * self.s_rem / self.com_height
    }
    /// (34): energy needed to push the robot over with stiffness `k_x` [J].
    pub fn w_max(&self, k_x: f64) -> f64 {
        let mg = self.mass * self.gravity;
        let r = mg * self.s_rem / (self.com_height * k_x + mg);
        0.5 * k_x * r * r
    }
    /// Closed form `K_x,opt = m g / h` [N/m].
    pub fn k_x_opt(&self) -> f64 {
        self.mass * self.gravity / self.com_height
    }
    /// `K_x,opt` by golden-section search of (34) over `log K_x` in
    /// `[1, 1e7]` N/m, to relative tolerance `rtol`.
    pub fn k_x_opt_numeric(&self, rtol: f64) -> Result<f64, ControlError> {
        self.validate()?;
        if self.s_rem <= 0.0 {
            return Err(ControlError::BadSetting {
                field: "s_rem",
                value: self.s_rem,
                reason: "W_max is identically zero without remaining support",
            });
        }
        let f = |lk: f64| -self.w_max(lk.exp());
        let (mut a, mut b) = (0.0f64, 1e7f64.ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (f(c), f(d));
        while b - a > rtol.max(1e-14) {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = f(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = f(d);
            }
        }
        Ok((0.5 * (a + b)).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optimum_is_mg_over_h_and_near_the_papers_700() {
        let p = PushModel {
            mass: 67.0,
            gravity: 9.81,
            com_height: 0.94,
            s_rem: 0.1,
        };
        let k = p.k_x_opt();
        assert!((k - 699.2).abs() < 0.1, "{k}");
        let kn = p.k_x_opt_numeric(1e-10).unwrap();
        assert!((kn / k - 1.0).abs() < 1e-6, "{kn} vs {k}");
        // A maximum, and s_rem does not move it.
        assert!(p.w_max(k) > p.w_max(0.9 * k) && p.w_max(k) > p.w_max(1.1 * k));
        let p2 = PushModel { s_rem: 0.03, ..p };
        assert!((p2.k_x_opt_numeric(1e-10).unwrap() / k - 1.0).abs() < 1e-6);
        // W_max(K_opt) = m g s^2 / (8 h).
        let w = 67.0 * 9.81 * 0.01 / (8.0 * 0.94);
        assert!((p.w_max(k) - w).abs() < 1e-12);
        assert!((p.f_x_max() - 67.0 * 9.81 * 0.1 / 0.94).abs() < 1e-12);
        let bad = PushModel { s_rem: 0.0, ..p };
        assert!(bad.k_x_opt_numeric(1e-8).is_err());
    }
}
