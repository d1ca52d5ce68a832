//! The nonlinear program the SQP solves:
//! `min f(x)  s.t.  gl <= g(x) <= gu,  xl <= x <= xu` (equalities where
//! `gl = gu`, infinite bounds as `+-f64::INFINITY` or beyond
//! [`SqpSettings::infinity`](super::SqpSettings::infinity)).
//!
//! Matrices are sparse: each has a fixed [`CscPattern`] queried once in
//! `Solver::new`, and the callbacks write only its nonzeros, in the
//! pattern's order (column by column). The defaults are dense patterns, so a
//! problem that declares nothing writes the dense column-major layout; the
//! Hessian is always the lower triangle (with the diagonal).
use super::pattern::CscPattern;

/// A nonlinear program with first derivatives and, optionally, the Hessian
/// of the Lagrangian `L = sigma f + lambda^T g` and least-squares residuals.
///
/// Callbacks write into caller-owned buffers and must not allocate on hot
/// paths; they take `&mut self` so a problem may keep its own workspace.
/// Non-finite output is detected by the solver (a typed error at setup, a
/// rejected trial point or `NumericalError` status during the solve).
pub trait Problem {
    /// Number of variables `n`.
    fn n(&self) -> usize;
    /// Number of general constraints `m`.
    fn m(&self) -> usize;
    /// Variable bounds `xl, xu` (length n) and constraint bounds `gl, gu`
    /// (length m).
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]);
    /// Default starting point (length n); a warm start overrides it.
    fn initial_point(&self, x: &mut [f64]);
    /// Objective `f(x)`.
    fn objective(&mut self, x: &[f64]) -> f64;
    /// Gradient of `f` (length n).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]);
    /// Constraint values `g(x)` (length m).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]);
    /// Structural nonzeros of the Jacobian `dg/dx` (m x n). Default: dense.
    /// Queried once, in `Solver::new`; every entry that can be nonzero
    /// anywhere must be in it.
    fn jacobian_pattern(&self) -> CscPattern {
        CscPattern::dense(self.m(), self.n())
    }
    /// Jacobian values in [`Problem::jacobian_pattern`]'s order (dense
    /// column-major `jac[i + j*m]` for the default pattern).
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]);
    /// Whether [`Problem::hessian`] is implemented.
    fn has_hessian(&self) -> bool {
        false
    }
    /// Structural nonzeros of the lower triangle (with the diagonal) of the
    /// Hessian of `sigma f + lambda^T g` (n x n). Default: dense lower triangle.
    fn hessian_pattern(&self) -> CscPattern {
        CscPattern::dense_lower(self.n())
    }
    /// Lower-triangle Hessian values of `sigma f + lambda^T g` in
    /// [`Problem::hessian_pattern`]'s order. Only called when
    /// [`Problem::has_hessian`] is true.
    fn hessian(&mut self, _x: &[f64], _sigma: f64, _lambda: &[f64], _h: &mut [f64]) {}
    /// Whether the first [`Problem::hessian`] needs a multiplier estimate:
    /// without warm-start multipliers the solver then computes one by a
    /// projected-gradient QP. A model that starts from Gauss-Newton and
    /// learns the constraints' curvature from steps does not need it.
    fn hessian_needs_initial_multipliers(&self) -> bool {
        true
    }
    /// Number of least-squares residuals `r` with `f = 0.5 |r|^2`, or 0 when
    /// the objective is not given in that form (Gauss-Newton needs it).
    fn n_residuals(&self) -> usize {
        0
    }
    /// Structural nonzeros of the residual Jacobian (nr x n). Default: dense.
    fn residual_jacobian_pattern(&self) -> CscPattern {
        CscPattern::dense(self.n_residuals(), self.n())
    }
    /// Residual Jacobian values in [`Problem::residual_jacobian_pattern`]'s
    /// order. Only called when [`Problem::n_residuals`] is positive.
    fn residual_jacobian(&mut self, _x: &[f64], _jr: &mut [f64]) {}
    /// A short name for logs and errors.
    fn name(&self) -> &str {
        "problem"
    }
    /// Self-check run by `Solver::new` (e.g. vector lengths of a problem
    /// assembled at run time).
    fn validate(&self) -> Result<(), super::SqpError> {
        Ok(())
    }
    /// Self-check at the (projected) starting point, run by `Solver::new`
    /// after the first evaluation: e.g. that a declared pattern holds every
    /// nonzero a dense callback writes.
    fn validate_at(&mut self, _x: &[f64]) -> Result<(), super::SqpError> {
        Ok(())
    }
}

impl<T: Problem + ?Sized> Problem for &mut T {
    fn n(&self) -> usize {
        (**self).n()
    }
    fn m(&self) -> usize {
        (**self).m()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        (**self).bounds(xl, xu, gl, gu)
    }
    fn initial_point(&self, x: &mut [f64]) {
        (**self).initial_point(x)
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (**self).objective(x)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        (**self).gradient(x, grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        (**self).constraints(x, g)
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        (**self).jacobian(x, jac)
    }
    fn jacobian_pattern(&self) -> CscPattern {
        (**self).jacobian_pattern()
    }
    fn hessian_pattern(&self) -> CscPattern {
        (**self).hessian_pattern()
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        (**self).residual_jacobian_pattern()
    }
    fn has_hessian(&self) -> bool {
        (**self).has_hessian()
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        (**self).hessian(x, sigma, lambda, h)
    }
    fn hessian_needs_initial_multipliers(&self) -> bool {
        (**self).hessian_needs_initial_multipliers()
    }
    fn n_residuals(&self) -> usize {
        (**self).n_residuals()
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        (**self).residual_jacobian(x, jr)
    }
    fn name(&self) -> &str {
        (**self).name()
    }
    fn validate(&self) -> Result<(), super::SqpError> {
        (**self).validate()
    }
    fn validate_at(&mut self, x: &[f64]) -> Result<(), super::SqpError> {
        (**self).validate_at(x)
    }
}
