//! How a sparse QP solve ended, what it did, and why setup was refused.
use thiserror::Error;

/// How [`SparseQp::solve`](super::SparseQp::solve) ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SparseQpStatus {
    /// Not solved yet.
    #[default]
    Unsolved,
    /// KKT conditions certified to `tol` (by the active-set method, possibly
    /// started from the fallback's active set).
    Solved,
    /// The clarabel fallback stopped early (iterations, lack of progress)
    /// with a finite, uncertified iterate.
    Inaccurate,
    /// The constraints are inconsistent (clarabel's certificate).
    PrimalInfeasible,
    /// The objective is unbounded below on the feasible set.
    DualInfeasible,
    /// The active-set method hit `max_iter` and no fallback is enabled.
    MaxIterations,
    /// Factorisation or refinement failed and no fallback could help.
    NumericalError,
}

impl SparseQpStatus {
    /// A certified solution.
    pub fn is_solved(self) -> bool {
        self == SparseQpStatus::Solved
    }
    /// An infeasibility certificate (primal or dual).
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            SparseQpStatus::PrimalInfeasible | SparseQpStatus::DualInfeasible
        )
    }
}

/// What the last solve did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SparseQpInfo {
    /// How it ended.
    pub status: SparseQpStatus,
    /// Active-set iterations (linear solves with one active set each).
    pub iterations: u32,
    /// Numeric KKT factorisations (an unchanged matrix and active set, as in
    /// a second-order correction, reuses the last one).
    pub factorisations: u32,
    /// Triangular solves with the factor (iterative refinement's included).
    pub solves: u32,
    /// The active-set iteration failed and the augmented Lagrangian
    /// repair ran (its Newton steps count in `iterations` and
    /// `factorisations`).
    pub repaired: bool,
    /// The active-set iteration stopped at `interior_after` iterations and
    /// the interior-point stage ran (its iterations count in `iterations`
    /// and `factorisations` too).
    pub interior: bool,
    /// Interior-point iterations.
    pub interior_iterations: u32,
    /// The interior point's answer was polished by the active set.
    pub polished: bool,
    /// The clarabel fallback ran.
    pub fallback: bool,
    /// Interior-point iterations of the fallback.
    pub fallback_iterations: u32,
    /// Rows in the final active set (equalities included).
    pub active: usize,
    /// Rows whose activity changed from the warm start to the final set.
    pub changes: usize,
    /// Largest KKT residual of the certificate (relative, as `tol`).
    pub kkt_error: f64,
}

/// Why [`SparseQp::new`](super::SparseQp::new) refused its data.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SparseQpError {
    /// A setting is out of range.
    #[error("invalid sparse QP setting `{field}` = {value}: {reason}")]
    InvalidSetting {
        /// Field name in `SparseQpSettings`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A pattern has the wrong size or shape.
    #[error("sparse QP matrix `{matrix}`: entry ({row}, {col}) {reason}")]
    Pattern {
        /// `"P"` or `"A"`.
        matrix: &'static str,
        /// Row of the offending entry (or the pattern's row count).
        row: usize,
        /// Column of the offending entry (or the pattern's column count).
        col: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The symbolic factorisation or clarabel's setup failed.
    #[error("sparse QP setup: {0}")]
    Setup(String),
}
