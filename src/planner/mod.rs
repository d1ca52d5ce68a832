//! MPC step planner on the CoM point-mass model (paper Sec. V, (15)-(16))
//! and the foot-placement heuristic (17).
//!
//! At every touchdown [`Planner::solve`] takes the measured CoM state and
//! the gait phase and returns the CoM trajectory over a 2 s horizon (a
//! degree-5 B-spline fixed at the start to the measured x, xd, xdd, 20 free
//! coefficients) and the future footholds (relative to the stance sole)
//! minimising (15) subject to (6) on a 10 ms grid and the step bounds.
//!
//! * Contact wrench (16) and its split (9): the point-mass wrench
//!   `m (g + xdd_c)` with zero moment about the CoM is moved to the
//!   load-weighted point `r = sum_i alpha_i s_i` between the soles; each
//!   loaded foot carries `alpha_i` of it at its own sole, with the same CoP
//!   offset `p = x - h xdd / g - r`. In DSP `alpha` of the rear foot goes
//!   1 -> 0 as `1 - (10u^3 - 15u^4 + 6u^5)`. Splitting `alpha W` and
//!   `(1 - alpha) W` each to its own sole instead would force the ZMP into
//!   both feet at once and forbid steps longer than the foot.
//! * Tie-break: (15) does not contain the footholds, so where (6) is slack
//!   any foothold is optimal; `w_tie_break sum_k (L_k - v_des T_step)^2`
//!   (step lengths toward the one walking at `v_des` needs) makes the QP
//!   strictly convex, so the plan is unique.
//! * Validity between grid points: (6) is imposed at every 10 ms grid
//!   point (4 rows each); the tests check the plan on a 1 ms grid as well.
//! * Solver: with constant height the problem is a strictly convex QP; a
//!   dual active-set method on sparse rows ([`qp`]) solves it, warm-started
//!   from the previous plan's active set shifted in time.
//! * Optional CoM height spline ([`VerticalPlanner`]): z(t) a second spline
//!   of the same basis; the contact rows become bilinear and the SQP solves
//!   the NLP ([`vertical_nlp`]), for stepping up or down.
//! * Infeasible requests: the fallback minimises the largest violation of
//!   (6) (one slack on all rows), then (15) at that violation, and reports
//!   [`PlanStatus::Infeasible`] with that plan.
mod error;
mod formulation;
mod heuristic;
mod plan;
pub mod qp;
pub mod report;
mod rows;
mod schedule;
mod settings;
mod solver;
mod state;
mod status;
mod vertical;
pub mod vertical_nlp;

pub use error::PlannerError;
pub use formulation::{Formulation, Mode, N_FIXED, ROWS_PER_POINT};
pub use heuristic::FootPlacement;
pub use plan::{FootLoad, Plan, Sample, SampleFoot};
pub use rows::SparseRows;
pub use schedule::{alpha, FootRef, Schedule, Segment};
pub use settings::PlannerSettings;
pub use solver::{Planner, WarmStart};
pub use state::{Phase, PlannerState};
pub use status::PlanStatus;
pub use vertical::{VerticalPlanner, VerticalSettings, VerticalState};
pub use vertical_nlp::VerticalNlp;
