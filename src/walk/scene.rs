//! `kind = "walk"` in a scene file: the walking controller on the scene's
//! terrain, see-saws, pushes, noise and model mismatch.
//!
//! ```toml
//! [controller]
//! kind = "walk"
//! primitive = "step014/primitive.json"   # relative to the scene file; or
//! # library = "lib" and step_length = 0.14 (a library of `seawalk library`:
//! # a primitive per step, entries or predictions, blended inside the SSP)
//! # step_lengths = [0.14, 0.16, 0.18]     # commanded per step with `library`
//! steps = 10          # default: as many as fit in [sim] duration_s
//! heuristic = true    # foot-placement heuristic (17); default true
//! start_x = 0.0       # x of the first stance (rear) sole [m]
//! swing_lift_m = 0.0  # extra swing height [m]
//! swing_fall = 0.0    # its descent, fraction of the SSP (0: a mid-swing bump)
//! swing_rise = 0.5    # its rise, fraction of the SSP (with swing_fall > 0)
//! touchdown_window_m = 0.05  # early contact farther from the target is a stub (default: none)
//! measured_support = false   # CoP limited to the sole's measured contact
//! hold_early_contact = false # an early contact is held until the planned touchdown
//! step_down_fraction = 1.0   # part of the SSP the trunk takes to come down after a step down
//! ```
//!
//! The robot starts at rest in the primitive's touchdown posture with its
//! rear sole at `start_x` on the surface there (`[robot]`'s posture is not
//! used; its `mass_scale` is).
use super::controller::{WalkController, WalkSettings};
use super::pattern::{PatternGenerator, PatternSettings};
use super::reference::StepReference;
use super::sequence::{library_reference, Selection, StepSequence};
use crate::gait::Primitive;
use crate::model::{Model, Vec6, Vec9};
use crate::sim::controller::static_balance;
use crate::sim::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `[controller]` table of a walking scene.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WalkSceneSpec {
    /// A `primitive.json` of `seawalk optimize` (relative to the scene file).
    #[serde(default)]
    pub primitive: Option<String>,
    /// A library directory of `seawalk library` (relative to the scene
    /// file), with `step_length`.
    #[serde(default)]
    pub library: Option<String>,
    /// Commanded step length with `library` \[m\]: every step's task,
    /// whose primitive (the nearest of the library's entries and its
    /// predictions every [`PREDICT_GRID_M`](super::experiment::PREDICT_GRID_M))
    /// is blended into inside the SSP.
    #[serde(default)]
    pub step_length: Option<f64>,
    /// Commanded step length of each step with `library` \[m\] (the last
    /// one holds; default: `step_length` for every step).
    #[serde(default)]
    pub step_lengths: Option<Vec<f64>>,
    /// Steps after the start transition (default: as many as fit).
    #[serde(default)]
    pub steps: Option<usize>,
    /// Foot-placement heuristic (17) on (default true).
    #[serde(default = "yes")]
    pub heuristic: bool,
    /// x of the first stance sole \[m\] (default 0).
    #[serde(default)]
    pub start_x: f64,
    /// Extra swing height at mid-swing \[m\] (default 0).
    #[serde(default)]
    pub swing_lift_m: f64,
    /// Descent of the swing lift as a fraction of the SSP (default 0: a
    /// mid-swing bump; see [`SwingLift`](super::SwingLift)).
    #[serde(default)]
    pub swing_fall: f64,
    /// Rise of the swing lift as a fraction of the SSP (default 0.5).
    #[serde(default = "half")]
    pub swing_rise: f64,
    /// Early contact farther than this from the target is not a touchdown
    /// \[m\] (default: none).
    #[serde(default)]
    pub touchdown_window_m: Option<f64>,
    /// CoP limited to the part of each sole that touches (default false).
    #[serde(default)]
    pub measured_support: bool,
    /// An early contact near the target is held until the planned
    /// touchdown (default false).
    #[serde(default)]
    pub hold_early_contact: bool,
    /// Part of the SSP over which the trunk comes down after a step down
    /// (default: `PatternSettings`').
    #[serde(default)]
    pub step_down_fraction: Option<f64>,
}

fn half() -> f64 {
    0.5
}

fn yes() -> bool {
    true
}

/// A field of the walk table that cannot be used: `(field, reason)`.
pub type WalkFieldError = (&'static str, String);

impl WalkSceneSpec {
    /// Checks the table alone (files are read when the walk is built).
    pub fn validate(&self) -> Result<(), WalkFieldError> {
        match (&self.primitive, &self.library, self.step_length) {
            (Some(_), None, None) => {}
            (None, Some(_), Some(l)) if l.is_finite() && l >= 0.0 => {}
            (None, Some(_), Some(_)) => {
                return Err(("step_length", "must be finite and >= 0".into()))
            }
            (None, Some(_), None) => return Err(("step_length", "needed with `library`".into())),
            _ => {
                return Err((
                    "primitive",
                    "give either `primitive` or `library` with `step_length`".into(),
                ))
            }
        }
        if let Some(ls) = &self.step_lengths {
            if self.library.is_none() {
                return Err(("step_lengths", "needs `library`".into()));
            }
            if ls.is_empty() || ls.iter().any(|l| !(l.is_finite() && *l >= 0.0)) {
                return Err((
                    "step_lengths",
                    "need at least one, each finite and >= 0".into(),
                ));
            }
        }
        if self.steps == Some(0) {
            return Err(("steps", "must be >= 1".into()));
        }
        if !self.start_x.is_finite() {
            return Err(("start_x", "must be finite".into()));
        }
        if !(self.swing_lift_m.is_finite() && (0.0..=0.2).contains(&self.swing_lift_m)) {
            return Err(("swing_lift_m", "must be in [0, 0.2]".into()));
        }
        if !(self.swing_fall.is_finite() && (0.0..=0.7).contains(&self.swing_fall)) {
            return Err(("swing_fall", "must be in [0, 0.7]".into()));
        }
        if !(self.swing_rise.is_finite() && (0.05..=0.9).contains(&self.swing_rise)) {
            return Err(("swing_rise", "must be in [0.05, 0.9]".into()));
        }
        if self
            .touchdown_window_m
            .is_some_and(|w| !(w.is_finite() && w > 0.0))
        {
            return Err(("touchdown_window_m", "must be finite and > 0".into()));
        }
        if self
            .step_down_fraction
            .is_some_and(|f| !(f.is_finite() && (0.1..=1.0).contains(&f)))
        {
            return Err(("step_down_fraction", "must be in [0.1, 1]".into()));
        }
        Ok(())
    }

    /// The reference this table names (paths relative to `scene_file`'s
    /// directory), and with `library` the step tasks of the walk.
    pub fn load_reference(
        &self,
        scene_file: &str,
    ) -> Result<(StepReference, Option<StepSequence>), WalkFieldError> {
        let base = Path::new(scene_file)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let at = |p: &str| -> PathBuf { base.join(p) };
        if let Some(p) = &self.primitive {
            let path = at(p);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| ("primitive", format!("{}: cannot read: {e}", path.display())))?;
            let p = Primitive::from_json_str(&text, &path.display().to_string())
                .map_err(|e| ("primitive", e.to_string()))?;
            let r = StepReference::new(&p).map_err(|e| ("primitive", e.to_string()))?;
            return Ok((r, None));
        }
        let (Some(dir), Some(l)) = (&self.library, self.step_length) else {
            return Err(("primitive", "no primitive given".into()));
        };
        let lib = crate::library::Library::open(at(dir)).map_err(|e| ("library", e.to_string()))?;
        let commanded = self.step_lengths.clone().unwrap_or_else(|| vec![l]);
        let grid = super::experiment::PREDICT_GRID_M;
        let r = library_reference(&lib, Selection::Predict { grid }, commanded[0])
            .map_err(|e| ("library", e.to_string()))?;
        let seq = StepSequence::new(&r, commanded).map_err(|e| ("step_lengths", e))?;
        Ok((r, Some(seq)))
    }
}

/// Simulated time a walk of `steps` steps needs with the pattern settings
/// `ps` and `tail_s` of rest after the stop \[s\].
pub fn walk_duration(r: &StepReference, ps: &PatternSettings, steps: usize, tail_s: f64) -> f64 {
    ps.hold_s + 4.0 * r.t_dsp() + steps as f64 * r.duration() + ps.rest_blend_s + tail_s
}

/// Puts the robot of `scene` at rest in the pattern's start posture with
/// its first stance sole at `start_x` on the surface there, the springs
/// preloaded for the static split; returns the pattern generator.
pub fn place_for_walk(
    model: &Model,
    scene: &mut Scene,
    reference: StepReference,
    ps: PatternSettings,
    start_x: f64,
) -> PatternGenerator {
    let ground = scene.terrain.height(start_x);
    let pattern = PatternGenerator::new(model, reference, ps, [start_x, ground]);
    let y = pattern.initial_posture();
    scene.y = y;
    scene.yd = Vec9::zeros();
    let tau: Vec6 = static_balance(model, &y).0;
    scene.theta = y.fixed_rows::<6>(3).into_owned() + model.k_inv() * tau;
    scene.thetad = Vec6::zeros();
    pattern
}

/// The scene's robot placed for the walk and its walking controller (the
/// dispatch of `kind = "walk"` in [`Simulation::new`](crate::sim::simulation::Simulation::new)).
pub fn walk_controller(
    model: &Model,
    scene: &Scene,
    spec: &WalkSceneSpec,
) -> Result<(Scene, WalkController), WalkFieldError> {
    let (reference, sequence) = spec.load_reference(&scene.file)?;
    let mut ps = PatternSettings {
        swing_lift_m: spec.swing_lift_m,
        swing_fall: spec.swing_fall,
        swing_rise: spec.swing_rise,
        touchdown_window_m: spec.touchdown_window_m.unwrap_or(f64::INFINITY),
        hold_early_contact: spec.hold_early_contact,
        step_down_fraction: spec
            .step_down_fraction
            .unwrap_or(PatternSettings::default().step_down_fraction),
        ..PatternSettings::default()
    };
    let per_step = reference.duration();
    let fixed = walk_duration(&reference, &ps, 0, 0.0);
    let available = scene.sim.duration_s - fixed;
    ps.steps = match spec.steps {
        Some(n) => {
            let need = walk_duration(&reference, &ps, n, 0.0);
            if need > scene.sim.duration_s + 1e-9 {
                return Err((
                    "steps",
                    format!(
                        "{n} steps need {need:.2} s (start, steps, stop, rest), [sim] duration_s is {:.2} s",
                        scene.sim.duration_s
                    ),
                ));
            }
            n
        }
        None if available >= per_step => (available / per_step).floor() as usize,
        None => {
            return Err((
                "steps",
                format!(
                    "[sim] duration_s {:.2} s leaves no time for a step ({:.2} s start/stop/rest, {per_step:.2} s per step)",
                    scene.sim.duration_s, fixed
                ),
            ))
        }
    };
    let mut placed = scene.clone();
    let mut pattern = place_for_walk(model, &mut placed, reference, ps, spec.start_x);
    if let Some(seq) = sequence {
        pattern.set_sequence(seq);
    }
    let settings = WalkSettings {
        heuristic: spec.heuristic,
        measured_support: spec.measured_support,
        ..WalkSettings::default()
    };
    let ctl = WalkController::new(model, pattern, settings)
        .map_err(|e| ("kind", format!("walking controller: {e}")))?;
    Ok((placed, ctl))
}
