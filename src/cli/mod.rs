//! Command-line front end. Each subcommand lives in its own file and only
//! calls the library's public API.
use clap::{Parser, Subcommand};

pub mod bench;
pub mod control;
pub mod demo;
pub mod model;
pub mod nlp;
pub mod sim;

/// Error type of the command line: one line for the user, exit code 2.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// seawalk: optimal and robust walking for series-elastic bipeds.
#[derive(Debug, Parser)]
#[command(name = "seawalk", version, about)]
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
    /// Run a simulation scene (TOML) and write its log.
    Simulate(sim::SimulateArgs),
    /// Intrinsic Cartesian stiffness (25)-(29) and stiffness design (33)-(37).
    Stiffness(control::StiffnessArgs),
    /// The main job on the bundled robot: model, stiffness, SQP, closed-loop scenes, push sweep.
    Demo(demo::DemoArgs),
    /// Benchmarks against named baselines, measured in the same run.
    #[command(subcommand)]
    Bench(bench::BenchCmd),
}

/// Dispatch a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Model(c) => model::run(c),
        Command::Nlp(c) => nlp::run(c),
        Command::Simulate(a) => sim::run(a),
        Command::Stiffness(a) => control::run(a),
        Command::Bench(c) => bench::run(c),
        Command::Demo(a) => demo::run(a),
    }
}
