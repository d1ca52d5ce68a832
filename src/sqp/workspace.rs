//! Every buffer the iteration loop touches, sized once in `Solver::new`.
//!
//! ## Memory allocation
//! `Solver::new` allocates this workspace, the Hessian buffers and the
//! normal QP (clarabel's own setup). The elastic QP is built on the first
//! iteration that needs it and then reused. Inside the loop the SQP code
//! itself allocates nothing; clarabel's `solve` is outside our control.

/// Iterate, trial point and step buffers (n variables, m constraints,
/// Jacobian and residual-Jacobian nonzeros).
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Current iterate.
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Gradient at `x`.
    pub grad: Vec<f64>,
    /// Constraints at `x`.
    pub g: Vec<f64>,
    /// Jacobian nonzeros at `x` (the problem's pattern).
    pub jac: Vec<f64>,
    /// Multipliers of the constraints.
    pub lam_g: Vec<f64>,
    /// Multipliers of the bounds.
    pub lam_x: Vec<f64>,
    /// QP step.
    pub d: Vec<f64>,
    /// QP multipliers of the constraints.
    pub qlam_g: Vec<f64>,
    /// QP multipliers of the bounds.
    pub qlam_x: Vec<f64>,
    /// Second-order-correction step.
    pub d_soc: Vec<f64>,
    /// SOC QP multipliers (constraints).
    pub slam_g: Vec<f64>,
    /// SOC QP multipliers (bounds).
    pub slam_x: Vec<f64>,
    /// QP linear term (length n).
    pub q: Vec<f64>,
    /// Trial point.
    pub x_t: Vec<f64>,
    /// Constraints at the trial point.
    pub g_t: Vec<f64>,
    /// Gradient at the new point.
    pub grad_t: Vec<f64>,
    /// Jacobian nonzeros at the new point.
    pub jac_t: Vec<f64>,
    /// `J d` (length m).
    pub jd: Vec<f64>,
    /// SOC linearisation constants `g(x + d) - J d` (length m).
    pub c_soc: Vec<f64>,
    /// Active-set weights of the constraints (length m).
    pub wg: Vec<f64>,
    /// Active-set weights of the bounds (length n).
    pub wx: Vec<f64>,
    /// Scratch of length n (KKT residual, BFGS vectors).
    pub r: Vec<f64>,
    /// BFGS step `s` (length n).
    pub s: Vec<f64>,
    /// BFGS gradient change `y` (length n).
    pub y: Vec<f64>,
    /// Residual Jacobian nonzeros for Gauss-Newton.
    pub jr: Vec<f64>,
    /// Zero vector (length n) for the feasibility QP.
    pub zero: Vec<f64>,
    /// Scaled multipliers handed to the Hessian callback (length m).
    pub lam_tmp: Vec<f64>,
}

impl Workspace {
    /// Buffers for n variables, m constraints, `nnz_j` Jacobian and
    /// `nnz_r` residual-Jacobian nonzeros.
    pub fn new(n: usize, m: usize, nnz_j: usize, nnz_r: usize) -> Self {
        let v = |k: usize| vec![0.0; k];
        Workspace {
            x: v(n),
            f: 0.0,
            grad: v(n),
            g: v(m),
            jac: v(nnz_j),
            lam_g: v(m),
            lam_x: v(n),
            d: v(n),
            qlam_g: v(m),
            qlam_x: v(n),
            d_soc: v(n),
            slam_g: v(m),
            slam_x: v(n),
            q: v(n),
            x_t: v(n),
            g_t: v(m),
            grad_t: v(n),
            jac_t: v(nnz_j),
            jd: v(m),
            c_soc: v(m),
            wg: v(m),
            wx: v(n),
            r: v(n),
            s: v(n),
            y: v(n),
            jr: v(nnz_r),
            zero: v(n),
            lam_tmp: v(m),
        }
    }
}
