//! `seawalk bench sim-output`: what writing a run's results costs against
//! the bare closed loop, measured in the same run.
//!
//! Baseline: the scene simulated with recording off (the closed loop
//! alone). Ours: the same scene end to end as `seawalk simulate` does it —
//! streamed `log.csv`/`extra.csv` at 1 kHz, `summary.json`, `summary.svg`,
//! `animation.html` into a staging directory that is then swapped in.
//! Goal: end to end within 1.5x of the bare loop.
use super::stats::{median, Stats};
use crate::model::Model;
use crate::sim::output::write_outputs;
use crate::sim::scene::Scene;
use crate::sim::simulation::{Recording, Simulation};
use crate::util::cpu_clock::CpuClock;
use crate::util::out_dir::OutDir;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The benchmark scene: 30 s standing under the joint-PD `stand`
/// controller (the PD stand scene of issue 14's measurement), every output on.
pub const SCENE: &str = "[sim]\nduration_s = 30.0\n[controller]\nkind = \"stand\"\n";

/// Goal on the ratio end-to-end / bare.
pub const GOAL_RATIO: f64 = 1.5;

/// Result of the benchmark (wall times in seconds).
#[derive(Debug, Clone, Serialize)]
pub struct SimOutputBench {
    /// The named baseline.
    pub baseline: &'static str,
    /// Simulated seconds per run.
    pub simulated_s: f64,
    /// Bare closed loop, recording off.
    pub bare_s: Stats,
    /// End to end with every output file.
    pub end_to_end_s: Stats,
    /// Median end-to-end over median bare (wall time: the goal).
    pub ratio: f64,
    /// CPU time (all threads, user + system) per bare run, median.
    pub bare_cpu_s: f64,
    /// CPU time per end-to-end run, median: the work, whether or not the
    /// writer thread found a free core.
    pub end_to_end_cpu_s: f64,
    /// `end_to_end_cpu_s / bare_cpu_s`.
    pub cpu_ratio: f64,
    /// Median over the runs of each end-to-end run's CPU time over the bare
    /// run just before it: under a drifting load, neighbours share the load.
    pub cpu_ratio_pairs: f64,
    /// The goal on `ratio`.
    pub goal: f64,
    /// Bytes written per run.
    pub bytes_written: u64,
}

fn dir_bytes(d: &Path) -> u64 {
    std::fs::read_dir(d)
        .map(|it| {
            it.filter_map(|e| e.ok())
                .filter_map(|e| e.metadata().ok())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

/// Runs both variants `reps` times each, alternating; outputs go under `tmp`.
pub fn run(model: &Model, reps: usize, tmp: &Path) -> Result<SimOutputBench, String> {
    let scene = Scene::from_toml(SCENE, "bench-sim-output", model).map_err(|e| e.to_string())?;
    let (mut bare, mut full) = (Vec::new(), Vec::new());
    let (mut bare_cpu, mut full_cpu) = (Vec::new(), Vec::new());
    let mut bytes = 0;
    let target = tmp.join("out");
    for _ in 0..reps.max(1) {
        let (t, c) = (Instant::now(), CpuClock::Process.now_s());
        let mut sim = Simulation::new(&scene, model.clone()).map_err(|e| e.to_string())?;
        sim.set_recording(Recording::Off)
            .map_err(|e| e.to_string())?;
        let o = sim.run();
        bare.push(t.elapsed().as_secs_f64());
        bare_cpu.push(CpuClock::Process.now_s() - c);
        if o.status.label() != "completed" {
            return Err(format!("bench scene ended {}", o.status));
        }
        let (t, c) = (Instant::now(), CpuClock::Process.now_s());
        let out = OutDir::prepare(&target, "summary.json").map_err(|e| e.to_string())?;
        let mut sim = Simulation::new(&scene, model.clone()).map_err(|e| e.to_string())?;
        sim.set_recording(Recording::Stream(out.path().to_path_buf()))
            .map_err(|e| e.to_string())?;
        let t_run = Instant::now();
        let o = sim.run();
        let wall = t_run.elapsed().as_secs_f64();
        write_outputs(&mut sim, &o, wall, out.path()).map_err(|e| e.to_string())?;
        out.commit().map_err(|e| e.to_string())?;
        full.push(t.elapsed().as_secs_f64());
        full_cpu.push(CpuClock::Process.now_s() - c);
        bytes = dir_bytes(&target);
    }
    let bare_s = Stats::of(&mut bare).ok_or("no timings")?;
    let end_to_end_s = Stats::of(&mut full).ok_or("no timings")?;
    let mut pairs: Vec<f64> = full_cpu.iter().zip(&bare_cpu).map(|(f, b)| f / b).collect();
    let cpu_ratio_pairs = median(&mut pairs);
    let (bare_cpu_s, end_to_end_cpu_s) = (median(&mut bare_cpu), median(&mut full_cpu));
    Ok(SimOutputBench {
        bare_cpu_s,
        end_to_end_cpu_s,
        cpu_ratio: end_to_end_cpu_s / bare_cpu_s,
        cpu_ratio_pairs,
        baseline: "bare closed loop (recording off)",
        simulated_s: scene.sim.duration_s,
        ratio: end_to_end_s.median / bare_s.median,
        bare_s,
        end_to_end_s,
        goal: GOAL_RATIO,
        bytes_written: bytes,
    })
}
