//! `seawalk bench sim`: real-time factor of the closed loop users run —
//! a flat walk under the walking controller of `walk` — with standing
//! under the balancing controller of `control` and under the joint-PD
//! `stand` controller beside it, against the named baseline "real time"
//! (a factor of 1 by definition: simulated seconds per wall-clock second).
use super::stats::Stats;
use crate::gait::Primitive;
use crate::model::Model;
use crate::sim::scene::{Scene, SceneError};
use crate::sim::simulation::{Recording, RunStatus, SimError, Simulation};
use crate::walk::{walk_scene, StepReference, WalkController, WalkError, WalkSettings, WalkSpec};
use serde::Serialize;
use std::time::Instant;

/// A 10 s standing scene on flat ground under the controller `kind`, default
/// contact and integrator settings (`balance`: the scene
/// `scenes/stand_balance.toml`; `stand`: the joint PD).
fn standing_scene(kind: &str) -> String {
    format!("[sim]\nduration_s = 10.0\n[controller]\nkind = \"{kind}\"\n")
}

/// Goal for the closed loop [x real time].
pub const GOAL_REALTIME_FACTOR: f64 = 200.0;

/// Steps of the timed flat walk (as `bench walk`'s default).
pub const WALK_STEPS: usize = 10;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimBenchError {
    /// A benchmark scene was rejected.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The simulation could not be set up.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The walk could not be set up.
    #[error(transparent)]
    Walk(#[from] WalkError),
    /// A run did not complete (a benchmark of a fall means nothing).
    #[error("bench sim: the {controller} run ended `{status}`: {reason}")]
    NotCompleted {
        /// Controller of the run.
        controller: String,
        /// How it ended.
        status: String,
        /// Why.
        reason: String,
    },
}

/// One closed loop timed.
#[derive(Debug, Clone, Serialize)]
pub struct SimCase {
    /// Controller name, as the scene's `[controller] kind`.
    pub controller: String,
    /// Simulated time per run [s].
    pub simulated_s: f64,
    /// Integrator steps per run.
    pub steps: usize,
    /// Integrator step [s].
    pub dt_s: f64,
    /// Wall time per run [s] over the timed runs (after one warm-up run).
    pub wall_s: Stats,
    /// Simulated over median wall time [x real time].
    pub realtime_factor: f64,
    /// Median wall time per integrator step [us].
    pub us_per_step: f64,
}

/// The three closed loops.
#[derive(Debug, Clone, Serialize)]
pub struct SimBench {
    /// The closed loop users run: the flat walk (walking controller).
    pub closed_loop: SimCase,
    /// Standing under the balancing controller.
    pub balance: SimCase,
    /// The joint-PD stand, for comparison with earlier figures.
    pub pd: SimCase,
}

/// Time `runs` runs of `scene` under its own controller.
fn time_scene(model: &Model, kind: &str, runs: usize) -> Result<SimCase, SimBenchError> {
    let scene = Scene::from_toml(&standing_scene(kind), &format!("bench-{kind}"), model)?;
    time_runs(&scene, runs, || Ok(Simulation::new(&scene, model.clone())?))
}

/// Time `runs` flat walks of [`WALK_STEPS`] steps on the primitive `p`
/// under the walking controller with default settings.
fn time_walk(model: &Model, p: &Primitive, runs: usize) -> Result<SimCase, SimBenchError> {
    let spec = WalkSpec::flat("bench-sim-walk", WALK_STEPS);
    let build = || {
        let reference = StepReference::new(p).map_err(|e| WalkError::Primitive {
            reason: e.to_string(),
        })?;
        let (scene, pattern) = walk_scene(model, reference, &spec)?;
        let ctl = WalkController::new(model, pattern, WalkSettings::default()).map_err(|e| {
            WalkError::Controller {
                reason: e.to_string(),
            }
        })?;
        Ok::<_, SimBenchError>((scene, ctl))
    };
    let (scene, _) = build()?;
    time_runs(&scene, runs, || {
        let (scene, ctl) = build()?;
        Ok(Simulation::with_controller(
            &scene,
            model.clone(),
            Box::new(ctl),
        )?)
    })
}

/// Time `runs` runs (plus one untimed warm-up) of the simulations `sim`
/// builds (on `scene`), no recording; the build is not timed.
fn time_runs(
    scene: &Scene,
    runs: usize,
    mut sim: impl FnMut() -> Result<Simulation, SimBenchError>,
) -> Result<SimCase, SimBenchError> {
    let mut walls = Vec::with_capacity(runs);
    let mut last = None;
    for r in 0..=runs.max(1) {
        let mut sim = sim()?;
        sim.set_recording(Recording::Off)?;
        let start = Instant::now();
        let out = sim.run();
        let wall = start.elapsed().as_secs_f64();
        if out.status != RunStatus::Completed {
            return Err(SimBenchError::NotCompleted {
                controller: out.controller,
                status: out.status.label().to_string(),
                reason: out.status.reason(),
            });
        }
        if r > 0 {
            walls.push(wall);
        }
        last = Some(out);
    }
    let out = last.expect("at least one run");
    let wall_s = Stats::of(&mut walls).expect("finite wall times");
    Ok(SimCase {
        controller: out.controller,
        simulated_s: out.duration_s,
        steps: out.steps,
        dt_s: scene.sim.dt_s,
        wall_s,
        realtime_factor: out.duration_s / wall_s.median,
        us_per_step: wall_s.median / out.steps as f64 * 1e6,
    })
}

/// Run the benchmark: `runs` timed runs of each closed loop, on one
/// thread; the walk on the primitive `walk`.
pub fn run(runs: usize, walk: &Primitive) -> Result<SimBench, SimBenchError> {
    let model = Model::bundled();
    Ok(SimBench {
        closed_loop: time_walk(&model, walk, runs)?,
        balance: time_scene(&model, "balance", runs)?,
        pd: time_scene(&model, "stand", runs)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_benchmark_scenes_parse_with_their_controller() {
        let model = Model::bundled();
        for kind in ["balance", "stand"] {
            let s = Scene::from_toml(&standing_scene(kind), "bench", &model).unwrap();
            assert_eq!(s.sim.duration_s, 10.0);
        }
    }
}
