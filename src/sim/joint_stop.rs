//! Mechanical hard stops at the URDF joint limits: a stiff one-sided
//! Hunt–Crossley spring-damper on each link angle `q_i`.
//!
//! With the excess `δ = lo - q` past the lower limit (or `q - hi` past the
//! upper one) and its rate `δ̇`, the stop pushes the joint back with
//!
//! ```text
//! τ_stop = max(0, k δ (1 + c δ̇))
//! ```
//!
//! zero at first touch (no impact spike), never pulling the joint into the
//! stop (clipped when it leaves fast), and dissipative in both directions:
//! the stored energy is `½ k δ²`, the power lost `k c δ δ̇²` while the
//! law is not clipped and `-k δ δ̇` while it is. The stiffness and damping
//! enter the integrator's step matrix (`K = k (1 + c δ̇)`, `D = k c δ`,
//! both ≥ 0), so the stop is stable at any step the contacts allow.
use crate::model::Vec6;

/// Default stop stiffness \[N m/rad\]: 180× the knee's SEA spring, so the
/// full motor torque (400 N m) held by a spring wound against the stop
/// presses it 4 mrad in.
pub const DEFAULT_STOP_STIFFNESS: f64 = 1e5;
/// Default Hunt–Crossley damping \[s/rad\]: a joint meeting its stop at
/// 1 rad/s keeps roughly a third of its speed (a rubber bumper).
pub const DEFAULT_STOP_DAMPING: f64 = 1.0;

/// The joint stops of one robot: limits and the contact law.
#[derive(Debug, Clone, PartialEq)]
pub struct JointStops {
    /// Lower limits \[rad\], in the order of the joints.
    pub lower: Vec6,
    /// Upper limits \[rad\].
    pub upper: Vec6,
    /// Stiffness `k` \[N m/rad\].
    pub stiffness: f64,
    /// Hunt–Crossley damping `c` \[s/rad\].
    pub damping: f64,
}

/// The stop's action on one joint at one state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StopTorque {
    /// Generalised torque on the joint \[N m\] (positive raises `q`).
    pub torque: f64,
    /// `-∂τ/∂q` \[N m/rad\], ≥ 0.
    pub stiffness: f64,
    /// `-∂τ/∂q̇` \[N m s/rad\], ≥ 0.
    pub damping: f64,
}

impl JointStops {
    /// Stops at `(lower, upper)` with the default law.
    pub fn at_limits(lower: Vec6, upper: Vec6) -> JointStops {
        JointStops {
            lower,
            upper,
            stiffness: DEFAULT_STOP_STIFFNESS,
            damping: DEFAULT_STOP_DAMPING,
        }
    }

    /// Signed excess past the nearer limit and its rate, as `(δ, δ̇, s)`
    /// with `s` the direction the stop pushes (`+1` at the lower limit);
    /// `None` inside the range.
    #[inline]
    fn excess(&self, i: usize, q: f64, qd: f64) -> Option<(f64, f64, f64)> {
        if q < self.lower[i] {
            Some((self.lower[i] - q, -qd, 1.0))
        } else if q > self.upper[i] {
            Some((q - self.upper[i], qd, -1.0))
        } else {
            None
        }
    }

    /// Torque and its linearisation on joint `i` at angle `q`, rate `qd`.
    #[inline]
    pub fn torque(&self, i: usize, q: f64, qd: f64) -> StopTorque {
        let Some((d, dd, s)) = self.excess(i, q, qd) else {
            return StopTorque::default();
        };
        let damp = 1.0 + self.damping * dd;
        if damp <= 0.0 {
            return StopTorque::default();
        }
        StopTorque {
            torque: s * self.stiffness * d * damp,
            stiffness: self.stiffness * damp,
            damping: self.stiffness * self.damping * d,
        }
    }

    /// Energy stored in the stops \[J\].
    pub fn energy(&self, q: &[f64]) -> f64 {
        (0..6)
            .filter_map(|i| self.excess(i, q[i], 0.0))
            .map(|(d, _, _)| 0.5 * self.stiffness * d * d)
            .sum()
    }

    /// Power the stops dissipate \[W\] (≥ 0).
    pub fn dissipation(&self, q: &[f64], qd: &[f64]) -> f64 {
        (0..6)
            .filter_map(|i| self.excess(i, q[i], qd[i]))
            .map(|(d, dd, _)| {
                let damp = 1.0 + self.damping * dd;
                if damp <= 0.0 {
                    -self.stiffness * d * dd
                } else {
                    self.stiffness * self.damping * d * dd * dd
                }
            })
            .sum()
    }
}

/// Largest excess of the joint angles `q` past `[lower, upper]` \[rad\]
/// (0 inside every range).
pub fn largest_excess(lower: &Vec6, upper: &Vec6, q: &[f64]) -> f64 {
    (0..6)
        .map(|i| (lower[i] - q[i]).max(q[i] - upper[i]))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stops() -> JointStops {
        JointStops::at_limits(Vec6::repeat(-0.5), Vec6::repeat(1.0))
    }

    #[test]
    fn inside_the_range_the_stop_does_nothing() {
        let s = stops();
        assert_eq!(s.torque(0, 0.3, 5.0), StopTorque::default());
        assert_eq!(s.energy(&[0.0; 6]), 0.0);
        let q = [0.0, 1.0, -0.5, 0.2, 0.0, 0.0];
        assert_eq!(largest_excess(&s.lower, &s.upper, &q), 0.0);
        let q = [0.0, 1.0, -0.7, 0.2, 1.1, 0.0];
        assert!((largest_excess(&s.lower, &s.upper, &q) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_stop_pushes_back_and_its_slopes_match_finite_differences() {
        let s = stops();
        for (q, qd) in [(-0.51, -0.3), (-0.52, 0.2), (1.01, 0.4), (1.02, -0.3)] {
            let t = s.torque(0, q, qd);
            // Pushes back into the range.
            assert!(t.torque * (0.25 - q) > 0.0, "q = {q}");
            let e = 1e-7;
            let fd_q = -(s.torque(0, q + e, qd).torque - s.torque(0, q - e, qd).torque) / (2.0 * e);
            let fd_v = -(s.torque(0, q, qd + e).torque - s.torque(0, q, qd - e).torque) / (2.0 * e);
            assert!(
                (fd_q - t.stiffness).abs() < 1e-5 * t.stiffness,
                "{fd_q} {t:?}"
            );
            assert!(
                (fd_v - t.damping).abs() < 1e-5 * t.damping.max(1.0),
                "{fd_v} {t:?}"
            );
        }
    }

    #[test]
    fn the_stop_never_pulls_and_always_dissipates() {
        let s = stops();
        // Leaving the lower stop fast (q rising at 2 rad/s, c = 1 s/rad).
        assert_eq!(s.torque(0, -0.51, 2.0).torque, 0.0);
        let mut q = [0.0; 6];
        let mut qd = [0.0; 6];
        for (x, v) in [
            (-0.51, -1.0),
            (-0.51, 0.5),
            (-0.51, 2.0),
            (1.01, 3.0),
            (1.01, -0.5),
        ] {
            q[0] = x;
            qd[0] = v;
            assert!(s.dissipation(&q, &qd) > 0.0, "q {x} qd {v}");
        }
        q[0] = -0.51;
        assert!((s.energy(&q) - 0.5 * 1e5 * 1e-4).abs() < 1e-9);
    }
}
