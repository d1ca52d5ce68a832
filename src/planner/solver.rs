//! The MPC step planner: build the QP for a state, solve it warm or cold,
//! fall back to the least-violating plan when no plan is feasible.
use super::formulation::{Formulation, Mode, N_FIXED, ROWS_PER_POINT};
use super::qp::ActiveSetQp;
use super::rows::SparseRows;
use super::schedule::Schedule;
use super::{Plan, PlanStatus, PlannerError, PlannerSettings, PlannerState};
use crate::control::qp::QpStatus;

/// Where the QP starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WarmStart {
    /// From the unconstrained minimiser.
    Cold,
    /// From the previous plan's active set shifted by `elapsed` seconds
    /// (the time since that plan's start, e.g. one step period at the next
    /// touchdown).
    Shift {
        /// Time since the previous plan started [s].
        elapsed: f64,
    },
}

/// Factor on (15) in the fallback's first phase: small, so the slack is
/// minimised first, and non-zero, so the QP stays strictly convex.
const FALLBACK_COST_SCALE: f64 = 1e-6;

/// Largest row violation a solved plan may show when re-measured (rows in
/// m of CoP and m/s^2 of friction): beyond it the plan is reported as a
/// numerical error rather than as valid.
const SELF_CHECK_TOL: f64 = 1e-6;

/// The step planner with every buffer it needs.
///
/// ## Memory allocation
/// [`Planner::new`] allocates; [`Planner::solve`] does not.
#[derive(Debug, Clone)]
pub struct Planner {
    settings: PlannerSettings,
    form: Formulation,
    schedule: Schedule,
    rows: SparseRows,
    h: Vec<f64>,
    g: Vec<f64>,
    qp: ActiveSetQp,
    plan: Plan,
    prev_active: Vec<usize>,
    warm: Vec<usize>,
    prev_steps_td: Vec<f64>,
    has_prev: bool,
}

impl Planner {
    /// A planner for these settings (validated).
    pub fn new(settings: PlannerSettings) -> Result<Self, PlannerError> {
        settings.validate()?;
        let form = Formulation::new(&settings)?;
        let n_max = settings.n_free + settings.max_steps() + 1;
        let m_max = ROWS_PER_POINT * settings.n_grid() + 2 * settings.max_steps() + 1;
        let plan = Plan::empty(&settings, form.spline.clone());
        Ok(Planner {
            rows: SparseRows::with_capacity(m_max, form.row_width()),
            h: vec![0.0; n_max * n_max],
            g: vec![0.0; n_max],
            qp: ActiveSetQp::new(n_max, m_max, settings.max_iter, settings.feas_tol),
            schedule: Schedule::with_capacity(&settings),
            plan,
            prev_active: Vec::with_capacity(n_max),
            warm: Vec::with_capacity(n_max),
            prev_steps_td: Vec::with_capacity(settings.max_steps()),
            has_prev: false,
            settings,
            form,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }
    /// The last plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// Rows of the last QP (for inspection and cross-checks).
    pub fn rows(&self) -> &SparseRows {
        &self.rows
    }

    /// Build the exact QP of `state` on the current schedule (after a
    /// [`Self::solve`] of the same state) and return its size; its cost is
    /// then [`Self::qp_parts`]'s `h`, `g`. For the height-spline NLP.
    pub(super) fn build_qp(&mut self, state: &PlannerState) -> usize {
        self.form.build(
            &self.settings,
            state,
            &self.schedule,
            Mode::Plan,
            &mut self.h,
            &mut self.g,
            &mut self.rows,
        )
    }
    /// Formulation, schedule and the last QP's `h` (row-major, stride its
    /// size) and `g`.
    pub(super) fn qp_parts(&self) -> (&Formulation, &Schedule, &[f64], &[f64]) {
        (&self.form, &self.schedule, &self.h, &self.g)
    }

    /// Plan from `state`. Never panics and never errors: how it ended is
    /// the plan's status. Allocation-free.
    pub fn solve(&mut self, state: &PlannerState, warm: WarmStart) -> &Plan {
        let s = self.settings;
        self.plan.iterations = 0;
        self.plan.footholds_rel.clear();
        if state.first_problem(s.t_ssp, s.t_dsp).is_some() {
            self.plan.status = PlanStatus::InvalidInput;
            self.plan.max_violation = f64::INFINITY;
            self.has_prev = false;
            return &self.plan;
        }
        self.schedule.build(
            &s,
            state.phase,
            state.t_in_phase,
            state.previous_x - state.stance_x,
        );
        self.shifted_warm_set(warm);
        let mut status = self.run(state, Mode::Plan, true);
        let mut violation = 0.0;
        if status == QpStatus::PrimalInfeasible {
            // Phase 1 starts from the rows active when infeasibility was
            // proven (same numbering; the slack's row comes last).
            self.warm.clear();
            self.warm.extend_from_slice(self.qp.active_set());
            status = self.run(state, Mode::MinViolation(FALLBACK_COST_SCALE), true);
            if status == QpStatus::Solved {
                let sigma = self.qp.x()[s.n_free + self.schedule.n_steps()].max(0.0);
                violation = sigma;
                let relax = sigma * (1.0 + 1e-7) + 1e-9;
                // Phase 2 starts from phase 1's active rows (same numbering;
                // the slack's own row, the last one, dropped).
                let sigma_row = self.rows.len() - 1;
                self.warm.clear();
                let active = self.qp.active_set().iter().filter(|&&i| i != sigma_row);
                self.warm.extend(active);
                status = self.run(state, Mode::Relaxed(relax), true);
                if status == QpStatus::PrimalInfeasible {
                    status = QpStatus::NonConvex;
                }
            }
        }
        self.finish(state, status, violation);
        &self.plan
    }

    /// Build and solve one QP; `warm` uses the prepared working set.
    fn run(&mut self, state: &PlannerState, mode: Mode, warm: bool) -> QpStatus {
        let n = self.form.build(
            &self.settings,
            state,
            &self.schedule,
            mode,
            &mut self.h,
            &mut self.g,
            &mut self.rows,
        );
        let start: &[usize] = if warm { &self.warm } else { &[] };
        let st = self.qp.solve(n, &self.h, &self.g, &self.rows, start);
        self.plan.iterations += self.qp.iterations();
        st
    }

    /// Map the previous active set to this plan's row numbering.
    fn shifted_warm_set(&mut self, warm: WarmStart) {
        self.warm.clear();
        let WarmStart::Shift { elapsed } = warm else {
            return;
        };
        if !self.has_prev || !elapsed.is_finite() || elapsed < 0.0 {
            return;
        }
        let s = &self.settings;
        let ng = s.n_grid();
        let shift = (elapsed / s.grid_dt).round() as usize;
        let passed = self
            .prev_steps_td
            .iter()
            .filter(|&&t| t <= elapsed + 1e-9)
            .count();
        let k_new = self.schedule.n_steps();
        for &id in &self.prev_active {
            let mapped = if id < ROWS_PER_POINT * ng {
                let (j, kind) = (id / ROWS_PER_POINT, id % ROWS_PER_POINT);
                (j >= shift).then(|| (j - shift) * ROWS_PER_POINT + kind)
            } else {
                let r = id - ROWS_PER_POINT * ng;
                let (k, side) = (r / 2, r % 2);
                (k >= passed && k - passed < k_new)
                    .then(|| ROWS_PER_POINT * ng + 2 * (k - passed) + side)
            };
            if let Some(m) = mapped {
                self.warm.push(m);
            }
        }
    }

    /// Copy the QP result into the plan and check it.
    fn finish(&mut self, state: &PlannerState, status: QpStatus, violation: f64) {
        let s = self.settings;
        let nf = s.n_free;
        let k = self.schedule.n_steps();
        let x = self.qp.x();
        let cf =
            self.form
                .fixed_coeffs([state.com[0] - state.stance_x, state.com[1], state.com[2]]);
        let p = &mut self.plan;
        p.coeffs[..N_FIXED].copy_from_slice(&cf);
        p.coeffs[N_FIXED..].copy_from_slice(&x[..nf]);
        p.footholds_rel.extend_from_slice(&x[nf..nf + k]);
        p.schedule.copy_from(&self.schedule);
        p.stance_x = state.stance_x;
        p.previous_x = state.previous_x;
        p.height = state.com_z.unwrap_or(s.com_height);
        set_costs(p, &self.form, &s, state);
        // The rows of the last QP hold the exact constraints when solved,
        // the relaxed ones in the fallback: re-measure against the exact ones.
        let exact_violation = if violation > 0.0 {
            violation
        } else {
            self.rows.max_violation(x)
        };
        p.status = match status {
            QpStatus::Solved if violation > 0.0 => PlanStatus::Infeasible,
            QpStatus::Solved if exact_violation <= SELF_CHECK_TOL => PlanStatus::Solved,
            QpStatus::Solved => PlanStatus::NumericalError,
            QpStatus::MaxIterations => PlanStatus::MaxIterations,
            _ => PlanStatus::NumericalError,
        };
        p.max_violation = if p.status.is_errored() {
            f64::INFINITY
        } else {
            exact_violation
        };
        // Remember the working set and touchdowns for the next warm start.
        self.prev_active.clear();
        self.prev_steps_td.clear();
        self.has_prev = p.status == PlanStatus::Solved;
        if self.has_prev {
            self.prev_active.extend_from_slice(self.qp.active_set());
            self.prev_steps_td
                .extend_from_slice(self.schedule.touchdowns());
        }
    }
}

/// (15) and the tie-break of `p`'s CoM curve and footholds, into `p`.
pub(super) fn set_costs(
    p: &mut Plan,
    form: &Formulation,
    s: &PlannerSettings,
    state: &PlannerState,
) {
    let t_end = s.horizon;
    let xe = form.spline.eval(&p.coeffs, t_end, 0);
    let ve = form.spline.eval(&p.coeffs, t_end, 1);
    let x_hat = state.com[0] - state.stance_x + state.v_des * s.horizon;
    p.cost = s.w_terminal_pos * (x_hat - xe).powi(2)
        + s.w_terminal_vel * (state.v_des - ve).powi(2)
        + s.w_accel * form.accel_integral(&p.coeffs);
    let l_nom = state.v_des * s.step_period();
    let mut prev = 0.0;
    p.tie_break = 0.0;
    for &d in &p.footholds_rel {
        p.tie_break += s.w_tie_break * (d - prev - l_nom).powi(2);
        prev = d;
    }
}
