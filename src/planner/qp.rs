//! Dense-Hessian, sparse-row dual active-set QP (Goldfarb-Idnani) with a
//! warm start from a guessed active set.
//!
//! ```text
//! min 1/2 x^T H x + g^T x   s.t.  a_i^T x >= b_i   (rows of SparseRows)
//! ```
//!
//! `H` must be positive definite. The dual method starts from the
//! unconstrained minimiser (cold) or from the minimiser on a guessed working
//! set with non-negative multipliers (warm), then adds the most violated row
//! until none is violated; a violated row that cannot be added proves the
//! problem infeasible. The same algorithm as `control::qp`, sized at run time
//! and reading only the nonzeros of each row.
//!
//! ## Memory allocation
//! [`ActiveSetQp::new`] allocates every buffer for `n_max` variables and
//! `m_max` rows; [`ActiveSetQp::solve`] allocates nothing.
// Index loops mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]
use super::rows::SparseRows;
use crate::control::qp::QpStatus;
use crate::util::dense::cholesky_in_place;

/// Workspace and result of the planner's QP.
#[derive(Debug, Clone)]
pub struct ActiveSetQp {
    n_max: usize,
    /// `J = L^-T Q`, row-major `n_max x n_max`: columns `0..q` span the
    /// active normals, the rest their `H`-orthogonal complement.
    jm: Vec<f64>,
    /// Upper-triangular factor of the active normals (`q x q` used).
    r: Vec<f64>,
    l: Vec<f64>,
    active: Vec<usize>,
    u: Vec<f64>,
    q: usize,
    x: Vec<f64>,
    is_active: Vec<bool>,
    row_norm: Vec<f64>,
    lambda: Vec<f64>,
    np: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    w: Vec<f64>,
    iterations: usize,
    max_iter: usize,
    feas_tol: f64,
    dep_tol: f64,
}

impl ActiveSetQp {
    /// Workspace for up to `n_max` variables and `m_max` rows.
    pub fn new(n_max: usize, m_max: usize, max_iter: usize, feas_tol: f64) -> Self {
        let nn = n_max * n_max;
        ActiveSetQp {
            n_max,
            jm: vec![0.0; nn],
            r: vec![0.0; nn],
            l: vec![0.0; nn],
            active: vec![0; n_max],
            u: vec![0.0; n_max],
            q: 0,
            x: vec![0.0; n_max],
            is_active: vec![false; m_max],
            row_norm: vec![0.0; m_max],
            lambda: vec![0.0; m_max],
            np: vec![0.0; n_max],
            d: vec![0.0; n_max],
            z: vec![0.0; n_max],
            rv: vec![0.0; n_max],
            w: vec![0.0; n_max],
            iterations: 0,
            max_iter,
            feas_tol,
            dep_tol: 1e-10,
        }
    }

    /// Primal solution (first `n` entries of the last solve).
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Rows active at the end of the last solve.
    pub fn active_set(&self) -> &[usize] {
        &self.active[..self.q]
    }
    /// Multiplier per row (`H x + g = sum_i lambda_i a_i`, `lambda >= 0`).
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// Active-set changes of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Solve with `h` (row-major, stride `n`), `g` and `rows`, starting from
    /// the working-set guess `warm` (row indices; empty = cold). Never
    /// panics on data; sizes beyond the capacity give `NonConvex`.
    pub fn solve(
        &mut self,
        n: usize,
        h: &[f64],
        g: &[f64],
        rows: &SparseRows,
        warm: &[usize],
    ) -> QpStatus {
        self.iterations = 0;
        self.q = 0;
        let m = rows.len();
        if n > self.n_max || m > self.is_active.len() || h.len() < n * n || g.len() < n {
            return QpStatus::NonConvex;
        }
        if !self.factor(n, h) || g[..n].iter().any(|v| !v.is_finite()) {
            return QpStatus::NonConvex;
        }
        for i in 0..m {
            self.is_active[i] = false;
            self.lambda[i] = 0.0;
            let nr = rows.norm(i);
            if !nr.is_finite() || !rows.rhs(i).is_finite() {
                return QpStatus::NonConvex;
            }
            self.row_norm[i] = nr;
        }
        self.warm_start(n, g, rows, warm);
        let status = self.iterate(n, rows);
        if status == QpStatus::Solved {
            self.refine(n, rows);
            for k in 0..self.q {
                self.lambda[self.active[k]] = self.u[k];
            }
        }
        status
    }

    fn iterate(&mut self, n: usize, rows: &SparseRows) -> QpStatus {
        let m = rows.len();
        loop {
            let mut worst = -self.feas_tol;
            let mut cp = usize::MAX;
            for i in 0..m {
                if self.is_active[i] {
                    continue;
                }
                if self.row_norm[i] == 0.0 {
                    if rows.rhs(i) > self.feas_tol {
                        return QpStatus::PrimalInfeasible;
                    }
                    continue;
                }
                let s = (rows.dot(i, &self.x) - rows.rhs(i)) / self.row_norm[i];
                if s < worst {
                    worst = s;
                    cp = i;
                }
            }
            if cp == usize::MAX {
                return QpStatus::Solved;
            }
            let mut u_new = 0.0;
            loop {
                self.iterations += 1;
                if self.iterations > self.max_iter {
                    return QpStatus::MaxIterations;
                }
                self.direction(n, rows, cp);
                let q = self.q;
                let d_norm = (0..n).map(|k| self.d[k] * self.d[k]).sum::<f64>().sqrt();
                let d2_norm = (q..n).map(|k| self.d[k] * self.d[k]).sum::<f64>().sqrt();
                let mut t1 = f64::INFINITY;
                let mut drop = usize::MAX;
                for k in 0..q {
                    if self.rv[k] > 0.0 {
                        let ratio = self.u[k] / self.rv[k];
                        if ratio < t1 {
                            t1 = ratio;
                            drop = k;
                        }
                    }
                }
                let s_p = rows.dot(cp, &self.x) - rows.rhs(cp);
                let dependent = d2_norm <= self.dep_tol * d_norm.max(f64::MIN_POSITIVE);
                let mut zn = 0.0;
                rows.for_each(cp, |c, v| zn += self.z[c] * v);
                let t2 = if dependent || zn <= 0.0 {
                    f64::INFINITY
                } else {
                    -s_p / zn
                };
                let t = t1.min(t2);
                if !t.is_finite() {
                    return QpStatus::PrimalInfeasible;
                }
                for k in 0..q {
                    self.u[k] -= t * self.rv[k];
                }
                u_new += t;
                if t2.is_finite() {
                    for i in 0..n {
                        self.x[i] += t * self.z[i];
                    }
                    if t2 <= t1 {
                        self.add_constraint(n, cp, u_new);
                        break;
                    }
                }
                self.drop_constraint(drop, n);
            }
        }
    }

    /// For row `cp`: `d = J^T a`, primal step `z = J2 d2`, dual step
    /// `rv = R^-1 d1`.
    fn direction(&mut self, n: usize, rows: &SparseRows, cp: usize) {
        let nm = self.n_max;
        for k in 0..n {
            self.d[k] = 0.0;
        }
        let (jm, d) = (&self.jm, &mut self.d);
        rows.for_each(cp, |ci, vi| {
            if vi != 0.0 {
                let row = &jm[ci * nm..ci * nm + n];
                for k in 0..n {
                    d[k] += row[k] * vi;
                }
            }
        });
        let q = self.q;
        for i in 0..n {
            let row = &self.jm[i * nm..i * nm + n];
            self.z[i] = (q..n).map(|k| row[k] * self.d[k]).sum();
        }
        for i in (0..q).rev() {
            let s: f64 = ((i + 1)..q).map(|k| self.r[i * nm + k] * self.rv[k]).sum();
            self.rv[i] = (self.d[i] - s) / self.r[i * nm + i];
        }
    }

    /// Start from the guessed working set: add its rows to the factors,
    /// release those with negative multipliers, and put `x` on the
    /// minimiser of the rest (the unconstrained one when `warm` is empty).
    fn warm_start(&mut self, n: usize, g: &[f64], rows: &SparseRows, warm: &[usize]) {
        let nm = self.n_max;
        for &i in warm {
            if self.q >= n || i >= rows.len() || self.is_active[i] || self.row_norm[i] == 0.0 {
                continue;
            }
            self.direction(n, rows, i);
            let q = self.q;
            let d_norm = (0..n).map(|k| self.d[k] * self.d[k]).sum::<f64>().sqrt();
            let d2_norm = (q..n).map(|k| self.d[k] * self.d[k]).sum::<f64>().sqrt();
            if d2_norm > 1e-6 * d_norm {
                self.add_constraint(n, i, 0.0);
            }
        }
        // jg = J^T g.
        for k in 0..n {
            self.np[k] = (0..n).map(|i| self.jm[i * nm + k] * g[i]).sum();
        }
        loop {
            let q = self.q;
            // w = R^-T b_A (forward substitution), u = R^-1 (w + (J^T g)_1).
            for i in 0..q {
                let s: f64 = (0..i).map(|k| self.r[k * nm + i] * self.w[k]).sum();
                self.w[i] = (rows.rhs(self.active[i]) - s) / self.r[i * nm + i];
            }
            for i in (0..q).rev() {
                let s: f64 = ((i + 1)..q).map(|k| self.r[i * nm + k] * self.u[k]).sum();
                self.u[i] = (self.w[i] + self.np[i] - s) / self.r[i * nm + i];
            }
            let mut worst = 0.0;
            let mut k_drop = usize::MAX;
            for k in 0..q {
                if self.u[k] < worst {
                    worst = self.u[k];
                    k_drop = k;
                }
            }
            if k_drop == usize::MAX {
                break;
            }
            self.drop_constraint(k_drop, n);
            for k in 0..n {
                self.np[k] = (0..n).map(|i| self.jm[i * nm + k] * g[i]).sum();
            }
        }
        let q = self.q;
        for i in 0..n {
            let row = &self.jm[i * nm..i * nm + n];
            let a: f64 = (0..q).map(|k| row[k] * self.w[k]).sum();
            let b: f64 = (q..n).map(|k| row[k] * self.np[k]).sum();
            self.x[i] = a - b;
        }
    }

    /// Cholesky `H = L L^T`, then `J = L^-T`. False if `H` is not positive
    /// definite or not finite.
    fn factor(&mut self, n: usize, h: &[f64]) -> bool {
        let nm = self.n_max;
        for i in 0..n {
            self.l[i * nm..i * nm + n].copy_from_slice(&h[i * n..(i + 1) * n]);
        }
        if cholesky_in_place(&mut self.l, n, nm).is_err() {
            return false;
        }
        for col in 0..n {
            for i in (0..n).rev() {
                let rhs = if i == col { 1.0 } else { 0.0 };
                let s: f64 = ((i + 1)..n)
                    .map(|k| self.l[k * nm + i] * self.jm[k * nm + col])
                    .sum();
                self.jm[i * nm + col] = (rhs - s) / self.l[i * nm + i];
            }
        }
        true
    }

    /// Append row `cp` (its `d = J^T a` is in `self.d`): Givens rotations
    /// zero `d[q+1..n]`; the new column of `R` is `d[0..=q]`.
    fn add_constraint(&mut self, n: usize, cp: usize, u_new: f64) {
        let nm = self.n_max;
        let q = self.q;
        for j in ((q + 1)..n).rev() {
            if self.d[j] == 0.0 {
                continue;
            }
            let hyp = self.d[j - 1].hypot(self.d[j]);
            let (c, s) = (self.d[j - 1] / hyp, self.d[j] / hyp);
            self.d[j - 1] = hyp;
            self.d[j] = 0.0;
            for i in 0..n {
                let (a, b) = (self.jm[i * nm + j - 1], self.jm[i * nm + j]);
                self.jm[i * nm + j - 1] = c * a + s * b;
                self.jm[i * nm + j] = -s * a + c * b;
            }
        }
        for i in 0..=q {
            self.r[i * nm + q] = self.d[i];
        }
        for i in (q + 1)..n.min(nm) {
            self.r[i * nm + q] = 0.0;
        }
        self.active[q] = cp;
        self.is_active[cp] = true;
        self.u[q] = u_new;
        self.q = q + 1;
    }

    /// Remove the `k`-th active row and restore the triangular `R`.
    fn drop_constraint(&mut self, k: usize, n: usize) {
        let nm = self.n_max;
        let q = self.q;
        self.is_active[self.active[k]] = false;
        for col in k..(q - 1) {
            for i in 0..q {
                self.r[i * nm + col] = self.r[i * nm + col + 1];
            }
            self.active[col] = self.active[col + 1];
            self.u[col] = self.u[col + 1];
        }
        for i in 0..q {
            self.r[i * nm + q - 1] = 0.0;
        }
        for j in k..(q - 1) {
            let (a, b) = (self.r[j * nm + j], self.r[(j + 1) * nm + j]);
            if b == 0.0 {
                continue;
            }
            let hyp = a.hypot(b);
            let (c, s) = (a / hyp, b / hyp);
            self.r[j * nm + j] = hyp;
            self.r[(j + 1) * nm + j] = 0.0;
            for col in (j + 1)..(q - 1) {
                let (x0, x1) = (self.r[j * nm + col], self.r[(j + 1) * nm + col]);
                self.r[j * nm + col] = c * x0 + s * x1;
                self.r[(j + 1) * nm + col] = -s * x0 + c * x1;
            }
            for i in 0..n {
                let (x0, x1) = (self.jm[i * nm + j], self.jm[i * nm + j + 1]);
                self.jm[i * nm + j] = c * x0 + s * x1;
                self.jm[i * nm + j + 1] = -s * x0 + c * x1;
            }
        }
        self.q = q - 1;
    }

    /// Project `x` back onto the active rows in the `H` metric
    /// (`x -= J1 R^-T (A x - b)`), removing round-off drift.
    fn refine(&mut self, n: usize, rows: &SparseRows) {
        let nm = self.n_max;
        let q = self.q;
        for i in 0..q {
            let res = rows.dot(self.active[i], &self.x) - rows.rhs(self.active[i]);
            let s: f64 = (0..i).map(|k| self.r[k * nm + i] * self.w[k]).sum();
            self.w[i] = (res - s) / self.r[i * nm + i];
        }
        for i in 0..n {
            let dx: f64 = (0..q).map(|k| self.jm[i * nm + k] * self.w[k]).sum();
            self.x[i] -= dx;
        }
    }
}
