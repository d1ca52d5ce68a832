//! The one Goldfarb-Idnani dual active-set QP of the crate (Goldfarb &
//! Idnani, Math. Prog. 27, 1983), behind three thin front-ends: the control
//! tick's fixed-size QP (`control::qp`), the step planner's sparse-row QP
//! (`planner::qp`) and the SQP's normal QP (`sqp::DenseActiveSet`).
//!
//! ```text
//! min 1/2 x^T P x + g^T x   s.t.  n_id^T x  = b_id   (equality ids)
//!                                 n_id^T x >= b_id   (every other id)
//! ```
//!
//! `P` must be positive definite (one Cholesky per matrix, reused while
//! it is unchanged). The front-end describes its constraints through
//! [`Constraints`]: ids `0..n_ids()`, each a normal (read through its
//! nonzeros) and a bound; a two-sided row is two ids.
//!
//! The method starts at the unconstrained minimiser and adds violated
//! constraints one at a time; every iterate minimises the QP over its
//! working set with nonnegative inequality multipliers (dual feasible), so
//! it ends when nothing is violated. A constraint that a full primal step
//! cannot reach costs a partial step and the removal of a working-set
//! member (the one whose multiplier hits zero first); no removable member
//! and no primal direction means the QP is infeasible.
//!
//! **Warm start**: equalities and a guessed working set are put into the
//! factorisation directly, skipping any that are linearly dependent (a
//! dependent equality must then hold, or the QP is infeasible); the
//! minimiser on that set and its multipliers follow in O(n^2), and members
//! with negative multipliers are removed (most negative first) until the
//! point is dual feasible. If the guess is the optimal set, the solve ends
//! with nothing added.
//!
//! **Degeneracy**: the front-end's choice of the next constraint (most
//! violated, scaled by the row norm), and after `n` consecutive zero-length
//! steps the smallest violated id (Bland's rule) so that ties cannot
//! cycle; an iteration limit.
//!
//! **Refinement**: steps of iterative refinement on the final working
//! set's KKT system remove the drift of the rank-one updates.
//!
//! ## Memory allocation
//! [`ActiveSet::new`] sizes every buffer (O(cap_n^2 + ids)); `factor` and
//! `solve` allocate nothing.
// Index loops mirror the matrix formulas; `!(a > b)` also catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
mod factor;

use crate::util::dense::cholesky_in_place;
use factor::Factor;

/// Two normals are linearly dependent when the new one's component outside
/// the working set's span is below this fraction of its length (`P` metric):
/// the default of [`Settings::dep_tol`].
pub const DEPENDENT: f64 = 1e-10;
/// A dual direction entry at or below this fraction of the largest counts
/// as zero when choosing the member to remove.
const DUAL_ZERO: f64 = 1e-13;
/// Relative residual (to `1 + |b|`) a linearly dependent equality may
/// keep: beyond it the equalities are inconsistent.
const EQ_TOL: f64 = 1e-9;

/// The constraints of one QP, as a front-end stores them.
pub trait Constraints {
    /// Number of constraint ids.
    fn n_ids(&self) -> usize;
    /// Calls `f(id)` for every equality id (in the order they are added).
    fn equalities(&self, f: impl FnMut(usize));
    /// Whether `id` is an equality (multiplier of any sign, never removed).
    fn is_equality(&self, id: usize) -> bool;
    /// `b_id`; an infinite bound is never active.
    fn bound(&self, id: usize) -> f64;
    /// Calls `f(j, v)` for the nonzeros `v = n_id[j]` of the normal.
    fn for_each(&self, id: usize, f: impl FnMut(usize, f64));
    /// `n_id^T x`.
    fn dot(&self, id: usize, x: &[f64]) -> f64 {
        let mut s = 0.0;
        self.for_each(id, |j, v| s += v * x[j]);
        s
    }
    /// `out += P x` (the refinement's residual).
    fn add_px(&self, x: &[f64], out: &mut [f64]);
    /// The constraint to add next at `x` (ids with `in_set[id]` are in the
    /// working set), or None when every one holds to the front-end's
    /// tolerance. With `bland` the smallest violated id (anti-cycling).
    fn most_violated(&mut self, x: &[f64], in_set: &[bool], bland: bool) -> Option<usize>;
}

/// The usual choice of the next constraint, for front-ends without
/// two-sided rows: the id with the largest violation `(b - n^T x) / |n|`
/// beyond `feas_tol` (a zero normal counts by its bound alone; equalities,
/// always in the working set, are skipped), or with `bland` the first.
pub fn most_violated_scaled<C: Constraints>(
    c: &C,
    norm: &[f64],
    feas_tol: f64,
    x: &[f64],
    in_set: &[bool],
    bland: bool,
) -> Option<usize> {
    let mut best = (feas_tol, usize::MAX);
    for id in 0..c.n_ids() {
        if in_set[id] || c.is_equality(id) {
            continue;
        }
        let b = c.bound(id);
        let viol = if norm[id] == 0.0 {
            b
        } else {
            (b - c.dot(id, x)) / norm[id]
        };
        if viol > best.0 {
            if bland {
                return Some(id);
            }
            best = (viol, id);
        }
    }
    (best.1 != usize::MAX).then_some(best.1)
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Status {
    /// Optimal: nothing violated, inequality multipliers nonnegative
    /// (for the SQP: before certification).
    #[default]
    Solved,
    /// A violated constraint that no dual step can make room for, or
    /// inconsistent equalities.
    Infeasible,
    /// `P` is not positive definite (or not finite; for the SQP even after
    /// the regularisation).
    NotConvex,
    /// The iteration limit was reached.
    MaxIterations,
    /// Non-finite numbers appeared (in `g` or along the iterations).
    NumericalError,
}

/// What one solve reports besides the solution.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Report {
    /// How it ended.
    pub status: Status,
    /// Working-set changes after the warm start.
    pub iterations: u32,
    /// Warm-start members that entered the factorisation.
    pub warm_added: usize,
    /// Whether any warm-start member had to leave again.
    pub warm_dropped: bool,
}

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
    let (n, q) = (f.n(), f.q);
    for i in 0..n {
        w[i] = f.col(i).iter().zip(a).map(|(c, v)| c * v).sum();
    }
    f.solve_rt(b, t);
    x[..n].fill(0.0);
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

/// Solver settings shared by every front-end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Working-set changes per solve.
    pub max_iter: u32,
    /// Iterative-refinement steps on the final working set.
    pub refine: usize,
    /// Linear-dependence test of a new normal (relative, `P` metric; the
    /// crate uses [`DEPENDENT`]).
    pub dep_tol: f64,
}

/// The dual active-set solver and its workspace for up to `cap_n`
/// variables and `cap_ids` constraint ids.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    cap_n: usize,
    n: usize,
    settings: Settings,
    /// `P`, then its Cholesky factor (row-major `n x n`, lower).
    chol: Vec<f64>,
    /// `L^-1` row-major.
    linv: Vec<f64>,
    factored: bool,
    iterations: u32,
    fac: Factor,
    x: Vec<f64>,
    dv: Vec<f64>,
    z: Vec<f64>,
    rdir: Vec<f64>,
    w: Vec<f64>,
    b: Vec<f64>,
    res: Vec<f64>,
    in_set: Vec<bool>,
}

impl ActiveSet {
    /// Workspace for up to `cap_n` variables and `cap_ids` constraint ids.
    pub fn new(cap_n: usize, cap_ids: usize, settings: Settings) -> Self {
        let v = || vec![0.0; cap_n];
        ActiveSet {
            cap_n,
            n: 0,
            settings,
            chol: vec![0.0; cap_n * cap_n],
            linv: vec![0.0; cap_n * cap_n],
            factored: false,
            iterations: 0,
            fac: Factor::new(cap_n),
            x: v(),
            dv: v(),
            z: v(),
            rdir: v(),
            w: v(),
            b: v(),
            res: v(),
            in_set: vec![false; cap_ids],
        }
    }

    /// Largest number of variables.
    pub fn cap_n(&self) -> usize {
        self.cap_n
    }
    /// Largest number of constraint ids.
    pub fn cap_ids(&self) -> usize {
        self.in_set.len()
    }
    /// Whether a positive definite `P` is factored (for the next `solve`).
    pub fn is_factored(&self) -> bool {
        self.factored
    }
    /// Working-set changes of the last solve.
    pub fn last_iterations(&self) -> u32 {
        self.iterations
    }
    /// Primal solution of the last solve (`n` entries).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }
    /// Constraint ids of the final working set.
    pub fn active(&self) -> &[usize] {
        &self.fac.active[..self.fac.q]
    }
    /// Their multipliers (`P x + g = sum_k u_k n_k`, `u_k >= 0` for
    /// inequalities), in the order of [`ActiveSet::active`].
    pub fn multipliers(&self) -> &[f64] {
        &self.fac.u[..self.fac.q]
    }

    /// Factor the `n x n` matrix `P` that `fill` writes into a zeroed
    /// row-major buffer (the lower triangle is read); false if `P` is not
    /// positive definite or `n` exceeds the capacity.
    pub fn factor(&mut self, n: usize, fill: impl FnOnce(&mut [f64])) -> bool {
        self.factored = false;
        if n > self.cap_n {
            return false;
        }
        self.n = n;
        let chol = &mut self.chol[..n * n];
        chol.fill(0.0);
        fill(chol);
        if cholesky_in_place(chol, n, n).is_err() {
            return false;
        }
        // L X = I column by column; X row-major into linv.
        let (l, x) = (&self.chol, &mut self.linv[..n * n]);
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

    /// Solve with the factored `P`, the linear term `g` and the constraints
    /// `c`, starting from the working-set guess `warm` (ids; empty: cold).
    /// Never panics on data; `c.n_ids()` beyond the capacity, or no factored
    /// `P`, is `NotConvex`.
    pub fn solve<C: Constraints>(&mut self, c: &mut C, g: &[f64], warm: &[usize]) -> Report {
        let mut rep = Report::default();
        self.iterations = 0;
        let n = self.n;
        if !self.factored || c.n_ids() > self.in_set.len() || g.len() < n {
            rep.status = Status::NotConvex;
            return rep;
        }
        if g[..n].iter().any(|v| !v.is_finite()) {
            rep.status = Status::NumericalError;
            return rep;
        }
        self.fac.reset(n, &self.linv);
        self.in_set[..c.n_ids()].fill(false);
        match self.warm_start(c, g, warm) {
            Ok((added, dropped)) => {
                rep.warm_added = added;
                rep.warm_dropped = dropped;
            }
            Err(st) => {
                rep.status = st;
                return rep;
            }
        }
        let mut zero_steps = 0;
        let mut iter = 0u32;
        loop {
            if !self.x[..n].iter().all(|v| v.is_finite()) {
                rep.status = Status::NumericalError;
                break;
            }
            let Some(p) = c.most_violated(&self.x[..n], &self.in_set, zero_steps > n) else {
                break;
            };
            if let Err(st) = self.add_violated(c, p, &mut iter, &mut zero_steps) {
                rep.status = st;
                break;
            }
        }
        if rep.status == Status::Solved {
            for _ in 0..self.settings.refine {
                self.refine(c, g);
            }
        }
        rep.iterations = iter;
        self.iterations = iter;
        rep
    }

    /// `dv = J^T n_id`.
    fn jt_normal<C: Constraints>(&mut self, c: &C, id: usize) {
        let n = self.n;
        for i in 0..n {
            let col = self.fac.col(i);
            let mut s = 0.0;
            c.for_each(id, |j, v| s += v * col[j]);
            self.dv[i] = s;
        }
    }

    /// Add `id` to the factorisation without moving; false if dependent.
    fn add_independent<C: Constraints>(&mut self, c: &C, id: usize) -> bool {
        self.jt_normal(c, id);
        let (tail, all) = self.fac.split_norms(&self.dv);
        if !(tail > self.settings.dep_tol * self.settings.dep_tol * all) || self.fac.q == self.n {
            return false;
        }
        self.fac.add(id, 0.0, &mut self.dv);
        self.in_set[id] = true;
        true
    }

    /// Minimiser on the working set and its multipliers (see [`eqp`]).
    fn equality_solution<C: Constraints>(&mut self, c: &C, g: &[f64]) {
        for k in 0..self.fac.q {
            self.b[k] = c.bound(self.fac.active[k]);
        }
        let t = (&mut self.w, &mut self.rdir, &mut self.dv);
        eqp(&self.fac, &g[..self.n], &self.b, t.0, t.1, &mut self.x, t.2);
        let q = self.fac.q;
        self.fac.u[..q].copy_from_slice(&self.dv[..q]);
    }

    /// Put equalities and the warm set into the working set, then remove
    /// negative multipliers. Returns how many warm members entered and
    /// whether any had to leave; Err if dependent equalities disagree.
    fn warm_start<C: Constraints>(
        &mut self,
        c: &C,
        g: &[f64],
        warm: &[usize],
    ) -> Result<(usize, bool), Status> {
        let mut skipped_eq = false;
        c.equalities(|id| {
            if c.bound(id).is_finite() && !self.add_independent(c, id) {
                skipped_eq = true;
            }
        });
        if skipped_eq {
            // A dependent equality must hold wherever the others do.
            self.equality_solution(c, g);
            let mut bad = false;
            c.equalities(|id| {
                let b = c.bound(id);
                if !self.in_set[id]
                    && b.is_finite()
                    && (c.dot(id, &self.x) - b).abs() > EQ_TOL * (1.0 + b.abs())
                {
                    bad = true;
                }
            });
            if bad {
                return Err(Status::Infeasible);
            }
        }
        let mut added = 0;
        for &id in warm {
            let live = id < c.n_ids() && !self.in_set[id] && !c.is_equality(id);
            if live && c.bound(id).is_finite() && self.add_independent(c, id) {
                added += 1;
            }
        }
        let mut dropped = false;
        loop {
            self.equality_solution(c, g);
            let mut worst = (0.0, usize::MAX);
            for k in 0..self.fac.q {
                let id = self.fac.active[k];
                if !c.is_equality(id) && self.fac.u[k] < worst.0 {
                    worst = (self.fac.u[k], k);
                }
            }
            if worst.1 == usize::MAX {
                break;
            }
            let id = self.fac.drop(worst.1);
            self.in_set[id] = false;
            dropped = true;
        }
        Ok((added, dropped))
    }

    /// Add the violated constraint `p`: full and partial steps, with
    /// removals, until `p` is in the working set. Counts changes in `iter`.
    fn add_violated<C: Constraints>(
        &mut self,
        c: &C,
        p: usize,
        iter: &mut u32,
        zero_steps: &mut usize,
    ) -> Result<(), Status> {
        let n = self.n;
        let mut u_plus = 0.0;
        loop {
            if *iter >= self.settings.max_iter {
                return Err(Status::MaxIterations);
            }
            *iter += 1;
            self.jt_normal(c, p);
            let q = self.fac.q;
            self.fac.primal_dir(&self.dv, &mut self.z[..n]);
            self.fac.dual_dir(&self.dv, &mut self.rdir);
            // Dual step limit: the first inequality member whose multiplier
            // reaches zero (smallest position on ties).
            let rmax = self.rdir[..q].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            let (mut t1, mut l) = (f64::INFINITY, usize::MAX);
            for k in 0..q {
                let rk = self.rdir[k];
                if rk > DUAL_ZERO * rmax && !c.is_equality(self.fac.active[k]) {
                    let t = self.fac.u[k].max(0.0) / rk;
                    if t < t1 {
                        t1 = t;
                        l = k;
                    }
                }
            }
            let (tail, all) = self.fac.split_norms(&self.dv);
            let sp = c.dot(p, &self.x) - c.bound(p);
            let t2 = if tail > self.settings.dep_tol * self.settings.dep_tol * all && q < n {
                (-sp / tail).max(0.0)
            } else {
                f64::INFINITY
            };
            if t1.is_infinite() && t2.is_infinite() {
                return Err(Status::Infeasible);
            }
            let t = t1.min(t2);
            if !t.is_finite() {
                return Err(Status::NumericalError);
            }
            *zero_steps = if t == 0.0 { *zero_steps + 1 } else { 0 };
            if t2.is_finite() && t > 0.0 {
                for (xk, zk) in self.x[..n].iter_mut().zip(&self.z) {
                    *xk += t * zk;
                }
            }
            for k in 0..q {
                self.fac.u[k] -= t * self.rdir[k];
            }
            u_plus += t;
            if t2 <= t1 {
                self.fac.add(p, u_plus, &mut self.dv);
                self.in_set[p] = true;
                return Ok(());
            }
            self.fac.u[l] = 0.0;
            let id = self.fac.drop(l);
            self.in_set[id] = false;
        }
    }

    /// One step of iterative refinement on the working set's KKT system:
    /// the residuals `P x + g - N u` and `b - N^T x` in, the correction from
    /// the same factorisation out. An ill-conditioned `P` (a Gauss-Newton
    /// `J_r^T J_r`) leaves the first solution with stationarity errors of
    /// ~1e-7 relative; one step brings them to rounding level.
    fn refine<C: Constraints>(&mut self, c: &C, g: &[f64]) {
        let (n, q) = (self.n, self.fac.q);
        self.res[..n].copy_from_slice(&g[..n]);
        c.add_px(&self.x[..n], &mut self.res[..n]);
        for k in 0..q {
            let (id, u) = (self.fac.active[k], self.fac.u[k]);
            let res = &mut self.res;
            c.for_each(id, |j, v| res[j] -= u * v);
            self.b[k] = c.bound(id) - c.dot(id, &self.x);
        }
        let t = (&mut self.w, &mut self.rdir, &mut self.dv);
        eqp(
            &self.fac,
            &self.res[..n],
            &self.b,
            t.0,
            t.1,
            &mut self.z,
            t.2,
        );
        for j in 0..n {
            self.x[j] += self.z[j];
        }
        for k in 0..q {
            let u = self.fac.u[k] + self.dv[k];
            let eq = c.is_equality(self.fac.active[k]);
            self.fac.u[k] = if eq { u } else { u.max(0.0) };
        }
    }
}
