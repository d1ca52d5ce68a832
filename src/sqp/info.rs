//! What a solve returns: iterate, multipliers, KKT residuals, counters and
//! timings. Preallocated in `Solver::new` and overwritten by each solve.
use super::error::SqpError;
use super::settings::QpMethod;
use super::status::SqpStatus;

/// First-order optimality residuals (unscaled, infinity norms).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kkt {
    /// Largest constraint or bound violation.
    pub primal: f64,
    /// `|grad f + J^T lambda_g + lambda_x|_inf`.
    pub dual: f64,
    /// Largest `|lambda_i| * slack_i` over inequalities and bounds.
    pub compl: f64,
    /// Ipopt's scaled overall error `max(primal, dual / s_d, compl / s_c)`.
    pub scaled: f64,
}

/// Wall-clock split of a solve, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Whole `solve` call.
    pub total_s: f64,
    /// Inside clarabel (loading data and solving).
    pub qp_s: f64,
    /// Number of QP solves (normal, elastic, second-order correction,
    /// feasibility).
    pub qp_solves: u64,
    /// Slowest single QP solve.
    pub qp_max_s: f64,
    /// Forming (Gauss-Newton's `J_r^T J_r`, not the callbacks) and
    /// convexifying the QP Hessian (the definiteness tests).
    pub hessian_s: f64,
    /// Inside the problem's callbacks.
    pub eval_s: f64,
}

impl Timings {
    /// Mean time per QP solve [s] (NaN before any).
    pub fn qp_mean_s(&self) -> f64 {
        self.qp_s / self.qp_solves as f64
    }
}

/// How the normal QPs of a solve were answered.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QpInfo {
    /// The method `SqpSettings::qp_method` resolved to.
    pub method: QpMethod,
    /// Normal QP solves (second-order corrections and the first-multiplier
    /// QP included; elastic and feasibility QPs are clarabel's and not here).
    pub solves: u64,
    /// Solves the active-set method answered, certified on the QP's KKT
    /// conditions.
    pub active_set_solves: u64,
    /// Solves the active-set method failed or did not certify, answered by
    /// clarabel instead.
    pub fallbacks: u64,
    /// Active-set solves that ended on their warm-start working set.
    pub warm_hits: u64,
    /// Mean final working-set size over the active-set solves.
    pub mean_active: f64,
    /// Working-set changes after the warm start, over all active-set solves.
    pub active_set_iterations: u64,
    /// Time in the normal QP solves [s].
    pub time_s: f64,
}

/// One accepted step, recorded when `SqpSettings::record_history` is on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IterRecord {
    /// Iteration number (0-based).
    pub iter: usize,
    /// Objective before the step.
    pub f: f64,
    /// l1 violation before the step.
    pub viol: f64,
    /// Penalty used by the line search.
    pub penalty: f64,
    /// Merit function before the step.
    pub merit_before: f64,
    /// Merit function at the accepted point (same penalty).
    pub merit_after: f64,
    /// Directional derivative of the merit function along the QP step.
    pub slope: f64,
    /// Step length.
    pub alpha: f64,
    /// The elastic QP gave the step.
    pub elastic: bool,
    /// The step is a second-order correction.
    pub soc: bool,
    /// Diagonal shift of the Hessian convexification.
    pub delta: f64,
}

/// Result of [`Solver::solve`](super::Solver::solve).
#[derive(Debug, Clone, Default)]
pub struct SqpResult {
    /// How the solve ended.
    pub status: SqpStatus,
    /// Final iterate (length n).
    pub x: Vec<f64>,
    /// Constraint multipliers, `L = f + lambda_g^T g + lambda_x^T x`
    /// (positive at an active upper bound), length m.
    pub lambda_g: Vec<f64>,
    /// Bound multipliers, same sign convention, length n.
    pub lambda_x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Constraint values at `x` (length m).
    pub g: Vec<f64>,
    /// KKT residuals at `(x, lambda)`.
    pub kkt: Kkt,
    /// SQP iterations (accepted steps).
    pub iterations: usize,
    /// Total clarabel interior-point iterations.
    pub qp_iterations: u64,
    /// Iterations that used the elastic QP.
    pub elastic_iterations: usize,
    /// Exact-Hessian iterations that fell back to the BFGS matrix.
    pub bfgs_fallbacks: usize,
    /// Accepted second-order corrections.
    pub soc_accepted: usize,
    /// Final l1 penalty of the merit function.
    pub penalty: f64,
    /// Timings.
    pub timings: Timings,
    /// Which QP method answered the normal QPs, warm-start hits, fallbacks.
    pub qp: QpInfo,
    /// Accepted steps, if recorded (capacity reserved at setup).
    pub history: Vec<IterRecord>,
    /// The callback failure behind a `NumericalError` status, if any.
    pub eval_error: Option<SqpError>,
}
