//! How a planning call ended.
use serde::Serialize;

/// Outcome of [`super::Planner::solve`]. Only [`PlanStatus::Solved`] is a
/// plan satisfying every constraint; [`PlanStatus::Infeasible`] carries the
/// safest-step fallback, which violates (6) by the plan's `max_violation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// Optimal, (6) and the step bounds hold on the whole grid.
    Solved,
    /// No plan satisfies (6): the plan is the fallback that minimises the
    /// largest CoP excursion (friction rows counted in CoP metres, scaled by
    /// h/g), then (15) among those.
    Infeasible,
    /// The QP hit its iteration limit; the plan is not valid.
    MaxIterations,
    /// Non-finite data or a failed self-check; the plan is not valid.
    NumericalError,
    /// The state failed validation; no plan was computed.
    InvalidInput,
}

impl PlanStatus {
    /// True when the plan satisfies every constraint.
    pub fn is_valid(&self) -> bool {
        matches!(self, PlanStatus::Solved)
    }
    /// True when the request had no feasible plan (a fallback is given).
    pub fn is_infeasible(&self) -> bool {
        matches!(self, PlanStatus::Infeasible)
    }
    /// True when no usable plan came out.
    pub fn is_errored(&self) -> bool {
        matches!(
            self,
            PlanStatus::MaxIterations | PlanStatus::NumericalError | PlanStatus::InvalidInput
        )
    }
    /// Name as written in JSON.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanStatus::Solved => "solved",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::MaxIterations => "max_iterations",
            PlanStatus::NumericalError => "numerical_error",
            PlanStatus::InvalidInput => "invalid_input",
        }
    }
}
