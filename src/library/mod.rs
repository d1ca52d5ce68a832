//! The primitive library over the task space (step length, step height):
//! building it in parallel with warm starts, resuming, sharding and merging
//! ([`build`], [`merge`]); querying it ([`Library`]: stored primitives,
//! the generalisation [`Regression`], blending (14) [`Blend`]); the cost of
//! transport of every primitive ([`cost_of_transport`]). See `docs/library.md`.
mod attempt;
mod blend;
mod blend_report;
mod build;
mod compare;
mod cot;
mod error;
mod eval;
mod fastest;
mod feasibility;
mod index;
mod merge;
mod open;
mod plot;
mod regression;
mod task;
mod trajectory;
mod warm;

pub use blend::{check_limits, Beta, Blend, BlendSettings, GroupMargin, LimitCheck};
pub use blend_report::{blend_report, largest_changes, BlendReport, ChangeRow};
pub use build::{build, finish, spec_model, task_settings, BuildEvent, BuildReport, BuildSpec};
pub use compare::{
    compare_actuation, compare_actuation_with, comparison_csv, comparison_svg, CompareRow,
    Comparison, FastestBoth,
};
pub use cot::{cost_of_transport, CostOfTransport, PAPER_COT, PAPER_COT_SPEED};
pub use error::LibraryError;
pub use eval::{holdout_eval, EvalReport, EvalRow};
pub use fastest::{fastest_feasible, Fastest, SpeedProbe, Verdict, MAX_SPEED};
pub use feasibility::{phase1, Feasibility};
pub use index::{
    scan_tasks, Attempt, Counts, Entry, Index, SeaRecord, INDEX_FILE, RESULT_FILE, TASKS_DIR,
};
pub use merge::merge;
pub use open::{Library, GENERALISATION_FILE};
pub use plot::line_chart;
pub use regression::Regression;
pub use task::{parse_range, task_grid, Shard, Task, TASK_RESOLUTION};
pub use trajectory::{StepTrajectory, Trajectory, TrajectoryPoint};
pub use warm::{
    carry, optimize_carried, pull_to_default, secant, secant_weight, shift, Carry, Solved,
};
