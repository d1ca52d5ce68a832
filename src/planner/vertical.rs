//! The planner with the optional second spline, the CoM height z(t)
//! ([`super::vertical_nlp`]): for stepping up or down, or to let the CoM
//! move vertically. The bilinear rows make it a nonlinear program, solved
//! by the SQP ([`crate::sqp`]) through its public API, started from the
//! constant-height QP's plan (x, footholds) and the height cost's
//! unconstrained minimiser (z).
//!
//! ```no_run
//! use seawalk::planner::{PlannerSettings, PlannerState, VerticalPlanner, VerticalSettings, VerticalState, WarmStart};
//! let s = PlannerSettings::default();
//! let mut p = VerticalPlanner::new(s, VerticalSettings::default()).unwrap();
//! let up = VerticalState { step_heights: vec![0.1], ..Default::default() };
//! let plan = p.solve(&PlannerState::nominal(&s, 0.175, 0.3), &up, WarmStart::Cold);
//! let [z, zd, zdd] = plan.com_z(1.0);
//! ```
//!
//! ## Memory allocation
//! Unlike [`super::Planner::solve`], [`VerticalPlanner::solve`] allocates:
//! it builds one SQP solver (and its clarabel QP) per call.
use super::formulation::N_FIXED;
use super::plan::sole_height;
use super::solver::set_costs;
use super::vertical_nlp::{VerticalData, VerticalNlp};
use super::{Plan, PlanStatus, Planner, PlannerError, PlannerSettings, PlannerState, WarmStart};
use crate::sqp::{HessianMode, Problem, Solver, SqpSettings, SqpStatus};
use serde::{Deserialize, Serialize};

/// Largest violation a solved plan may show when re-measured (as the
/// constant-height planner's self-check: m of CoP, m/s^2 of friction).
const SELF_CHECK_TOL: f64 = 1e-6;

/// Settings of the height spline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalSettings {
    /// Weight of `int (z - e - h)^2 dt`, the CoM height above the loaded
    /// soles' weighted height `e` against `h` (the state's `com_z`, else
    /// the planner's `com_height`) [1/(m^2 s)] (default 100).
    pub w_track: f64,
    /// Weight of `int zdd^2 dt` [s^3/m^2] (default 1, as a2 of (15)).
    pub w_zdd: f64,
    /// Keep z at its start height (the height spline present but flat; zd,
    /// zdd taken as 0). The rows stay bilinear: a cross-check against the
    /// constant-height QP (default false).
    pub pinned: bool,
    /// KKT tolerance of the SQP (default 1e-9).
    pub tol: f64,
    /// SQP iteration limit (default 100).
    pub max_iter: usize,
}

impl Default for VerticalSettings {
    fn default() -> Self {
        VerticalSettings {
            w_track: 100.0,
            w_zdd: 1.0,
            pinned: false,
            tol: 1e-9,
            max_iter: 100,
        }
    }
}

impl VerticalSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let bad = |field, value, reason| PlannerError::BadSetting {
            field,
            value,
            reason,
        };
        for (field, v) in [
            ("vertical.w_track", self.w_track),
            ("vertical.w_zdd", self.w_zdd),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "must be positive (z must be unique)"));
            }
        }
        if !(self.tol.is_finite() && self.tol > 0.0 && self.tol < 1e-3) {
            return Err(bad("vertical.tol", self.tol, "must be in (0, 1e-3)"));
        }
        if self.max_iter == 0 {
            return Err(bad("vertical.max_iter", 0.0, "must be positive"));
        }
        Ok(())
    }
}

/// The vertical part of the measured state and the terrain: the `"vertical"`
/// object of a `seawalk plan --state` file. Heights relative to the stance
/// sole [m].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerticalState {
    /// CoM `[z, zd, zdd]` [m, m/s, m/s^2]; default: at rest at the height
    /// `h` above the loaded soles.
    #[serde(default)]
    pub com_z: Option<[f64; 3]>,
    /// Height of the previous (rear or swing-origin) sole [m] (default 0).
    #[serde(default)]
    pub previous_z: f64,
    /// Heights of the future footholds in touchdown order [m]; the last
    /// one repeats (default: all 0, flat ground). `[0.1]`: a step up onto
    /// a 10 cm platform.
    #[serde(default)]
    pub step_heights: Vec<f64>,
}

impl VerticalState {
    /// The first field out of range and its value.
    pub fn first_problem(&self, state: &PlannerState) -> Option<(&'static str, f64)> {
        if let Some(c) = self.com_z {
            if !(c[0].is_finite() && c[0] > 0.0 && c[0] < 10.0) {
                return Some(("vertical.com_z", c[0]));
            }
            if let Some(&v) = c[1..].iter().find(|v| !(v.is_finite() && v.abs() <= 1e3)) {
                return Some(("vertical.com_z", v));
            }
        }
        if !(self.previous_z.is_finite() && self.previous_z.abs() < 10.0) {
            return Some(("vertical.previous_z", self.previous_z));
        }
        if let Some(&v) = self
            .step_heights
            .iter()
            .find(|v| !(v.is_finite() && v.abs() < 10.0))
        {
            return Some(("vertical.step_heights", v));
        }
        // The previous sole is told apart from the stance sole by its x.
        if state.previous_x == state.stance_x && self.previous_z != 0.0 {
            return Some(("vertical.previous_z", self.previous_z));
        }
        None
    }

    /// Check the fields; `file` names the source in errors.
    pub fn validate(&self, state: &PlannerState, file: &str) -> Result<(), PlannerError> {
        match self.first_problem(state) {
            None => Ok(()),
            Some((field, value)) => Err(PlannerError::BadState {
                file: file.into(),
                field,
                reason: if field == "vertical.previous_z" && value.is_finite() {
                    format!("{value} m for a previous sole at the stance sole's x")
                } else {
                    format!("{value} is not a finite height/rate in range")
                },
            }),
        }
    }
}

/// The step planner with the CoM height spline.
#[derive(Debug, Clone)]
pub struct VerticalPlanner {
    planner: Planner,
    vs: VerticalSettings,
    plan: Plan,
    sqp_status: SqpStatus,
    nlp: Option<VerticalNlp>,
}

impl VerticalPlanner {
    /// A planner for these settings (both validated).
    pub fn new(settings: PlannerSettings, vs: VerticalSettings) -> Result<Self, PlannerError> {
        vs.validate()?;
        let planner = Planner::new(settings)?;
        let plan = planner.plan().clone();
        Ok(VerticalPlanner {
            planner,
            vs,
            plan,
            sqp_status: SqpStatus::Unsolved,
            nlp: None,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        self.planner.settings()
    }
    /// The height-spline settings.
    pub fn vertical_settings(&self) -> &VerticalSettings {
        &self.vs
    }
    /// How the last SQP ended (`Unsolved` when it did not run).
    pub fn sqp_status(&self) -> SqpStatus {
        self.sqp_status
    }
    /// The last plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// The NLP of the last call (for inspection and derivative checks;
    /// `None` before the first valid state).
    pub fn nlp(&self) -> Option<&VerticalNlp> {
        self.nlp.as_ref()
    }

    /// Plan from `state` and `vertical`. Never panics and never errors:
    /// how it ended is the plan's status ([`PlanStatus::Solved`] only when
    /// the SQP converged and every row holds when re-measured). `warm` is
    /// passed to the constant-height QP that gives the start.
    pub fn solve(
        &mut self,
        state: &PlannerState,
        vertical: &VerticalState,
        warm: WarmStart,
    ) -> &Plan {
        self.sqp_status = SqpStatus::Unsolved;
        let s = *self.planner.settings();
        let h_ref = state.com_z.unwrap_or(s.com_height);
        let qp_state = PlannerState {
            com_z: Some(h_ref),
            ..*state
        };
        let qp_status = self.planner.solve(&qp_state, warm).status();
        self.plan.clone_from(self.planner.plan());
        if qp_status == PlanStatus::InvalidInput || vertical.first_problem(state).is_some() {
            self.plan.status = PlanStatus::InvalidInput;
            self.plan.max_violation = f64::INFINITY;
            return &self.plan;
        }
        let n1 = self.planner.build_qp(&qp_state);
        let (form, schedule, hx, gx) = self.planner.qp_parts();
        let prev_rel = state.previous_x - state.stance_x;
        let heights = &vertical.step_heights;
        let foot_z = |f| sole_height(f, heights, prev_rel, vertical.previous_z);
        let z0 = match (self.vs.pinned, vertical.com_z) {
            (false, Some(c)) => c,
            (true, Some(c)) => [c[0], 0.0, 0.0],
            (_, None) => {
                // Start at h_ref above the support's load-weighted sole height.
                let e0: f64 = schedule
                    .support(0.0)
                    .iter()
                    .map(|(f, a)| a * foot_z(*f))
                    .sum();
                [h_ref + e0, 0.0, 0.0]
            }
        };
        let cfx = form.fixed_coeffs([state.com[0] - state.stance_x, state.com[1], state.com[2]]);
        let cfz = form.fixed_coeffs(z0);
        let mut nlp = VerticalNlp::new(
            form,
            VerticalData {
                settings: &s,
                schedule,
                cfx,
                cfz,
                hx,
                gx,
                foot_z: &foot_z,
                h_ref,
                w_track: self.vs.w_track,
                w_zdd: self.vs.w_zdd,
                pinned: self.vs.pinned.then_some(z0[0]),
            },
        );
        let nf = s.n_free;
        let mut u0 = vec![0.0; nlp.n()];
        u0[..nf].copy_from_slice(&self.plan.coeffs[N_FIXED..]);
        u0[nf..n1].copy_from_slice(&self.plan.footholds_rel);
        if self.vs.pinned {
            u0[n1..].fill(z0[0]);
        } else {
            nlp.z_start(&mut u0[n1..]);
        }
        nlp.set_start(&u0);
        let qp_candidate = {
            let mut u = u0.clone();
            u[n1..].fill(z0[0]);
            (nlp.max_violation(&u), u)
        };
        let settings = SqpSettings::default()
            .hessian(HessianMode::Exact)
            .tol(self.vs.tol)
            .max_iter(self.vs.max_iter);
        let (status, u, iterations, violation) = match Solver::new(nlp.clone(), settings) {
            Ok(mut solver) => {
                let r = solver.solve();
                let v = nlp.max_violation(&r.x);
                (r.status, r.x.clone(), r.iterations, v)
            }
            Err(_) => (SqpStatus::NumericalError, u0.clone(), 0, f64::INFINITY),
        };
        self.sqp_status = status;
        self.nlp = Some(nlp);
        let infeasible = status.is_infeasible() || qp_status.is_infeasible();
        let chosen = choose(status, infeasible, (u, violation), qp_candidate);
        let p = &mut self.plan;
        write_vertical(p, chosen, (nf, n1), z0[0], &cfz, vertical);
        p.iterations = iterations;
        set_costs(p, form, &s, state);
        &self.plan
    }
}

/// What to report: the SQP's plan `(u, violation)` when it converged and
/// holds; the least-violating of it and the flat-z QP plan when the request
/// is infeasible; otherwise a non-valid status. The flag says the flat plan
/// was taken.
fn choose(
    status: SqpStatus,
    infeasible: bool,
    (u, violation): (Vec<f64>, f64),
    qp_candidate: (f64, Vec<f64>),
) -> (PlanStatus, Vec<f64>, f64, bool) {
    if status.is_solved() && violation <= SELF_CHECK_TOL {
        (PlanStatus::Solved, u, violation, false)
    } else if infeasible {
        if qp_candidate.0 < violation {
            (PlanStatus::Infeasible, qp_candidate.1, qp_candidate.0, true)
        } else {
            (PlanStatus::Infeasible, u, violation, false)
        }
    } else if status == SqpStatus::MaxIterations {
        (PlanStatus::MaxIterations, u, f64::INFINITY, false)
    } else {
        (PlanStatus::NumericalError, u, f64::INFINITY, false)
    }
}

/// Writes the chosen variables `u` (x coefficients, `n1 - nf` footholds,
/// then z coefficients) into the plan, with the fixed z coefficients `cfz`
/// (or `height` throughout for the flat plan).
fn write_vertical(
    p: &mut Plan,
    (plan_status, u, violation, flat): (PlanStatus, Vec<f64>, f64, bool),
    (nf, n1): (usize, usize),
    height: f64,
    cfz: &[f64; N_FIXED],
    vertical: &VerticalState,
) {
    p.coeffs[N_FIXED..].copy_from_slice(&u[..nf]);
    p.footholds_rel.clear();
    p.footholds_rel.extend_from_slice(&u[nf..n1]);
    p.vertical = true;
    let flat_z = [height; N_FIXED];
    p.zcoeffs[..N_FIXED].copy_from_slice(if flat { &flat_z } else { cfz });
    p.zcoeffs[N_FIXED..].copy_from_slice(&u[n1..]);
    p.foot_heights.clear();
    p.foot_heights.extend_from_slice(&vertical.step_heights);
    p.previous_z = vertical.previous_z;
    p.height = height;
    p.status = plan_status;
    p.max_violation = violation;
}
