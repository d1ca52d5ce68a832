//! A [`Problem`] assembled from closures: handy for tests and for callers
//! that already have their functions (the step planner, small NLPs).
use super::error::SqpError;
use super::problem::Problem;

type Scalar = Box<dyn FnMut(&[f64]) -> f64>;
type Vector = Box<dyn FnMut(&[f64], &mut [f64])>;
type Hess = Box<dyn FnMut(&[f64], f64, &[f64], &mut [f64])>;

/// Closure-backed problem; unset callbacks default to zero constraints,
/// infinite bounds and a zero starting point.
pub struct FnProblem {
    n: usize,
    m: usize,
    nr: usize,
    name: String,
    xl: Vec<f64>,
    xu: Vec<f64>,
    gl: Vec<f64>,
    gu: Vec<f64>,
    x0: Vec<f64>,
    f: Scalar,
    grad: Vector,
    g: Vector,
    jac: Vector,
    hess: Option<Hess>,
    jr: Option<Vector>,
    pattern: Option<Vec<(usize, usize)>>,
}

impl std::fmt::Debug for FnProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "FnProblem({}, n = {}, m = {})",
            self.name, self.n, self.m
        )
    }
}

impl FnProblem {
    /// A problem with n variables and m constraints (`f = 0` until set).
    pub fn new(n: usize, m: usize) -> Self {
        FnProblem {
            n,
            m,
            nr: 0,
            name: "fn_problem".into(),
            xl: vec![f64::NEG_INFINITY; n],
            xu: vec![f64::INFINITY; n],
            gl: vec![f64::NEG_INFINITY; m],
            gu: vec![f64::INFINITY; m],
            x0: vec![0.0; n],
            f: Box::new(|_| 0.0),
            grad: Box::new(|_, g| g.fill(0.0)),
            g: Box::new(|_, g| g.fill(0.0)),
            jac: Box::new(|_, j| j.fill(0.0)),
            hess: None,
            jr: None,
            pattern: None,
        }
    }
    /// Name used in logs and errors.
    pub fn name(mut self, s: &str) -> Self {
        self.name = s.into();
        self
    }
    /// Objective.
    pub fn objective(mut self, f: impl FnMut(&[f64]) -> f64 + 'static) -> Self {
        self.f = Box::new(f);
        self
    }
    /// Gradient.
    pub fn gradient(mut self, f: impl FnMut(&[f64], &mut [f64]) + 'static) -> Self {
        self.grad = Box::new(f);
        self
    }
    /// Constraints.
    pub fn constraints(mut self, f: impl FnMut(&[f64], &mut [f64]) + 'static) -> Self {
        self.g = Box::new(f);
        self
    }
    /// Dense column-major Jacobian.
    pub fn jacobian(mut self, f: impl FnMut(&[f64], &mut [f64]) + 'static) -> Self {
        self.jac = Box::new(f);
        self
    }
    /// Hessian of `sigma f + lambda^T g` (dense, column-major).
    pub fn hessian(mut self, f: impl FnMut(&[f64], f64, &[f64], &mut [f64]) + 'static) -> Self {
        self.hess = Some(Box::new(f));
        self
    }
    /// Residual Jacobian (nr x n) of `f = 0.5 |r|^2`, for Gauss-Newton.
    pub fn residual_jacobian(
        mut self,
        nr: usize,
        f: impl FnMut(&[f64], &mut [f64]) + 'static,
    ) -> Self {
        self.nr = nr;
        self.jr = Some(Box::new(f));
        self
    }
    /// Structural nonzeros `(row, col)` of the Jacobian (dense if unset).
    pub fn jacobian_pattern(mut self, entries: Vec<(usize, usize)>) -> Self {
        self.pattern = Some(entries);
        self
    }
    /// Variable bounds.
    pub fn variable_bounds(mut self, xl: Vec<f64>, xu: Vec<f64>) -> Self {
        self.xl = xl;
        self.xu = xu;
        self
    }
    /// Constraint bounds.
    pub fn constraint_bounds(mut self, gl: Vec<f64>, gu: Vec<f64>) -> Self {
        self.gl = gl;
        self.gu = gu;
        self
    }
    /// Starting point.
    pub fn start(mut self, x0: Vec<f64>) -> Self {
        self.x0 = x0;
        self
    }
}

fn copy_padded(dst: &mut [f64], src: &[f64], fill: f64) {
    // `validate` reports wrong lengths; fill with NaN rather than panic.
    if src.len() == dst.len() {
        dst.copy_from_slice(src);
    } else {
        dst.fill(fill);
    }
}

impl Problem for FnProblem {
    fn n(&self) -> usize {
        self.n
    }
    fn m(&self) -> usize {
        self.m
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        copy_padded(xl, &self.xl, f64::NAN);
        copy_padded(xu, &self.xu, f64::NAN);
        copy_padded(gl, &self.gl, f64::NAN);
        copy_padded(gu, &self.gu, f64::NAN);
    }
    fn initial_point(&self, x: &mut [f64]) {
        copy_padded(x, &self.x0, f64::NAN);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        (self.grad)(x, grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        (self.g)(x, g)
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        (self.jac)(x, jac)
    }
    fn jacobian_pattern(&self, nonzero: &mut [bool]) -> bool {
        match &self.pattern {
            Some(p) => {
                for &(i, j) in p {
                    if i < self.m && j < self.n {
                        nonzero[i + j * self.m] = true;
                    }
                }
                true
            }
            None => false,
        }
    }
    fn has_hessian(&self) -> bool {
        self.hess.is_some()
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        if let Some(f) = self.hess.as_mut() {
            f(x, sigma, lambda, h)
        }
    }
    fn n_residuals(&self) -> usize {
        self.nr
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        if let Some(f) = self.jr.as_mut() {
            f(x, jr)
        }
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn validate(&self) -> Result<(), SqpError> {
        for (what, expected, got) in [
            ("xl", self.n, self.xl.len()),
            ("xu", self.n, self.xu.len()),
            ("x0", self.n, self.x0.len()),
            ("gl", self.m, self.gl.len()),
            ("gu", self.m, self.gu.len()),
        ] {
            if expected != got {
                return Err(SqpError::DimensionMismatch {
                    problem: self.name.clone(),
                    what,
                    expected,
                    got,
                });
            }
        }
        if let Some(&(row, col)) = self
            .pattern
            .iter()
            .flatten()
            .find(|(i, j)| *i >= self.m || *j >= self.n)
        {
            return Err(SqpError::JacobianPattern {
                problem: self.name.clone(),
                row,
                col,
                reason: "lies outside the m x n Jacobian",
            });
        }
        Ok(())
    }
}
