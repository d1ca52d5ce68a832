//! Errors of the gait OCP setup (settings, configuration files, primitives).
use crate::spline::SplineError;
use crate::sqp::SqpError;
use thiserror::Error;

/// Why a gait OCP could not be set up, or a file not read.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GaitError {
    /// A setting is out of range or contradicts another.
    #[error("gait setting `{field}` = {value}: {reason}")]
    InvalidSetting {
        /// Field of [`super::GaitSettings`].
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is required.
        reason: String,
    },
    /// A configuration or primitive file is malformed.
    #[error("{file}: {field}: {reason}")]
    File {
        /// File path as given.
        file: String,
        /// Offending field (or `-` for the whole file).
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The initial guess cannot be evaluated (e.g. the step is longer than the legs reach).
    #[error("initial guess not evaluable at t = {t} s: {reason}")]
    Unreachable {
        /// Time of the first bad grid point [s].
        t: f64,
        /// What failed.
        reason: String,
    },
    /// A spline could not be built.
    #[error(transparent)]
    Spline(#[from] SplineError),
    /// The SQP rejected the problem.
    #[error(transparent)]
    Sqp(#[from] SqpError),
}
