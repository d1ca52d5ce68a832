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
