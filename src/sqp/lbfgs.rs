//! Limited-memory damped BFGS: the last `mem` secant pairs instead of a
//! dense n x n matrix, for problems without an exact or Gauss-Newton
//! Hessian beyond the dense path.
//!
//! `B` is the BFGS recursion from `sigma I` over the stored pairs
//! `(s_i, r_i)`, where `r_i` is Powell's damped gradient change (so
//! `s_i^T r_i >= 0.2 s_i^T B_i s_i > 0` and `B` stays positive definite).
//! Unrolled, `B = sigma I + sum_i (a_i a_i^T - b_i b_i^T)` with
//! `a_i = r_i / sqrt(s_i^T r_i)` and `b_i = B_i s_i / sqrt(s_i^T B_i s_i)`
//! (Byrd, Nocedal and Schnabel's unrolled form of the compact
//! representation). For the QP, the low-rank part is rewritten as
//! `Z Lambda Z^T` with orthonormal `Z` (a thin QR of `[a b]` and the
//! eigenvalues of the small core `R diag(+1, -1) R^T`): at most `mem`
//! eigenvalues are positive and at most `mem` negative (inertia of a
//! congruence), and every negative one exceeds `-sigma` because `B` is
//! positive definite. The sparse QP lifts each direction as one extra KKT
//! row and column (`lift_cols`), positive ones in the rows' (negative)
//! pivot group and negative ones in the variables' (positive) group, so
//! its KKT matrix stays quasi-definite.
//!
//! `sigma` is set once, from the first pair (`y^T y / s^T y`, Nocedal and
//! Wright (6.20)), as the dense BFGS matrix does: while at most `mem`
//! pairs are stored the two are the same matrix (tested to 1e-10).
//!
//! ## Memory allocation
//! Everything is sized in [`Lbfgs::new`] (O(n mem) plus O(mem^2));
//! updates and factorisations allocate nothing.
use super::dense;
use super::hessian::{initial_bfgs_scale, powell_theta};

/// Columns whose remaining norm after orthogonalisation falls below this
/// fraction of their original norm are dependent and dropped.
const DEPENDENT: f64 = 1e-10;
/// Eigenvalues below this relative to the largest are zero.
const ZERO_EIG: f64 = 1e-14;
/// Cyclic Jacobi sweeps at most (the core has at most 2 mem rows).
const JACOBI_SWEEPS: usize = 60;

/// The limited-memory BFGS state.
#[derive(Debug, Clone)]
pub struct Lbfgs {
    n: usize,
    mem: usize,
    sigma: f64,
    scaled: bool,
    /// Stored pairs, oldest first: `s` and damped `r` (n each).
    s: Vec<f64>,
    r: Vec<f64>,
    count: usize,
    /// Unrolled factors `a_i`, `b_i` (n each) and whether pair i is used.
    a: Vec<f64>,
    b: Vec<f64>,
    used: Vec<bool>,
    bs: Vec<f64>,
    /// Orthonormal basis (n x 2 mem), the core (2 mem x 2 mem), its
    /// eigenvectors and eigenvalues.
    q: Vec<f64>,
    rr: Vec<f64>,
    core: Vec<f64>,
    evec: Vec<f64>,
    eval: Vec<f64>,
    /// Lifted columns `z_i sqrt|lambda_i|` (n x 2 mem): the first `mem`
    /// for positive eigenvalues, the last `mem` for negative ones (zero
    /// columns where unused), and their signs.
    lift: Vec<f64>,
    sign: Vec<f64>,
}

impl Lbfgs {
    /// State for n variables keeping `mem >= 1` pairs; `B = I`.
    pub fn new(n: usize, mem: usize) -> Self {
        let k = 2 * mem;
        let mut sign = vec![1.0; k];
        sign[mem..].fill(-1.0);
        Lbfgs {
            n,
            mem,
            sigma: 1.0,
            scaled: false,
            s: vec![0.0; n * mem],
            r: vec![0.0; n * mem],
            count: 0,
            a: vec![0.0; n * mem],
            b: vec![0.0; n * mem],
            used: vec![false; mem],
            bs: vec![0.0; n],
            q: vec![0.0; n * k],
            rr: vec![0.0; k * k],
            core: vec![0.0; k * k],
            evec: vec![0.0; k * k],
            eval: vec![0.0; k],
            lift: vec![0.0; n * k],
            sign,
        }
    }

    /// Back to `B = I` with no pairs.
    pub fn reset(&mut self) {
        self.sigma = 1.0;
        self.scaled = false;
        self.count = 0;
        self.used.fill(false);
        self.lift.fill(0.0);
    }

    /// Pairs kept at most.
    pub fn memory(&self) -> usize {
        self.mem
    }

    /// Pairs stored.
    #[cfg(test)]
    pub fn pairs(&self) -> usize {
        self.count
    }

    /// The lifted columns as of the last [`Lbfgs::lift_cols`].
    pub fn lifted(&self) -> &[f64] {
        &self.lift
    }

    /// The multiple of the identity `B` starts from.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// `out = B v`.
    pub fn mul(&self, v: &[f64], out: &mut [f64]) {
        let n = self.n;
        for j in 0..n {
            out[j] = self.sigma * v[j];
        }
        for i in (0..self.count).filter(|&i| self.used[i]) {
            let (a, b) = (&self.a[i * n..(i + 1) * n], &self.b[i * n..(i + 1) * n]);
            let (ta, tb) = (dense::dot(a, v), dense::dot(b, v));
            for j in 0..n {
                out[j] += ta * a[j] - tb * b[j];
            }
        }
    }

    /// `v^T B v`.
    pub fn quad(&self, v: &[f64]) -> f64 {
        let n = self.n;
        let mut q = self.sigma * dense::dot(v, v);
        for i in (0..self.count).filter(|&i| self.used[i]) {
            q += dense::dot(&self.a[i * n..(i + 1) * n], v).powi(2)
                - dense::dot(&self.b[i * n..(i + 1) * n], v).powi(2);
        }
        q
    }

    /// Powell-damped update with step `s` and gradient change `y`, the
    /// same rule as the dense BFGS matrix (`r = theta y + (1 - theta) B s`
    /// with `s^T r >= 0.2 s^T B s`); the oldest pair goes when `mem` are
    /// stored. Returns false (no update) for a negligible `s`.
    pub fn update(&mut self, s: &[f64], y: &[f64]) -> bool {
        let ss = dense::dot(s, s);
        if !(ss > 1e-30) || !ss.is_finite() {
            return false;
        }
        let sy = dense::dot(s, y);
        if !self.scaled {
            if let Some(gamma) = initial_bfgs_scale(ss, sy, y) {
                self.sigma = gamma;
            }
        }
        self.scaled = true;
        let mut bs = std::mem::take(&mut self.bs);
        self.mul(s, &mut bs);
        let sbs = dense::dot(s, &bs);
        let ok = sbs > 0.0 && sbs.is_finite() && self.push(s, y, &bs, sy, sbs);
        self.bs = bs;
        if ok {
            self.unroll();
        }
        ok
    }

    /// Store the damped pair (dropping the oldest when full); false if
    /// `s^T r` is not positive (only from rounding).
    fn push(&mut self, s: &[f64], y: &[f64], bs: &[f64], sy: f64, sbs: f64) -> bool {
        let n = self.n;
        let theta = powell_theta(sy, sbs);
        let sr = theta * sy + (1.0 - theta) * sbs;
        if !(sr > 0.0) || !sr.is_finite() {
            return false;
        }
        let slot = if self.count == self.mem {
            // Oldest out: shift the pairs down by one.
            self.s.copy_within(n.., 0);
            self.r.copy_within(n.., 0);
            self.mem - 1
        } else {
            self.count += 1;
            self.count - 1
        };
        self.s[slot * n..(slot + 1) * n].copy_from_slice(s);
        let pr = &mut self.r[slot * n..(slot + 1) * n];
        for j in 0..n {
            pr[j] = theta * y[j] + (1.0 - theta) * bs[j];
        }
        true
    }

    /// The unrolled factors `a_i`, `b_i` of the stored pairs, oldest first.
    fn unroll(&mut self) {
        let n = self.n;
        for i in 0..self.count {
            // B_i s_i from sigma and the factors of pairs j < i.
            let s = &self.s[i * n..(i + 1) * n];
            for j in 0..n {
                self.bs[j] = self.sigma * s[j];
            }
            for k in (0..i).filter(|&k| self.used[k]) {
                let (a, b) = (&self.a[k * n..(k + 1) * n], &self.b[k * n..(k + 1) * n]);
                let (ta, tb) = (dense::dot(a, s), dense::dot(b, s));
                for j in 0..n {
                    self.bs[j] += ta * a[j] - tb * b[j];
                }
            }
            let sbs = dense::dot(s, &self.bs);
            let sr = dense::dot(s, &self.r[i * n..(i + 1) * n]);
            self.used[i] = sbs > 0.0 && sr > 0.0 && sbs.is_finite() && sr.is_finite();
            if !self.used[i] {
                continue;
            }
            let (fa, fb) = (1.0 / sr.sqrt(), 1.0 / sbs.sqrt());
            for j in 0..n {
                self.a[i * n + j] = fa * self.r[i * n + j];
                self.b[i * n + j] = fb * self.bs[j];
            }
        }
        for u in &mut self.used[self.count..] {
            *u = false;
        }
    }

    /// `B` as a dense column-major n x n matrix (the dense path, tests).
    pub fn dense(&self, out: &mut [f64]) {
        let n = self.n;
        out[..n * n].fill(0.0);
        for j in 0..n {
            out[j + j * n] = self.sigma;
        }
        for i in (0..self.count).filter(|&i| self.used[i]) {
            let (a, b) = (&self.a[i * n..(i + 1) * n], &self.b[i * n..(i + 1) * n]);
            for c in 0..n {
                for r in 0..n {
                    out[r + c * n] += a[r] * a[c] - b[r] * b[c];
                }
            }
        }
    }

    /// The lifted columns of `B - sigma I = sum_i sign_i l_i l_i^T`
    /// (n x 2 mem column-major; the first `mem` with sign +1, the rest -1;
    /// unused columns zero) and the signs. See the module doc.
    pub fn lift_cols(&mut self) -> (&[f64], &[f64]) {
        let q = self.orthonormalise();
        self.core_eigen(q);
        let (n, mem) = (self.n, self.mem);
        self.lift.fill(0.0);
        let lmax = self.eval[..q].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut np, mut nn) = (0, 0);
        for e in 0..q {
            let lam = self.eval[e];
            if !(lam.abs() > ZERO_EIG * lmax) {
                continue;
            }
            let slot = if lam > 0.0 {
                np += 1;
                np - 1
            } else {
                nn += 1;
                mem + nn - 1
            };
            if np > mem || nn > mem {
                // Cannot happen (inertia bound); a rounding artefact at
                // worst, dropped.
                continue;
            }
            let w = lam.abs().sqrt();
            let col = &mut self.lift[slot * n..(slot + 1) * n];
            for c in 0..q {
                let f = w * self.evec[c + e * 2 * mem];
                if f != 0.0 {
                    for j in 0..n {
                        col[j] += f * self.q[j + c * n];
                    }
                }
            }
        }
        (&self.lift, &self.sign)
    }

    /// Thin QR of `[a_1 .. a_p, b_1 .. b_p]` by modified Gram-Schmidt with
    /// one re-orthogonalisation: `Q` (n x q) and `R` (q x 2 mem, column c
    /// the coefficients of factor c) in `rr`; returns q.
    fn orthonormalise(&mut self) -> usize {
        let (n, mem) = (self.n, self.mem);
        let k = 2 * mem;
        self.rr.fill(0.0);
        let mut q = 0;
        for c in 0..k {
            let (i, neg) = (c % mem, c >= mem);
            if i >= self.count || !self.used[i] {
                continue;
            }
            let src = if neg { &self.b } else { &self.a };
            let v = &src[i * n..(i + 1) * n];
            let v0 = dense::dot(v, v).sqrt();
            let (head, tail) = self.q.split_at_mut(q * n);
            let w = &mut tail[..n];
            w.copy_from_slice(v);
            for _ in 0..2 {
                for p in 0..q {
                    let qp = &head[p * n..(p + 1) * n];
                    let t = dense::dot(qp, w);
                    self.rr[p + c * k] += t;
                    for j in 0..n {
                        w[j] -= t * qp[j];
                    }
                }
            }
            let nw = dense::dot(w, w).sqrt();
            if nw > DEPENDENT * v0 {
                for x in w.iter_mut() {
                    *x /= nw;
                }
                self.rr[q + c * k] = nw;
                q += 1;
            }
        }
        q
    }

    /// Eigen-decomposition of the core `T = R diag(+1, -1) R^T` (q x q)
    /// by cyclic Jacobi rotations: eigenvectors in `evec` (column e, leading
    /// dimension 2 mem), eigenvalues in `eval`.
    fn core_eigen(&mut self, q: usize) {
        let k = 2 * self.mem;
        for r in 0..q {
            for c in 0..q {
                let mut t = 0.0;
                for f in 0..k {
                    let sg = if f < self.mem { 1.0 } else { -1.0 };
                    t += sg * self.rr[r + f * k] * self.rr[c + f * k];
                }
                self.core[r + c * k] = t;
            }
        }
        jacobi(&mut self.core, &mut self.evec, &mut self.eval, q, k);
    }
}

/// Cyclic Jacobi eigen-decomposition of the symmetric q x q matrix `a`
/// (leading dimension `ld`, destroyed): `v` the eigenvectors by columns,
/// `w` the eigenvalues.
fn jacobi(a: &mut [f64], v: &mut [f64], w: &mut [f64], q: usize, ld: usize) {
    for c in 0..q {
        for r in 0..q {
            v[r + c * ld] = if r == c { 1.0 } else { 0.0 };
        }
    }
    for _ in 0..JACOBI_SWEEPS {
        let mut off = 0.0;
        let mut diag = 0.0;
        for c in 0..q {
            diag += a[c + c * ld].powi(2);
            for r in 0..c {
                off += a[r + c * ld].powi(2);
            }
        }
        // Off-diagonal mass at rounding level (eps^2 times the diagonal's).
        if !(off > 1e-28 * diag) {
            break;
        }
        for p in 0..q {
            for r in p + 1..q {
                let apr = a[p + r * ld];
                if apr == 0.0 {
                    continue;
                }
                let (app, arr) = (a[p + p * ld], a[r + r * ld]);
                let theta = (arr - app) / (2.0 * apr);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let cs = 1.0 / (t * t + 1.0).sqrt();
                let sn = t * cs;
                for i in 0..q {
                    let (aip, air) = (a[i + p * ld], a[i + r * ld]);
                    a[i + p * ld] = cs * aip - sn * air;
                    a[i + r * ld] = sn * aip + cs * air;
                }
                for i in 0..q {
                    let (api, ari) = (a[p + i * ld], a[r + i * ld]);
                    a[p + i * ld] = cs * api - sn * ari;
                    a[r + i * ld] = sn * api + cs * ari;
                }
                for i in 0..q {
                    let (vip, vir) = (v[i + p * ld], v[i + r * ld]);
                    v[i + p * ld] = cs * vip - sn * vir;
                    v[i + r * ld] = sn * vip + cs * vir;
                }
            }
        }
    }
    for c in 0..q {
        w[c] = a[c + c * ld];
    }
}

#[cfg(test)]
mod tests {
    use super::super::hessian::{HessianWork, ModelKind};
    use super::super::pattern::CscPattern;
    use super::*;
    use crate::util::Rng;

    fn dense_bfgs(n: usize) -> HessianWork {
        let none = CscPattern::dense(0, n);
        HessianWork::new(
            n,
            ModelKind::Dense,
            &CscPattern::dense_lower(n),
            &none,
            |_| true,
            &none,
            true,
        )
        .unwrap()
    }

    fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
        let scale = dense::norm_inf(a).max(dense::norm_inf(b)).max(1.0);
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    }

    /// Random pairs, a third with `s^T y < 0` (damped).
    fn pair(rng: &mut Rng, n: usize, s: &mut [f64], y: &mut [f64]) {
        for j in 0..n {
            s[j] = rng.normal();
            y[j] = 2.0 * s[j] + 0.7 * rng.normal();
        }
        if rng.uniform() < 0.33 {
            y.iter_mut().for_each(|v| *v = -*v);
        }
    }

    #[test]
    fn compact_form_equals_the_dense_bfgs_recursion_while_memory_lasts() {
        let (n, mem) = (7, 5);
        let mut rng = Rng::new(11);
        let mut w = dense_bfgs(n);
        let mut l = Lbfgs::new(n, mem);
        let (mut s, mut y) = (vec![0.0; n], vec![0.0; n]);
        let mut bl = vec![0.0; n * n];
        for _ in 0..mem {
            pair(&mut rng, n, &mut s, &mut y);
            assert_eq!(w.bfgs_update(&s, &y), l.update(&s, &y));
            l.dense(&mut bl);
            let d = max_rel_diff(&w.b, &bl);
            assert!(d < 1e-10, "compact vs dense: {d:e}");
        }
        assert_eq!(l.pairs(), mem);
    }

    #[test]
    fn lifted_columns_reproduce_b_and_keep_its_inertia() {
        let (n, mem) = (9, 3);
        let mut rng = Rng::new(5);
        let mut l = Lbfgs::new(n, mem);
        let (mut s, mut y) = (vec![0.0; n], vec![0.0; n]);
        let (mut b, mut bl) = (vec![0.0; n * n], vec![0.0; n * n]);
        for it in 0..8 {
            pair(&mut rng, n, &mut s, &mut y);
            l.update(&s, &y);
            assert!(l.pairs() == (it + 1).min(mem));
            l.dense(&mut b);
            let sigma = l.sigma();
            let (cols, sign) = l.lift_cols();
            bl.fill(0.0);
            for j in 0..n {
                bl[j + j * n] = sigma;
            }
            for (c, &sg) in sign.iter().enumerate() {
                let z = &cols[c * n..(c + 1) * n];
                for q in 0..n {
                    for r in 0..n {
                        bl[r + q * n] += sg * z[r] * z[q];
                    }
                }
            }
            let d = max_rel_diff(&b, &bl);
            assert!(d < 1e-10, "lifted vs B: {d:e}");
            // Positive definite B: sigma I - (negative part) stays definite,
            // i.e. every negative direction has |lambda| < sigma.
            for c in mem..2 * mem {
                let z = &cols[c * n..(c + 1) * n];
                assert!(
                    dense::dot(z, z) < sigma,
                    "negative eigenvalue beyond -sigma"
                );
            }
            // B v agrees with the dense product, and v^T B v > 0.
            let mut bv = vec![0.0; n];
            l.mul(&s, &mut bv);
            let mut want = vec![0.0; n];
            dense::symv(&b, n, &s, &mut want);
            assert!(max_rel_diff(&bv, &want) < 1e-12);
            assert!(l.quad(&s) > 0.0);
        }
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let ld = 4;
        let a0 = [
            4.0, 1.0, -2.0, 0.0, 1.0, 3.0, 0.5, 0.0, -2.0, 0.5, -1.0, 0.0,
        ];
        let mut a = vec![0.0; ld * ld];
        for c in 0..3 {
            for r in 0..3 {
                a[r + c * ld] = a0[r + c * ld];
            }
        }
        let (mut v, mut w) = (vec![0.0; ld * ld], vec![0.0; ld]);
        jacobi(&mut a, &mut v, &mut w, 3, ld);
        for e in 0..3 {
            for r in 0..3 {
                let av: f64 = (0..3).map(|c| a0[r + c * ld] * v[c + e * ld]).sum();
                assert!((av - w[e] * v[r + e * ld]).abs() < 1e-12);
            }
        }
    }
}
