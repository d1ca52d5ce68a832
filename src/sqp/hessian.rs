//! The QP Hessian: the model (exact, Gauss-Newton or damped BFGS) and its
//! convexification. Clarabel needs a positive semidefinite `P`; an exact
//! Lagrangian Hessian often is indefinite even where the reduced Hessian on
//! the active constraints is positive definite. We therefore try, in order:
//!
//! 1. `P = H` (Newton step unchanged);
//! 2. `P = H + rho (sum_a J_a^T J_a + sum_b e_b e_b^T)` over the constraints
//!    and bounds predicted active by the last QP, with the QP objective
//!    also shifted by `-rho J_a^T t_a` so that the added term is
//!    `rho/2 |J_a d - t_a|^2`, which vanishes on the predicted active face:
//!    when the prediction is right the QP solution and its multipliers are
//!    exactly those of the indefinite QP (Debreu's lemma makes `P` positive
//!    definite for large enough `rho`);
//! 3. `P = H + delta I`, with Ipopt's rule for `delta` (start from a third
//!    of the last shift, grow by 8, first by 100).
//!
//! Positive definiteness is checked by a dense Cholesky factorisation in a
//! preallocated buffer.
use super::dense;

/// Buffers and state of the Hessian model, sized once for n variables.
#[derive(Debug, Clone)]
pub struct HessianWork {
    n: usize,
    /// Model Hessian of this iteration (column-major n x n): exact,
    /// `J_r^T J_r`, or a copy of the BFGS matrix.
    pub h: Vec<f64>,
    /// Damped BFGS matrix, updated on every accepted step in every mode:
    /// the model in `Bfgs` mode, the fallback in `Exact` mode.
    pub b: Vec<f64>,
    /// Convexified QP Hessian (column-major n x n).
    pub p: Vec<f64>,
    chol: Vec<f64>,
    bs: Vec<f64>,
    r: Vec<f64>,
    nz: Vec<usize>,
    /// Weight of the active-set augmentation used in the last
    /// [`HessianWork::convexify`] (0 when none).
    pub rho: f64,
    /// Diagonal shift used in the last convexification (0 when none).
    pub delta: f64,
    delta_last: f64,
    bfgs_scaled: bool,
    /// Extra diagonal shift imposed after a failed line search (a
    /// trust-region-like shortening of the next step); 0 normally.
    pub extra: f64,
}

impl HessianWork {
    /// Buffers for n variables; the BFGS matrix starts as the identity.
    pub fn new(n: usize) -> Self {
        let mut w = HessianWork {
            n,
            h: vec![0.0; n * n],
            b: vec![0.0; n * n],
            p: vec![0.0; n * n],
            chol: vec![0.0; n * n],
            bs: vec![0.0; n],
            r: vec![0.0; n],
            nz: vec![0; n],
            rho: 0.0,
            delta: 0.0,
            delta_last: 0.0,
            bfgs_scaled: false,
            extra: 0.0,
        };
        w.bfgs_reset();
        w
    }

    /// Reset the BFGS matrix to the identity.
    pub fn bfgs_reset(&mut self) {
        let n = self.n;
        self.b.fill(0.0);
        for i in 0..n {
            self.b[i + i * n] = 1.0;
        }
        self.bfgs_scaled = false;
    }

    /// Powell-damped BFGS update of `b` with step `s` and Lagrangian
    /// gradient change `y`. Damping replaces `y` by
    /// `r = theta y + (1 - theta) B s` so that `s^T r >= 0.2 s^T B s`, which
    /// keeps `B` positive definite. Returns false (no update) when `s` is
    /// negligible.
    pub fn bfgs_update(&mut self, s: &[f64], y: &[f64]) -> bool {
        let n = self.n;
        let ss = dense::dot(s, s);
        if !(ss > 1e-30) || !ss.is_finite() {
            return false;
        }
        let sy = dense::dot(s, y);
        if !self.bfgs_scaled && sy > 1e-12 * ss.sqrt() * dense::dot(y, y).sqrt() {
            // Nocedal-Wright (6.20): scale the initial matrix to y's curvature.
            let gamma = dense::dot(y, y) / sy;
            for i in 0..n {
                self.b[i + i * n] = gamma;
            }
        }
        self.bfgs_scaled = true;
        dense::symv(&self.b, n, s, &mut self.bs);
        let sbs = dense::dot(s, &self.bs);
        if !(sbs > 0.0) || !sbs.is_finite() {
            return false;
        }
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr = dense::dot(s, &self.r);
        if !(sr > 0.0) || !sr.is_finite() {
            return false;
        }
        for j in 0..n {
            for i in 0..n {
                self.b[i + j * n] += self.r[i] * self.r[j] / sr - self.bs[i] * self.bs[j] / sbs;
            }
        }
        dense::symmetrize(&mut self.b, n);
        true
    }

    /// `h = J_r^T J_r` from the column-major nr x n residual Jacobian.
    pub fn gauss_newton(&mut self, jr: &[f64], nr: usize) {
        let n = self.n;
        for j in 0..n {
            for i in 0..=j {
                let v = dense::dot(&jr[i * nr..(i + 1) * nr], &jr[j * nr..(j + 1) * nr]);
                self.h[i + j * n] = v;
                self.h[j + i * n] = v;
            }
        }
    }

    fn try_factor(&mut self) -> bool {
        self.chol.copy_from_slice(&self.p);
        dense::cholesky(&mut self.chol, self.n)
    }

    fn fill_p(&mut self, rho: f64, delta: f64, jac: &[f64], m: usize, wg: &[f64], wx: &[f64]) {
        let n = self.n;
        self.p.copy_from_slice(&self.h);
        if rho > 0.0 {
            for (i, &w) in wg.iter().enumerate() {
                if w == 0.0 {
                    continue;
                }
                // Only the row's nonzeros: cost nnz_i^2, not n^2.
                let mut k = 0;
                for b in 0..n {
                    if jac[i + b * m] != 0.0 {
                        self.nz[k] = b;
                        k += 1;
                    }
                }
                for &b in &self.nz[..k] {
                    let jb = rho * w * jac[i + b * m];
                    for &a in &self.nz[..k] {
                        self.p[a + b * n] += jac[i + a * m] * jb;
                    }
                }
            }
            for (j, &w) in wx.iter().enumerate() {
                self.p[j + j * n] += rho * w;
            }
        }
        let scale = self.extra
            * (1.0
                + self
                    .h
                    .iter()
                    .step_by(n + 1)
                    .fold(0.0f64, |a, v| a.max(v.abs())));
        for i in 0..n {
            self.p[i + i * n] += delta + scale;
        }
    }

    /// Fill `p` from `h` as described in the module doc. `wg` (length m)
    /// and `wx` (length n) are 1 for constraints/bounds predicted active
    /// (always 1 for equalities) and 0 otherwise. Sets `rho` and `delta`;
    /// returns false if no shift up to 1e20 gives a positive definite `p`.
    /// With `allow_shift` false it stops before step 3 (the caller then
    /// falls back to the BFGS matrix rather than a shifted exact Hessian).
    pub fn convexify(
        &mut self,
        jac: &[f64],
        m: usize,
        wg: &[f64],
        wx: &[f64],
        allow_shift: bool,
    ) -> bool {
        let n = self.n;
        self.rho = 0.0;
        self.delta = 0.0;
        self.fill_p(0.0, 0.0, jac, m, wg, wx);
        if self.try_factor() {
            return true;
        }
        let mut scale = 1.0f64;
        for i in 0..n {
            scale = scale.max(self.h[i + i * n].abs());
        }
        let mut jn = 0.0f64;
        for (i, &w) in wg.iter().enumerate() {
            if w != 0.0 {
                let mut s = 0.0;
                for b in 0..n {
                    s += jac[i + b * m] * jac[i + b * m];
                }
                jn = jn.max(s);
            }
        }
        if wx.iter().any(|&w| w != 0.0) {
            jn = jn.max(1.0);
        }
        let mut rho = 0.0;
        if jn > 0.0 {
            for k in [1.0, 1e2, 1e4] {
                rho = k * scale / jn;
                self.fill_p(rho, 0.0, jac, m, wg, wx);
                if self.try_factor() {
                    self.rho = rho;
                    return true;
                }
            }
        }
        if !allow_shift {
            return false;
        }
        let mut delta = if self.delta_last > 0.0 {
            (self.delta_last / 3.0).max(1e-20)
        } else {
            1e-4
        };
        let grow = if self.delta_last > 0.0 { 8.0 } else { 100.0 };
        while delta <= 1e20 {
            self.fill_p(rho, delta, jac, m, wg, wx);
            if self.try_factor() {
                self.rho = rho;
                self.delta = delta;
                self.delta_last = delta;
                return true;
            }
            delta *= grow;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::Rng;

    #[test]
    fn damped_bfgs_stays_positive_definite_under_negative_curvature() {
        let n = 5;
        let mut w = HessianWork::new(n);
        let mut rng = Rng::new(3);
        let (mut s, mut y) = (vec![0.0; n], vec![0.0; n]);
        let mut negative = 0;
        for _ in 0..40 {
            for i in 0..n {
                s[i] = rng.normal();
                y[i] = rng.normal();
            }
            if dense::dot(&s, &y) < 0.0 {
                negative += 1;
            }
            w.bfgs_update(&s, &y);
            let mut c = w.b.clone();
            assert!(dense::cholesky(&mut c, n), "BFGS matrix lost definiteness");
        }
        assert!(negative > 10, "test must exercise s^T y < 0");
    }

    #[test]
    fn convexify_keeps_a_definite_hessian_and_fixes_an_indefinite_one() {
        let mut w = HessianWork::new(2);
        w.h.copy_from_slice(&[2.0, 0.0, 0.0, 1.0]);
        assert!(w.convexify(&[], 0, &[], &[0.0, 0.0], true));
        assert_eq!((w.rho, w.delta), (0.0, 0.0));
        // Indefinite H = diag(1, -1) with the equality x1 = c active:
        // the augmentation on J = [0, 1] suffices, no shift needed.
        w.h.copy_from_slice(&[1.0, 0.0, 0.0, -1.0]);
        assert!(w.convexify(&[0.0, 1.0], 1, &[1.0], &[0.0, 0.0], true));
        assert!(w.rho > 0.0 && w.delta == 0.0);
        // Nothing active: only a shift helps.
        assert!(!w.convexify(&[0.0, 1.0], 1, &[0.0], &[0.0, 0.0], false));
        assert!(w.convexify(&[0.0, 1.0], 1, &[0.0], &[0.0, 0.0], true));
        assert!(w.delta > 1.0);
    }
}
