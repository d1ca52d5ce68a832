//! [`SparseQp`]: `min 0.5 x^T P x + q^T x  s.t.  l <= A x <= u` by a
//! primal-dual active-set method on the fixed-pattern KKT system of
//! `Kkt` (`kkt.rs`), warm-started from the previous solve's active set,
//! certified on the QP's own KKT conditions, with clarabel as fallback.
use super::fallback::{Fallback, FallbackOutcome};
use super::kkt::Kkt;
use super::settings::SparseQpSettings;
use super::status::{SparseQpError, SparseQpInfo, SparseQpStatus};
use crate::sqp::CscPattern;

mod alm;
mod ipm;

/// Activity of a row in the working set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    /// `y_k = 0`.
    Off,
    /// `A_k x = u_k`, `y_k >= 0`.
    Upper,
    /// `A_k x = l_k`, `y_k <= 0`.
    Lower,
    /// `l_k = u_k`: always active, `y_k` free.
    Equal,
}

/// A sparse convex QP solved by a primal-dual active-set method.
///
/// Every row `k` of `A` is two-sided, `l_k <= A_k x <= u_k`, with
/// `-inf`/`+inf` for an absent side and `l_k = u_k` for an equality. The
/// multipliers `y` satisfy `P x + q + A^T y = 0`, `y_k >= 0` at an active
/// upper side and `y_k <= 0` at an active lower side (the SQP's and
/// Ipopt's sign convention).
///
/// Each iteration solves the KKT system of the current active set (one
/// numeric refactorisation on the fixed pattern), then releases active rows
/// whose multiplier has the wrong sign and adds violated rows at the
/// violated side (Hintermüller-Ito-Kunisch); it ends when the set is
/// unchanged. The last solve's active set is kept, so the next solve (the
/// next SQP iteration, or a re-solve with new bounds) starts from it. The
/// result is accepted only if the QP's KKT conditions hold to `tol`;
/// otherwise, or at `max_iter`, a proximal augmented Lagrangian method with
/// semismooth Newton steps and an exact line search (`solver/alm.rs`,
/// globally convergent, on the same KKT pattern) solves it from the last
/// iterate, and only if that fails too does clarabel solve the same QP,
/// its active set seeding a final active-set pass.
///
/// ## Memory allocation
/// Everything (the KKT pattern and its symbolic factorisation, the clarabel
/// fallback, all vectors) is allocated in [`SparseQp::new`]; `update_*` and
/// `solve` allocate nothing of their own (clarabel's `solve`, when the
/// fallback runs, is outside our control).
pub struct SparseQp {
    n: usize,
    r: usize,
    settings: SparseQpSettings,
    p_pat: CscPattern,
    a_pat: CscPattern,
    p: Vec<f64>,
    a: Vec<f64>,
    /// `A` with every row scaled to unit infinity norm (what the KKT
    /// matrix holds), and the row scales `rs`: `y_k = rs_k yhat_k`.
    a_s: Vec<f64>,
    rs: Vec<f64>,
    /// `a` changed since `a_s` was computed.
    a_dirty: bool,
    q: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    side: Vec<Side>,
    start: Vec<Side>,
    good_side: Vec<Side>,
    /// Candidate changes of one active-set update (score, row, new side).
    cand: Vec<(f64, usize, Side)>,
    /// Rows whose change alone made the working set inconsistent.
    tabu: Vec<bool>,
    kkt: Kkt,
    /// The factorisation matches `p`, `a` and `side`.
    factored: bool,
    /// `x`, `y` come from a consistent working set of this solve.
    fresh: bool,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    ax: Vec<f64>,
    grad: Vec<f64>,
    x_fb: Vec<f64>,
    y_fb: Vec<f64>,
    fallback: Option<Fallback>,
    /// The augmented Lagrangian repair's workspace.
    alm: alm::AlmWork,
    /// The interior-point stage's workspace.
    ipm_work: ipm::IpmWork,
    info: SparseQpInfo,
    /// Low-rank columns of `P` (n per slot) and their signs.
    lr: Vec<f64>,
    lr_sign: Vec<f64>,
}

impl std::fmt::Debug for SparseQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseQp")
            .field("n", &self.n)
            .field("rows", &self.r)
            .field("kkt", &self.kkt)
            .finish()
    }
}

impl SparseQp {
    /// Set up for `P` (the upper triangle's pattern, n x n, diagonal
    /// optional) and `A` (r x n), with row bounds `l`, `u` (length r,
    /// `l_k <= u_k`, infinite where absent; which sides are finite and
    /// which rows are equalities is fixed from here on). Values start at
    /// zero (`P`, `A`, `q`): load them with the `update_*` methods.
    pub fn new(
        p: CscPattern,
        a: CscPattern,
        l: &[f64],
        u: &[f64],
        settings: SparseQpSettings,
    ) -> Result<Self, SparseQpError> {
        Self::with_low_rank(p, a, l, u, &[], settings)
    }

    /// As [`SparseQp::new`], with a low-rank term `sum_i sign_i l_i l_i^T`
    /// of `P` in `slot_sign.len()` slots (values by
    /// [`SparseQp::update_low_rank`], zero until then). `P` plus the
    /// negative-sign terms must stay positive definite. The clarabel
    /// fallback does not take the term: it must be off.
    pub fn with_low_rank(
        p: CscPattern,
        a: CscPattern,
        l: &[f64],
        u: &[f64],
        slot_sign: &[f64],
        settings: SparseQpSettings,
    ) -> Result<Self, SparseQpError> {
        settings.validate()?;
        if !slot_sign.is_empty() && settings.fallback {
            return Err(SparseQpError::Setup(
                "a low-rank term of P needs the clarabel fallback off".into(),
            ));
        }
        check_data(&p, &a, l, u)?;
        let (n, r) = (p.ncols(), a.nrows());
        let side: Vec<Side> = (0..r)
            .map(|k| if l[k] == u[k] { Side::Equal } else { Side::Off })
            .collect();
        let kkt = Kkt::new(&p, &a, slot_sign).map_err(SparseQpError::Setup)?;
        let k = slot_sign.len();
        let fallback = if settings.fallback {
            let eq: Vec<bool> = side.iter().map(|&s| s == Side::Equal).collect();
            let lo: Vec<bool> = l.iter().map(|v| v.is_finite()).collect();
            let hi: Vec<bool> = u.iter().map(|v| v.is_finite()).collect();
            let f = Fallback::new(
                &p,
                &a,
                &eq,
                &lo,
                &hi,
                settings.fallback_max_iter,
                settings.fallback_tol,
            );
            Some(f.map_err(SparseQpError::Setup)?)
        } else {
            None
        };
        Ok(SparseQp {
            n,
            r,
            p: vec![0.0; p.nnz()],
            a: vec![0.0; a.nnz()],
            a_s: vec![0.0; a.nnz()],
            rs: vec![1.0; r],
            a_dirty: true,
            q: vec![0.0; n],
            l: l.to_vec(),
            u: u.to_vec(),
            start: side.clone(),
            good_side: side.clone(),
            cand: Vec::with_capacity(r),
            tabu: vec![false; r],
            side,
            kkt,
            factored: false,
            fresh: false,
            rhs: vec![0.0; n + r + k],
            sol: vec![0.0; n + r + k],
            lr: vec![0.0; n * k],
            lr_sign: slot_sign.to_vec(),
            x: vec![0.0; n],
            y: vec![0.0; r],
            ax: vec![0.0; r],
            grad: vec![0.0; n],
            x_fb: vec![0.0; n],
            y_fb: vec![0.0; r],
            fallback,
            alm: alm::AlmWork::new(n, r),
            ipm_work: ipm::IpmWork::new(n, r),
            info: SparseQpInfo::default(),
            settings,
            p_pat: p,
            a_pat: a,
        })
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of rows of `A`.
    pub fn rows(&self) -> usize {
        self.r
    }
    /// Nonzeros of the KKT factor (fill-in included): the per-iteration cost.
    pub fn factor_nnz(&self) -> usize {
        self.kkt.nnz_l()
    }

    /// New values of `P` (on its pattern).
    pub fn update_p(&mut self, p: &[f64]) {
        self.p.copy_from_slice(p);
        self.factored = false;
    }
    /// New values of `A` (on its pattern).
    pub fn update_a(&mut self, a: &[f64]) {
        self.a.copy_from_slice(a);
        self.factored = false;
        self.a_dirty = true;
    }
    /// New low-rank columns (n per slot, slot by slot; zero for an
    /// unused slot).
    pub fn update_low_rank(&mut self, cols: &[f64]) {
        self.lr.copy_from_slice(cols);
        self.factored = false;
    }
    /// New linear term.
    pub fn update_q(&mut self, q: &[f64]) {
        self.q.copy_from_slice(q);
    }
    /// New row bounds; a finite side must stay finite, an infinite side
    /// infinite and an equality an equality (the fallback's cones are
    /// fixed), which the values are clamped to otherwise.
    pub fn update_bounds(&mut self, l: &[f64], u: &[f64]) {
        for k in 0..self.r {
            if self.side[k] == Side::Equal {
                // An equality keeps its one value.
                self.l[k] = l[k];
                self.u[k] = l[k];
            } else {
                self.l[k] = l[k];
                self.u[k] = u[k];
            }
        }
    }

    /// Bounds of row `k` may be changed in place (the SQP adapter writes
    /// them directly).
    pub(crate) fn bounds_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.l, &mut self.u)
    }
    /// Linear term in place.
    pub(crate) fn q_mut(&mut self) -> &mut [f64] {
        &mut self.q
    }
    /// `A`'s values in place (invalidates the factorisation).
    pub(crate) fn a_mut(&mut self) -> &mut [f64] {
        self.factored = false;
        self.a_dirty = true;
        &mut self.a
    }

    /// Forget the active set: the next solve starts from the equalities.
    pub fn cold_start(&mut self) {
        for s in &mut self.side {
            if *s != Side::Equal {
                *s = Side::Off;
            }
        }
        self.factored = false;
    }

    /// Start the next solve from the rows whose multiplier in `y` exceeds
    /// `thr` in magnitude (upper side for positive, lower for negative;
    /// a side that is infinite is not activated).
    pub fn warm_start_multipliers(&mut self, y: &[f64], thr: f64) {
        for k in 0..self.r {
            if self.side[k] == Side::Equal {
                continue;
            }
            self.side[k] = if y[k] > thr && self.u[k].is_finite() {
                Side::Upper
            } else if y[k] < -thr && self.l[k].is_finite() {
                Side::Lower
            } else {
                Side::Off
            };
        }
        self.factored = false;
    }

    /// The primal solution of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// The row multipliers of the last solve.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// What the last solve did.
    pub fn info(&self) -> &SparseQpInfo {
        &self.info
    }

    /// Solve from the kept active set; never errors, see the status.
    pub fn solve(&mut self) -> SparseQpStatus {
        if self.a_dirty {
            self.scale_rows();
        }
        self.start.copy_from_slice(&self.side);
        self.info = SparseQpInfo::default();
        self.fresh = false;
        self.kkt.take_solves();
        let ia = self.settings.interior_after;
        let first = if ia > 0 {
            ia.min(self.settings.max_iter)
        } else {
            self.settings.max_iter
        };
        let mut status = self.active_set(first, ia > 0);
        if status != SparseQpStatus::Solved && ia > 0 {
            self.info.interior = true;
            status = self.ipm();
        }
        if status != SparseQpStatus::Solved {
            self.info.repaired = true;
            if !self.x.iter().chain(&self.y).all(|v| v.is_finite()) {
                self.x.fill(0.0);
                self.y.fill(0.0);
            }
            status = self.alm();
        }
        if status != SparseQpStatus::Solved && self.fallback.is_some() {
            status = self.run_fallback();
        }
        self.info.status = status;
        self.info.solves = self.kkt.take_solves();
        self.info.active = self.side.iter().filter(|&&s| s != Side::Off).count();
        self.info.changes = self
            .side
            .iter()
            .zip(&self.start)
            .filter(|(a, b)| a != b)
            .count();
        status
    }

    /// Row equilibration of the KKT matrix: each row of `A` scaled to unit
    /// infinity norm. Without it a transcription whose rows are small
    /// against `P` (hanging chain N = 1000: `|A_k| ~ 4e-3`, `|P| ~ 1e5`)
    /// has a Schur complement `A P^-1 A^T` down to 1e-11, below the dual
    /// regularisation, and refinement stalls at a relative residual of
    /// 3e-6 (every QP then went to clarabel, 100 iterations each).
    fn scale_rows(&mut self) {
        self.rs.fill(0.0);
        let rows = self.a_pat.rowval();
        for (e, &v) in self.a.iter().enumerate() {
            let k = rows[e];
            self.rs[k] = self.rs[k].max(v.abs());
        }
        for s in &mut self.rs {
            *s = if *s > 0.0 && s.is_finite() {
                1.0 / *s
            } else {
                1.0
            };
        }
        for (e, &v) in self.a.iter().enumerate() {
            self.a_s[e] = v * self.rs[rows[e]];
        }
        self.a_dirty = false;
        self.factored = false;
    }

    /// The active-set iterations, at most `max_iter`; with `stall_exit`,
    /// a stall of the candidate count (a crawl) ends them instead of
    /// throttling the changes.
    fn active_set(&mut self, max_iter: u32, stall_exit: bool) -> SparseQpStatus {
        // Fewest candidate changes so far and iterations without a new low:
        // after `STALL` such iterations, one change per iteration.
        let (mut best, mut stall) = (usize::MAX, 0);
        let mut have_good = false;
        let mut cold_tried = false;
        self.tabu.fill(false);
        // Changes allowed per iteration: all, until a stall or an
        // inconsistent set halves it; a consistent step doubles it again.
        let (mut limit, mut made) = (usize::MAX, 0usize);
        for _ in 0..max_iter {
            let Ok(res) = self.solve_working_set() else {
                return SparseQpStatus::NumericalError;
            };
            let scale = 1.0 + inf_norm(&self.rhs);
            let bad = !(res <= INCONSISTENT * scale);
            if bad && !have_good && cold_tried {
                // The equalities alone are inconsistent too (singular: a
                // vertex QP whose Hessian has no curvature on the states).
                // Accepting that solution as the last consistent one led
                // 40 iterations astray; the repair starts from the kept x.
                return SparseQpStatus::MaxIterations;
            }
            if bad && !have_good && !cold_tried {
                // The warm start itself is inconsistent (dependent rows with
                // conflicting sides, e.g. a seed from an interior-point
                // solution that marks both a state bound and the dynamics
                // that fix it): start over from the equalities alone.
                cold_tried = true;
                self.cold_start();
                continue;
            }
            if !res.is_finite() {
                return SparseQpStatus::NumericalError;
            }
            if bad && have_good {
                // The working set is inconsistent (dependent rows with
                // conflicting sides): back to the last consistent one, and
                // from now on one change per iteration.
                self.revert_to_good(made);
                limit = (made / 2).max(1);
            } else {
                if limit != usize::MAX {
                    limit = limit.saturating_mul(2);
                }
                self.accept_solution();
                have_good = true;
            }
            if stall >= STALL && stall_exit {
                return SparseQpStatus::MaxIterations;
            }
            if stall >= STALL {
                limit = (made / 2).max(1);
                stall = 0;
            }
            let cand;
            (cand, made) = self.update_active_set(limit);
            if cand < best {
                (best, stall) = (cand, 0);
            } else {
                stall += 1;
            }
            if cand == 0 {
                return if self.certify() {
                    SparseQpStatus::Solved
                } else {
                    SparseQpStatus::NumericalError
                };
            }
            self.factored = false;
        }
        SparseQpStatus::MaxIterations
    }

    /// One KKT solve for the current working set (refactorising first if
    /// the matrix or the set changed); returns the refined residual.
    fn solve_working_set(&mut self) -> Result<f64, ()> {
        if !self.factored {
            let side = &self.side;
            self.kkt
                .assemble(&self.p, &self.a_s, &self.lr, |k| side[k] != Side::Off);
            self.kkt
                .factor(self.settings.static_reg, self.settings.dual_reg)
                .map_err(|_| ())?;
            self.info.factorisations += 1;
            self.factored = true;
        }
        self.info.iterations += 1;
        let n = self.n;
        for j in 0..n {
            self.rhs[j] = -self.q[j];
        }
        for k in 0..self.r {
            self.rhs[n + k] = self.rs[k]
                * match self.side[k] {
                    Side::Off => 0.0,
                    Side::Upper => self.u[k],
                    Side::Lower | Side::Equal => self.l[k],
                };
        }
        Ok(self.kkt.solve(
            &self.rhs,
            &mut self.sol,
            self.settings.refine_steps,
            self.settings.refine_tol,
        ))
    }

    /// Back to the last consistent working set; a single change (`made`
    /// = 1) that alone broke the set is not tried again in this solve.
    fn revert_to_good(&mut self, made: usize) {
        if made == 1 {
            if let Some(k) = (0..self.r).find(|&k| self.side[k] != self.good_side[k]) {
                self.tabu[k] = true;
            }
        }
        self.side.copy_from_slice(&self.good_side);
    }

    /// The last solve's `(x, y)` (multipliers unscaled) become the
    /// iterate, and its working set the last consistent one.
    fn accept_solution(&mut self) {
        let n = self.n;
        self.x.copy_from_slice(&self.sol[..n]);
        for k in 0..self.r {
            self.y[k] = self.rs[k] * self.sol[n + k];
        }
        self.good_side.copy_from_slice(&self.side);
        self.fresh = true;
    }

    /// The primal-dual active-set rule: release active rows whose
    /// multiplier has the wrong sign, add violated inactive rows at the
    /// violated side; at most `limit` of these changes, the worst first
    /// (the safeguard against cycling and inconsistent working sets: full
    /// PDAS converges for M-matrix-like KKT systems, as OCP transcriptions
    /// mostly are, but can cycle on general ones). Returns the number of
    /// candidate changes and the number made.
    fn update_active_set(&mut self, limit: usize) -> (usize, usize) {
        self.ax.fill(0.0);
        self.a_pat.mul_add(&self.a, &self.x, &mut self.ax);
        let tol = self.settings.tol;
        let ymax = inf_norm(&self.y);
        let td = tol * (1.0 + ymax);
        self.cand.clear();
        for k in 0..self.r {
            let (ax, l, u, y) = (self.ax[k], self.l[k], self.u[k], self.y[k]);
            let (new, score) = match self.side[k] {
                Side::Upper if y < -td => (Side::Off, -y / (1.0 + ymax)),
                Side::Lower if y > td => (Side::Off, y / (1.0 + ymax)),
                Side::Off if ax > u + tol * (1.0 + u.abs()) => {
                    (Side::Upper, (ax - u) / (1.0 + u.abs()))
                }
                Side::Off if ax < l - tol * (1.0 + l.abs()) => {
                    (Side::Lower, (l - ax) / (1.0 + l.abs()))
                }
                _ => continue,
            };
            if self.tabu[k] {
                continue;
            }
            self.cand.push((score, k, new));
        }
        let nc = self.cand.len();
        if nc > limit {
            self.cand
                .select_nth_unstable_by(limit - 1, |a, b| b.0.total_cmp(&a.0));
        }
        let made = nc.min(limit);
        for &(_, k, new) in &self.cand[..made] {
            self.side[k] = new;
        }
        (nc, made)
    }

    /// The QP's KKT conditions at `(x, y)`, independent of the active set:
    /// stationarity, primal feasibility, dual signs and complementarity.
    fn certify(&mut self) -> bool {
        let tol = self.settings.tol;
        if !self.x.iter().chain(&self.y).all(|v| v.is_finite()) {
            self.info.kkt_error = f64::INFINITY;
            return false;
        }
        self.ax.fill(0.0);
        self.a_pat.mul_add(&self.a, &self.x, &mut self.ax);
        // grad = P x (symmetric from the upper triangle) + q + A^T y.
        let mut grad = std::mem::take(&mut self.grad);
        self.hess_mul(&self.x, &mut grad);
        grad.iter_mut().zip(&self.q).for_each(|(g, q)| *g += q);
        self.grad = grad;
        let mut scale = 1.0f64.max(inf_norm(&self.q)).max(inf_norm(&self.grad));
        let mut aty_max = 0.0f64;
        for j in 0..self.n {
            let mut s = 0.0;
            for e in self.a_pat.col(j) {
                s += self.a[e] * self.y[self.a_pat.rowval()[e]];
            }
            aty_max = aty_max.max(s.abs());
            self.grad[j] += s;
        }
        scale = scale.max(aty_max);
        let stat = inf_norm(&self.grad) / scale;
        let ymax = inf_norm(&self.y);
        let mut worst = stat;
        for k in 0..self.r {
            let (ax, l, u, y) = (self.ax[k], self.l[k], self.u[k], self.y[k]);
            let feas = ((l - ax) / (1.0 + l.abs()))
                .max((ax - u) / (1.0 + u.abs()))
                .max(0.0);
            // Complementarity: a multiplier pushes only from its own side.
            let sd = tol * (1.0 + ymax);
            let compl = if y > sd {
                (u - ax).abs() / (1.0 + u.abs())
            } else if y < -sd {
                (ax - l).abs() / (1.0 + l.abs())
            } else {
                0.0
            };
            worst = worst.max(feas).max(compl);
        }
        self.info.kkt_error = worst;
        worst <= tol
    }

    /// clarabel on the same data; its active set seeds one more active-set
    /// pass, whose certified result is preferred.
    fn run_fallback(&mut self) -> SparseQpStatus {
        let Some(fb) = self.fallback.as_mut() else {
            return SparseQpStatus::NumericalError;
        };
        self.info.fallback = true;
        let (out, it) = fb.solve(
            &self.p,
            &self.q,
            &self.a,
            &self.l,
            &self.u,
            &mut self.x_fb,
            &mut self.y_fb,
        );
        self.info.fallback_iterations = it;
        match out {
            FallbackOutcome::PrimalInfeasible => return SparseQpStatus::PrimalInfeasible,
            FallbackOutcome::DualInfeasible => return SparseQpStatus::DualInfeasible,
            FallbackOutcome::Failed => return SparseQpStatus::NumericalError,
            FallbackOutcome::Solved | FallbackOutcome::Inaccurate => {}
        }
        // Seed from the interior-point solution: multipliers well above its
        // complementarity level mark the active rows; one more active-set
        // pass then gives exact multipliers if that set is right.
        let thr = 1e-7 * (1.0 + inf_norm(&self.y_fb));
        let y_fb = std::mem::take(&mut self.y_fb);
        self.warm_start_multipliers(&y_fb, thr);
        self.y_fb = y_fb;
        if self.active_set(self.settings.max_iter, false) == SparseQpStatus::Solved {
            return SparseQpStatus::Solved;
        }
        self.x.copy_from_slice(&self.x_fb);
        self.y.copy_from_slice(&self.y_fb);
        self.certify();
        if out == FallbackOutcome::Solved {
            SparseQpStatus::Solved
        } else {
            SparseQpStatus::Inaccurate
        }
    }
}

/// Active-set iterations without fewer candidate changes than ever before
/// that switch the method to one change per iteration.
const STALL: u32 = 3;
/// A KKT solve whose refined residual stays above this (relative to the
/// right-hand side) had an inconsistent working set.
const INCONSISTENT: f64 = 1e-6;

/// The sizes and shapes `SparseQp::new` requires: `P` square and upper
/// triangular, `A` with n columns, one consistent bound pair per row.
fn check_data(p: &CscPattern, a: &CscPattern, l: &[f64], u: &[f64]) -> Result<(), SparseQpError> {
    let bad = |matrix, row, col, reason| {
        Err(SparseQpError::Pattern {
            matrix,
            row,
            col,
            reason,
        })
    };
    let n = p.ncols();
    if p.nrows() != n {
        return bad("P", p.nrows(), n, "is the size: P must be square");
    }
    if let Some((i, j)) = (0..n).find_map(|j| {
        p.col(j)
            .map(|k| p.rowval()[k])
            .find(|&i| i > j)
            .map(|i| (i, j))
    }) {
        return bad(
            "P",
            i,
            j,
            "lies below the diagonal: give the upper triangle",
        );
    }
    if a.ncols() != n {
        return bad("A", a.nrows(), a.ncols(), "is the size: A needs n columns");
    }
    let r = a.nrows();
    if l.len() != r || u.len() != r {
        return bad(
            "A",
            l.len(),
            u.len(),
            "are the bound lengths: need one per row",
        );
    }
    if let Some(k) = (0..r).find(|&k| l[k].is_nan() || u[k].is_nan() || l[k] > u[k]) {
        return bad("A", k, 0, "has inconsistent bounds (l > u or NaN)");
    }
    Ok(())
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}
