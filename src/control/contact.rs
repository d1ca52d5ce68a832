//! Contact model (6) as linear inequality rows on one foot wrench
//! `W = [f_x, f_z, tau_y]` (world-aligned, at the sole, acting on the robot;
//! centre of pressure `p = -tau_y / f_z` along the sole x axis).
use super::error::{check_range, ControlError};

/// Rows per foot produced by [`foot_rows`].
pub const CONTACT_ROWS: usize = 6;

/// One level of the contact model: the controller uses less conservative
/// limits than the planner, so a planned wrench is always admissible to the
/// controller (paper, Sec. IX).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLimits {
    /// Friction coefficient `mu` in (6) (control default 0.7, planning 0.5).
    pub mu: f64,
    /// Fraction of the heel-to-toe range the CoP may use, shrunk about its
    /// midpoint (control default 0.9, planning 0.6 as in the paper).
    pub cop_fraction: f64,
    /// Normal force every loaded foot keeps at least [N] (control default
    /// 5 N, planning 20 N): keeps the contact from chattering open.
    pub fz_min: f64,
    /// Upper bound on a fully loaded foot's normal force [N] (default 2000 N,
    /// about 3 m g). It is scaled by the contact weight during ramps.
    pub fz_max: f64,
}

impl ContactLimits {
    /// The controller's limits.
    pub fn control() -> Self {
        ContactLimits {
            mu: 0.7,
            cop_fraction: 0.9,
            fz_min: 5.0,
            fz_max: 2000.0,
        }
    }
    /// The planner's limits (60 % of the CoP range, as in the paper).
    pub fn planning() -> Self {
        ContactLimits {
            mu: 0.5,
            cop_fraction: 0.6,
            fz_min: 20.0,
            fz_max: 2000.0,
        }
    }
    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_range("mu", self.mu, 0.0, 10.0, "friction in [0, 10]")?;
        check_range("cop_fraction", self.cop_fraction, 0.0, 1.0, "in [0, 1]")?;
        check_range("fz_min", self.fz_min, 0.0, 1e6, "in [0, 1e6] N")?;
        check_range(
            "fz_max",
            self.fz_max,
            self.fz_min.max(1e-9),
            1e7,
            "must exceed fz_min",
        )
    }
    /// Admissible CoP interval `[p_min, p_max]` [m] for a sole spanning
    /// `heel..toe` along its x axis.
    pub fn cop_bounds(&self, heel: f64, toe: f64) -> (f64, f64) {
        let mid = 0.5 * (heel + toe);
        let half = 0.5 * (toe - heel) * self.cop_fraction;
        (mid - half, mid + half)
    }
    /// True when `self` admits everything `other` admits (same foot).
    pub fn contains(&self, other: &ContactLimits) -> bool {
        self.mu >= other.mu
            && self.cop_fraction >= other.cop_fraction
            && self.fz_min <= other.fz_min
            && self.fz_max >= other.fz_max
    }
}

/// The rows `g_k . W >= h_k` of (6) for one foot, with contact weight
/// `s in [0, 1]` (1 = fully loaded; the normal-force bounds scale with `s`,
/// so at `s = 0` the only admissible wrench is zero):
///
/// 1. `f_z >= s f_z,min`
/// 2. `mu f_z - f_x >= 0`, 3. `mu f_z + f_x >= 0`
/// 4. `p_max f_z + tau >= 0` (p <= p_max), 5. `-p_min f_z - tau >= 0` (p >= p_min)
/// 6. `-f_z >= -s f_z,max`
pub fn foot_rows(
    lim: &ContactLimits,
    heel: f64,
    toe: f64,
    s: f64,
) -> ([[f64; 3]; CONTACT_ROWS], [f64; CONTACT_ROWS]) {
    foot_rows_capped(lim, heel, toe, s, lim.fz_max)
}

/// [`foot_rows`] with the normal-force bound `min(fz_cap, f_z,max)` [N]
/// before weight scaling (the controller caps a foot by the load it must
/// carry, so a ramp unloads it over most of the ramp time).
pub fn foot_rows_capped(
    lim: &ContactLimits,
    heel: f64,
    toe: f64,
    s: f64,
    fz_cap: f64,
) -> ([[f64; 3]; CONTACT_ROWS], [f64; CONTACT_ROWS]) {
    let (pmin, pmax) = lim.cop_bounds(heel, toe);
    let upper = fz_cap.min(lim.fz_max).max(lim.fz_min);
    let s = s.clamp(0.0, 1.0);
    (
        [
            [0.0, 1.0, 0.0],
            [-1.0, lim.mu, 0.0],
            [1.0, lim.mu, 0.0],
            [0.0, pmax, 1.0],
            [0.0, -pmin, -1.0],
            [0.0, -1.0, 0.0],
        ],
        [s * lim.fz_min, 0.0, 0.0, 0.0, 0.0, -s * upper],
    )
}

/// Largest violation of (6) by `w` [N or Nm] (0 when admissible).
pub fn violation(lim: &ContactLimits, heel: f64, toe: f64, s: f64, w: &[f64; 3]) -> f64 {
    let (g, h) = foot_rows(lim, heel, toe, s);
    (0..CONTACT_ROWS)
        .map(|k| h[k] - (g[k][0] * w[0] + g[k][1] * w[1] + g[k][2] * w[2]))
        .fold(0.0, f64::max)
}

/// Centre of pressure `p = -tau_y / f_z` [m], `None` when unloaded.
pub fn cop(w: &[f64; 3]) -> Option<f64> {
    (w[1] > 1e-9).then(|| -w[2] / w[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_match_the_cone_and_cop_definitions() {
        let lim = ContactLimits::control();
        let (heel, toe) = (-0.08, 0.17);
        let (pmin, pmax) = lim.cop_bounds(heel, toe);
        let fz = 300.0;
        // Inside: CoP at the midpoint, half the friction.
        let mid = 0.5 * (pmin + pmax);
        assert_eq!(
            violation(&lim, heel, toe, 1.0, &[0.3 * fz, fz, -mid * fz]),
            0.0
        );
        // CoP beyond the toe bound by 1 cm: violation 0.01 * fz.
        let v = violation(&lim, heel, toe, 1.0, &[0.0, fz, -(pmax + 0.01) * fz]);
        assert!((v - 0.01 * fz).abs() < 1e-9);
        let v = violation(&lim, heel, toe, 1.0, &[0.0, fz, -(pmin - 0.01) * fz]);
        assert!((v - 0.01 * fz).abs() < 1e-9);
        // Friction exceeded by 10 N.
        let v = violation(&lim, heel, toe, 1.0, &[lim.mu * fz + 10.0, fz, 0.0]);
        assert!((v - 10.0).abs() < 1e-9);
        // Pulling on the ground is never admissible; at s = 0 only zero is.
        assert!(violation(&lim, heel, toe, 1.0, &[0.0, -1.0, 0.0]) > 0.0);
        assert!(violation(&lim, heel, toe, 0.0, &[0.0, 1.0, 0.0]) > 0.0);
        assert_eq!(violation(&lim, heel, toe, 0.0, &[0.0, 0.0, 0.0]), 0.0);
        assert_eq!(cop(&[0.0, fz, -mid * fz]), Some(mid));
    }

    #[test]
    fn control_margins_contain_planning_margins() {
        let (c, p) = (ContactLimits::control(), ContactLimits::planning());
        assert!(c.contains(&p) && !p.contains(&c));
        c.validate().unwrap();
        p.validate().unwrap();
        let bad = ContactLimits {
            cop_fraction: 1.5,
            ..c
        };
        assert!(matches!(
            bad.validate(),
            Err(ControlError::BadSetting {
                field: "cop_fraction",
                ..
            })
        ));
    }
}
