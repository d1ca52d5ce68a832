//! `seawalk bench library`: the default task space (step length 0.00-0.30 m
//! by 0.02, height 0) solved from scratch with the default gait settings on
//! every core, warm starts from the nearest finished neighbour. Reports the
//! wall time against the 30 s goal and the parallel speed-up (the sum of the
//! per-task times over the wall time, measured in the same run).
use crate::gait::GaitSettings;
use crate::library::{build, parse_range, task_grid, BuildEvent, BuildSpec, LibraryError};
use crate::model::BUNDLED_SEA_TOML;
use serde::Serialize;

/// Goal for the whole default library [s].
pub const GOAL_S: f64 = 30.0;

/// Result of the benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct LibraryBench {
    /// Tasks solved.
    pub tasks: usize,
    /// Wall time of the whole library [s].
    pub wall_s: f64,
    /// Median wall time of one task (all its attempts) [s].
    pub median_task_s: f64,
    /// Sum of the per-task times over the wall time (parallel speed-up).
    pub speedup: f64,
    /// Worker threads.
    pub jobs: usize,
    /// Every task solved (served: to the tolerance, the acceptable level or
    /// the noise floor).
    pub all_solved: bool,
    /// Tasks solved to the KKT tolerance itself (the requirement
    /// for every step length of the default task space).
    pub to_tolerance: usize,
    /// The goal [s].
    pub goal_s: f64,
}

/// Builds the default library into a fresh temporary directory (removed
/// afterwards); `progress` gets (done, total).
pub fn run(progress: &(dyn Fn(usize, usize) + Sync)) -> Result<LibraryBench, LibraryError> {
    let lengths = parse_range("--step-lengths", "0.00:0.30:0.02")?;
    let tasks = task_grid(&lengths, &[0.0]);
    let mut spec = BuildSpec::new(
        GaitSettings::default(),
        tasks,
        BUNDLED_SEA_TOML.to_string(),
        "<bundled urdf/c_runner.toml>".into(),
    );
    spec.jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let dir = std::env::temp_dir().join(format!("seawalk-bench-library-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let r = build(&dir, &spec, &|e| {
        if let BuildEvent::TaskDone { done, total, .. } = e {
            progress(*done, *total)
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
    let r = r?;
    let sum: f64 = r.task_s.iter().sum();
    let mut times = r.task_s.clone();
    let median = crate::bench::stats::Stats::of(&mut times).map_or(f64::NAN, |s| s.median);
    Ok(LibraryBench {
        tasks: r.total,
        wall_s: r.wall_s,
        median_task_s: median,
        speedup: sum / r.wall_s.max(1e-9),
        jobs: spec.jobs,
        all_solved: r.failed.is_empty(),
        to_tolerance: r.solved - r.solved_acceptable - r.solved_to_noise_floor,
        goal_s: GOAL_S,
    })
}
