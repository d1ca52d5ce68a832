//! [`Problem`] for the NLPs generated under `generated/nlp` by
//! `python3 -m codegen nlp` (the generated crate knows nothing of this
//! trait: it exports plain kernels and an `NlpDescriptor`).
use super::error::SqpError;
use super::pattern::CscPattern;
use super::problem::Problem;
use seawalk_generated::nlp::{NlpDescriptor, ALL};

/// A generated NLP with its parameter values.
#[derive(Clone)]
pub struct GeneratedProblem {
    desc: &'static NlpDescriptor,
    p: Vec<f64>,
    out1: [f64; 1],
}

impl std::fmt::Debug for GeneratedProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GeneratedProblem({})", self.desc.name)
    }
}

/// All generated problems, sorted by name.
pub fn generated_problems() -> &'static [&'static NlpDescriptor] {
    ALL
}

/// Look a generated problem up by name.
pub fn find_generated(name: &str) -> Option<&'static NlpDescriptor> {
    ALL.iter().copied().find(|d| d.name == name)
}

impl GeneratedProblem {
    /// The problem with its default parameters.
    pub fn new(desc: &'static NlpDescriptor) -> Self {
        GeneratedProblem {
            desc,
            p: desc.p0.to_vec(),
            out1: [0.0],
        }
    }
    /// The problem with parameters `p` (length `desc.np`).
    pub fn with_parameters(desc: &'static NlpDescriptor, p: &[f64]) -> Result<Self, SqpError> {
        if p.len() != desc.np {
            return Err(SqpError::DimensionMismatch {
                problem: desc.name.to_string(),
                what: "p",
                expected: desc.np,
                got: p.len(),
            });
        }
        Ok(GeneratedProblem {
            desc,
            p: p.to_vec(),
            out1: [0.0],
        })
    }
    /// The descriptor (published optimum, dimensions).
    pub fn descriptor(&self) -> &'static NlpDescriptor {
        self.desc
    }
}

impl Problem for GeneratedProblem {
    fn n(&self) -> usize {
        self.desc.n
    }
    fn m(&self) -> usize {
        self.desc.m
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.copy_from_slice(self.desc.lbx);
        xu.copy_from_slice(self.desc.ubx);
        gl.copy_from_slice(self.desc.lbg);
        gu.copy_from_slice(self.desc.ubg);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(self.desc.x0);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (self.desc.f)(x, &self.p, &mut self.out1);
        self.out1[0]
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        (self.desc.grad)(x, &self.p, grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        (self.desc.g)(x, &self.p, g)
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        (self.desc.jac)(x, &self.p, jac)
    }
    fn jacobian_pattern(&self) -> CscPattern {
        let d = self.desc;
        pattern(d.m, d.n, d.jac_rows, d.jac_cols)
    }
    fn hessian_pattern(&self) -> CscPattern {
        let d = self.desc;
        pattern(d.n, d.n, d.hess_rows, d.hess_cols)
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        let d = self.desc;
        pattern(d.nr, d.n, d.jr_rows, d.jr_cols)
    }
    fn has_hessian(&self) -> bool {
        true
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        (self.desc.hess)(x, &self.p, sigma, lambda, h)
    }
    fn n_residuals(&self) -> usize {
        self.desc.nr
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        (self.desc.jr)(x, &self.p, jr)
    }
    fn name(&self) -> &str {
        self.desc.name
    }
    fn validate(&self) -> Result<(), SqpError> {
        let d = self.desc;
        for (what, expected, got) in [
            ("x0", d.n, d.x0.len()),
            ("lbx", d.n, d.lbx.len()),
            ("ubx", d.n, d.ubx.len()),
            ("lbg", d.m, d.lbg.len()),
            ("ubg", d.m, d.ubg.len()),
            ("p", d.np, self.p.len()),
            ("jac_cols", d.jac_rows.len(), d.jac_cols.len()),
            ("hess_cols", d.hess_rows.len(), d.hess_cols.len()),
            ("jr_cols", d.jr_rows.len(), d.jr_cols.len()),
        ] {
            if expected != got {
                return Err(SqpError::DimensionMismatch {
                    problem: d.name.to_string(),
                    what,
                    expected,
                    got,
                });
            }
        }
        for (matrix, rows, cols, nr) in [
            ("jacobian", d.jac_rows, d.jac_cols, d.m),
            ("hessian", d.hess_rows, d.hess_cols, d.n),
            ("residual_jacobian", d.jr_rows, d.jr_cols, d.nr),
        ] {
            let bad = rows.iter().zip(cols).enumerate().find(|&(k, (&i, &j))| {
                i >= nr || j >= d.n || (k > 0 && (cols[k - 1], rows[k - 1]) >= (j, i))
            });
            if let Some((_, (&row, &col))) = bad {
                return Err(SqpError::Pattern {
                    problem: d.name.to_string(),
                    matrix,
                    row,
                    col,
                    reason: "outside the matrix or not in column-compressed order",
                });
            }
        }
        Ok(())
    }
}

/// The CSC pattern of generated (row, col) lists, which are in
/// column-compressed order. `Solver::new` checks the pattern's size
/// against the values the kernel writes (an out-of-range or duplicate entry,
/// never emitted by the generator, is dropped and so fails that check).
fn pattern(nrows: usize, ncols: usize, rows: &[usize], cols: &[usize]) -> CscPattern {
    let e: Vec<(usize, usize)> = rows
        .iter()
        .copied()
        .zip(cols.iter().copied())
        .filter(|&(i, j)| i < nrows && j < ncols)
        .collect();
    CscPattern::from_entries(nrows, ncols, &e).expect("entries filtered to the matrix")
}

/// Whether `f` matches the published optimum (1e-6 relative, absolute
/// near zero): the success criterion of the test set, the CLI and the demo.
pub fn matches_optimum(f: f64, f_opt: Option<f64>) -> bool {
    match f_opt {
        Some(fo) => f.is_finite() && (f - fo).abs() <= 1e-6 * fo.abs().max(1.0),
        None => false,
    }
}

/// The default strategy of the CLI, the benchmarks and the test set: the
/// Hessian chosen by structure. Generated problems carry their exact
/// (sparse) Hessian. Beyond [`DENSE_MAX_N`](super::DENSE_MAX_N) variables
/// (transcriptions, the gait OCP) that is the model: exact Newton-SQP on
/// the sparse path. Small dense problems take the damped BFGS first and the
/// exact Hessian if BFGS does not end solved: on the Hock-Schittkowski set
/// that reaches 78/82 against 77/82 exact-first (hs002, where exact
/// converges to Ipopt's local minimum 4.94). Returns the result and the
/// mode that produced it; errors only on an invalid problem.
pub fn solve_generated(
    desc: &'static NlpDescriptor,
    settings: super::SqpSettings,
) -> Result<(super::SqpResult, super::HessianMode), SqpError> {
    use super::{HessianMode, Solver};
    // Generated problems always carry their exact Hessian.
    let order = HessianMode::by_structure(true, desc.nr > 0, desc.n);
    let mut last = None;
    for &mode in order {
        let mut s = Solver::new(GeneratedProblem::new(desc), settings.clone().hessian(mode))?;
        let r = s.solve().clone();
        let done = r.status.is_solved();
        last = Some((r, mode));
        if done {
            break;
        }
    }
    Ok(last.expect("at least one mode"))
}
