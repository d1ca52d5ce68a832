//! Step-planner settings: robot data, gait timing, weights of (15), limits.
use super::PlannerError;
use crate::control::contact::ContactLimits;
use crate::model::{FootGeometry, Model};

/// Settings of the MPC step planner. Every field is public; [`Default`] is
/// the bundled robot ([`PlannerSettings::for_model`] of `Model::bundled()`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings {
    /// Total mass m [kg] (default: the model's, 67 kg).
    pub mass: f64,
    /// Gravitational acceleration [m/s^2] (default: the model's).
    pub gravity: f64,
    /// Constant CoM height above the ground [m] (default: the model's CoM
    /// height in the nominal posture, 0.941 m). A state may override it.
    pub com_height: f64,
    /// Sole extent along x, heel < 0 < toe [m] (default: the model's foot).
    pub foot: FootGeometry,
    /// Contact limits (6) used for planning (default
    /// `ContactLimits::planning()`: mu 0.5, 60 % of the CoP range). Only `mu`
    /// and `cop_fraction` are used: the planner's split fixes each foot's
    /// normal force to its share of m g, so `f_z >= 0` is the normal-force
    /// condition and `fz_min`/`fz_max` do not apply.
    pub contact: ContactLimits,
    /// Single-support duration [s] (default 0.6).
    pub t_ssp: f64,
    /// Double-support duration [s] (default 0.2).
    pub t_dsp: f64,
    /// Prediction horizon t_p [s] (default 2.0, as in the paper).
    pub horizon: f64,
    /// Degree of the CoM B-spline (default 5: the planned wrenches are then
    /// C2, which the SEA motor torques need).
    pub degree: usize,
    /// Free spline coefficients after fixing x, xd, xdd at the start
    /// (default 20, as in the paper; the spline has `n_free + 3`).
    pub n_free: usize,
    /// Constraint grid spacing [s] (default 0.01). Constraints (6) hold at
    /// every grid point; 0.1 s (the paper's) lets the CoP leave the foot in
    /// between.
    pub grid_dt: f64,
    /// a0 of (15) on `(x_hat - x(t_p))^2` [1/m^2] (default 100).
    pub w_terminal_pos: f64,
    /// a1 of (15) on `(xd_hat - xd(t_p))^2` [s^2/m^2] (default 100).
    pub w_terminal_vel: f64,
    /// a2 of (15) on `int xdd^2 dt` [s^3/m^2] (default 1).
    pub w_accel: f64,
    /// Tie-break weight on `sum_k (L_k - v_des (t_ssp + t_dsp))^2` [1/m^2]
    /// (default 1e-2). Makes the footholds unique where (6) is slack; keep it
    /// small against a0..a2 so it only decides what (15) leaves open.
    pub w_tie_break: f64,
    /// Shortest step, negative = backward [m] (default -0.30).
    pub step_min: f64,
    /// Longest step [m] (default 0.45).
    pub step_max: f64,
    /// Time over which the CoP margin ramps in from the full foot at t = 0
    /// to `cop_fraction` [s] (default 0.1). A measured state whose CoP uses
    /// the whole foot is then still plannable.
    pub margin_ramp: f64,
    /// Active-set changes allowed per QP (default 400).
    pub max_iter: usize,
    /// Constraint tolerance of the QP, relative to the row norm (default 1e-10).
    pub feas_tol: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings::for_model(&Model::bundled())
    }
}

impl PlannerSettings {
    /// Defaults with the robot data (mass, gravity, foot, CoM height in the
    /// nominal posture) taken from `model`.
    pub fn for_model(model: &Model) -> Self {
        PlannerSettings {
            mass: model.total_mass(),
            gravity: model.gravity_accel(),
            com_height: model.com(&model.nominal_posture())[1],
            foot: model.foot(),
            contact: ContactLimits::planning(),
            t_ssp: 0.6,
            t_dsp: 0.2,
            horizon: 2.0,
            degree: 5,
            n_free: 20,
            grid_dt: 0.01,
            w_terminal_pos: 100.0,
            w_terminal_vel: 100.0,
            w_accel: 1.0,
            w_tie_break: 1e-2,
            step_min: -0.30,
            step_max: 0.45,
            margin_ramp: 0.1,
            max_iter: 400,
            feas_tol: 1e-10,
        }
    }

    /// Step period `t_ssp + t_dsp` [s].
    pub fn step_period(&self) -> f64 {
        self.t_ssp + self.t_dsp
    }

    /// Number of grid points `0, dt, ..., horizon`.
    pub fn n_grid(&self) -> usize {
        (self.horizon / self.grid_dt).round() as usize + 1
    }

    /// Most footholds that can touch down within the horizon.
    pub fn max_steps(&self) -> usize {
        (self.horizon / self.step_period()).ceil() as usize
    }

    /// Admissible CoP interval `[p_min, p_max]` [m] at plan time `t` [s]:
    /// the full foot at t = 0, shrinking linearly to `cop_fraction` of it
    /// at `margin_ramp`.
    pub fn cop_bounds(&self, t: f64) -> (f64, f64) {
        let ramp = if self.margin_ramp > 0.0 {
            (t / self.margin_ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let frac = 1.0 - (1.0 - self.contact.cop_fraction) * ramp;
        let mid = 0.5 * (self.foot.heel + self.foot.toe);
        let half = 0.5 * (self.foot.toe - self.foot.heel) * frac;
        (mid - half, mid + half)
    }

    /// Check every field; called by [`super::Planner::new`]. The first
    /// failing row of the table (in field order) is the error.
    pub fn validate(&self) -> Result<(), PlannerError> {
        let (f, dt) = (self.contact.cop_fraction, self.grid_dt);
        let steps = self.horizon / dt;
        let convex = "must be positive (the QP must be strictly convex)";
        let positive = |field, value: f64, reason| (field, value, value > 0.0, reason);
        let rows: [(&'static str, f64, bool, &'static str); 22] = [
            positive("mass", self.mass, "must be positive [kg]"),
            positive("gravity", self.gravity, "must be positive [m/s^2]"),
            positive("com_height", self.com_height, "must be positive [m]"),
            (
                "foot.heel",
                self.foot.heel,
                self.foot.heel < self.foot.toe,
                "heel must lie behind toe",
            ),
            positive("contact.mu", self.contact.mu, "must be positive"),
            (
                "contact.cop_fraction",
                f,
                f > 0.0 && f <= 1.0,
                "must be in (0, 1]",
            ),
            positive("t_ssp", self.t_ssp, "must be positive [s]"),
            positive("t_dsp", self.t_dsp, "must be positive [s]"),
            positive("horizon", self.horizon, "must be positive [s]"),
            (
                "grid_dt",
                dt,
                dt > 0.0 && dt <= self.horizon,
                "must be in (0, horizon] [s]",
            ),
            (
                "grid_dt",
                dt,
                (steps - steps.round()).abs() < 1e-9 && steps <= 1e5,
                "must divide the horizon into at most 1e5 intervals",
            ),
            (
                "degree",
                self.degree as f64,
                (3..=7).contains(&self.degree),
                "must be in 3..=7 (xdd must be continuous)",
            ),
            (
                "n_free",
                self.n_free as f64,
                self.n_free > self.degree && self.n_free <= 200,
                "must be in degree+1..=200",
            ),
            positive("w_terminal_pos", self.w_terminal_pos, convex),
            positive("w_terminal_vel", self.w_terminal_vel, convex),
            positive("w_accel", self.w_accel, convex),
            positive("w_tie_break", self.w_tie_break, convex),
            (
                "step_min",
                self.step_min,
                self.step_min < self.step_max,
                "must be below step_max [m]",
            ),
            (
                "step_max",
                self.step_max,
                self.step_max > self.step_min,
                "must exceed step_min [m]",
            ),
            (
                "margin_ramp",
                self.margin_ramp,
                self.margin_ramp >= 0.0,
                "must be non-negative [s]",
            ),
            positive("max_iter", self.max_iter as f64, "must be positive"),
            (
                "feas_tol",
                self.feas_tol,
                self.feas_tol > 0.0 && self.feas_tol < 1e-3,
                "must be in (0, 1e-3)",
            ),
        ];
        for (field, value, ok, reason) in rows {
            if !(value.is_finite() && ok) {
                return Err(PlannerError::BadSetting {
                    field,
                    value,
                    reason,
                });
            }
        }
        Ok(())
    }
}
