//! How a solve ended.
use std::fmt;

/// Termination status of [`Solver::solve`](super::Solver::solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SqpStatus {
    /// `solve` has not run yet.
    #[default]
    Unsolved,
    /// Scaled KKT error below `tol`.
    Solved,
    /// KKT error below `acceptable_tol` only.
    SolvedAcceptable,
    /// Iteration limit reached.
    MaxIterations,
    /// Stationary point of the constraint violation with nonzero violation.
    LocallyInfeasible,
    /// The QP subproblem could not be solved, even in elastic mode.
    QpFailure,
    /// The line search found no acceptable step.
    LineSearchFailure,
    /// Non-finite values from a callback at an accepted point, or a Hessian
    /// that no regularisation could make positive definite.
    NumericalError,
}

impl SqpStatus {
    /// Solved to `tol` or to the acceptable level.
    pub fn is_solved(&self) -> bool {
        matches!(self, SqpStatus::Solved | SqpStatus::SolvedAcceptable)
    }
    /// The problem was judged infeasible.
    pub fn is_infeasible(&self) -> bool {
        matches!(self, SqpStatus::LocallyInfeasible)
    }
    /// Ended by a numerical or QP failure rather than a limit or a verdict.
    pub fn is_errored(&self) -> bool {
        matches!(
            self,
            SqpStatus::QpFailure | SqpStatus::LineSearchFailure | SqpStatus::NumericalError
        )
    }
    /// snake_case name, as printed in JSON output (e.g. `"solved"`).
    pub fn as_str(&self) -> &'static str {
        match self {
            SqpStatus::Unsolved => "unsolved",
            SqpStatus::Solved => "solved",
            SqpStatus::SolvedAcceptable => "solved_acceptable",
            SqpStatus::MaxIterations => "max_iterations",
            SqpStatus::LocallyInfeasible => "locally_infeasible",
            SqpStatus::QpFailure => "qp_failure",
            SqpStatus::LineSearchFailure => "line_search_failure",
            SqpStatus::NumericalError => "numerical_error",
        }
    }
}

impl fmt::Display for SqpStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::SqpStatus::*;

    /// The JSON name is `as_str` (files written before the enum stay readable).
    #[test]
    fn serde_names_are_the_printed_ones() {
        for s in [
            Unsolved,
            Solved,
            SolvedAcceptable,
            MaxIterations,
            LocallyInfeasible,
            QpFailure,
            LineSearchFailure,
            NumericalError,
        ] {
            let j = serde_json::to_string(&s).unwrap();
            assert_eq!(j, format!("\"{}\"", s.as_str()));
            assert_eq!(serde_json::from_str::<super::SqpStatus>(&j).unwrap(), s);
        }
    }
}
