//! The C⁴ smooth step used for every offset and speed ramp of the pattern
//! generator: `r(s) = s⁵ (126 - 420 s + 540 s² - 315 s³ + 70 s⁴)` rises from
//! 0 to 1 on `s ∈ [0, 1]` with derivatives 1..4 zero at both ends, so an
//! offset ramped by it keeps the primitive's trajectory C⁴ (the SEA motor
//! torque needs `y` up to its 4th derivative).

/// Monomial coefficients of `r`, lowest power first.
const C: [f64; 10] = [0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];

/// `d^k r / ds^k` at `s`, clamped to the ends outside `[0, 1]`.
pub fn smooth_step(s: f64, k: usize) -> f64 {
    if s <= 0.0 {
        return 0.0;
    }
    if s >= 1.0 {
        return if k == 0 { 1.0 } else { 0.0 };
    }
    poly_derivative(&C, s, k)
}

/// `d^k/ds^k` of the polynomial with monomial coefficients `c` (lowest first).
fn poly_derivative(c: &[f64], s: f64, k: usize) -> f64 {
    // Horner on the k-th derivative's coefficients.
    let mut acc = 0.0;
    for p in (k..c.len()).rev() {
        let mut f = c[p];
        for j in 0..k {
            f *= (p - j) as f64;
        }
        acc = acc * s + f;
    }
    acc
}

/// Monomial coefficients of the bump `1024 s⁵ (1 - s)⁵` (1 at s = 1/2).
const BUMP: [f64; 11] = [
    0.0, 0.0, 0.0, 0.0, 0.0, 1024.0, -5120.0, 10240.0, -10240.0, 5120.0, -1024.0,
];

/// `d^k b / ds^k` of the C⁴ bump `b(s) = 1024 s⁵ (1 - s)⁵`: 0 at both ends
/// with derivatives 1..4, 1 at `s = 1/2`, 0 outside `[0, 1]`.
pub fn bump(s: f64, k: usize) -> f64 {
    if s <= 0.0 || s >= 1.0 {
        return 0.0;
    }
    poly_derivative(&BUMP, s, k)
}

/// A value moving from `from` to `to` over `[t0, t0 + duration]` along the
/// smooth step; `derivs(t)` gives the value and its time derivatives 1..4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// Value before `t0`.
    pub from: f64,
    /// Value after `t0 + duration`.
    pub to: f64,
    /// Start time \[s\].
    pub t0: f64,
    /// Duration \[s\] (> 0).
    pub duration: f64,
}

impl Ramp {
    /// A constant value.
    pub fn constant(v: f64) -> Ramp {
        Ramp {
            from: v,
            to: v,
            t0: 0.0,
            duration: 1.0,
        }
    }

    /// Value and time derivatives 0..4 at `t`.
    pub fn derivs(&self, t: f64) -> [f64; 5] {
        let d = self.to - self.from;
        let s = (t - self.t0) / self.duration;
        let mut out = [0.0; 5];
        let mut scale = d;
        for (k, o) in out.iter_mut().enumerate() {
            *o = scale * smooth_step(s, k);
            scale /= self.duration;
        }
        out[0] += self.from;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_step_derivatives_match_finite_differences_and_vanish_at_the_ends() {
        assert_eq!(smooth_step(0.0, 0), 0.0);
        assert!((smooth_step(1.0 - 1e-12, 0) - 1.0).abs() < 1e-9);
        assert!((smooth_step(0.5, 0) - 0.5).abs() < 1e-12);
        for k in 1..5 {
            assert!(smooth_step(1e-9, k).abs() < 1e-4, "k {k} at 0");
            assert!(smooth_step(1.0 - 1e-9, k).abs() < 1e-4, "k {k} at 1");
            for &s in &[0.13, 0.5, 0.77] {
                let h = 1e-6;
                let fd = (smooth_step(s + h, k - 1) - smooth_step(s - h, k - 1)) / (2.0 * h);
                let an = smooth_step(s, k);
                assert!(
                    (fd - an).abs() < 1e-5 * (1.0 + an.abs()),
                    "k {k} s {s}: {fd} vs {an}"
                );
            }
        }
        let r = Ramp {
            from: 1.0,
            to: 3.0,
            t0: 0.5,
            duration: 0.25,
        };
        let h = 1e-6;
        let t = 0.6;
        assert!((bump(0.5, 0) - 1.0).abs() < 1e-12);
        for k in 1..5 {
            let fd = (bump(0.3 + h, k - 1) - bump(0.3 - h, k - 1)) / (2.0 * h);
            assert!(
                (fd - bump(0.3, k)).abs() < 1e-4 * (1.0 + fd.abs()),
                "bump k {k}"
            );
            assert!(bump(1e-9, k).abs() < 1e-3, "bump k {k} at 0");
        }
        let fd = (r.derivs(t + h)[0] - r.derivs(t - h)[0]) / (2.0 * h);
        assert!((fd - r.derivs(t)[1]).abs() < 1e-5);
        assert_eq!(r.derivs(0.0)[0], 1.0);
        assert_eq!(r.derivs(1.0)[0], 3.0);
    }
}
