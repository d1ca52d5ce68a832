//! Goldfarb-Idnani dual active-set QP (Goldfarb & Idnani, Math. Prog. 27,
//! 1983) for the SQP's normal QP: dense positive definite `P` (one Cholesky
//! per QP, reused while `P` is unchanged), sparse constraint rows read
//! through the Jacobian's row view.
//!
//! The method starts at the unconstrained minimiser and adds violated
//! constraints one at a time; every iterate minimises the QP over its
//! working set with nonnegative inequality multipliers (dual feasible), so
//! it ends when nothing is violated. A constraint that a full primal step
//! cannot reach costs a partial step and the removal of a working-set
//! member (the one whose multiplier hits zero first); no removable member
//! and no primal direction means the QP is infeasible.
//!
//! **Warm start**: equalities and the previous solve's working set (or a
//! seed from multipliers) are put into the factorisation directly, skipping
//! any that are linearly dependent; the minimiser on that set and its
//! multipliers follow in O(n^2), and members with negative multipliers are
//! removed (most negative first) until the point is dual feasible. If the
//! previous set is still the optimal one, the solve then ends with nothing
//! added.
//!
//! **Degeneracy**: most-violated (scaled by the row norm) selection, and
//! after `n` consecutive zero-length steps the smallest violated index
//! (Bland's rule) so that ties cannot cycle; an iteration limit.
//!
//! ## Memory allocation
//! [`DenseActiveSet::new`] sizes every buffer (O(n^2 + m)); `solve`
//! allocates nothing.
mod factor;

use super::qp_method::{ActiveSetQp, ActiveSetReport, ActiveSetStatus, QpData};
use crate::util::dense::cholesky_in_place;
use factor::Factor;

/// Two normals are linearly dependent when the new one's component outside
/// the working set's span is below this fraction of its length (`P` metric).
const DEPENDENT: f64 = 1e-10;
/// Relative violation (to `1 + |bound|`) below which a constraint holds.
const FEAS_TOL: f64 = 1e-10;
/// A dual direction entry at or below this fraction of the largest counts
/// as zero when choosing the member to remove.
const DUAL_ZERO: f64 = 1e-13;

/// Iterative-refinement steps after the solve (see `refine`).
const REFINE_STEPS: usize = 2;

/// Constraint ids: `2 k + side`, `k < m` a row, `k >= m` the bound of
/// variable `k - m`; side 0 the lower side (normal `+a`, bound `lo`), side 1
/// the upper one (normal `-a`, bound `-hi`).
const UPPER: usize = 1;

/// The equality-constrained QP `min 0.5 x^T P x + a^T x, N^T x = b` on the
/// working set of `f`: `x = J_1 R^-T b - J_2 J_2^T a`,
/// `u = R^-1 (R^-T b + J_1^T a)` (`P x + a = N u`). `w`, `t` are scratch.
fn eqp(
    f: &Factor,
    a: &[f64],
    b: &[f64],
    w: &mut [f64],
    t: &mut [f64],
    x: &mut [f64],
    u: &mut [f64],
) {
    let (n, q) = (x.len(), f.q);
    for i in 0..n {
        w[i] = f.col(i).iter().zip(a).map(|(c, v)| c * v).sum();
    }
    f.solve_rt(b, t);
    x.fill(0.0);
    for i in 0..n {
        let c = if i < q { t[i] } else { -w[i] };
        if c != 0.0 {
            for (xk, jk) in x.iter_mut().zip(f.col(i)) {
                *xk += c * jk;
            }
        }
    }
    for k in 0..q {
        t[k] += w[k];
    }
    f.dual_dir(t, u);
}

/// Dense Goldfarb-Idnani solver and its workspace for n variables and m rows.
#[derive(Debug, Clone)]
pub struct DenseActiveSet {
    n: usize,
    m: usize,
    max_iter: u32,
    /// Dense `P`, then its Cholesky factor (row-major, lower).
    chol: Vec<f64>,
    /// `L^-1` row-major.
    linv: Vec<f64>,
    factored: bool,
    fac: Factor,
    x: Vec<f64>,
    /// `J x` for every row.
    s: Vec<f64>,
    /// 2-norm of each row.
    norm: Vec<f64>,
    dv: Vec<f64>,
    z: Vec<f64>,
    rdir: Vec<f64>,
    w: Vec<f64>,
    b: Vec<f64>,
    res: Vec<f64>,
    /// Working-set flag per row (0 none, 1 lower, 2 upper) and per bound.
    in_row: Vec<u8>,
    in_bnd: Vec<u8>,
    /// Constraint ids to start from (capacity m + n).
    warm: Vec<usize>,
}

impl DenseActiveSet {
    /// Workspace for n variables, m rows, at most `max_iter` working-set
    /// changes per solve (0: `10 n + 100`).
    pub fn new(n: usize, m: usize, max_iter: u32) -> Self {
        let max_iter = if max_iter == 0 {
            (10 * n + 100) as u32
        } else {
            max_iter
        };
        DenseActiveSet {
            n,
            m,
            max_iter,
            chol: vec![0.0; n * n],
            linv: vec![0.0; n * n],
            factored: false,
            fac: Factor::new(n),
            x: vec![0.0; n],
            s: vec![0.0; m],
            norm: vec![0.0; m],
            dv: vec![0.0; n],
            z: vec![0.0; n],
            rdir: vec![0.0; n],
            w: vec![0.0; n],
            b: vec![0.0; n],
            res: vec![0.0; n],
            in_row: vec![0; m],
            in_bnd: vec![0; n],
            warm: Vec::with_capacity(m + n),
        }
    }

    /// Cholesky of `P` and `L^-1`; false if `P` is not positive definite.
    fn factor_p(&mut self, data: &QpData<'_>) -> bool {
        let n = self.n;
        self.chol.fill(0.0);
        for (i, j, k) in data.pu.entries() {
            // Upper entry (i <= j) into the lower triangle.
            self.chol[j * n + i] += data.p[k];
        }
        if cholesky_in_place(&mut self.chol, n, n).is_err() {
            return false;
        }
        // L X = I column by column; X row-major into linv.
        let (l, x) = (&self.chol, &mut self.linv);
        x.fill(0.0);
        for c in 0..n {
            x[c * n + c] = 1.0 / l[c * n + c];
            for i in c + 1..n {
                let mut s = 0.0;
                for k in c..i {
                    s += l[i * n + k] * x[k * n + c];
                }
                x[i * n + c] = -s / l[i * n + i];
            }
        }
        self.factored = true;
        true
    }

    fn is_row(&self, id: usize) -> bool {
        id / 2 < self.m
    }

    /// `n_id^T v`.
    fn normal_dot(&self, data: &QpData<'_>, id: usize, v: &[f64]) -> f64 {
        let k = id / 2;
        let t = if k < self.m {
            data.row_dot(k, v)
        } else {
            v[k - self.m]
        };
        if id % 2 == UPPER {
            -t
        } else {
            t
        }
    }

    /// The bound `b_id` of `n_id^T d >= b_id`.
    fn bound(&self, data: &QpData<'_>, id: usize) -> f64 {
        let k = id / 2;
        let (lo, hi) = if k < self.m {
            (data.lo[k], data.hi[k])
        } else {
            (data.dl[k - self.m], data.du[k - self.m])
        };
        if id % 2 == UPPER {
            -hi
        } else {
            lo
        }
    }

    fn is_equality(&self, data: &QpData<'_>, id: usize) -> bool {
        let k = id / 2;
        k < self.m && data.lo[k] == data.hi[k]
    }

    /// `dv = J^T n_id`.
    fn jt_normal(&mut self, data: &QpData<'_>, id: usize) {
        let (n, k) = (self.n, id / 2);
        let sg = if id % 2 == UPPER { -1.0 } else { 1.0 };
        let jt = &self.fac.jt;
        if k < self.m {
            let rv = data.rows;
            let r = rv.row(k);
            for i in 0..n {
                let col = &jt[i * n..(i + 1) * n];
                let s: f64 = r
                    .clone()
                    .map(|e| data.jac[rv.pos[e]] * col[rv.col[e]])
                    .sum();
                self.dv[i] = sg * s;
            }
        } else {
            let j = k - self.m;
            for i in 0..n {
                self.dv[i] = sg * jt[i * n + j];
            }
        }
    }

    fn mark(&mut self, id: usize, on: bool) {
        let k = id / 2;
        let v = if on { 1 + (id % 2) as u8 } else { 0 };
        if k < self.m {
            self.in_row[k] = v;
        } else {
            self.in_bnd[k - self.m] = v;
        }
    }

    /// Add `id` to the factorisation without moving; false if dependent.
    fn add_independent(&mut self, data: &QpData<'_>, id: usize) -> bool {
        self.jt_normal(data, id);
        let (tail, all) = self.fac.split_norms(&self.dv);
        if !(tail > DEPENDENT * DEPENDENT * all) || self.fac.q == self.n {
            return false;
        }
        self.fac.add(id, 0.0, &mut self.dv);
        self.mark(id, true);
        true
    }

    /// Minimiser on the working set and its multipliers (see [`eqp`]).
    fn equality_solution(&mut self, data: &QpData<'_>) {
        for k in 0..self.fac.q {
            self.b[k] = self.bound(data, self.fac.active[k]);
        }
        let t = (&mut self.w, &mut self.rdir, &mut self.dv);
        eqp(&self.fac, data.q, &self.b, t.0, t.1, &mut self.x, t.2);
        let q = self.fac.q;
        self.fac.u[..q].copy_from_slice(&self.dv[..q]);
    }

    /// One step of iterative refinement on the working set's KKT system:
    /// the residuals `P x + q - N u` and `b - N^T x` in, the correction from
    /// the same factorisation out. An ill-conditioned `P` (a Gauss-Newton
    /// `J_r^T J_r`) leaves the first solution with stationarity errors of
    /// ~1e-7 relative; one step brings them to rounding level.
    fn refine(&mut self, data: &QpData<'_>) {
        let (n, q) = (self.n, self.fac.q);
        // res = P x + q - sum_k u_k n_k.
        self.res.copy_from_slice(data.q);
        for (i, j, k) in data.pu.entries() {
            let v = data.p[k];
            self.res[i] += v * self.x[j];
            if i != j {
                self.res[j] += v * self.x[i];
            }
        }
        let rv = data.rows;
        for k in 0..q {
            let id = self.fac.active[k];
            let (row, u) = (id / 2, self.fac.u[k]);
            let su = if id % 2 == UPPER { -u } else { u };
            if row < self.m {
                for e in rv.row(row) {
                    self.res[rv.col[e]] -= su * data.jac[rv.pos[e]];
                }
            } else {
                self.res[row - self.m] -= su;
            }
            self.b[k] = self.bound(data, id) - self.normal_dot(data, id, &self.x);
        }
        let t = (&mut self.w, &mut self.rdir, &mut self.dv);
        eqp(&self.fac, &self.res, &self.b, t.0, t.1, &mut self.z, t.2);
        for j in 0..n {
            self.x[j] += self.z[j];
        }
        for k in 0..q {
            let u = self.fac.u[k] + self.dv[k];
            let eq = self.is_equality(data, self.fac.active[k]);
            self.fac.u[k] = if eq { u } else { u.max(0.0) };
        }
    }

    /// Put equalities and the warm set into the working set, then remove
    /// negative multipliers. Returns how many warm members entered and
    /// whether any had to leave.
    fn warm_start(&mut self, data: &QpData<'_>) -> (usize, bool) {
        for i in 0..self.m {
            if data.lo[i] == data.hi[i] && data.lo[i].is_finite() {
                self.add_independent(data, 2 * i);
            }
        }
        let mut added = 0;
        for w in 0..self.warm.len() {
            let id = self.warm[w];
            let k = id / 2;
            let live = if k < self.m {
                self.in_row[k] == 0 && data.lo[k] != data.hi[k]
            } else {
                self.in_bnd[k - self.m] == 0
            };
            if live && self.bound(data, id).is_finite() && self.add_independent(data, id) {
                added += 1;
            }
        }
        let mut dropped = false;
        loop {
            self.equality_solution(data);
            let mut worst = (0.0, usize::MAX);
            for k in 0..self.fac.q {
                let id = self.fac.active[k];
                if !self.is_equality(data, id) && self.fac.u[k] < worst.0 {
                    worst = (self.fac.u[k], k);
                }
            }
            if worst.1 == usize::MAX {
                break;
            }
            let id = self.fac.drop(worst.1);
            self.mark(id, false);
            dropped = true;
        }
        (added, dropped)
    }

    /// The constraint to add next: the most violated (relative to its norm),
    /// or with `bland` the first violated one; None when all hold.
    fn most_violated(&self, data: &QpData<'_>, bland: bool) -> Option<usize> {
        let mut best = (0.0, usize::MAX);
        for i in 0..self.m {
            if self.in_row[i] != 0 {
                continue;
            }
            let (lo, hi, v) = (data.lo[i], data.hi[i], self.s[i]);
            let (viol, id, b) = if lo - v > 0.0 {
                (lo - v, 2 * i, lo)
            } else if v - hi > 0.0 {
                (v - hi, 2 * i + UPPER, hi)
            } else {
                continue;
            };
            if viol > FEAS_TOL * (1.0 + b.abs()) {
                let sc = viol / self.norm[i].max(1e-300);
                if bland {
                    return Some(id);
                }
                if sc > best.0 {
                    best = (sc, id);
                }
            }
        }
        for j in 0..self.n {
            if self.in_bnd[j] != 0 {
                continue;
            }
            let (lo, hi, v) = (data.dl[j], data.du[j], self.x[j]);
            let k = self.m + j;
            let (viol, id, b) = if lo - v > 0.0 {
                (lo - v, 2 * k, lo)
            } else if v - hi > 0.0 {
                (v - hi, 2 * k + UPPER, hi)
            } else {
                continue;
            };
            if viol > FEAS_TOL * (1.0 + b.abs()) {
                if bland {
                    return Some(id);
                }
                if viol > best.0 {
                    best = (viol, id);
                }
            }
        }
        (best.1 != usize::MAX).then_some(best.1)
    }

    fn refresh_rows(&mut self, data: &QpData<'_>) {
        for i in 0..self.m {
            self.s[i] = data.row_dot(i, &self.x);
        }
    }

    /// Add the violated constraint `p`: full and partial steps, with
    /// removals, until `p` is in the working set. Counts changes in `iter`.
    fn add_violated(
        &mut self,
        data: &QpData<'_>,
        p: usize,
        iter: &mut u32,
        zero_steps: &mut usize,
    ) -> Result<(), ActiveSetStatus> {
        let mut u_plus = 0.0;
        loop {
            if *iter >= self.max_iter {
                return Err(ActiveSetStatus::MaxIterations);
            }
            *iter += 1;
            self.jt_normal(data, p);
            let q = self.fac.q;
            self.fac.primal_dir(&self.dv, &mut self.z);
            self.fac.dual_dir(&self.dv, &mut self.rdir);
            // Dual step limit: the first inequality member whose multiplier
            // reaches zero (smallest position on ties).
            let rmax = crate::sqp::dense::norm_inf(&self.rdir[..q]);
            let (mut t1, mut l) = (f64::INFINITY, usize::MAX);
            for k in 0..q {
                let rk = self.rdir[k];
                if rk > DUAL_ZERO * rmax && !self.is_equality(data, self.fac.active[k]) {
                    let t = self.fac.u[k].max(0.0) / rk;
                    if t < t1 {
                        t1 = t;
                        l = k;
                    }
                }
            }
            let (tail, all) = self.fac.split_norms(&self.dv);
            let sp = self.normal_dot(data, p, &self.x) - self.bound(data, p);
            let t2 = if tail > DEPENDENT * DEPENDENT * all && q < self.n {
                (-sp / tail).max(0.0)
            } else {
                f64::INFINITY
            };
            if t1.is_infinite() && t2.is_infinite() {
                return Err(ActiveSetStatus::Infeasible);
            }
            let t = t1.min(t2);
            if !t.is_finite() {
                return Err(ActiveSetStatus::NumericalError);
            }
            *zero_steps = if t == 0.0 { *zero_steps + 1 } else { 0 };
            if t2.is_finite() && t > 0.0 {
                for (xk, zk) in self.x.iter_mut().zip(&self.z) {
                    *xk += t * zk;
                }
            }
            for k in 0..q {
                self.fac.u[k] -= t * self.rdir[k];
            }
            u_plus += t;
            if t2 <= t1 {
                self.fac.add(p, u_plus, &mut self.dv);
                self.mark(p, true);
                return Ok(());
            }
            self.fac.u[l] = 0.0;
            let id = self.fac.drop(l);
            self.mark(id, false);
        }
    }

    fn write_solution(&self, d: &mut [f64], lam_g: &mut [f64], lam_x: &mut [f64]) {
        d.copy_from_slice(&self.x);
        lam_g.fill(0.0);
        lam_x.fill(0.0);
        for k in 0..self.fac.q {
            let id = self.fac.active[k];
            // Normal +a (lower side): P d + q = u a, so lam = -u; upper: +u.
            let l = if id % 2 == UPPER {
                self.fac.u[k]
            } else {
                -self.fac.u[k]
            };
            if self.is_row(id) {
                lam_g[id / 2] = l;
            } else {
                lam_x[id / 2 - self.m] = l;
            }
        }
    }

    fn run(&mut self, data: &QpData<'_>) -> ActiveSetReport {
        let mut rep = ActiveSetReport::default();
        if (data.p_changed || !self.factored) && !self.factor_p(data) {
            self.factored = false;
            rep.status = ActiveSetStatus::NotConvex;
            return rep;
        }
        self.fac.reset(&self.linv);
        self.in_row.fill(0);
        self.in_bnd.fill(0);
        let rv = data.rows;
        for i in 0..self.m {
            self.norm[i] = rv
                .row(i)
                .map(|e| data.jac[rv.pos[e]].powi(2))
                .sum::<f64>()
                .sqrt();
        }
        let (added, dropped) = self.warm_start(data);
        rep.warm_added = added;
        let mut zero_steps = 0;
        let mut iter = 0u32;
        loop {
            if !self.x.iter().all(|v| v.is_finite()) {
                rep.status = ActiveSetStatus::NumericalError;
                break;
            }
            self.refresh_rows(data);
            let Some(p) = self.most_violated(data, zero_steps > self.n) else {
                break;
            };
            if let Err(st) = self.add_violated(data, p, &mut iter, &mut zero_steps) {
                rep.status = st;
                break;
            }
        }
        if rep.status == ActiveSetStatus::Solved {
            for _ in 0..REFINE_STEPS {
                self.refine(data);
            }
        }
        rep.iterations = iter;
        rep.active = self.fac.q;
        rep.warm_hit = !self.warm.is_empty() && !dropped && iter == 0;
        rep
    }
}

impl ActiveSetQp for DenseActiveSet {
    fn solve(
        &mut self,
        data: &QpData<'_>,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> ActiveSetReport {
        let rep = self.run(data);
        if rep.status == ActiveSetStatus::Solved {
            self.write_solution(d, lam_g, lam_x);
            // The next solve starts from this working set (inequalities).
            self.warm.clear();
            for k in 0..self.fac.q {
                let id = self.fac.active[k];
                if !self.is_equality(data, id) {
                    self.warm.push(id);
                }
            }
        }
        rep
    }

    fn seed(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        self.warm.clear();
        for (i, &l) in lam_g.iter().enumerate() {
            if l != 0.0 {
                self.warm.push(2 * i + usize::from(l > 0.0));
            }
        }
        for (j, &l) in lam_x.iter().enumerate() {
            if l != 0.0 {
                self.warm.push(2 * (self.m + j) + usize::from(l > 0.0));
            }
        }
    }
}
