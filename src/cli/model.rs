//! `seawalk model check|eval`.
use super::bench::BenchOpts;
use super::CliError;
use clap::Subcommand;

/// Model commands.
#[derive(Debug, Subcommand)]
pub enum ModelCmd {
    /// Fail if generated/ does not match urdf/.
    Check,
}

/// Run a model command.
pub fn run(_cmd: ModelCmd) -> Result<(), CliError> {
    Err("model: not built yet".into())
}

/// `seawalk bench model`.
pub fn bench(_o: BenchOpts) -> Result<(), CliError> {
    Err("bench model: not built yet".into())
}
