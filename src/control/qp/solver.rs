//! Goldfarb-Idnani dual active-set iterations on fixed-size arrays.
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
use super::{QpError, QpProblem, QpSettings, QpStatus};
use crate::util::dense::cholesky_in_place;

/// Dense dual active-set QP solver with workspace for `N` variables and `M`
/// constraint rows. Create once, call [`DenseQp::solve`] every tick.
#[derive(Debug, Clone)]
pub struct DenseQp<const N: usize, const M: usize> {
    settings: QpSettings,
    /// `J = L^-T Q`: columns `0..q` span the active normals, the rest their
    /// `H`-orthogonal complement.
    jm: [[f64; N]; N],
    /// Upper-triangular factor of the active normals, `q x q`.
    r: [[f64; N]; N],
    active: [usize; N],
    sign: [f64; N],
    u: [f64; N],
    q: usize,
    x: [f64; N],
    lambda: [f64; M],
    row_norm: [f64; M],
    iterations: usize,
    status: QpStatus,
}

impl<const N: usize, const M: usize> DenseQp<N, M> {
    /// A solver with validated settings.
    pub fn new(settings: QpSettings) -> Result<Self, QpError> {
        settings.validate()?;
        Ok(DenseQp {
            settings,
            jm: [[0.0; N]; N],
            r: [[0.0; N]; N],
            active: [0; N],
            sign: [1.0; N],
            u: [0.0; N],
            q: 0,
            x: [0.0; N],
            lambda: [0.0; M],
            row_norm: [0.0; M],
            iterations: 0,
            status: QpStatus::NonConvex,
        })
    }

    /// Primal solution (first `n` entries are meaningful).
    pub fn x(&self) -> &[f64; N] {
        &self.x
    }
    /// Multipliers per constraint row, in the sign convention
    /// `H x + c = sum_i lambda_i a_i` (inequalities: `lambda_i >= 0`).
    pub fn lambda(&self) -> &[f64; M] {
        &self.lambda
    }
    /// Active-set changes used by the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Status of the last solve.
    pub fn status(&self) -> QpStatus {
        self.status
    }
    /// Constraint rows active at the solution (equalities included).
    pub fn active_set(&self) -> &[usize] {
        &self.active[..self.q]
    }

    /// Solve `p`. Never panics, never allocates; the outcome is the status.
    pub fn solve(&mut self, p: &QpProblem<N, M>) -> QpStatus {
        self.status = self.run(p);
        if self.status == QpStatus::Solved {
            for _ in 0..self.settings.refine {
                self.refine(p);
            }
        }
        self.status
    }

    fn run(&mut self, p: &QpProblem<N, M>) -> QpStatus {
        let n = p.n();
        let m = p.m();
        self.q = 0;
        self.iterations = 0;
        self.x = [0.0; N];
        self.lambda = [0.0; M];
        if !self.factor(p) || p.c[..n].iter().any(|v| !v.is_finite()) {
            return QpStatus::NonConvex;
        }
        for i in 0..m {
            let nr = (0..n).map(|j| p.a[i][j] * p.a[i][j]).sum::<f64>().sqrt();
            if !nr.is_finite() || !p.b[i].is_finite() {
                return QpStatus::NonConvex;
            }
            self.row_norm[i] = nr;
        }
        // Unconstrained minimiser x = -J J^T c.
        let mut jc = [0.0; N];
        for (k, jck) in jc.iter_mut().enumerate().take(n) {
            *jck = (0..n).map(|i| self.jm[i][k] * p.c[i]).sum();
        }
        for i in 0..n {
            self.x[i] = -(0..n).map(|k| self.jm[i][k] * jc[k]).sum::<f64>();
        }
        let mut next_eq = 0;
        loop {
            // Step 1: pick the constraint to add.
            let (cp, sgn) = if next_eq < p.n_eq() {
                let i = next_eq;
                next_eq += 1;
                let s = self.slack(p, i);
                (i, if s > 0.0 { -1.0 } else { 1.0 })
            } else {
                let mut worst = 0.0;
                let mut pick = usize::MAX;
                for i in p.n_eq()..m {
                    if self.active[..self.q].contains(&i) || self.row_norm[i] == 0.0 {
                        if self.row_norm[i] == 0.0 && p.b[i] > self.settings.feas_tol {
                            return QpStatus::PrimalInfeasible;
                        }
                        continue;
                    }
                    let s = self.slack(p, i) / self.row_norm[i];
                    if s < worst {
                        worst = s;
                        pick = i;
                    }
                }
                if pick == usize::MAX || worst >= -self.settings.feas_tol {
                    self.collect_lambda();
                    return QpStatus::Solved;
                }
                (pick, 1.0)
            };
            let is_eq = cp < p.n_eq();
            if self.row_norm[cp] == 0.0 {
                if p.b[cp].abs() > self.settings.feas_tol {
                    return QpStatus::PrimalInfeasible;
                }
                continue;
            }
            let mut u_new = 0.0;
            // Step 2: move until constraint cp is satisfied (full step).
            loop {
                self.iterations += 1;
                if self.iterations > self.settings.max_iter {
                    return QpStatus::MaxIterations;
                }
                let mut np = [0.0; N];
                for j in 0..n {
                    np[j] = sgn * p.a[cp][j];
                }
                let mut d = [0.0; N];
                for (k, dk) in d.iter_mut().enumerate().take(n) {
                    *dk = (0..n).map(|i| self.jm[i][k] * np[i]).sum();
                }
                let q = self.q;
                // Primal direction z = J2 d2, dual direction r = R^-1 d1.
                let mut z = [0.0; N];
                for (i, zi) in z.iter_mut().enumerate().take(n) {
                    *zi = (q..n).map(|k| self.jm[i][k] * d[k]).sum();
                }
                let mut rv = [0.0; N];
                for i in (0..q).rev() {
                    let s: f64 = ((i + 1)..q).map(|k| self.r[i][k] * rv[k]).sum();
                    rv[i] = (d[i] - s) / self.r[i][i];
                }
                let d_norm = (0..n).map(|k| d[k] * d[k]).sum::<f64>().sqrt();
                let d2_norm = (q..n).map(|k| d[k] * d[k]).sum::<f64>().sqrt();
                // Partial step: largest dual step keeping active inequality
                // multipliers non-negative.
                let mut t1 = f64::INFINITY;
                let mut drop = usize::MAX;
                for k in 0..q {
                    if self.active[k] >= p.n_eq() && rv[k] > 0.0 {
                        let ratio = self.u[k] / rv[k];
                        if ratio < t1 {
                            t1 = ratio;
                            drop = k;
                        }
                    }
                }
                let s_p = sgn * self.slack(p, cp);
                let dependent = d2_norm <= self.settings.dep_tol * d_norm.max(f64::MIN_POSITIVE);
                let zn: f64 = (0..n).map(|i| z[i] * np[i]).sum();
                let t2 = if dependent || zn <= 0.0 {
                    f64::INFINITY
                } else {
                    -s_p / zn
                };
                if is_eq && dependent && s_p.abs() <= self.settings.feas_tol * self.row_norm[cp] {
                    // Redundant, consistent equality: nothing to add.
                    break;
                }
                let t = t1.min(t2);
                if !t.is_finite() {
                    return QpStatus::PrimalInfeasible;
                }
                if !t2.is_finite() {
                    // Dual step only, then release the blocking constraint.
                    for k in 0..q {
                        self.u[k] -= t * rv[k];
                    }
                    u_new += t;
                    self.drop_constraint(drop, n);
                    continue;
                }
                for i in 0..n {
                    self.x[i] += t * z[i];
                }
                for k in 0..q {
                    self.u[k] -= t * rv[k];
                }
                u_new += t;
                if t2 <= t1 {
                    self.add_constraint(&mut d, n, cp, sgn, u_new);
                    break;
                }
                self.drop_constraint(drop, n);
            }
        }
    }

    /// `a_i^T x - b_i`.
    fn slack(&self, p: &QpProblem<N, M>, i: usize) -> f64 {
        (0..p.n()).map(|j| p.a[i][j] * self.x[j]).sum::<f64>() - p.b[i]
    }

    /// Cholesky `H = L L^T` (the crate's one dense Cholesky,
    /// `util::dense`), then `J = L^-T` (upper triangular).
    fn factor(&mut self, p: &QpProblem<N, M>) -> bool {
        let n = p.n();
        let mut l = p.h;
        if cholesky_in_place(l.as_flattened_mut(), n, N).is_err() {
            return false;
        }
        self.jm = [[0.0; N]; N];
        // Solve L^T J = I column by column (back substitution).
        for col in 0..n {
            for i in (0..n).rev() {
                let rhs = if i == col { 1.0 } else { 0.0 };
                let s: f64 = ((i + 1)..n).map(|k| l[k][i] * self.jm[k][col]).sum();
                self.jm[i][col] = (rhs - s) / l[i][i];
            }
        }
        true
    }

    /// Append constraint `cp` (direction `d = J^T n_p`): Givens rotations
    /// zero `d[q+1..n]` and the new column of `R` is `d[0..=q]`.
    fn add_constraint(&mut self, d: &mut [f64; N], n: usize, cp: usize, sgn: f64, u_new: f64) {
        let q = self.q;
        for j in ((q + 1)..n).rev() {
            if d[j] == 0.0 {
                continue;
            }
            let h = d[j - 1].hypot(d[j]);
            let (c, s) = (d[j - 1] / h, d[j] / h);
            d[j - 1] = h;
            d[j] = 0.0;
            for row in self.jm.iter_mut().take(n) {
                let (a, b) = (row[j - 1], row[j]);
                row[j - 1] = c * a + s * b;
                row[j] = -s * a + c * b;
            }
        }
        for i in 0..=q {
            self.r[i][q] = d[i];
        }
        self.active[q] = cp;
        self.sign[q] = sgn;
        self.u[q] = u_new;
        self.q = q + 1;
    }

    /// Remove the `k`-th active constraint; the multiplier of the constraint
    /// being added (kept outside `u`) is unaffected.
    fn drop_constraint(&mut self, k: usize, n: usize) {
        let q = self.q;
        for col in k..(q - 1) {
            for i in 0..q {
                self.r[i][col] = self.r[i][col + 1];
            }
            self.active[col] = self.active[col + 1];
            self.sign[col] = self.sign[col + 1];
            self.u[col] = self.u[col + 1];
        }
        for i in 0..q {
            self.r[i][q - 1] = 0.0;
        }
        // Restore triangularity of the Hessenberg part.
        for j in k..(q - 1) {
            let (a, b) = (self.r[j][j], self.r[j + 1][j]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (c, s) = (a / h, b / h);
            self.r[j][j] = h;
            self.r[j + 1][j] = 0.0;
            for col in (j + 1)..(q - 1) {
                let (x0, x1) = (self.r[j][col], self.r[j + 1][col]);
                self.r[j][col] = c * x0 + s * x1;
                self.r[j + 1][col] = -s * x0 + c * x1;
            }
            for row in self.jm.iter_mut().take(n) {
                let (x0, x1) = (row[j], row[j + 1]);
                row[j] = c * x0 + s * x1;
                row[j + 1] = -s * x0 + c * x1;
            }
        }
        self.q = q - 1;
    }

    fn collect_lambda(&mut self) {
        self.lambda = [0.0; M];
        for k in 0..self.q {
            self.lambda[self.active[k]] = self.sign[k] * self.u[k];
        }
    }

    /// One projection of `x` onto the active constraints in the `H` metric:
    /// `x -= J1 R^-T (N^T x - b)`, removing round-off drift.
    fn refine(&mut self, p: &QpProblem<N, M>) {
        let (n, q) = (p.n(), self.q);
        let mut res = [0.0; N];
        for k in 0..q {
            let i = self.active[k];
            res[k] = self.sign[k] * self.slack(p, i);
        }
        // w = R^-T res (forward substitution on R^T).
        let mut w = [0.0; N];
        for i in 0..q {
            let s: f64 = (0..i).map(|k| self.r[k][i] * w[k]).sum();
            w[i] = (res[i] - s) / self.r[i][i];
        }
        for i in 0..n {
            let dx: f64 = (0..q).map(|k| self.jm[i][k] * w[k]).sum();
            self.x[i] -= dx;
        }
    }
}
