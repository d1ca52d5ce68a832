//! What the two clarabel QP wrappers (the SQP subproblem in `qp.rs` and the
//! sparse QP's fallback) share: the solver settings, the cones of the
//! equalities-first row order, and how clarabel's status and solution are
//! read.
use clarabel::solver::{DefaultSettings, DefaultSolution, SolverStatus, SupportedConeT};

/// How a clarabel solve ended, as both wrappers use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ClarabelOutcome {
    /// Solved or almost solved.
    Solved,
    /// Stopped early (iterations, lack of progress, time) with a finite iterate.
    Inaccurate,
    /// Primal infeasible (or almost).
    PrimalInfeasible,
    /// Dual infeasible, i.e. unbounded (or almost).
    DualInfeasible,
    /// Numerical failure or a non-finite iterate.
    Failed,
}

/// Settings of a solver built once and updated in place: presolve and
/// zero dropping off (either would change the pattern the updates assume).
pub(crate) fn settings(max_iter: u32, tol: f64) -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_iter,
        tol_feas: tol,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_ktratio: 1e-7,
        ..DefaultSettings::default()
    }
}

/// The zero cone over the first `n_zero` of `rows` rows (the equalities),
/// the nonnegative cone over the rest.
pub(crate) fn cones(n_zero: usize, rows: usize) -> Vec<SupportedConeT<f64>> {
    let mut cones = Vec::new();
    if n_zero > 0 {
        cones.push(SupportedConeT::ZeroConeT(n_zero));
    }
    if rows > n_zero {
        cones.push(SupportedConeT::NonnegativeConeT(rows - n_zero));
    }
    cones
}

/// The outcome of the last solve; `Solved` and `Inaccurate` only with a
/// finite `x` and `z`.
pub(crate) fn outcome(sol: &DefaultSolution<f64>) -> ClarabelOutcome {
    let out = match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => ClarabelOutcome::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return ClarabelOutcome::PrimalInfeasible
        }
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
            return ClarabelOutcome::DualInfeasible
        }
        SolverStatus::MaxIterations
        | SolverStatus::InsufficientProgress
        | SolverStatus::MaxTime => ClarabelOutcome::Inaccurate,
        _ => return ClarabelOutcome::Failed,
    };
    if sol.x.iter().chain(&sol.z).all(|v| v.is_finite()) {
        out
    } else {
        ClarabelOutcome::Failed
    }
}

/// clarabel's rows of a QP in the two-sided form `lo_k <= a_k x <= hi_k`
/// (k over the QP's constraint rows and then its variable bounds): the
/// equalities first (zero cone, `a_k x = hi_k`), then for every other k
/// its finite upper side (`a_k x + s = hi_k`) and its finite lower side
/// (`-a_k x + s = -lo_k`). Each clarabel row is `(k, sign)`. This is the
/// one place where clarabel's rows, right-hand sides and multipliers are
/// mapped to the QP's; both wrappers go through it.
#[derive(Debug, Clone)]
pub(crate) struct ConeRows {
    /// `(k, sign)` of each clarabel row, in clarabel's order.
    pub rows: Vec<(usize, f64)>,
    /// Leading rows in the zero cone.
    pub n_zero: usize,
}

impl ConeRows {
    /// Rows for `count` two-sided rows; `eq(k)` an equality, `lo(k)` /
    /// `hi(k)` a finite lower / upper side.
    pub fn new(
        count: usize,
        eq: impl Fn(usize) -> bool,
        lo: impl Fn(usize) -> bool,
        hi: impl Fn(usize) -> bool,
    ) -> Self {
        let mut rows: Vec<(usize, f64)> = (0..count).filter(|&k| eq(k)).map(|k| (k, 1.0)).collect();
        let n_zero = rows.len();
        for k in (0..count).filter(|&k| !eq(k)) {
            if hi(k) {
                rows.push((k, 1.0));
            }
            if lo(k) {
                rows.push((k, -1.0));
            }
        }
        ConeRows { rows, n_zero }
    }

    /// The cones of these rows followed by `extra` nonnegative rows.
    pub fn cones(&self, extra: usize) -> Vec<SupportedConeT<f64>> {
        cones(self.n_zero, self.rows.len() + extra)
    }

    /// Right-hand sides of these rows (the first `rows.len()` of `b`).
    pub fn rhs(&self, lo: &[f64], hi: &[f64], b: &mut [f64]) {
        for (b, &(k, s)) in b.iter_mut().zip(&self.rows) {
            *b = if s > 0.0 { hi[k] } else { -lo[k] };
        }
    }

    /// The QP's multipliers `y` (`> 0` pushing from the upper side) from
    /// clarabel's `z` (its first `rows.len()` entries).
    pub fn multipliers(&self, z: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for (&z, &(k, s)) in z.iter().zip(&self.rows) {
            y[k] += s * z;
        }
    }
}
