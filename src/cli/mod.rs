//! Command-line front end. Each subcommand lives in its own file and only
//! calls the library's public API.
use clap::{Parser, Subcommand};

pub mod bench;
pub mod blend;
pub mod compare;
pub mod control;
pub mod demo;
pub mod experiment;
pub mod library;
pub mod model;
pub mod nlp;
pub mod optimize;
pub mod plan;
pub mod sim;

/// Error type of the command line: one line for the user. Exit code 2
/// (bad input) unless it is a [`NotSucceeded`] (exit code 1).
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// Exit codes of `seawalk`, the same for every subcommand.
pub mod exit_code {
    /// The command did what was asked (a robot that falls in a simulation
    /// is a result: its status is in the summary, the exit code is 0).
    pub const DONE: i32 = 0;
    /// The command ran but did not succeed: a simulation diverged
    /// numerically, an optimisation ended unsolved (`max_iterations`,
    /// `qp_failure`, infeasible, ...). Its results are still written.
    pub const NOT_SUCCEEDED: i32 = 1;
    /// Bad input: a malformed or missing file, an unknown key, an
    /// out-of-range value, an unusable `--out` (also clap's usage errors).
    pub const BAD_INPUT: i32 = 2;
}

/// A command that ran to its end without succeeding (exit code
/// [`exit_code::NOT_SUCCEEDED`]); the message says what ended it.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NotSucceeded(pub String);

/// `--sea FILE`: the SEA data (K, B, limits) a command runs with.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SeaArg {
    /// SEA data file (TOML). Default: urdf/c_runner.toml, read at run time;
    /// the copy compiled into the binary only when that file does not exist.
    #[arg(long = "sea", value_name = "FILE")]
    pub file: Option<std::path::PathBuf>,
}

/// The model with the SEA data of `--sea` (or its default); says on stderr
/// when the compiled-in copy is used.
pub fn load_model(sea: &SeaArg) -> Result<crate::model::Model, CliError> {
    let (params, note) = crate::model::SeaParams::resolve(sea.file.as_deref())?;
    if let Some(n) = note {
        eprintln!("note: {n}");
    }
    Ok(crate::model::Model::with_sea(params)?)
}

/// A result JSON must not carry `null` where a number overflowed (serde_json
/// writes NaN and infinity as `null`): the path of the first `null`, except
/// at the top-level keys in `may_be_null`, is an error.
pub fn check_json_finite(
    v: &serde_json::Value,
    what: &str,
    may_be_null: &[&str],
) -> Result<(), CliError> {
    fn first_null(v: &serde_json::Value, path: &mut String) -> bool {
        match v {
            serde_json::Value::Null => true,
            serde_json::Value::Array(a) => a.iter().enumerate().any(|(i, x)| {
                let n = path.len();
                path.push_str(&format!("[{i}]"));
                let found = first_null(x, path);
                if !found {
                    path.truncate(n);
                }
                found
            }),
            serde_json::Value::Object(o) => o.iter().any(|(k, x)| {
                let n = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                let found = first_null(x, path);
                if !found {
                    path.truncate(n);
                }
                found
            }),
            _ => false,
        }
    }
    let mut path = String::new();
    let found = match v {
        serde_json::Value::Object(o) => o
            .iter()
            .filter(|(k, _)| !may_be_null.contains(&k.as_str()))
            .any(|(k, x)| {
                path = k.clone();
                first_null(x, &mut path)
            }),
        other => first_null(other, &mut path),
    };
    if found {
        return Err(NotSucceeded(format!(
            "{what}: the result has a non-finite number at `{path}` (overflow or an undefined value)"
        ))
        .into());
    }
    Ok(())
}

/// The exit code for the error `e` returned by [`run`].
pub fn exit_code_of(e: &CliError) -> i32 {
    if e.downcast_ref::<NotSucceeded>().is_some() {
        exit_code::NOT_SUCCEEDED
    } else {
        exit_code::BAD_INPUT
    }
}

/// seawalk: optimal and robust walking for series-elastic bipeds.
#[derive(Debug, Parser)]
#[command(
    name = "seawalk",
    version,
    about,
    after_help = "Exit codes: 0 done (a robot that falls is a result), 1 ran but did not succeed \
                  (simulation diverged, optimisation not solved), 2 bad input."
)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Robot model: staleness check, kernel evaluation.
    #[command(subcommand)]
    Model(model::ModelCmd),
    /// Nonlinear programs generated under generated/nlp: list, solve.
    #[command(subcommand)]
    Nlp(nlp::NlpCmd),
    /// Optimal cyclic step primitive (Sec. IV): primitive.json, trajectory.csv, plots.
    Optimize(optimize::OptimizeArgs),
    /// Primitive library over the task space: build (resume, shard), merge, eval.
    Library(library::LibraryArgs),
    /// Transition (14) between two library steps: trajectory, limit margins.
    Blend(blend::BlendArgs),
    /// SEA-optimal vs rigid-optimal primitives over speed: can the SEA robot track each?
    CompareActuation(compare::CompareArgs),
    /// Run a simulation scene (TOML) and write its log.
    Simulate(sim::SimulateArgs),
    /// Intrinsic Cartesian stiffness (25)-(29) and stiffness design (33)-(37).
    Stiffness(control::StiffnessArgs),
    /// The main job on the bundled robot: model, stiffness, SQP, closed-loop scenes, push sweep.
    Demo(demo::DemoArgs),
    /// MPC step planner (15)-(16) on a state file (JSON).
    Plan(plan::PlanArgs),
    /// Walking experiments in closed loop (flat, ...): metrics.json, logs, plots.
    Experiment(experiment::ExperimentArgs),
    /// Benchmarks against named baselines, measured in the same run.
    #[command(subcommand)]
    Bench(bench::BenchCmd),
}

/// Dispatch a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Model(c) => model::run(c),
        Command::Nlp(c) => nlp::run(c),
        Command::Optimize(a) => optimize::run(a),
        Command::Library(a) => library::run(a),
        Command::Blend(a) => blend::run(a),
        Command::CompareActuation(a) => compare::run(a),
        Command::Simulate(a) => sim::run(a),
        Command::Stiffness(a) => control::run(a),
        Command::Bench(c) => bench::run(c),
        Command::Demo(a) => demo::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Experiment(a) => experiment::run(a),
    }
}
