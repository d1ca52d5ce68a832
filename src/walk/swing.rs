//! Extra swing-sole height for ground nobody modelled.
//!
//! The primitive's swing sole descends along its own height profile onto
//! the ground it was optimised for, so a toe (0.17 m ahead of the sole
//! frame) meeting higher ground is stopped short of the target: a stub.
//! The *clearance* shape lifts the sole by `height` over the first `rise`
//! of the single support (`rise`), holds it while the foot travels, and descends
//! over the last `fall` of it, steeply, when the foot is nearly over its
//! target: whatever is under the foot then is met from above. Ground met
//! on the way down is a touchdown ([`SwingLift::land`]): from there the
//! lift holds the sole where it landed instead of pressing it on down to
//! the primitive's ground.
use super::ramp::{bump, smooth_step};
use crate::gait::N_END;

/// Extra swing-sole height over the single support (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingLift {
    /// Height \[m\] (0: none).
    pub height: f64,
    /// Rise as a fraction of the single support (clearance shape).
    pub rise: f64,
    /// Descent as a fraction of the single support; 0 selects the C⁴ bump
    /// (peak `height` at mid-swing, the shape before the clearance).
    pub fall: f64,
    /// Primitive time of a touchdown on ground above the primitive's
    /// \[s\] (`INFINITY`: none).
    pub landed: f64,
    /// Lift held from `landed` on, through the double support \[m\].
    pub hold: f64,
}

impl SwingLift {
    /// No lift.
    pub const NONE: SwingLift = SwingLift {
        height: 0.0,
        rise: 0.5,
        fall: 0.0,
        landed: f64::INFINITY,
        hold: 0.0,
    };

    /// A lift of `height`, up over the first `rise` of the SSP and down
    /// over its last `fall` (`fall` 0: the bump).
    pub fn new(height: f64, rise: f64, fall: f64) -> SwingLift {
        SwingLift {
            height,
            rise,
            fall,
            ..SwingLift::NONE
        }
    }

    /// The lift and its time derivatives 1..4 at primitive time `t` of a
    /// single support lasting `t_ssp`.
    pub fn derivs(&self, t: f64, t_ssp: f64) -> [f64; N_END] {
        let mut d = [0.0; N_END];
        if t >= self.landed {
            d[0] = self.hold;
            return d;
        }
        if self.height == 0.0 || t >= t_ssp {
            return d;
        }
        let s = t / t_ssp;
        if self.fall <= 0.0 {
            let mut scale = self.height;
            for (k, v) in d.iter_mut().enumerate() {
                *v = scale * bump(s, k);
                scale /= t_ssp;
            }
            return d;
        }
        let r = self.rise.clamp(0.05, 0.95);
        let f = self.fall.min(1.0 - r);
        let (mut up, mut down) = (self.height, self.height);
        for (k, v) in d.iter_mut().enumerate() {
            *v = up * smooth_step(s / r, k) - down * smooth_step((s - (1.0 - f)) / f, k);
            up /= r * t_ssp;
            down /= f * t_ssp;
        }
        d
    }

    /// A touchdown at primitive time `t` with the sole `dz` above where the
    /// reference has it \[m\]: from now on the lift holds the sole there
    /// (its value then, corrected by `dz`, never below 0).
    pub fn land(&mut self, t: f64, t_ssp: f64, dz: f64) {
        if self.landed.is_finite() {
            return;
        }
        self.hold = (self.derivs(t, t_ssp)[0] + dz).max(0.0);
        self.landed = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearance_holds_the_height_and_its_derivatives_match_finite_differences() {
        let (t_ssp, h) = (0.6, 0.07);
        let l = SwingLift::new(h, 0.3, 0.25);
        assert_eq!(l.derivs(0.0, t_ssp), [0.0; N_END]);
        assert!(l.derivs(t_ssp, t_ssp).iter().all(|v| *v == 0.0));
        assert!((l.derivs(0.5 * t_ssp, t_ssp)[0] - h).abs() < 1e-15);
        // Central differences, off the rise's and the fall's ends (where the
        // next derivative has a kink and the difference an O(e) error).
        let e = 1e-7;
        for i in 0..60 {
            let t = t_ssp * (i as f64 + 0.37) / 60.0;
            let (a, b) = (l.derivs(t - e, t_ssp), l.derivs(t + e, t_ssp));
            let c = l.derivs(t, t_ssp);
            for k in 0..N_END - 1 {
                let fd = (b[k] - a[k]) / (2.0 * e);
                let tol = 1e-4 * (1.0 + c[k + 1].abs());
                assert!(
                    (fd - c[k + 1]).abs() < tol,
                    "t {t} k {k}: {fd} vs {}",
                    c[k + 1]
                );
            }
        }
    }

    #[test]
    fn a_landing_holds_the_sole_where_it_landed() {
        let t_ssp = 0.6;
        let mut l = SwingLift::new(0.07, 0.3, 0.25);
        let t = 0.52;
        let before = l.derivs(t, t_ssp)[0];
        assert!(before > 0.0 && before < 0.07);
        l.land(t, t_ssp, 0.004);
        for tt in [t, 0.58, 0.7] {
            let d = l.derivs(tt, t_ssp);
            assert!((d[0] - before - 0.004).abs() < 1e-15);
            assert!(d[1..].iter().all(|v| *v == 0.0));
        }
    }
}
