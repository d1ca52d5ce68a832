//! Typed errors of problem setup (`Solver::new`, warm start).
use thiserror::Error;

/// Which user callback produced a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Callback {
    /// [`Problem::objective`](super::Problem::objective).
    Objective,
    /// [`Problem::gradient`](super::Problem::gradient).
    Gradient,
    /// [`Problem::constraints`](super::Problem::constraints).
    Constraints,
    /// [`Problem::jacobian`](super::Problem::jacobian).
    Jacobian,
    /// [`Problem::hessian`](super::Problem::hessian).
    Hessian,
    /// [`Problem::residual_jacobian`](super::Problem::residual_jacobian).
    ResidualJacobian,
    /// [`Problem::initial_point`](super::Problem::initial_point) or a warm start.
    InitialPoint,
}

/// Why a problem or settings were rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SqpError {
    /// A setting is out of range.
    #[error("invalid setting `{field}` = {value}: {reason}")]
    InvalidSetting {
        /// Field name in `SqpSettings`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The problem has no variables.
    #[error("problem `{problem}` has no variables (n = 0)")]
    EmptyProblem {
        /// Problem name.
        problem: String,
    },
    /// A lower bound exceeds its upper bound (or a bound is NaN).
    #[error(
        "problem `{problem}`: {kind} bound {index} inconsistent: lower {lower} > upper {upper}"
    )]
    InconsistentBounds {
        /// Problem name.
        problem: String,
        /// `"x"` or `"g"`.
        kind: &'static str,
        /// Index of the variable or constraint.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A supplied vector has the wrong length.
    #[error("problem `{problem}`: `{what}` has length {got}, expected {expected}")]
    DimensionMismatch {
        /// Problem name.
        problem: String,
        /// Which vector.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Supplied length.
        got: usize,
    },
    /// A callback returned NaN or infinity.
    #[error("problem `{problem}`: {callback:?} returned a non-finite value at entry {index}")]
    NonFinite {
        /// Problem name.
        problem: String,
        /// Which callback.
        callback: Callback,
        /// Entry of its output.
        index: usize,
    },
    /// The chosen Hessian mode needs a callback the problem lacks.
    #[error("problem `{problem}`: Hessian mode {mode:?} needs {needs}")]
    HessianUnavailable {
        /// Problem name.
        problem: String,
        /// The requested mode.
        mode: super::HessianMode,
        /// The missing capability.
        needs: &'static str,
    },
    /// A sparsity pattern is malformed, has the wrong size, is not lower
    /// triangular (Hessian), or misses a nonzero a callback produced.
    #[error("problem `{problem}`: {matrix} pattern entry ({row}, {col}) {reason}")]
    Pattern {
        /// Problem name.
        problem: String,
        /// `"jacobian"`, `"hessian"` or `"residual_jacobian"`.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// Clarabel refused the QP at setup.
    #[error("QP setup failed: {0}")]
    QpSetup(String),
}
