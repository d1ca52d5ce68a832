//! `seawalk stiffness` (owned by the control work).
use super::bench::BenchOpts;
use super::CliError;
use clap::Args;

/// Arguments of `seawalk stiffness`.
#[derive(Debug, Args)]
pub struct StiffnessArgs {
    /// Named posture.
    #[arg(long, default_value = "nominal")]
    pub posture: String,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Run `seawalk stiffness`.
pub fn run(_a: StiffnessArgs) -> Result<(), CliError> {
    Err("stiffness: not built yet".into())
}

/// `seawalk bench control`.
pub fn bench(_o: BenchOpts) -> Result<(), CliError> {
    Err("bench control: not built yet".into())
}
