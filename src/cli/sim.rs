//! `seawalk simulate` and `seawalk bench sim`.
use super::bench::BenchOpts;
use super::{load_model, CliError, NotSucceeded, SeaArg};
use crate::sim::output::write_outputs;
use crate::sim::scene::Scene;
use crate::sim::simulation::{Progress, Recording, Simulation};
use crate::util::out_dir::OutDir;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal as _, Write as _};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `seawalk bench sim`.
#[derive(Debug, Args)]
pub struct SimBenchArgs {
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The step primitive of the timed walk (default: the 0.14 m primitive
    /// solved first, ~2 s).
    #[arg(long)]
    pub primitive: Option<PathBuf>,
}

/// Simulated durations above this \[s\] show a progress bar on stderr.
pub const PROGRESS_ABOVE_S: f64 = 5.0;

/// Arguments of `seawalk simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scene file (TOML).
    #[arg(long)]
    pub scene: PathBuf,
    /// Output directory (log.csv, extra.csv, summary.json, summary.svg,
    /// animation.html); a rerun replaces it as a whole.
    #[arg(long)]
    pub out: PathBuf,
    /// SEA data.
    #[command(flatten)]
    pub sea: SeaArg,
    /// No progress bar (it is also off when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
}

/// A progress bar over simulated seconds, or a hidden one.
pub fn sim_bar(duration_s: f64, show: bool) -> ProgressBar {
    if !show || duration_s <= PROGRESS_ABOVE_S || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new((duration_s * 1e3).round() as u64);
    b.set_style(
        ProgressStyle::with_template("simulating [{bar:30}] {msg} {elapsed} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    b
}

/// Run `seawalk simulate`.
pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    // Everything that can be checked is checked before the run.
    let out = OutDir::prepare(&a.out, "summary.json")?;
    let model = load_model(&a.sea)?;
    let scene = Scene::from_file(&a.scene, &model)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let mut sim = Simulation::new(&scene, model)?;
    sim.set_recording(Recording::Stream(out.path().to_path_buf()))?;
    let bar = sim_bar(scene.sim.duration_s, !a.quiet);
    let start = Instant::now();
    let outcome = sim.run_with_progress(&mut |p: Progress| {
        bar.set_position((p.t * 1e3).round() as u64);
        bar.set_message(format!("{:.1} / {:.1} s", p.t, p.duration));
    });
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let files = write_outputs(&mut sim, &outcome, wall, out.path())?;
    let files: Vec<PathBuf> = files.iter().map(|f| out.final_path(f)).collect();
    out.commit()?;
    // A closed pipe (`| head`) must not turn into a panic: ignore write errors.
    let mut so = std::io::stdout().lock();
    let reason = outcome.status.reason();
    let extra = if reason.is_empty() {
        String::new()
    } else {
        format!(" ({reason})")
    };
    let _ = writeln!(
        so,
        "{}: {}{} after {:.3} s of {:.3} s simulated in {:.3} s wall ({:.0}x real time)",
        scene.file,
        outcome.status.label(),
        extra,
        outcome.duration_s,
        outcome.requested_duration_s,
        wall,
        outcome.duration_s / wall.max(1e-12)
    );
    for f in files {
        let _ = writeln!(so, "  wrote {}", f.display());
    }
    if outcome.status.diverged() {
        return Err(NotSucceeded(format!(
            "{}: the simulation diverged at t = {:.4} s: {reason} (results written to {})",
            scene.file,
            outcome.duration_s,
            a.out.display()
        ))
        .into());
    }
    Ok(())
}

/// `seawalk bench sim`: the balancing closed loop and the joint-PD stand,
/// 10 s each, median of 5 runs against "real time".
pub fn bench(o: SimBenchArgs) -> Result<(), CliError> {
    let model = crate::model::Model::bundled();
    let p = super::experiment::bench_primitive(&model, o.primitive.as_deref())?;
    // A benchmark run that falls or diverges ran but did not succeed.
    let b = crate::bench::sim::run(5, &p).map_err(|e| match e {
        e @ crate::bench::sim::SimBenchError::NotCompleted { .. } => {
            CliError::from(NotSucceeded(e.to_string()))
        }
        e => e.into(),
    })?;
    let goal = crate::bench::sim::GOAL_REALTIME_FACTOR;
    let c = &b.closed_loop;
    if o.json {
        let case = |c: &crate::bench::sim::SimCase| {
            serde_json::json!({
                "controller": c.controller,
                "realtime_factor": c.realtime_factor,
                "simulated_s": c.simulated_s,
                "wall_s": c.wall_s.median,
                "wall_s_min": c.wall_s.min,
                "runs": c.wall_s.n,
                "steps": c.steps,
                "dt_s": c.dt_s,
                "us_per_step": c.us_per_step,
            })
        };
        let mut v = case(c);
        v["baseline"] = "real time".into();
        v["baseline_factor"] = 1.0.into();
        v["goal"] = goal.into();
        v["step_length_m"] = p.step_length.into();
        v["balance"] = case(&b.balance);
        v["pd"] = case(&b.pd);
        println!("{v}");
        return Ok(());
    }
    println!(
        "bench sim: a {}-step flat walk ({} m steps, {:.1} s), and 10 s standing; dt {} ms, controller 1 kHz, median of {} runs",
        crate::bench::sim::WALK_STEPS,
        p.step_length,
        c.simulated_s,
        c.dt_s * 1e3,
        c.wall_s.n
    );
    println!(
        "  {:<34} {:>10} {:>12} {:>12}",
        "", "wall [s]", "x real time", "us/step"
    );
    println!("  {:<34} {:>10} {:>12.1}", "baseline: real time", "", 1.0);
    for (label, k) in [
        ("closed loop: walking controller", c),
        ("standing: balancing controller", &b.balance),
        ("standing: joint PD (stand)", &b.pd),
    ] {
        println!(
            "  {:<34} {:>10.4} {:>12.1} {:>12.2}",
            label, k.wall_s.median, k.realtime_factor, k.us_per_step
        );
    }
    println!(
        "  goal >= {goal:.0}x real time for the closed loop ({}): {}",
        c.controller,
        if c.realtime_factor >= goal {
            "met"
        } else {
            "NOT met"
        }
    );
    Ok(())
}

/// `seawalk bench sim-output`: end-to-end `simulate` of 30 s of the PD
/// stand scene against the bare closed loop (median of 7 each).
pub fn bench_output(o: BenchOpts) -> Result<(), CliError> {
    let model = crate::model::Model::bundled();
    let tmp = std::env::temp_dir().join(format!("seawalk-bench-output-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let r = crate::bench::sim_output::run(&model, 7, &tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    let r = r.map_err(|e| NotSucceeded(format!("bench sim-output: {e}")))?;
    if o.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "bench sim-output: {:.0} s PD stand scene, median of {}",
            r.simulated_s, r.bare_s.n
        );
        println!("  baseline: {:<28} {:8.3} s", r.baseline, r.bare_s.median);
        println!(
            "  end to end (logs at 1 kHz, summary, plot, animation) {:8.3} s, {:.1} MB written",
            r.end_to_end_s.median,
            r.bytes_written as f64 / 1e6
        );
        println!(
            "  ratio {:.2} (goal <= {:.1}: {}); CPU time {:.3} s vs {:.3} s, ratio {:.2}, \
             per pair {:.2} (goal: {}; the CSV writer thread overlaps the loop when a core is free)",
            r.ratio,
            r.goal,
            if r.ratio <= r.goal { "met" } else { "NOT met" },
            r.end_to_end_cpu_s,
            r.bare_cpu_s,
            r.cpu_ratio,
            r.cpu_ratio_pairs,
            if r.cpu_ratio_pairs <= r.goal { "met" } else { "NOT met" },
        );
    }
    Ok(())
}
