//! `seawalk simulate` (owned by the simulator work).
use super::bench::BenchOpts;
use super::CliError;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `seawalk simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scene file (TOML).
    #[arg(long)]
    pub scene: PathBuf,
    /// Output directory for log.csv and summary.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `seawalk simulate`.
pub fn run(_a: SimulateArgs) -> Result<(), CliError> {
    Err("simulate: not built yet".into())
}

/// `seawalk bench sim`.
pub fn bench(_o: BenchOpts) -> Result<(), CliError> {
    Err("bench sim: not built yet".into())
}
