//! Typed errors of the control module.
use super::qp::QpError;
use thiserror::Error;

/// Why a controller, design or SEA loop could not be set up or evaluated.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// A matrix that must be symmetric positive definite is not.
    #[error("{what}: not symmetric positive definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveDefinite {
        /// Which matrix (e.g. "joint stiffness K").
        what: &'static str,
        /// Its smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
    },
    /// A matrix that must be invertible is (numerically) singular.
    #[error("{what}: singular (reciprocal condition {rcond:e})")]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// Estimated reciprocal condition number.
        rcond: f64,
    },
    /// An input contains NaN or infinity.
    #[error("{field}[{index}] is not finite")]
    NonFinite {
        /// Input field.
        field: &'static str,
        /// First bad entry.
        index: usize,
    },
    /// An input slice has the wrong length.
    #[error("{field}: expected {expected} entries, got {got}")]
    WrongSize {
        /// Input field.
        field: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A setting is out of its admissible range.
    #[error("setting {field} = {value}: {reason}")]
    BadSetting {
        /// Setting name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The QP could not be set up.
    #[error(transparent)]
    Qp(#[from] QpError),
}

/// `Err(NonFinite)` naming the first non-finite entry of `v`.
pub fn check_finite(field: &'static str, v: &[f64]) -> Result<(), ControlError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(ControlError::NonFinite { field, index }),
        None => Ok(()),
    }
}

/// `Err(BadSetting)` unless `lo <= value <= hi` and finite.
pub fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    reason: &'static str,
) -> Result<(), ControlError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ControlError::BadSetting {
            field,
            value,
            reason,
        })
    }
}
