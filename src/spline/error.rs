//! Errors of the spline constructors.
use thiserror::Error;

/// Why a B-spline could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SplineError {
    /// The degree exceeds [`super::MAX_DEGREE`].
    #[error("B-spline degree {degree} exceeds the supported maximum {max}")]
    DegreeTooHigh {
        /// Requested degree.
        degree: usize,
        /// Largest supported degree.
        max: usize,
    },
    /// Fewer coefficients than a single polynomial piece needs.
    #[error("B-spline of degree {degree} needs at least {min} coefficients, got {n_coeffs}")]
    TooFewCoeffs {
        /// Requested degree.
        degree: usize,
        /// Requested number of coefficients.
        n_coeffs: usize,
        /// `degree + 1`.
        min: usize,
    },
    /// The domain is empty, reversed or not finite.
    #[error("B-spline domain [{t0}, {t1}] is invalid: {reason}")]
    BadDomain {
        /// Start of the domain.
        t0: f64,
        /// End of the domain.
        t1: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// A breakpoint is not finite, decreases, or repeats too often.
    #[error("B-spline breakpoint {index} ({value}): {reason}")]
    BadBreakpoint {
        /// Index into the breakpoint slice.
        index: usize,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
}
