//! `seawalk nlp list|solve` (owned by the SQP work).
use super::bench::BenchOpts;
use super::CliError;
use clap::Subcommand;

/// NLP commands.
#[derive(Debug, Subcommand)]
pub enum NlpCmd {
    /// List the generated problems.
    List,
}

/// Run an NLP command.
pub fn run(_cmd: NlpCmd) -> Result<(), CliError> {
    Err("nlp: not built yet".into())
}

/// `seawalk bench nlp`.
pub fn bench(_o: BenchOpts) -> Result<(), CliError> {
    Err("bench nlp: not built yet".into())
}
