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
//!
//! Ground *below* the primitive's (a step down) is not met by `t_ssp`: with
//! a reach speed the sole then goes on down, the trunk with it, until the
//! foot lands ([`SwingLift::land`]). Held at the planned touchdown instead,
//! a foot stepping off the tipped see-saw hung 7-9 cm above the ground
//! through the whole double support and took no load.
use super::pattern::integral_smooth_step;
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
    /// Speed of the reach below the primitive's touchdown \[m/s\] (0:
    /// none): from `t_ssp` until the landing the sole and the trunk go down
    /// at it, reached over `REACH_RISE_S` along the smooth step.
    pub reach_speed: f64,
    /// Trunk height offset held from `landed` on \[m\] (the reach's depth
    /// at the landing; 0 for a landing before `t_ssp`).
    pub trunk_hold: f64,
}

/// Time over which the reach below the planned touchdown gets up to speed
/// \[s\] (the smooth step's integral: C⁴ from rest).
const REACH_RISE_S: f64 = 0.05;

impl SwingLift {
    /// No lift.
    pub const NONE: SwingLift = SwingLift {
        height: 0.0,
        rise: 0.5,
        fall: 0.0,
        landed: f64::INFINITY,
        hold: 0.0,
        reach_speed: 0.0,
        trunk_hold: 0.0,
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
        if t >= t_ssp {
            return self.reach(t - t_ssp);
        }
        if self.height == 0.0 {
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

    /// The reach `tau` after `t_ssp`: the offset (≤ 0) and its time
    /// derivatives 1..4 of a descent whose speed rises to `reach_speed`
    /// along the smooth step over `REACH_RISE_S`.
    fn reach(&self, tau: f64) -> [f64; N_END] {
        let mut d = [0.0; N_END];
        if self.reach_speed <= 0.0 || tau <= 0.0 {
            return d;
        }
        let (v, r) = (self.reach_speed, REACH_RISE_S);
        let s = tau / r;
        d[0] = -v * r * integral_smooth_step(s);
        let mut scale = -v;
        for (k, o) in d.iter_mut().enumerate().skip(1) {
            *o = scale * smooth_step(s, k - 1);
            scale /= r;
        }
        d
    }

    /// The trunk height offset and its derivatives 1..4 at primitive time
    /// `t`: the reach below the planned touchdown until the landing, then
    /// its depth held (the trunk comes down with the reaching sole, whose
    /// leg is nearly straight at touchdown and has no reach of its own).
    pub fn trunk_derivs(&self, t: f64, t_ssp: f64) -> [f64; N_END] {
        if t >= self.landed {
            let mut d = [0.0; N_END];
            d[0] = self.trunk_hold;
            return d;
        }
        self.reach(t - t_ssp)
    }

    /// How far the sole has reached below the planned touchdown at
    /// primitive time `t` \[m\] (≥ 0).
    pub fn reach_depth(&self, t: f64, t_ssp: f64) -> f64 {
        -self.trunk_derivs(t, t_ssp)[0]
    }

    /// A touchdown at primitive time `t` with the sole `dz` above where the
    /// reference has it \[m\]: from now on the lift holds the sole there
    /// (its value then, corrected by `dz`; never below 0 unless the sole
    /// reached below the planned touchdown), and the trunk at the reach's
    /// depth.
    pub fn land(&mut self, t: f64, t_ssp: f64, dz: f64) {
        if self.landed.is_finite() {
            return;
        }
        let depth = self.reach_depth(t, t_ssp);
        self.hold = self.derivs(t, t_ssp)[0] + dz;
        if depth == 0.0 {
            self.hold = self.hold.max(0.0);
        }
        self.trunk_hold = -depth;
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
        for i in 0..60 {
            derivatives_match_differences(&l, t_ssp * (i as f64 + 0.37) / 60.0, t_ssp);
        }
    }

    /// Each derivative 1..4 of the lift at `t` against the central
    /// difference of the one below.
    fn derivatives_match_differences(l: &SwingLift, t: f64, t_ssp: f64) {
        let e = 1e-7;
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

    #[test]
    fn the_reach_below_the_touchdown_is_smooth_takes_the_trunk_and_holds_at_the_landing() {
        let t_ssp = 0.6;
        let mut l = SwingLift {
            reach_speed: 0.4,
            ..SwingLift::new(0.07, 0.5, 0.0)
        };
        // Nothing before t_ssp on the trunk; sole and trunk together after.
        assert_eq!(l.trunk_derivs(0.5, t_ssp), [0.0; N_END]);
        assert_eq!(l.derivs(t_ssp, t_ssp), [0.0; N_END]);
        for i in 0..40 {
            let t = t_ssp + 0.2 * (i as f64 + 0.37) / 40.0;
            assert_eq!(l.derivs(t, t_ssp), l.trunk_derivs(t, t_ssp));
            derivatives_match_differences(&l, t, t_ssp);
        }
        // Up to speed after the rise: 0.4 m/s down, 10 mm in the rise.
        let d = l.derivs(t_ssp + 0.15, t_ssp);
        assert!((d[1] + 0.4).abs() < 1e-12 && (d[0] + 0.4 * (0.15 - 0.025)).abs() < 1e-12);
        // Landing 2 mm above the reference: the sole is held there (below
        // the planned touchdown), the trunk at the depth reached.
        let t = t_ssp + 0.1;
        let depth = l.reach_depth(t, t_ssp);
        l.land(t, t_ssp, 0.002);
        for tt in [t, t + 0.05, 0.8] {
            assert!((l.derivs(tt, t_ssp)[0] - (0.002 - depth)).abs() < 1e-15);
            assert!((l.trunk_derivs(tt, t_ssp)[0] + depth).abs() < 1e-15);
        }
        assert!(depth > 0.02 && depth < 0.04, "{depth}");
    }
}
