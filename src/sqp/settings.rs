//! Solver settings: plain pub fields with defaults, builder-style setters,
//! and [`SqpSettings::validate`] (called by `Solver::new`).
use super::error::SqpError;

/// How the QP's Hessian is formed each iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HessianMode {
    /// Exact Hessian of the Lagrangian from the problem, convexified on the
    /// QP (augmented with the predicted active constraints, then shifted).
    Exact,
    /// `J_r^T J_r` from the residual Jacobian; for `f = 0.5 |r|^2` costs
    /// such as the gait's integral of squared motor torque.
    GaussNewton,
    /// Damped (Powell) BFGS approximation, positive definite by design.
    Bfgs,
    /// Limited-memory damped BFGS (the last `lbfgs_memory` pairs): no
    /// n x n matrix; on the sparse path its low-rank part is lifted into
    /// the QP's KKT system. The default where the problem has neither an
    /// exact nor a Gauss-Newton Hessian and n exceeds `DENSE_MAX_N`.
    Lbfgs,
}

impl HessianMode {
    /// The modes to try, in order, for a problem with or without an exact
    /// Hessian and least-squares residuals at n variables: beyond
    /// `DENSE_MAX_N`, exact if available, else Gauss-Newton, else L-BFGS
    /// (no n x n matrix); on the dense path damped BFGS first, then exact
    /// if BFGS does not end solved (78/82 on the Hock-Schittkowski set).
    pub fn by_structure(has_hessian: bool, has_residuals: bool, n: usize) -> &'static [Self] {
        use HessianMode::*;
        match (n > super::setup::DENSE_MAX_N, has_hessian, has_residuals) {
            (true, true, _) => &[Exact],
            (true, false, true) => &[GaussNewton],
            (true, false, false) => &[Lbfgs],
            (false, true, _) => &[Bfgs, Exact],
            (false, false, _) => &[Bfgs],
        }
    }
}

/// Which method solves the SQP's (normal) QP subproblem. The elastic and
/// feasibility QPs (slack variables, semidefinite) always go to clarabel,
/// and so does any QP that an active-set method does not certify.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpMethod {
    /// Chosen by size in `Solver::new` (see `docs/sqp.md` for the rule and
    /// the measurements behind it).
    #[default]
    Auto,
    /// clarabel's interior point method only (cannot warm start).
    Clarabel,
    /// Goldfarb-Idnani dual active set with a dense Hessian and sparse
    /// constraint rows, warm-started from the previous QP's active set;
    /// every solution is certified on the QP's KKT conditions, clarabel
    /// takes over otherwise.
    DenseActiveSet,
    /// Sparse primal-dual active set on a fixed-pattern KKT system (QDLDL,
    /// one symbolic factorisation), warm-started from the previous QP's
    /// active set, for large sparse problems; certified, clarabel otherwise.
    SparseActiveSet,
}

/// Settings of the SQP solver. Defaults follow Ipopt's termination levels.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpSettings {
    /// Iteration limit (default 500). Small dense problems need 5-50.
    pub max_iter: usize,
    /// Tolerance on the scaled KKT error (default 1e-8, Ipopt's `tol`).
    pub tol: f64,
    /// "Acceptable" KKT level (default 1e-6): reached for
    /// `acceptable_iter` consecutive iterations, or at a failure, gives
    /// `SolvedAcceptable`.
    pub acceptable_tol: f64,
    /// Consecutive acceptable iterations that stop the solve (default 15).
    pub acceptable_iter: usize,
    /// Hessian model (default `Exact`; `Bfgs` when no Hessian is supplied).
    pub hessian: HessianMode,
    /// Secant pairs kept by `HessianMode::Lbfgs` (default 10).
    pub lbfgs_memory: usize,
    /// Try a second-order correction when the full step is rejected
    /// (default true): cures the Maratos effect near the solution.
    pub second_order_correction: bool,
    /// Allow the elastic (l1 feasibility-restoration) QP when the
    /// linearisation is inconsistent (default true).
    pub elastic_mode: bool,
    /// Largest l1 penalty of the merit function and the elastic QP
    /// (default 1e8); beyond it the problem is declared locally infeasible.
    pub penalty_max: f64,
    /// Armijo sufficient-decrease constant (default 1e-4), in (0, 0.5).
    pub armijo: f64,
    /// Backtracking factor of the line search (default 0.5), in (0, 1).
    pub backtrack: f64,
    /// Smallest step length before the line search gives up (default 1e-10).
    pub min_step: f64,
    /// Bounds at or beyond this magnitude are infinite (default 1e19).
    pub infinity: f64,
    /// Feasibility tolerance of the QP solver (default 1e-10).
    pub qp_tol: f64,
    /// Iteration limit of each QP solve (default 100).
    pub qp_max_iter: u32,
    /// QP method (default `Auto`).
    pub qp_method: QpMethod,
    /// Gradient-based scaling of objective and constraints at the start
    /// (default true, as Ipopt's `nlp_scaling_method`).
    pub scaling: bool,
    /// Largest gradient entry after scaling (default 100, Ipopt's
    /// `nlp_scaling_max_gradient`).
    pub scaling_max_gradient: f64,
    /// Floor of the objective's noise in the Armijo test, in scaled units
    /// (default 0: the first-order rounding model alone). A caller that
    /// measured the noise (`Solver::noise_floor`) sets it, so the line
    /// search does not reject steps whose decrease the objective cannot
    /// resolve.
    pub objective_noise: f64,
    /// Print an Ipopt-like iteration log (default false).
    pub verbose: bool,
    /// Record every accepted step in `SqpResult::history` (default false;
    /// the buffer is reserved at setup).
    pub record_history: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            max_iter: 500,
            tol: 1e-8,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            hessian: HessianMode::Exact,
            lbfgs_memory: 10,
            second_order_correction: true,
            elastic_mode: true,
            penalty_max: 1e8,
            armijo: 1e-4,
            backtrack: 0.5,
            min_step: 1e-10,
            infinity: 1e19,
            qp_tol: 1e-10,
            qp_max_iter: 100,
            qp_method: QpMethod::Auto,
            scaling: true,
            scaling_max_gradient: 100.0,
            objective_noise: 0.0,
            verbose: false,
            record_history: false,
        }
    }
}

macro_rules! setter {
    ($name:ident, $t:ty) => {
        #[doc = concat!("Builder-style setter of [`SqpSettings::", stringify!($name), "`].")]
        pub fn $name(mut self, v: $t) -> Self {
            self.$name = v;
            self
        }
    };
}

impl SqpSettings {
    setter!(max_iter, usize);
    setter!(tol, f64);
    setter!(acceptable_tol, f64);
    setter!(acceptable_iter, usize);
    setter!(hessian, HessianMode);
    setter!(lbfgs_memory, usize);
    setter!(second_order_correction, bool);
    setter!(elastic_mode, bool);
    setter!(penalty_max, f64);
    setter!(armijo, f64);
    setter!(backtrack, f64);
    setter!(min_step, f64);
    setter!(infinity, f64);
    setter!(qp_tol, f64);
    setter!(qp_max_iter, u32);
    setter!(qp_method, QpMethod);
    setter!(scaling, bool);
    setter!(scaling_max_gradient, f64);
    setter!(objective_noise, f64);
    setter!(verbose, bool);
    setter!(record_history, bool);

    /// Check every field; the error names the field, its value and why.
    pub fn validate(&self) -> Result<(), SqpError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(SqpError::InvalidSetting {
                field,
                value,
                reason,
            })
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be at least 1");
        }
        if !pos(self.tol) {
            return bad("tol", self.tol, "must be finite and positive");
        }
        if !pos(self.acceptable_tol) || self.acceptable_tol < self.tol {
            return bad("acceptable_tol", self.acceptable_tol, "must be >= tol");
        }
        if !pos(self.penalty_max) {
            return bad(
                "penalty_max",
                self.penalty_max,
                "must be finite and positive",
            );
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return bad("armijo", self.armijo, "must lie in (0, 0.5)");
        }
        if !(self.backtrack > 0.0 && self.backtrack < 1.0) {
            return bad("backtrack", self.backtrack, "must lie in (0, 1)");
        }
        if !(self.min_step > 0.0 && self.min_step < 1.0) {
            return bad("min_step", self.min_step, "must lie in (0, 1)");
        }
        if !(self.infinity > 1.0) {
            return bad("infinity", self.infinity, "must exceed 1");
        }
        if !(self.qp_tol > 0.0 && self.qp_tol < 1e-3) {
            return bad("qp_tol", self.qp_tol, "must lie in (0, 1e-3)");
        }
        if !pos(self.scaling_max_gradient) {
            return bad(
                "scaling_max_gradient",
                self.scaling_max_gradient,
                "must be finite and positive",
            );
        }
        if !(self.objective_noise >= 0.0 && self.objective_noise.is_finite()) {
            return bad(
                "objective_noise",
                self.objective_noise,
                "must be finite and non-negative",
            );
        }
        if self.lbfgs_memory == 0 || self.lbfgs_memory > 100 {
            return bad(
                "lbfgs_memory",
                self.lbfgs_memory as f64,
                "must lie in 1..=100",
            );
        }
        if self.qp_max_iter == 0 {
            return bad("qp_max_iter", 0.0, "must be at least 1");
        }
        Ok(())
    }
}
