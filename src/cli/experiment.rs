//! `seawalk experiment NAME [--quick] --out DIR`: the walking experiments
//! of `walk::experiment` (parses, runs, prints).
use super::{load_model, CliError, SeaArg};
use crate::gait::Primitive;
use crate::library::Library;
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
    /// Largest push up to which every push survives, mid-SSP and in DSP,
    /// both directions, with and without step adaptation (a scan every
    /// 0.5 N s; every 2 N s with --quick).
    Push,
    /// The unmodelled see-saw obstacle of Fig. 1 (up 100 mm in two steps, a
    /// plank that tips under the robot).
    Seesaw,
    /// The fastest speed walked for 10 s (4 s with --quick), SEA-optimal
    /// against rigid-optimal primitives (needs --library and --rigid-library).
    Speed,
    /// The flat walk with the plant's masses +-10 % and sensor noise.
    Mismatch,
    /// A flat walk from --library whose commanded step changes from
    /// --step-length to --change-to, each step's primitive chosen from the
    /// library and blended (14) into inside the SSP.
    SpeedChange,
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
    /// The step primitive (a primitive.json of `seawalk optimize`); all
    /// but `speed`.
    #[arg(long)]
    pub primitive: Option<PathBuf>,
    /// `speed`: the SEA-optimal library (`seawalk library`); `flat`: walk
    /// from it instead of `--primitive` (a primitive per step, blended);
    /// `speed-change`: the library walked.
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// `flat --library`, `speed-change`: the commanded step length \[m\]
    /// (a solved entry for `flat`).
    #[arg(long, default_value_t = 0.14)]
    pub step_length: f64,
    /// `speed-change`: the commanded step length changed to \[m\].
    #[arg(long, default_value_t = 0.248)]
    pub change_to: f64,
    /// `speed`: the rigid-optimal library (`seawalk library --actuation rigid`).
    #[arg(long)]
    pub rigid_library: Option<PathBuf>,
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
    let d = out.path();
    let open = |f: &Option<PathBuf>, opt: &str| -> Result<Library, CliError> {
        let f = f
            .as_ref()
            .ok_or_else(|| format!("experiment {:?}: {opt} DIR is required", a.name))?;
        Ok(Library::open(f)?)
    };
    let primitive = || -> Result<Primitive, CliError> {
        let f = a
            .primitive
            .as_ref()
            .ok_or_else(|| "experiment: --primitive FILE is required".to_string())?;
        let text = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
        Ok(Primitive::from_json_str(&text, &f.display().to_string())?)
    };
    let mut metrics = match a.name {
        ExperimentName::Speed => {
            let sea = open(&a.library, "--library")?;
            let rigid = open(&a.rigid_library, "--rigid-library")?;
            experiment::speed(&model, &sea, &rigid, &o, d, &mut progress)?
        }
        ExperimentName::Flat if a.library.is_some() && a.primitive.is_none() => {
            let lib = open(&a.library, "--library")?;
            experiment::flat_library(&model, &lib, a.step_length, &o, d, &mut progress)?
        }
        ExperimentName::SpeedChange => {
            let lib = open(&a.library, "--library")?;
            let ls = [a.step_length, a.change_to];
            experiment::speed_change(&model, &lib, ls, &o, d, &mut progress)?
        }
        ExperimentName::Flat => experiment::flat(&model, &primitive()?, &o, d, &mut progress)?,
        ExperimentName::Push => experiment::push(&model, &primitive()?, &o, d, &mut progress)?,
        ExperimentName::Seesaw => experiment::seesaw(&model, &primitive()?, &o, d, &mut progress)?,
        ExperimentName::Mismatch => {
            experiment::mismatch(&model, &primitive()?, &o, d, &mut progress)?
        }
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

/// Arguments of `seawalk bench walk`.
#[derive(Debug, Args)]
pub struct WalkBenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The step primitive (default: the 0.14 m primitive solved first, ~2 s).
    #[arg(long)]
    pub primitive: Option<PathBuf>,
    /// Steps of the flat walk whose ticks are timed.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Walk from this library instead, changing speed (0.14 -> 0.248 m
    /// steps, 3 before and 3 after the ramp): steps blend (14) between
    /// primitives, and their ticks are reported on their own.
    #[arg(long)]
    pub library: Option<PathBuf>,
}

/// The primitive a walking benchmark runs on: the file `path` (a
/// `primitive.json`), or the 0.14 m primitive solved now (~2 s).
pub(super) fn bench_primitive(
    model: &crate::model::Model,
    path: Option<&std::path::Path>,
) -> Result<Primitive, CliError> {
    Ok(match path {
        Some(f) => {
            let text = std::fs::read_to_string(f).map_err(|e| format!("{}: {e}", f.display()))?;
            Primitive::from_json_str(&text, &f.display().to_string())?
        }
        None => {
            let s = crate::gait::GaitSettings::default();
            crate::gait::optimize(model, &s, None, false)?.0
        }
    })
}

/// `seawalk bench walk`.
pub fn bench(a: WalkBenchArgs) -> Result<(), CliError> {
    use crate::bench::walk::WalkSource;
    let model = crate::model::Model::bundled();
    let lib = a.library.as_ref().map(Library::open).transpose()?;
    let commanded = experiment::change_schedule(0.14, 0.248, 3, 3);
    let (source, steps, length) = match &lib {
        Some(lib) => (WalkSource::Library(lib, &commanded), commanded.len(), 0.14),
        None => {
            let p = bench_primitive(&model, a.primitive.as_deref())?;
            let l = p.step_length;
            let b = crate::bench::walk::run(&model, WalkSource::Primitive(&p), a.steps.max(1))
                .map_err(|e| e.to_string())?;
            return print_bench(&a, &b, l);
        }
    };
    let b = crate::bench::walk::run(&model, source, steps).map_err(|e| e.to_string())?;
    print_bench(&a, &b, length)
}

/// Prints `seawalk bench walk`'s result (`l`: the first step length).
fn print_bench(
    a: &WalkBenchArgs,
    b: &crate::bench::walk::WalkBench,
    l: f64,
) -> Result<(), CliError> {
    if a.json {
        println!("{}", serde_json::to_string(&b).map_err(|e| e.to_string())?);
        return Ok(());
    }
    println!(
        "bench walk: {} ticks of a {}-step flat walk ({}), step length {} m, replayed",
        b.ticks, b.steps, b.walk_status, l
    );
    println!(
        "  {:<46} {:>9} {:>9} {:>9}",
        "", "median", "p99", "max [us]"
    );
    println!(
        "  {:<46} {:>9.2} {:>9.2} {:>9.1}",
        "baseline: balancing controller, same states",
        b.balance_us.median,
        b.balance_us.p99,
        b.balance_max_us
    );
    println!(
        "  {:<46} {:>9.2} {:>9.2} {:>9.1}",
        "walking tick (pattern, heuristic, balancing)",
        b.walk_us.median,
        b.walk_us.p99,
        b.walk_max_us
    );
    if let (Some(_), Some(o)) = (&b.blend_us, &b.ssp_us) {
        println!(
            "  {:<46} {:>9.2} {:>9.2} {:>9}",
            "  SSP ticks on one primitive", o.median, o.p99, "-"
        );
    }
    if let Some(s) = &b.blend_us {
        println!(
            "  {:<46} {:>9.2} {:>9.2} {:>9}",
            format!("of which in a blending SSP ({} ticks)", b.blend_ticks),
            s.median,
            s.p99,
            "-"
        );
    }
    println!(
        "  ratio {:.2}; allocations over all walking ticks: {}; goal median <= {:.0} us: {}",
        b.ratio,
        b.walk_allocations
            .map_or("not counted".to_string(), |n| n.to_string()),
        b.goal_us,
        if b.walk_us.median <= b.goal_us {
            "met"
        } else {
            "NOT met"
        }
    );
    Ok(())
}
