//! Settings of one step primitive's OCP: timing, discretisation, limits.
use super::GaitError;
use serde::{Deserialize, Serialize};

/// Which actuator model the OCP optimises for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Actuation {
    /// Series-elastic actuators: cost (5) `∫ tau_m^T tau_m dt`, motor limits (7).
    #[default]
    Sea,
    /// Rigid actuators: cost `∫ tau^T tau dt`, no actuator dynamics in the OCP.
    Rigid,
}

impl Actuation {
    /// `"sea"` or `"rigid"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Actuation::Sea => "sea",
            Actuation::Rigid => "rigid",
        }
    }
}

/// The SQP's Hessian model for the step NLP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HessianModel {
    /// `J_r^T J_r` of the cost's residuals: no constraint curvature, so
    /// the SQP converges linearly.
    #[default]
    GaussNewton,
    /// Gauss-Newton plus a per-grid-point SR1 block learnt from the steps
    /// (the Lagrangian's second-order terms). Experimental: from the start
    /// the blocks make the QP Hessian so indefinite that the SQP stalls
    /// behind a 1e4 diagonal shift; with `curvature_after_step = 1e-2` the
    /// warm 0.14 m step solves in 57 iterations, more than Gauss-Newton's 39
    /// (docs/gait.md, "Not done yet").
    PartitionedSr1,
    /// Gauss-Newton plus the exact per-point curvature `sum_o w_o d^2 out_o / du^2`
    /// by central differences of the compiled kernel Jacobian (two Jacobian
    /// sweeps per z-dependent input per point: slow, for measuring Newton's
    /// rate: warm 0.14 m in 10 iterations with `curvature_after_step = 1e-2`).
    FiniteDifference,
    /// Gauss-Newton plus the same curvature from the compiled second-order
    /// kernels (`gait_curv_ssp`, `gait_curv_dsp`): Newton's Hessian. With
    /// `curvature_after_step = 1e-2` warm 0.14 m in 10 iterations, but cold
    /// 0.12 m (rigid and SEA) did not finish in 120 s (docs/gait.md).
    Exact,
}

/// Settings of the step-primitive OCP (Sec. IV). Plain fields with
/// defaults from the paper where it gives them; [`GaitSettings::validate`]
/// is called by the OCP constructor. A TOML file with any subset of these
/// fields overrides the defaults (`seawalk optimize --config`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitSettings {
    /// Step length L [m] (default 0.14): the right foot lifts off L behind
    /// the left foot and lands L ahead of it; the trunk advances L per step
    /// (L < 0 is a backward step: lift-off |L| ahead, touchdown |L| behind).
    pub step_length: f64,
    /// Step height h [m] (default 0, flat ground): the right foot lifts off
    /// at height -h and lands at +h relative to the standing left foot, and
    /// the trunk rises h per step, so the primitive is the cyclic gait on a
    /// staircase of rise h (h < 0 steps down).
    pub step_height: f64,
    /// Single-support duration [s] (default 0.6, paper).
    pub t_ssp: f64,
    /// Double-support duration [s] (default 0.2, paper).
    pub t_dsp: f64,
    /// Spline degree (default 5, so the 4th derivative is continuous; >= 5).
    pub degree: usize,
    /// Coefficients of each trunk curve (x, z, phi) over the whole step (default 40).
    pub trunk_coeffs: usize,
    /// Coefficients of each swing-sole curve (x, z, phi) over the SSP (default 30).
    pub swing_coeffs: usize,
    /// Constraint and cost grid step [s] (default 0.005); must divide both phases.
    pub grid_dt: f64,
    /// Friction coefficient mu of (6) (default 0.5; not given in the paper).
    pub friction: f64,
    /// Fraction of the foot length the CoP may use, centred on the foot (default 0.6, paper).
    pub cop_fraction: f64,
    /// Fraction of the motor speed limit that may be used (default 0.6, paper).
    pub speed_fraction: f64,
    /// Swing heel and toe clearance in the middle of the swing [m] (default 0.02, paper).
    pub clearance: f64,
    /// Fraction of the SSP, centred, in which the clearance applies (default 0.5);
    /// outside it heel and toe only stay above the ground.
    pub clearance_window: f64,
    /// Smallest knee flexion [rad] (default 0.1): keeps the leg IK regular.
    pub knee_min: f64,
    /// Smallest normal force [N] (default 1.0): unilateral contact with a margin.
    pub fz_min: f64,
    /// Relative margin by which the optimiser's bounds are tightened so that
    /// the limits also hold between grid points (default 0.01).
    pub margin: f64,
    /// Actuator model (default `sea`).
    pub actuation: Actuation,
    /// SQP iteration limit (default 200).
    pub max_iter: usize,
    /// SQP KKT tolerance (default 1e-6).
    pub tol: f64,
    /// SQP Hessian model (default `gauss_newton`).
    pub hessian: HessianModel,
    /// With a curvature model: Gauss-Newton until the SQP step's largest
    /// coefficient change falls to this [m, rad], the curvature after that
    /// (far from the optimum the exact Lagrangian Hessian is so indefinite
    /// that the SQP shifts it by 1e10). Absent: the curvature from the start.
    pub curvature_after_step: Option<f64>,
    /// With `exact` or `finite_difference`: the curvature is evaluated at
    /// every k-th Hessian after the switch and reused in between (Gauss-Newton
    /// is always current; default 1: every time). Measured on the warm 0.14 m
    /// step: reusing the first curvature to the end (100) took 92 iterations
    /// where evaluating it every time takes 10.
    pub curvature_every: usize,
}

impl Default for GaitSettings {
    fn default() -> Self {
        GaitSettings {
            step_length: 0.14,
            step_height: 0.0,
            t_ssp: 0.6,
            t_dsp: 0.2,
            degree: 5,
            trunk_coeffs: 40,
            swing_coeffs: 30,
            grid_dt: 0.005,
            friction: 0.5,
            cop_fraction: 0.6,
            speed_fraction: 0.6,
            clearance: 0.02,
            clearance_window: 0.5,
            knee_min: 0.1,
            fz_min: 1.0,
            margin: 0.01,
            actuation: Actuation::Sea,
            max_iter: 200,
            tol: 1e-6,
            hessian: HessianModel::GaussNewton,
            curvature_after_step: None,
            curvature_every: 1,
        }
    }
}

impl GaitSettings {
    /// These settings with the compiled exact curvature after the step has
    /// fallen to 1e-2 (`hessian = "exact"`, `curvature_after_step = 1e-2`):
    /// the retry for a task Gauss-Newton leaves at `max_iterations`. It
    /// solves rigid 0.20 and 0.24 m from the default guess, which end
    /// `max_iterations` with Gauss-Newton (docs/gait.md).
    pub fn with_exact_curvature(&self) -> GaitSettings {
        GaitSettings {
            hessian: HessianModel::Exact,
            curvature_after_step: Some(1e-2),
            ..self.clone()
        }
    }

    /// These settings for the online warm solve from a stored tangent's
    /// prediction ([`crate::gait::StepSolver::solve_online`]): the exact
    /// curvature after the step has fallen to 1e-2, evaluated at every
    /// second Hessian and reused in between (`curvature_every = 2`). On the
    /// warm 0.14 m step from 0.12 m it keeps the 5 iterations of evaluating
    /// it every time (KKT 6.1e-7 against 2.1e-7, the 1 ms cost the same to
    /// 4.4e-9) with 2 curvatures instead of 4 (docs/gait.md).
    pub fn for_online_warm(&self) -> GaitSettings {
        GaitSettings {
            curvature_every: 2,
            ..self.with_exact_curvature()
        }
    }

    /// Total step duration `t_ssp + t_dsp` [s].
    pub fn duration(&self) -> f64 {
        self.t_ssp + self.t_dsp
    }

    /// Number of grid intervals over the step.
    pub fn n_grid(&self) -> usize {
        (self.duration() / self.grid_dt).round() as usize
    }

    /// Number of grid intervals in the SSP (touchdown is grid point `n_ssp`).
    pub fn n_ssp(&self) -> usize {
        (self.t_ssp / self.grid_dt).round() as usize
    }

    /// Reads a TOML file of overrides (unknown fields are errors). Every
    /// error names `file`, a value out of range too (as `File`, with the
    /// field), so each command that reads a `--config` says which file.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, GaitError> {
        let s: GaitSettings = toml::from_str(text).map_err(|e| GaitError::File {
            file: file.to_string(),
            field: e
                .span()
                .map(|r| format!("bytes {}..{}", r.start, r.end))
                .unwrap_or_else(|| "-".into()),
            reason: e.message().to_string(),
        })?;
        s.validate().map_err(|e| match e {
            GaitError::InvalidSetting {
                field,
                value,
                reason,
            } => GaitError::File {
                file: file.to_string(),
                field: field.to_string(),
                reason: format!("{value}: {reason}"),
            },
            e => e,
        })?;
        Ok(s)
    }

    /// Every field in range, the grid consistent with phases and knots.
    pub fn validate(&self) -> Result<(), GaitError> {
        self.validate_step()?;
        self.validate_splines()?;
        self.validate_grid()?;
        self.validate_limits()?;
        self.validate_solver()
    }

    /// Step length and height finite, both phases positive.
    fn validate_step(&self) -> Result<(), GaitError> {
        if !self.step_length.is_finite() {
            return bad("step_length", self.step_length, "must be finite");
        }
        if !self.step_height.is_finite() {
            return bad("step_height", self.step_height, "must be finite");
        }
        if !positive(self.t_ssp) {
            return bad("t_ssp", self.t_ssp, "must be positive");
        }
        if !positive(self.t_dsp) {
            return bad(
                "t_dsp",
                self.t_dsp,
                "must be positive (the DSP splits the wrench smoothly)",
            );
        }
        Ok(())
    }

    /// Degree and coefficient counts leave room for the cyclic and the
    /// lift-off / touchdown conditions.
    fn validate_splines(&self) -> Result<(), GaitError> {
        if self.degree < 5 || self.degree > crate::spline::MAX_DEGREE {
            return bad(
                "degree",
                self.degree as f64,
                "must be 5..=12: tau_m needs a continuous 4th derivative",
            );
        }
        if self.trunk_coeffs < 10.max(self.degree + 1) {
            return bad(
                "trunk_coeffs",
                self.trunk_coeffs as f64,
                "must be >= 10 (5 cyclic conditions at each end) and > degree",
            );
        }
        if self.swing_coeffs < 11.max(self.degree + 1) {
            return bad(
                "swing_coeffs",
                self.swing_coeffs as f64,
                "must be >= 11 (5 fixed at lift-off, 5 at touchdown) and > degree",
            );
        }
        Ok(())
    }

    /// The grid divides both phases and has at least 3 points per knot
    /// interval (needs valid phases and splines).
    fn validate_grid(&self) -> Result<(), GaitError> {
        if !positive(self.grid_dt) {
            return bad("grid_dt", self.grid_dt, "must be positive");
        }
        for (f, t) in [("t_ssp", self.t_ssp), ("t_dsp", self.t_dsp)] {
            let k = t / self.grid_dt;
            if (k - k.round()).abs() > 1e-6 || k.round() < 2.0 {
                return bad(
                    "grid_dt",
                    self.grid_dt,
                    &format!("must divide {f} = {t} s into at least 2 intervals"),
                );
            }
        }
        let knot_t = self.duration() / (self.trunk_coeffs - self.degree) as f64;
        let knot_s = self.t_ssp / (self.swing_coeffs - self.degree) as f64;
        if knot_t.min(knot_s) < 3.0 * self.grid_dt - 1e-12 {
            return bad(
                "grid_dt",
                self.grid_dt,
                &format!(
                    "fewer than 3 grid points per knot interval (knots every {:.4} s): the optimiser would exploit the grid; use fewer coefficients or a finer grid",
                    knot_t.min(knot_s)
                ),
            );
        }
        Ok(())
    }

    /// Contact, clearance, knee and margin limits in range.
    fn validate_limits(&self) -> Result<(), GaitError> {
        if !positive(self.friction) {
            return bad("friction", self.friction, "must be positive");
        }
        for (f, v) in [
            ("cop_fraction", self.cop_fraction),
            ("speed_fraction", self.speed_fraction),
            ("clearance_window", self.clearance_window),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return bad(f, v, "must be in (0, 1]");
            }
        }
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return bad("clearance", self.clearance, "must be >= 0");
        }
        if !(self.knee_min.is_finite() && self.knee_min > 0.0) {
            return bad(
                "knee_min",
                self.knee_min,
                "must be positive (the IK is singular at a straight knee)",
            );
        }
        if !(self.fz_min.is_finite() && self.fz_min >= 0.0) {
            return bad("fz_min", self.fz_min, "must be >= 0");
        }
        if !(self.margin >= 0.0 && self.margin < 0.5) {
            return bad("margin", self.margin, "must be in [0, 0.5)");
        }
        Ok(())
    }

    /// The SQP's iteration limit, tolerance and curvature switches.
    fn validate_solver(&self) -> Result<(), GaitError> {
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be at least 1");
        }
        if !positive(self.tol) {
            return bad("tol", self.tol, "must be positive");
        }
        if self.curvature_every == 0 {
            return bad("curvature_every", 0.0, "must be at least 1");
        }
        if let Some(v) = self
            .curvature_after_step
            .filter(|v| !(*v >= 0.0 && v.is_finite()))
        {
            return bad("curvature_after_step", v, "must be finite and >= 0");
        }
        Ok(())
    }
}

/// Finite and > 0.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// The error naming `field`, its value and why it is refused.
fn bad(field: &'static str, value: f64, reason: &str) -> Result<(), GaitError> {
    Err(GaitError::InvalidSetting {
        field,
        value,
        reason: reason.to_string(),
    })
}
