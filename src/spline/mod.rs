//! Clamped B-splines: exact derivatives and sparse coefficient maps.
//!
//! The gait OCP (Sec. IV of the paper) and the step planner describe curves
//! in time as B-splines. A clamped spline of degree `p` with `n`
//! coefficients passes through its first and last coefficient, and each
//! point in time depends on only `p + 1` of them, so the map from
//! coefficients to values (or to any derivative) at a set of times is a
//! banded sparse matrix ([`BasisMatrix`]). The default degree 5 makes the
//! 4th derivative continuous, which the SEA chain needs (motor torque uses
//! link torque up to its 2nd derivative, which uses `y` up to its 4th).
//!
//! Two independent evaluations are provided on purpose: [`BSpline::eval`]
//! runs de Boor's algorithm on differenced coefficients, while
//! [`BSpline::basis`] (and [`BasisMatrix`] built from it) evaluates the basis
//! functions by the Cox–de Boor recurrence and raises derivative order by the
//! basis-derivative recurrence. The tests check one against the other.
//!
//! ## Memory allocation
//! Only the constructors and [`BSpline::basis_matrix`] allocate;
//! [`BSpline::eval`], [`BSpline::basis`], [`BSpline::basis_ders`] and
//! [`BasisMatrix::mul`] work on the caller's buffers or the stack.
mod basis_matrix;
mod bspline;
mod error;

pub use basis_matrix::BasisMatrix;
pub use bspline::{BSpline, MAX_DEGREE};
pub use error::SplineError;
