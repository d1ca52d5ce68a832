//! `seawalk simulate` and `seawalk bench sim`.
use super::bench::BenchOpts;
use super::{load_model, CliError, NotSucceeded, SeaArg};
use crate::model::Model;
use crate::sim::output::write_outputs;
use crate::sim::scene::Scene;
use crate::sim::simulation::{Progress, Recording, Simulation};
use crate::util::out_dir::OutDir;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal as _, Write as _};
use std::path::PathBuf;
use std::time::Instant;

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

/// The benchmark scene: 10 s standing on flat ground under the `stand`
/// controller, default contact and integrator settings, no recording.
pub const BENCH_SCENE: &str = r#"
[sim]
duration_s = 10.0
[controller]
kind = "stand"
"#;

/// `seawalk bench sim`: real-time factor of a 10 s closed-loop standing
/// simulation on one thread, against the named baseline "real time" (a
/// factor of 1 by definition: simulated seconds per wall-clock second).
pub fn bench(o: BenchOpts) -> Result<(), CliError> {
    let model = Model::bundled();
    let scene = Scene::from_toml(BENCH_SCENE, "bench-standing", &model)?;
    let mut best = f64::INFINITY;
    let mut outcome = None;
    for _ in 0..5 {
        let mut sim = Simulation::new(&scene, model.clone())?;
        sim.set_recording(Recording::Off)?;
        let start = Instant::now();
        let out = sim.run();
        best = best.min(start.elapsed().as_secs_f64());
        outcome = Some(out);
    }
    let out = outcome.expect("ran");
    if out.status.label() != "completed" {
        return Err(NotSucceeded(format!(
            "bench sim: standing run ended `{}`: {}",
            out.status.label(),
            out.status.reason()
        ))
        .into());
    }
    let factor = out.duration_s / best;
    if o.json {
        println!(
            "{}",
            serde_json::json!({
                "realtime_factor": factor,
                "baseline": "real time",
                "baseline_factor": 1.0,
                "goal": 200.0,
                "simulated_s": out.duration_s,
                "wall_s": best,
                "steps": out.steps,
                "dt_s": scene.sim.dt_s,
                "us_per_step": best / out.steps as f64 * 1e6,
            })
        );
    } else {
        println!("bench sim: 10 s closed-loop standing (stand controller, dt {} ms, controller 1 kHz), best of 5", scene.sim.dt_s * 1e3);
        println!("  {:<24} {:>12} {:>12}", "", "wall [s]", "x real time");
        println!(
            "  {:<24} {:>12.3} {:>12.1}",
            "baseline: real time", out.duration_s, 1.0
        );
        println!("  {:<24} {:>12.4} {:>12.1}", "seawalk sim", best, factor);
        println!(
            "  {:.2} us per step; goal >= 200x real time: {}",
            best / out.steps as f64 * 1e6,
            if factor >= 200.0 { "met" } else { "NOT met" }
        );
    }
    Ok(())
}
