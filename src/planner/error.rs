//! Errors of the step planner's setup and input parsing (a solve never
//! errors: it reports a [`super::PlanStatus`]).
use thiserror::Error;

/// Misuse caught when the planner is built or its input is read.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlannerError {
    /// A setting out of its admissible range.
    #[error("planner settings: {field} = {value} ({reason})")]
    BadSetting {
        /// Setting name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A field of the planner state out of its admissible range.
    #[error("{file}: field `{field}`: {reason}")]
    BadState {
        /// Where the state came from (a file name, or `<state>`).
        file: String,
        /// The offending field.
        field: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// The state file is not valid JSON of the expected shape.
    #[error("{file}:{line}:{column}: {reason}")]
    Parse {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message (names the unknown or missing field).
        reason: String,
    },
    /// The spline basis could not be built from the settings.
    #[error("planner settings: CoM spline: {0}")]
    Spline(#[from] crate::spline::SplineError),
}
