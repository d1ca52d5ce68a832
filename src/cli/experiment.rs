//! `seawalk experiment NAME [--quick] --out DIR`: the walking experiments
//! of `walk::experiment` (parses, runs, prints).
use super::{load_model, CliError, SeaArg};
use crate::gait::Primitive;
use crate::sim::simulation::Progress;
use crate::util::out_dir::OutDir;
use crate::walk::experiment::{self, ExperimentOptions};
use clap::{Args, ValueEnum};
use std::io::Write as _;
use std::path::PathBuf;

/// Which experiment.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ExperimentName {
    /// Walk 18 m on flat ground (3 m with --quick): CoT, tracking, Fig. 7/8.
    Flat,
    /// Largest survived push mid-SSP and in DSP, both directions, with and
    /// without step adaptation (bisection to 0.5 N s; 2 N s with --quick).
    Push,
    /// The unmodelled see-saw obstacle of Fig. 1 (up 100 mm in two steps, a
    /// plank that tips under the robot).
    Seesaw,
}

/// Arguments of `seawalk experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// The experiment.
    #[arg(value_enum)]
    pub name: ExperimentName,
    /// Shortened runs.
    #[arg(long)]
    pub quick: bool,
    /// The step primitive (a primitive.json of `seawalk optimize`).
    #[arg(long)]
    pub primitive: PathBuf,
    /// Output directory (metrics.json, log.csv, plots, animation); a rerun
    /// replaces it as a whole.
    #[arg(long)]
    pub out: PathBuf,
    /// Balancing only: no step adaptation (heuristic (17), step planner).
    #[arg(long)]
    pub no_adaptation: bool,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// SEA data.
    #[command(flatten)]
    pub sea: SeaArg,
}

/// Run `seawalk experiment`.
pub fn run(a: ExperimentArgs) -> Result<(), CliError> {
    let out = OutDir::prepare(&a.out, "metrics.json")?;
    let model = load_model(&a.sea)?;
    let text = std::fs::read_to_string(&a.primitive)
        .map_err(|e| format!("{}: {e}", a.primitive.display()))?;
    let p = Primitive::from_json_str(&text, &a.primitive.display().to_string())?;
    let o = ExperimentOptions {
        quick: a.quick,
        seed: a.seed,
        adaptation: !a.no_adaptation,
    };
    let bar = super::sim::sim_bar(f64::INFINITY, true);
    let mut progress = |pr: Progress| {
        bar.set_length((pr.duration * 1e3) as u64);
        bar.set_position((pr.t * 1e3) as u64);
    };
    let mut metrics = match a.name {
        ExperimentName::Flat => experiment::flat(&model, &p, &o, out.path(), &mut progress)?,
        ExperimentName::Push => experiment::push(&model, &p, &o, out.path(), &mut progress)?,
        ExperimentName::Seesaw => experiment::seesaw(&model, &p, &o, out.path(), &mut progress)?,
    };
    bar.finish_and_clear();
    experiment::mark_non_finite(&mut metrics);
    let text = serde_json::to_string_pretty(&metrics).map_err(|e| e.to_string())?;
    crate::util::write_atomic(&out.path().join("metrics.json"), text.as_bytes())
        .map_err(|e| e.to_string())?;
    out.commit()?;
    let mut so = std::io::stdout().lock();
    let _ = writeln!(so, "{text}");
    let _ = writeln!(so, "  wrote {}", a.out.display());
    Ok(())
}
