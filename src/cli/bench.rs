//! `seawalk bench ...`: each benchmark prints a ratio against a named
//! baseline measured in the same run.
use super::CliError;
use clap::{Args, Subcommand};

/// Benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCmd {
    /// M + h + both foot Jacobians, ours against Pinocchio (C++).
    Model(BenchOpts),
    /// Our SQP against Ipopt: the Hock-Schittkowski set, or `--scaling`.
    Nlp(super::nlp::NlpBenchArgs),
    /// The 0.14 m step primitive cold and warm, and Ipopt on the identical NLP.
    Gait(GaitBenchArgs),
    /// The default primitive library from scratch (goal: under 30 s).
    Library(BenchOpts),
    /// Real-time factor of the walking closed loop, standing beside it.
    Sim(super::sim::SimBenchArgs),
    /// One full control tick: median/p99 and allocations.
    Control(BenchOpts),
    /// Writing a run's results (logs, plot, animation) against the bare closed loop.
    SimOutput(BenchOpts),
    /// MPC step planner at touchdown, cold and warm, against Ipopt on the same NLP.
    Planner(BenchOpts),
    /// One walking-controller tick against the balancing tick on the same states.
    Walk(super::experiment::WalkBenchArgs),
}

/// Options common to all benchmarks.
#[derive(Debug, Args)]
pub struct BenchOpts {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Options of `bench gait`.
#[derive(Debug, Args)]
pub struct GaitBenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Skip the Ipopt baseline (it takes minutes).
    #[arg(long)]
    pub no_ipopt: bool,
}

/// Run a benchmark.
pub fn run(cmd: BenchCmd) -> Result<(), CliError> {
    match cmd {
        BenchCmd::Model(o) => super::model::bench(o),
        BenchCmd::Nlp(o) => super::nlp::bench(o),
        BenchCmd::Gait(o) => super::optimize::bench(o),
        BenchCmd::Library(o) => super::library::bench(o),
        BenchCmd::Sim(o) => super::sim::bench(o),
        BenchCmd::Control(o) => super::control::bench(o),
        BenchCmd::Planner(o) => super::plan::bench(o),
        BenchCmd::SimOutput(o) => super::sim::bench_output(o),
        BenchCmd::Walk(o) => super::experiment::bench(o),
    }
}
