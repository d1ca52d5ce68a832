//! The nonlinear program the SQP solves:
//! `min f(x)  s.t.  gl <= g(x) <= gu,  xl <= x <= xu` (equalities where
//! `gl = gu`, infinite bounds as `+-f64::INFINITY` or beyond
//! [`SqpSettings::infinity`](super::SqpSettings::infinity)).
//!
//! Matrices are dense and column-major (the layout the generated kernels
//! write): the Jacobian `J[i, j] = dg_i/dx_j` is stored at `i + j * m`. A
//! sparse path would add a structure query with a default of "dense"; the
//! solver only reads the Jacobian through the QP assembly in `qp.rs`.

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
    /// Dense column-major Jacobian of `g` (m x n, `jac[i + j*m]`).
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]);
    /// Structural nonzeros of the Jacobian: set `nonzero[i + j*m] = true`
    /// for every entry that can be nonzero and return true. The default
    /// (false) means dense. Entries outside the pattern must be zero (checked
    /// at the start); the QP then carries only these entries, which keeps
    /// clarabel's KKT factorisation sparse for large, sparse problems.
    fn jacobian_pattern(&self, _nonzero: &mut [bool]) -> bool {
        false
    }
    /// Whether [`Problem::hessian`] is implemented.
    fn has_hessian(&self) -> bool {
        false
    }
    /// Dense column-major Hessian of `sigma f + lambda^T g` (n x n, both
    /// triangles). Only called when [`Problem::has_hessian`] is true.
    fn hessian(&mut self, _x: &[f64], _sigma: f64, _lambda: &[f64], _h: &mut [f64]) {}
    /// Number of least-squares residuals `r` with `f = 0.5 |r|^2`, or 0 when
    /// the objective is not given in that form (Gauss-Newton needs it).
    fn n_residuals(&self) -> usize {
        0
    }
    /// Dense column-major Jacobian of the residuals (nr x n). Only called
    /// when [`Problem::n_residuals`] is positive.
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
    fn jacobian_pattern(&self, nonzero: &mut [bool]) -> bool {
        (**self).jacobian_pattern(nonzero)
    }
    fn has_hessian(&self) -> bool {
        (**self).has_hessian()
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        (**self).hessian(x, sigma, lambda, h)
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
}
