//! A [`Problem`] assembled from closures: handy for tests and for callers
//! that already have their functions (the step planner, the gait OCP).
//!
//! Matrices come either sparse (`sparse_jacobian`, `sparse_hessian`,
//! `sparse_residual_jacobian`: a [`CscPattern`] and a closure writing its
//! nonzeros) or dense (`jacobian`, `hessian`, `residual_jacobian`: the
//! closure writes the full column-major matrix into a scratch buffer the
//! problem owns, and the entries of the declared pattern, dense unless
//! `jacobian_pattern` is given, are gathered from it). The dense form is
//! the convenient one for tiny problems; `Solver::new` checks that it puts
//! no nonzero outside the declared pattern.
use super::error::SqpError;
use super::pattern::CscPattern;
use super::problem::Problem;

type Scalar = Box<dyn FnMut(&[f64]) -> f64>;
type Vector = Box<dyn FnMut(&[f64], &mut [f64])>;
type Hess = Box<dyn FnMut(&[f64], f64, &[f64], &mut [f64])>;

/// A matrix callback: sparse values, or a dense matrix gathered into a pattern.
enum Mat<F> {
    Sparse(F),
    /// Closure, scratch of the dense matrix.
    Dense(F, Vec<f64>),
}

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
    jac: Mat<Vector>,
    jac_pattern: Option<Vec<(usize, usize)>>,
    jac_csc: CscPattern,
    hess: Option<(Mat<Hess>, CscPattern)>,
    jr: Option<(Mat<Vector>, CscPattern)>,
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
            jac: Mat::Sparse(Box::new(|_, j| j.fill(0.0))),
            jac_pattern: None,
            jac_csc: CscPattern::from_entries(m, n, &[]).expect("empty pattern"),
            hess: None,
            jr: None,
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
    /// Dense column-major Jacobian (`j[i + k*m]`), gathered into the pattern
    /// of [`FnProblem::jacobian_pattern`] (dense if unset).
    pub fn jacobian(mut self, f: impl FnMut(&[f64], &mut [f64]) + 'static) -> Self {
        self.jac = Mat::Dense(Box::new(f), vec![0.0; self.m * self.n]);
        self.jac_csc = self.entries_csc();
        self
    }
    /// Sparse Jacobian: the closure writes the nonzeros of `pattern` (m x n)
    /// in its order.
    pub fn sparse_jacobian(
        mut self,
        pattern: CscPattern,
        f: impl FnMut(&[f64], &mut [f64]) + 'static,
    ) -> Self {
        self.jac = Mat::Sparse(Box::new(f));
        self.jac_csc = pattern;
        self.jac_pattern = None;
        self
    }
    /// Structural nonzeros `(row, col)` of the dense [`FnProblem::jacobian`]
    /// (dense if unset); the solver then carries only these entries.
    pub fn jacobian_pattern(mut self, entries: Vec<(usize, usize)>) -> Self {
        self.jac_pattern = Some(entries);
        self.jac_csc = self.entries_csc();
        self
    }
    /// Hessian of `sigma f + lambda^T g`, dense column-major with both
    /// triangles; its lower triangle is passed on.
    pub fn hessian(mut self, f: impl FnMut(&[f64], f64, &[f64], &mut [f64]) + 'static) -> Self {
        let n = self.n;
        self.hess = Some((
            Mat::Dense(Box::new(f), vec![0.0; n * n]),
            CscPattern::dense_lower(n),
        ));
        self
    }
    /// Sparse Hessian of `sigma f + lambda^T g`: `pattern` is its lower
    /// triangle (n x n, with the diagonal), the closure writes its nonzeros.
    pub fn sparse_hessian(
        mut self,
        pattern: CscPattern,
        f: impl FnMut(&[f64], f64, &[f64], &mut [f64]) + 'static,
    ) -> Self {
        self.hess = Some((Mat::Sparse(Box::new(f)), pattern));
        self
    }
    /// Dense column-major residual Jacobian (nr x n) of `f = 0.5 |r|^2`,
    /// for Gauss-Newton.
    pub fn residual_jacobian(
        mut self,
        nr: usize,
        f: impl FnMut(&[f64], &mut [f64]) + 'static,
    ) -> Self {
        self.nr = nr;
        self.jr = Some((
            Mat::Dense(Box::new(f), vec![0.0; nr * self.n]),
            CscPattern::dense(nr, self.n),
        ));
        self
    }
    /// Sparse residual Jacobian: `pattern` is nr x n, the closure writes its
    /// nonzeros.
    pub fn sparse_residual_jacobian(
        mut self,
        pattern: CscPattern,
        f: impl FnMut(&[f64], &mut [f64]) + 'static,
    ) -> Self {
        self.nr = pattern.nrows();
        self.jr = Some((Mat::Sparse(Box::new(f)), pattern));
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

    fn entries_csc(&self) -> CscPattern {
        match &self.jac_pattern {
            // Entries outside the matrix are reported by `validate`.
            Some(e) => CscPattern::from_entries(self.m, self.n, e)
                .unwrap_or_else(|_| CscPattern::dense(self.m, self.n)),
            None => CscPattern::dense(self.m, self.n),
        }
    }

    fn pattern_error(&self, matrix: &'static str, row: usize, col: usize) -> SqpError {
        SqpError::Pattern {
            problem: self.name.clone(),
            matrix,
            row,
            col,
            reason: "is nonzero at the start but outside the declared pattern",
        }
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

/// Gather the pattern's entries from a dense column-major matrix.
fn gather(p: &CscPattern, dense: &[f64], out: &mut [f64]) {
    let nr = p.nrows();
    for (i, j, k) in p.entries() {
        out[k] = dense[i + j * nr];
    }
}

/// First entry of the dense matrix that is nonzero outside `p` (for a
/// lower-triangle pattern only the lower triangle is checked).
fn outside(p: &CscPattern, dense: &[f64], lower: bool) -> Option<(usize, usize)> {
    let nr = p.nrows();
    (0..p.ncols()).find_map(|j| {
        (if lower { j } else { 0 }..nr)
            .find(|&i| dense[i + j * nr] != 0.0 && p.find(i, j).is_none())
            .map(|i| (i, j))
    })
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
    fn jacobian_pattern(&self) -> CscPattern {
        self.jac_csc.clone()
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        match &mut self.jac {
            Mat::Sparse(f) => f(x, jac),
            Mat::Dense(f, d) => {
                f(x, d);
                gather(&self.jac_csc, d, jac);
            }
        }
    }
    fn has_hessian(&self) -> bool {
        self.hess.is_some()
    }
    fn hessian_pattern(&self) -> CscPattern {
        match &self.hess {
            Some((_, p)) => p.clone(),
            None => CscPattern::dense_lower(self.n),
        }
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        match &mut self.hess {
            Some((Mat::Sparse(f), _)) => f(x, sigma, lambda, h),
            Some((Mat::Dense(f, d), p)) => {
                f(x, sigma, lambda, d);
                gather(p, d, h);
            }
            None => {}
        }
    }
    fn n_residuals(&self) -> usize {
        self.nr
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        match &self.jr {
            Some((_, p)) => p.clone(),
            None => CscPattern::dense(0, self.n),
        }
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        match &mut self.jr {
            Some((Mat::Sparse(f), _)) => f(x, jr),
            Some((Mat::Dense(f, d), p)) => {
                f(x, d);
                gather(p, d, jr);
            }
            None => {}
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
            .jac_pattern
            .iter()
            .flatten()
            .find(|(i, j)| *i >= self.m || *j >= self.n)
        {
            return Err(SqpError::Pattern {
                problem: self.name.clone(),
                matrix: "jacobian",
                row,
                col,
                reason: "lies outside the m x n Jacobian",
            });
        }
        Ok(())
    }
    fn validate_at(&mut self, x: &[f64]) -> Result<(), SqpError> {
        if let Mat::Dense(f, d) = &mut self.jac {
            f(x, d);
            if let Some((i, j)) = outside(&self.jac_csc, d, false) {
                return Err(self.pattern_error("jacobian", i, j));
            }
        }
        Ok(())
    }
}
