//! `seawalk simulate` and `seawalk bench sim`.
use super::bench::BenchOpts;
use super::CliError;
use crate::model::Model;
use crate::sim::output::write_outputs;
use crate::sim::scene::Scene;
use crate::sim::simulation::Simulation;
use clap::Args;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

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
pub fn run(a: SimulateArgs) -> Result<(), CliError> {
    let model = Model::bundled();
    let scene = Scene::from_file(&a.scene, &model)?;
    let mut sim = Simulation::new(&scene, model)?;
    let start = Instant::now();
    let outcome = sim.run();
    let wall = start.elapsed().as_secs_f64();
    let files = write_outputs(&sim, &outcome, wall, &a.out)?;
    // A closed pipe (`| head`) must not turn into a panic: ignore write errors.
    let mut so = std::io::stdout().lock();
    let extra = if outcome.reason.is_empty() {
        String::new()
    } else {
        format!(" ({})", outcome.reason)
    };
    let _ = writeln!(
        so,
        "{}: {}{} after {:.3} s of {:.3} s simulated in {:.3} s wall ({:.0}x real time)",
        scene.file,
        outcome.status,
        extra,
        outcome.duration_s,
        outcome.requested_duration_s,
        wall,
        outcome.duration_s / wall.max(1e-12)
    );
    for f in files {
        let _ = writeln!(so, "  wrote {}", f.display());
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
        sim.set_recording(false);
        let start = Instant::now();
        let out = sim.run();
        best = best.min(start.elapsed().as_secs_f64());
        outcome = Some(out);
    }
    let out = outcome.expect("ran");
    if out.status != "completed" {
        return Err(format!(
            "bench sim: standing run ended `{}`: {}",
            out.status, out.reason
        )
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
