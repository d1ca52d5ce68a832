//! Ipopt's gradient-based problem scaling: the solver works on
//! `s_f f(x)` and `s_i g_i(x)` with `s = min(1, max_gradient / |grad|_inf)`
//! at the starting point (never below 1e-8), so badly scaled models (heat
//! exchanger design, the gait's torques in N m) do not drown the merit
//! function and the KKT test. Results are unscaled on output.
use super::pattern::CscPattern;
use super::problem::Problem;

/// Objective and constraint scale factors, fixed in `Solver::new`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scaling {
    /// Objective factor `s_f`.
    pub f: f64,
    /// Constraint factors `s_i` (length m).
    pub g: Vec<f64>,
    /// Row of each Jacobian nonzero (to scale the values).
    rows: Vec<usize>,
}

fn factor(norm: f64, max_gradient: f64) -> f64 {
    if norm > max_gradient {
        (max_gradient / norm).max(1e-8)
    } else {
        1.0
    }
}

impl Scaling {
    /// No scaling.
    pub fn unit(m: usize) -> Self {
        Scaling {
            f: 1.0,
            g: vec![1.0; m],
            rows: Vec::new(),
        }
    }

    /// Factors from the unscaled gradient and the Jacobian values on `jp`.
    pub fn gradient_based(grad: &[f64], jp: &CscPattern, jac: &[f64], max_gradient: f64) -> Self {
        let f = factor(super::dense::norm_inf(grad), max_gradient);
        let mut row = vec![0.0f64; jp.nrows()];
        for (i, _, k) in jp.entries() {
            row[i] = row[i].max(jac[k].abs());
        }
        let g = row.iter().map(|&r| factor(r, max_gradient)).collect();
        Scaling {
            f,
            g,
            rows: jp.rowval().to_vec(),
        }
    }

    /// Scaled objective.
    pub fn objective<P: Problem>(&self, p: &mut P, x: &[f64]) -> f64 {
        self.f * p.objective(x)
    }

    /// Scaled gradient.
    pub fn gradient<P: Problem>(&self, p: &mut P, x: &[f64], out: &mut [f64]) {
        p.gradient(x, out);
        if self.f != 1.0 {
            out.iter_mut().for_each(|v| *v *= self.f);
        }
    }

    /// Scaled constraints.
    pub fn constraints<P: Problem>(&self, p: &mut P, x: &[f64], out: &mut [f64]) {
        p.constraints(x, out);
        for (v, s) in out.iter_mut().zip(&self.g) {
            *v *= s;
        }
    }

    /// Scaled Jacobian.
    pub fn jacobian<P: Problem>(&self, p: &mut P, x: &[f64], out: &mut [f64]) {
        p.jacobian(x, out);
        // Unit scaling keeps no row list: nothing to do.
        for (v, &i) in out.iter_mut().zip(&self.rows) {
            *v *= self.g[i];
        }
    }

    /// Hessian of the scaled Lagrangian `s_f f + lambda^T S g`; `tmp` has
    /// length m.
    pub fn hessian<P: Problem>(
        &self,
        p: &mut P,
        x: &[f64],
        lambda: &[f64],
        tmp: &mut [f64],
        out: &mut [f64],
    ) {
        for i in 0..tmp.len() {
            tmp[i] = self.g[i] * lambda[i];
        }
        p.hessian(x, self.f, tmp, out);
    }
}
