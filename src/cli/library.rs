//! `seawalk library`: build (resume, shard), `merge`, `eval` of the primitive library.
use super::optimize::ActuationArg;
use super::{CliError, NotSucceeded, SeaArg};
use crate::gait::{Actuation, GaitSettings};
use crate::library::{
    build, holdout_eval, merge, parse_range, task_grid, BuildEvent, BuildSpec, Library, Shard,
};
use crate::util::write_atomic;
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Arguments of `seawalk library`: build by default, or a subcommand.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct LibraryArgs {
    /// `merge` or `eval` (without one: build).
    #[command(subcommand)]
    pub cmd: Option<LibraryCmd>,
    /// Build options.
    #[command(flatten)]
    pub build: BuildArgs,
}

/// Subcommands of `seawalk library`.
#[derive(Debug, Subcommand)]
pub enum LibraryCmd {
    /// Combine shards (or compatible libraries) into one.
    Merge(MergeArgs),
    /// Hold-out evaluation of the generalisation.
    Eval(EvalArgs),
}

/// `seawalk library --step-lengths ... --out DIR`.
#[derive(Debug, Args)]
pub struct BuildArgs {
    /// Step lengths `A:B:STEP` [m] (or one value).
    #[arg(long, default_value = "0.00:0.30:0.02", allow_hyphen_values = true)]
    pub step_lengths: String,
    /// Step heights `A:B:STEP` [m] (or one value).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    pub step_heights: String,
    /// Actuator model of every primitive.
    #[arg(long, value_enum, default_value = "sea")]
    pub actuation: ActuationArg,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Solve only slice `i/n` of the task space (cluster job arrays; then `library merge`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Solve again the tasks an earlier run left unsolved.
    #[arg(long)]
    pub retry_failed: bool,
    /// TOML file overriding GaitSettings fields (timing, grid, limits).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Library directory (created, or resumed).
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// SEA data.
    #[command(flatten)]
    pub sea: SeaArg,
}

/// `seawalk library merge --out DIR SHARD...`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The merged library (created or merged into).
    #[arg(long)]
    pub out: PathBuf,
    /// Library directories to merge.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

/// `seawalk library eval DIR --holdout K`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The library directory.
    pub dir: PathBuf,
    /// Hold out every K-th solved task.
    #[arg(long, default_value_t = 3)]
    pub holdout: usize,
    /// Print the JSON table instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The SEA data file's text and name (as `--sea` resolves it).
pub fn sea_text(sea: &SeaArg) -> Result<(String, String), CliError> {
    let p = match &sea.file {
        Some(p) => p.clone(),
        None => PathBuf::from(crate::model::DEFAULT_SEA_FILE),
    };
    if sea.file.is_some() || p.exists() {
        let t = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        return Ok((t, p.display().to_string()));
    }
    eprintln!(
        "note: {} not found here: using the SEA data compiled into this binary",
        crate::model::DEFAULT_SEA_FILE
    );
    Ok((
        crate::model::BUNDLED_SEA_TOML.to_string(),
        "<bundled urdf/c_runner.toml>".into(),
    ))
}

/// Gait settings from `--config` (or the defaults) with `actuation`.
pub fn settings_of(config: &Option<PathBuf>, a: ActuationArg) -> Result<GaitSettings, CliError> {
    let mut s = match config {
        Some(p) => {
            let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            GaitSettings::from_toml_str(&t, &p.display().to_string())?
        }
        None => GaitSettings::default(),
    };
    s.actuation = match a {
        ActuationArg::Sea => Actuation::Sea,
        ActuationArg::Rigid => Actuation::Rigid,
    };
    Ok(s)
}

/// An indicatif bar for `total` items (hidden when `quiet`).
pub fn bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} (ETA {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b
}

/// Run `seawalk library ...`.
pub fn run(a: LibraryArgs) -> Result<(), CliError> {
    match a.cmd {
        Some(LibraryCmd::Merge(m)) => run_merge(m),
        Some(LibraryCmd::Eval(e)) => run_eval(e),
        None => run_build(a.build),
    }
}

fn run_build(a: BuildArgs) -> Result<(), CliError> {
    let out = a.out.clone().ok_or("--out DIR is required")?;
    let lengths = parse_range("--step-lengths", &a.step_lengths)?;
    let heights = parse_range("--step-heights", &a.step_heights)?;
    let mut tasks = task_grid(&lengths, &heights);
    if let Some(s) = &a.shard {
        tasks = Shard::parse(s)?.select(&tasks);
    }
    let settings = settings_of(&a.config, a.actuation)?;
    let (sea_toml, sea_file) = sea_text(&a.sea)?;
    let mut spec = BuildSpec::new(settings, tasks, sea_toml, sea_file);
    spec.jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    spec.retry_failed = a.retry_failed;
    let pb = bar(0, a.quiet);
    pb.set_prefix("library");
    let progress = |e: &BuildEvent| match e {
        BuildEvent::Started { total, resumed } => {
            pb.set_length(*total as u64);
            pb.set_position(*resumed as u64);
            pb.set_message(format!("({resumed} resumed) 0 failures"));
            pb.reset_eta();
        }
        BuildEvent::TaskDone {
            entry,
            done,
            failures,
            ..
        } => {
            pb.set_position(*done as u64);
            pb.set_message(format!(
                "{failures} failures, last L = {:.3} m {} (KKT {:.1e})",
                entry.step_length,
                entry.status.as_str(),
                entry.kkt
            ));
        }
    };
    let r = build(&out, &spec, &progress)?;
    pb.finish_and_clear();
    println!(
        "library {}: {} tasks ({} resumed, {} solved now ({} only to the acceptable level, {} to the noise floor), {} failed) in {:.1} s; wrote {}",
        out.display(),
        r.total,
        r.resumed,
        r.solved,
        r.solved_acceptable,
        r.solved_to_noise_floor,
        r.failed.len(),
        r.wall_s,
        out.join("index.json").display()
    );
    if !r.failed.is_empty() {
        let names: Vec<String> = r.failed.iter().map(|t| t.label()).collect();
        return Err(NotSucceeded(format!("library: unsolved tasks: {}", names.join("; "))).into());
    }
    Ok(())
}

fn run_merge(m: MergeArgs) -> Result<(), CliError> {
    let idx = merge(&m.out, &m.dirs)?;
    let solved = idx.tasks.iter().filter(|e| e.is_solved()).count();
    println!(
        "merged {} libraries into {}: {} tasks ({} solved)",
        m.dirs.len(),
        m.out.display(),
        idx.tasks.len(),
        solved
    );
    Ok(())
}

fn run_eval(e: EvalArgs) -> Result<(), CliError> {
    let lib = Library::open(&e.dir)?;
    let pb = bar(0, e.json);
    pb.set_prefix("eval");
    let progress = |done: usize, total: usize| {
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    };
    let r = holdout_eval(&lib, e.holdout, &progress)?;
    pb.finish_and_clear();
    let json = serde_json::to_string_pretty(&r)?;
    let p = e.dir.join("eval.json");
    write_atomic(&p, json.as_bytes()).map_err(|err| format!("{}: {err}", p.display()))?;
    if e.json {
        println!("{json}");
        return Ok(());
    }
    println!(
        "hold-out every {}-th task ({} training tasks, {}, length scale {}):",
        r.holdout, r.n_train, r.method, r.length_scale
    );
    println!("  L [m]   param err   cost incr   max viol   SQP it. (pred / neighbour)");
    for row in &r.rows {
        println!(
            "  {:6.3}  {:9.2e}  {:+9.2e}  {:9.2e}  {:3} / {:3} ({:?})",
            row.step_length,
            row.param_error,
            row.cost_increase,
            row.max_violation,
            row.sqp_iterations,
            row.sqp_iterations_from_neighbour,
            row.reoptimized_status
        );
    }
    println!("  wrote {}", p.display());
    Ok(())
}

/// `seawalk bench library`.
pub fn bench(o: super::bench::BenchOpts) -> Result<(), CliError> {
    let pb = bar(0, o.json);
    pb.set_prefix("bench library");
    let b = crate::bench::library::run(&|done, total| {
        pb.set_length(total as u64);
        pb.set_position(done as u64);
    })?;
    pb.finish_and_clear();
    if o.json {
        println!("{}", serde_json::to_string(&b)?);
        return Ok(());
    }
    println!(
        "library (default task space, {} tasks, {} jobs): {:.1} s wall (goal {} s), median task {:.2} s, parallel speed-up {:.2}, all solved: {}, {} to the KKT tolerance",
        b.tasks, b.jobs, b.wall_s, b.goal_s, b.median_task_s, b.speedup, b.all_solved, b.to_tolerance
    );
    Ok(())
}
