//! One closed-loop walk in the simulator: a scene built around the
//! primitive's start posture, the walking controller, the run, and the
//! figures every experiment reports.
use super::controller::{WalkController, WalkSettings};
use super::cot::Cot;
use super::error::WalkError;
use super::pattern::{PatternGenerator, PatternSettings};
use super::record::WalkRecord;
use super::reference::StepReference;
use super::scene::{place_for_walk, walk_duration};
use super::sequence::{LibraryWalkReport, SequenceRecord, StepSequence};
use crate::gait::Primitive;
use crate::model::Model;
use crate::sim::scene::{Push, Scene};
use crate::sim::simulation::{Outcome, Progress, Recording, Simulation};
use serde::Serialize;

/// What to walk on and how.
#[derive(Debug, Clone)]
pub struct WalkSpec {
    /// Name for messages (the scene's `file`).
    pub name: String,
    /// Scene TOML without `[controller]` and `[robot]` (terrain, see-saws,
    /// noise, `[sim]` without `duration_s`, fall limits, log options).
    pub scene_toml: String,
    /// Steps after the start transition.
    pub steps: usize,
    /// x of the first stance (rear) sole \[m\].
    pub start_x: f64,
    /// Extra simulated time after the stop \[s\].
    pub tail_s: f64,
    /// Pushes at the trunk.
    pub pushes: Vec<Push>,
    /// Plant mass scale (model mismatch), 1 or 7 numbers.
    pub mass_scale: Option<Vec<f64>>,
    /// Walking controller settings.
    pub walk: WalkSettings,
    /// Pattern settings (`steps` is overwritten by `steps` above).
    pub pattern: PatternSettings,
}

impl WalkSpec {
    /// Flat ground, no disturbance.
    pub fn flat(name: &str, steps: usize) -> WalkSpec {
        WalkSpec {
            name: name.to_string(),
            scene_toml: String::new(),
            steps,
            start_x: 0.0,
            tail_s: 0.5,
            pushes: Vec::new(),
            mass_scale: None,
            walk: WalkSettings::default(),
            pattern: PatternSettings::default(),
        }
    }
}

/// How a walk ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WalkStatus {
    /// Walked all steps and came to rest.
    Completed,
    /// Fell (the simulator's ground-truth check).
    Fell,
    /// The simulation diverged (non-finite numbers).
    Diverged,
}

/// Figures of one walk.
#[derive(Debug, Clone, Serialize)]
pub struct WalkMetrics {
    /// How it ended.
    pub status: WalkStatus,
    /// `status != completed` because of a fall.
    pub fell: bool,
    /// The simulator's one-line reason, empty when completed.
    pub reason: String,
    /// CoM x travelled from the start to the end \[m\].
    pub distance_m: f64,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// Touchdowns registered.
    pub touchdowns: usize,
    /// Cost of transport over the walking steps (start and stop excluded).
    pub cot: Option<Cot>,
    /// RMS and largest CoM x tracking error during the steps \[m\].
    pub com_error_rms_m: f64,
    /// Largest CoM x, z tracking error during the steps \[m\].
    pub com_error_max_m: [f64; 2],
    /// Largest |trunk pitch| \[rad\].
    pub max_pitch_rad: f64,
    /// The controller's own fall detector fired: time \[s\] and first reason.
    pub detector: Option<(f64, super::fall::FallState)>,
    /// The MPC step planner's calls (count, longest and mean solve); `None`
    /// without step adaptation.
    pub planner: Option<super::replan::ReplanStats>,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// A walk over several primitives: the step tasks' choices and the
    /// blends walked with their limit margins.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub library: Option<LibraryWalkReport>,
}

/// A finished walk: the simulation (for its logs and outputs), the
/// outcome, the controller's record and the figures.
pub struct WalkResult {
    /// The simulation after the run.
    pub sim: Simulation,
    /// Its outcome.
    pub outcome: Outcome,
    /// The walking controller's record.
    pub record: WalkRecord,
    /// Figures.
    pub metrics: WalkMetrics,
    /// A walk over several primitives: what its step tasks chose.
    pub sequence: Option<SequenceRecord>,
}

/// The scene of a walk and its pattern generator: the spec's TOML, the
/// duration from the step count, the robot at the primitive's start posture
/// (first stance sole at `start_x` on the terrain there) with its springs
/// preloaded for the static split.
pub fn walk_scene(
    model: &Model,
    reference: StepReference,
    spec: &WalkSpec,
) -> Result<(Scene, PatternGenerator), WalkError> {
    let mut ps = spec.pattern;
    ps.steps = spec.steps;
    let duration = walk_duration(&reference, &ps, spec.steps, spec.tail_s);
    let mut text = spec.scene_toml.clone();
    if !text.contains("[sim]") {
        text.push_str("\n[sim]\n");
    }
    text = text.replacen("[sim]", &format!("[sim]\nduration_s = {duration:.6}"), 1);
    text.push_str("\n[controller]\nkind = \"passive\"\n");
    if let Some(ms) = &spec.mass_scale {
        let v: Vec<String> = ms.iter().map(|x| format!("{x}")).collect();
        text.push_str(&format!("\n[robot]\nmass_scale = [{}]\n", v.join(", ")));
    }
    let mut scene = Scene::from_toml(&text, &spec.name, model).map_err(|e| WalkError::Scene {
        reason: e.to_string(),
    })?;
    let pattern = place_for_walk(model, &mut scene, reference, ps, spec.start_x);
    scene.pushes.extend(spec.pushes.iter().copied());
    Ok((scene, pattern))
}

/// Runs one walk of `primitive` as `spec` says.
pub fn run_walk(
    model: &Model,
    primitive: &Primitive,
    spec: &WalkSpec,
    recording: Recording,
    progress: &mut dyn FnMut(Progress),
) -> Result<WalkResult, WalkError> {
    let reference = StepReference::new(primitive).map_err(|e| WalkError::Primitive {
        reason: e.to_string(),
    })?;
    let (scene, pattern) = walk_scene(model, reference, spec)?;
    run_scene(model, scene, pattern, spec, recording, progress)
}

/// Runs one walk over the primitives of `reference` (primitive 0 first),
/// each step's chosen by `sequence` and blended into inside the SSP.
pub fn run_sequence_walk(
    model: &Model,
    reference: StepReference,
    sequence: StepSequence,
    spec: &WalkSpec,
    recording: Recording,
    progress: &mut dyn FnMut(Progress),
) -> Result<WalkResult, WalkError> {
    let record = sequence.record();
    let (scene, mut pattern) = walk_scene(model, reference, spec)?;
    pattern.set_sequence(sequence);
    let mut r = run_scene(model, scene, pattern, spec, recording, progress)?;
    let rec = record.borrow().clone();
    r.metrics.library = Some(LibraryWalkReport::new(&rec));
    r.sequence = Some(rec);
    Ok(r)
}

fn run_scene(
    model: &Model,
    scene: Scene,
    pattern: PatternGenerator,
    spec: &WalkSpec,
    recording: Recording,
    progress: &mut dyn FnMut(Progress),
) -> Result<WalkResult, WalkError> {
    let ctl =
        WalkController::new(model, pattern, spec.walk).map_err(|e| WalkError::Controller {
            reason: e.to_string(),
        })?;
    let record = ctl.record();
    let planner = ctl.planner_stats();
    let mut sim =
        Simulation::with_controller(&scene, model.clone(), Box::new(ctl)).map_err(|e| {
            WalkError::Scene {
                reason: e.to_string(),
            }
        })?;
    sim.set_recording(recording).map_err(|e| WalkError::Scene {
        reason: e.to_string(),
    })?;
    let com0 = model.com(&scene.y)[0];
    let t = std::time::Instant::now();
    let outcome = sim.run_with_progress(progress);
    let wall_s = t.elapsed().as_secs_f64();
    let record = record.borrow().clone();
    let y_end = crate::model::Vec9::from_column_slice(&outcome.final_y);
    let distance_m = model.com(&y_end)[0] - com0;
    let status = if outcome.status.diverged() {
        WalkStatus::Diverged
    } else if outcome.fell() {
        WalkStatus::Fell
    } else {
        WalkStatus::Completed
    };
    let cot = record
        .cot_distance()
        .filter(|d| *d > 0.05)
        .map(|d| record.cot.cot(model.total_mass(), model.gravity_accel(), d));
    let metrics = WalkMetrics {
        status,
        fell: status == WalkStatus::Fell,
        reason: outcome.status.reason(),
        distance_m,
        duration_s: outcome.duration_s,
        touchdowns: record.touchdowns.len(),
        cot,
        com_error_rms_m: record.com_error_rms(),
        com_error_max_m: record.max_com_error,
        max_pitch_rad: record.max_pitch,
        detector: record.detector,
        planner: planner.get(),
        wall_s,
        library: None,
    };
    Ok(WalkResult {
        sim,
        outcome,
        record,
        metrics,
        sequence: None,
    })
}
