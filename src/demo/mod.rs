//! `seawalk demo`: the most complete pipeline that exists so far, on the
//! bundled robot, with every result on disk (JSON/CSV beside SVG/HTML).
//!
//! 1. model: staleness stamp, robot figures, kernel sizes;
//! 2. stiffness: intrinsic K_CoM (25) beside the paper's (32), K_x,opt
//!    (33)-(34) and the stiffness design (35)-(37);
//! 3. optimiser health: the SQP on the Hock-Schittkowski set;
//! 4. closed loop: the bundled scenes (balancing on flat ground, a push
//!    with noise and model mismatch, a tipping see-saw, a passive fall);
//! 5. a push-recovery sweep of the balancing controller (impulse against
//!    outcome), run in parallel;
//! 6. the primitive libraries (SEA-optimal and rigid-optimal over step
//!    length), built into a cache or reused from it;
//! 7. walking: the flat walk (and Fig. 7 at 0.31 m/s, Fig. 8), the
//!    see-saw, the push table, the speed table, the model mismatch;
//! 8. the report: `report.html` (self-contained) and `report.md`.
mod library_cache;
mod push_sweep;
mod report;

use crate::control::report::{stiffness_report, StiffnessReport};
use crate::model::{stamp, Model, ModelError, Posture};
use crate::sim::output::write_outputs;
use crate::sim::scene::Scene;
use crate::sim::simulation::{Recording, RunStatus, Simulation};
use crate::sqp::{generated_problems, matches_optimum, solve_generated, SqpSettings};
use crate::util::out_dir::OutDir;
use crate::util::write_atomic;
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

pub use library_cache::{cache_dir, demo_libraries, DemoLibraries};
pub use push_sweep::{best, push_sweep, sweep_bound, PushResult};
pub use report::{key_rows, write_report, KeyRow, FIGURES, LINKS};

/// The scenes the demo runs, read from `DemoSettings::scenes` at run time.
pub const SCENE_NAMES: [&str; 5] = [
    "stand_balance",
    "push",
    "seesaw_tip",
    "stand_flat",
    "passive_fall",
];

/// The same scenes as compiled into the binary: used only when the scene
/// directory does not exist (run outside a checkout), and then said so.
pub const BUNDLED_SCENES: [(&str, &str); 5] = [
    (
        "stand_balance",
        include_str!("../../scenes/stand_balance.toml"),
    ),
    ("push", include_str!("../../scenes/push.toml")),
    ("seesaw_tip", include_str!("../../scenes/seesaw_tip.toml")),
    ("stand_flat", include_str!("../../scenes/stand_flat.toml")),
    (
        "passive_fall",
        include_str!("../../scenes/passive_fall.toml"),
    ),
];

/// Demo options.
#[derive(Debug, Clone)]
pub struct DemoSettings {
    /// Output directory (replaced as a whole at the end of a successful run).
    pub out: PathBuf,
    /// URDF to check the generated kernels against (missing: the demo fails).
    pub urdf: PathBuf,
    /// Directory of the scene files [`SCENE_NAMES`] (`NAME.toml`).
    pub scenes: PathBuf,
    /// Impulses of the push sweep [N s].
    pub impulses: Vec<f64>,
    /// Walking stage: flat 3 m instead of 18 m, no push table, short
    /// speed and mismatch runs (tests).
    pub walk_quick: bool,
    /// Cache of the primitive libraries (kept between runs; not under `out`,
    /// which is replaced as a whole).
    pub cache: PathBuf,
    /// Gait settings of the libraries' primitives.
    pub library_gait: crate::gait::GaitSettings,
    /// Step lengths of the SEA-optimal library \[m\] (0.14 m is the flat
    /// walk's 0.175 m/s, 0.248 m Fig. 7's 0.31 m/s).
    pub sea_lengths: Vec<f64>,
    /// Step lengths of the rigid-optimal library \[m\] (empty: no rigid
    /// library and no speed experiment); the SEA library's, so every speed
    /// row has a rigid task.
    pub rigid_lengths: Vec<f64>,
    /// The walking experiments to run, of `flat`, `seesaw`, `push`,
    /// `speed`, `mismatch` (default all; `push` is skipped when quick).
    pub walk_experiments: Vec<String>,
}

impl Default for DemoSettings {
    fn default() -> Self {
        DemoSettings {
            out: PathBuf::from("out/demo"),
            urdf: PathBuf::from("urdf/c_runner.urdf"),
            scenes: PathBuf::from("scenes"),
            impulses: (1..=16).map(|i| 2.5 * i as f64).collect(),
            walk_quick: false,
            cache: PathBuf::from("out/cache"),
            library_gait: crate::gait::GaitSettings::default(),
            sea_lengths: vec![0.06, 0.10, 0.14, 0.18, 0.22, 0.248],
            rigid_lengths: vec![0.06, 0.10, 0.14, 0.18, 0.22, 0.248],
            walk_experiments: ["flat", "seesaw", "push", "speed", "mismatch"]
                .map(String::from)
                .to_vec(),
        }
    }
}

impl DemoSettings {
    /// The shortened demo (`seawalk demo --quick`): coarse primitives (12
    /// coefficients per curve, 20 ms grid, 5 % margin), a 3-impulse sweep,
    /// the 3 m flat walk and the see-saw.
    pub fn quick(self) -> DemoSettings {
        DemoSettings {
            impulses: vec![5.0, 20.0, 40.0],
            walk_quick: true,
            library_gait: crate::gait::GaitSettings {
                trunk_coeffs: 12,
                swing_coeffs: 12,
                grid_dt: 0.02,
                margin: 0.05,
                ..crate::gait::GaitSettings::default()
            },
            // Both solve on the coarse grid (a library needs two solved
            // tasks for its generalisation); no rigid library, no speed.
            sea_lengths: vec![0.12, 0.14],
            rigid_lengths: vec![],
            walk_experiments: ["flat", "seesaw"].map(String::from).to_vec(),
            ..self
        }
    }
}

/// One simulated scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    /// Scene name.
    pub name: String,
    /// Controller kind.
    pub controller: String,
    /// How the run ended; written as its label (`completed`, `fell` or
    /// `diverged`), with the detail in `reason`.
    #[serde(serialize_with = "serialize_status_label")]
    pub status: RunStatus,
    /// Why it ended early, if it did.
    pub reason: String,
    /// Simulated time [s].
    pub duration_s: f64,
    /// Largest horizontal CoM excursion from the start [m].
    pub max_com_excursion_m: f64,
    /// Largest sole slip [m].
    pub max_foot_slip_m: f64,
    /// Motor work [J].
    pub motor_work_j: f64,
    /// Simulated over wall-clock time.
    pub realtime_factor: f64,
    /// Output directory of the run.
    pub dir: String,
}

/// Everything the demo measured.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    /// Kernel stamp check: "ok" or the staleness message.
    pub model_check: String,
    /// The robot data the results were made with.
    pub provenance: crate::model::Provenance,
    /// Where the scenes came from (the directory, or the compiled-in copies).
    pub scenes_from: String,
    /// Notes for the user (e.g. compiled-in copies used), one line each.
    pub notes: Vec<String>,
    /// Total mass [kg].
    pub mass_kg: f64,
    /// CoM height in the nominal posture [m].
    pub com_height_m: f64,
    /// Hip link-side inertia in the nominal posture [kg m^2].
    pub hip_inertia_kgm2: f64,
    /// CasADi instructions over all kernels.
    pub kernel_instructions: usize,
    /// K_CoM (25), SSP, nominal posture (rows x, z, phi).
    pub k_com_ssp: Vec<Vec<f64>>,
    /// The paper's (32).
    pub k_com_ssp_paper: Vec<Vec<f64>>,
    /// K_x,opt (33)-(34) [N/m].
    pub k_x_opt: f64,
    /// Fitted per-leg joint stiffness (36).
    pub k_opt: Vec<Vec<f64>>,
    /// Hock-Schittkowski problems solved to the published optimum / total.
    pub nlp_solved: [usize; 2],
    /// Time for the whole set [s].
    pub nlp_time_s: f64,
    /// Closed-loop scenes.
    pub scenes: Vec<SceneResult>,
    /// Push sweep of the balancing controller.
    pub push_sweep: Vec<PushResult>,
    /// Largest forward impulse survived in the sweep [N s] (0 if none).
    pub max_impulse_survived_ns: f64,
    /// Largest backward impulse survived (a magnitude) [N s].
    pub max_backward_impulse_survived_ns: f64,
    /// The ankle-strategy bound of each side at the sweep's push height
    /// (`m omega d h / H`).
    pub ankle_bound: crate::control::capture::AnkleBound,
    /// Where the primitive libraries came from (built now or cached).
    pub library: String,
    /// The walking stage: the primitive's status and each experiment's
    /// `metrics.json` (files under `walk/`).
    pub walking: serde_json::Value,
    /// Wall-clock time of the demo [s].
    pub wall_s: f64,
}

/// What can stop the demo (each names the file or step).
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// A bundled scene does not parse (a bug: tests parse them all).
    #[error("scene {name}: {reason}")]
    Scene {
        /// Scene.
        name: String,
        /// Why.
        reason: String,
    },
    /// A result could not be written.
    #[error("{file}: {reason}")]
    Write {
        /// File.
        file: String,
        /// Why.
        reason: String,
    },
    /// A step failed.
    #[error("{step}: {reason}")]
    Step {
        /// Step.
        step: &'static str,
        /// Why.
        reason: String,
    },
}

/// How far one stage of the demo is: `done` of `total` units finished.
/// The demo reports it through the callback given to [`run`]; the caller
/// decides how to show it (the CLI draws a bar).
#[derive(Debug, Clone, Copy)]
pub struct StageProgress {
    /// The stage, e.g. "closed-loop scenes".
    pub stage: &'static str,
    /// Units finished.
    pub done: u64,
    /// Units in the stage.
    pub total: u64,
}

/// A progress callback; called from worker threads, hence `Sync`.
pub type ProgressFn<'a> = &'a (dyn Fn(StageProgress) + Sync);

/// Counts finished units of one stage and reports each to the callback.
pub struct StageCounter<'a> {
    stage: &'static str,
    total: u64,
    done: AtomicU64,
    report: ProgressFn<'a>,
}

impl<'a> StageCounter<'a> {
    /// A stage of `total` units; reports `done = 0` at once.
    pub fn start(stage: &'static str, total: u64, report: ProgressFn<'a>) -> Self {
        report(StageProgress {
            stage,
            done: 0,
            total,
        });
        StageCounter {
            stage,
            total,
            done: AtomicU64::new(0),
            report,
        }
    }

    /// One more unit finished.
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.report)(StageProgress {
            stage: self.stage,
            done,
            total: self.total,
        });
    }
}

/// Run one scene (TOML text) and write its outputs under `dir`, the logs
/// streamed to disk.
pub fn run_scene(
    model: &Model,
    name: &str,
    toml: &str,
    dir: &Path,
) -> Result<SceneResult, DemoError> {
    let scene_err = |e: String| DemoError::Scene {
        name: name.into(),
        reason: e,
    };
    let scene = Scene::from_toml(toml, name, model).map_err(|e| scene_err(e.to_string()))?;
    let mut sim = Simulation::new(&scene, model.clone()).map_err(|e| scene_err(e.to_string()))?;
    std::fs::create_dir_all(dir).map_err(|e| DemoError::Write {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    sim.set_recording(Recording::Stream(dir.to_path_buf()))
        .map_err(|e| scene_err(e.to_string()))?;
    let t0 = Instant::now();
    let out = sim.run();
    let wall = t0.elapsed().as_secs_f64();
    write_outputs(&mut sim, &out, wall, dir).map_err(|e| DemoError::Write {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(SceneResult {
        name: name.into(),
        controller: out.controller.clone(),
        status: out.status.clone(),
        reason: out.status.reason(),
        duration_s: out.duration_s,
        max_com_excursion_m: out.max_com_excursion_m,
        max_foot_slip_m: out.max_foot_slip_m,
        motor_work_j: out.motor_work_j,
        realtime_factor: out.duration_s / wall.max(1e-9),
        dir: name.to_string(),
    })
}

/// Writes a run status as its one-word label: the detail is the `reason`
/// field beside it.
fn serialize_status_label<S: serde::Serializer>(
    status: &RunStatus,
    s: S,
) -> Result<S::Ok, S::Error> {
    s.serialize_str(status.label())
}

/// A scene's name and TOML text.
pub type NamedScene = (String, String);

/// The demo's scenes as (name, TOML text): from `dir`, or the compiled-in
/// copies (with a note) when `dir` does not exist.
pub fn load_scenes(dir: &Path) -> Result<(Vec<NamedScene>, Option<String>), DemoError> {
    if !dir.is_dir() {
        let note = format!(
            "scene directory {} not found: using the scenes compiled into this binary",
            dir.display()
        );
        let v = BUNDLED_SCENES
            .iter()
            .map(|(n, t)| (n.to_string(), t.to_string()))
            .collect();
        return Ok((v, Some(note)));
    }
    SCENE_NAMES
        .iter()
        .map(|n| {
            let p = dir.join(format!("{n}.toml"));
            std::fs::read_to_string(&p)
                .map(|t| (n.to_string(), t))
                .map_err(|e| DemoError::Scene {
                    name: p.display().to_string(),
                    reason: format!("cannot read: {e}"),
                })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(|v| (v, None))
}

/// Largest |v_i - v_0|.
pub fn max_excursion(v: &[f64]) -> f64 {
    v.first()
        .map(|&v0| v.iter().fold(0.0f64, |a, &x| a.max((x - v0).abs())))
        .unwrap_or(0.0)
}

fn to_json<T: Serialize>(v: &T, path: &Path) -> Result<(), DemoError> {
    let text = serde_json::to_string_pretty(v).map_err(|e| DemoError::Write {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes()).map_err(|e| DemoError::Write {
        file: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Run the whole demo with `model` (its SEA data as the caller loaded it).
/// Everything is written into a staging directory that replaces `s.out`
/// at the end, so a rerun leaves no stale files and a failed run leaves
/// the last results.
pub fn run(
    s: &DemoSettings,
    model: &Model,
    progress: ProgressFn<'_>,
) -> Result<DemoSummary, DemoError> {
    let t0 = Instant::now();
    let staging = OutDir::prepare(&s.out, "summary.json").map_err(|e| DemoError::Write {
        file: s.out.display().to_string(),
        reason: e.reason,
    })?;
    let out = staging.path().to_path_buf();
    let mut notes = Vec::new();
    if model.sea().source.bundled {
        notes.push("SEA data: the copy compiled into this binary".to_string());
    }
    let (scenes_toml, note) = load_scenes(&s.scenes)?;
    let scenes_from = if note.is_some() {
        "compiled-in copies".to_string()
    } else {
        s.scenes.display().to_string()
    };
    notes.extend(note);
    let model_check = model_check(&s.urdf)?;
    let rep = stiffness_stage(model, &out)?;
    let (nlp_solved, nlp_time_s) = nlp_stage(progress);
    let scenes = scene_stage(model, &scenes_toml, &out, progress)?;
    // 5. the push sweep of the balancing controller.
    let b = StageCounter::start("push-recovery sweep", 2 * s.impulses.len() as u64, progress);
    let ankle_bound = sweep_bound(model);
    let sweep = push_sweep(
        model,
        &s.impulses,
        &ankle_bound,
        &out.join("push_sweep"),
        &b,
    )?;
    let (libs, library) = library_stage(model, s, progress)?;
    // 7. walking: the flat, see-saw, push, speed and mismatch experiments.
    let walking = walk_stage(model, s, &libs, &out.join("walk"), progress)?;
    let y0 = model.nominal_posture();
    let summary = DemoSummary {
        model_check,
        provenance: model.provenance(),
        scenes_from,
        notes,
        mass_kg: model.total_mass(),
        com_height_m: model.com(&y0)[1] - model.sole_pose(crate::model::Foot::Left, &y0)[1],
        hip_inertia_kgm2: model.mass_matrix(&y0)[(3, 3)],
        kernel_instructions: crate::model::kernels::KERNEL_INSTRUCTIONS
            .iter()
            .map(|(_, c)| c)
            .sum(),
        k_com_ssp: rep.k_com_ssp,
        k_com_ssp_paper: rep.k_com_ssp_paper,
        k_x_opt: rep.k_x_opt,
        k_opt: rep.k_opt,
        nlp_solved,
        nlp_time_s,
        scenes,
        max_impulse_survived_ns: best(&sweep, true),
        max_backward_impulse_survived_ns: best(&sweep, false),
        push_sweep: sweep,
        ankle_bound,
        library,
        walking,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    to_json(&summary, &out.join("summary.json"))?;
    // 8. the report.
    write_report(&summary, &out)?;
    staging.commit().map_err(|e| DemoError::Write {
        file: s.out.display().to_string(),
        reason: e.reason,
    })?;
    Ok(summary)
}

/// A failed demo step, named, with its error's text.
fn step_error(step: &'static str) -> impl Fn(&dyn std::fmt::Display) -> DemoError {
    move |e| DemoError::Step {
        step,
        reason: e.to_string(),
    }
}

/// Stage 1, the kernel stamp against `urdf`: "ok" or the staleness message.
/// A missing or unreadable URDF fails the demo; stale kernels are reported
/// (the results are then those of the compiled kernels).
fn model_check(urdf: &Path) -> Result<String, DemoError> {
    match stamp::check(&stamp::CheckPaths::new(urdf)) {
        Ok(_) => Ok("ok".to_string()),
        Err(e @ ModelError::Stale { .. }) => Ok(e.to_string()),
        Err(e) => Err(step_error("model check")(&e)),
    }
}

/// Stage 2, the stiffness report in the nominal posture, written with the
/// model's provenance to `out/stiffness.json`.
fn stiffness_stage(model: &Model, out: &Path) -> Result<StiffnessReport, DemoError> {
    let err = step_error("stiffness");
    let rep = stiffness_report(model, Posture::Nominal).map_err(|e| err(&e))?;
    let mut rep_json = serde_json::to_value(&rep).map_err(|e| err(&e))?;
    rep_json["provenance"] = serde_json::json!(model.provenance());
    to_json(&rep_json, &out.join("stiffness.json"))?;
    Ok(rep)
}

/// Stage 3, the SQP on the HS set only (the scaling families, up to n = 3000,
/// are `bench nlp --scaling`'s): `[solved to the published optimum,
/// total]` and the wall time \[s\].
fn nlp_stage(progress: ProgressFn<'_>) -> ([usize; 2], f64) {
    let probs: Vec<_> = generated_problems()
        .iter()
        .filter(|d| d.source.starts_with("codegen/hs/"))
        .collect();
    let b = StageCounter::start("SQP: HS test set", probs.len() as u64, progress);
    let tn = Instant::now();
    let solved: usize = probs
        .iter()
        .map(|d| {
            b.inc();
            match solve_generated(d, SqpSettings::default()) {
                Ok((r, _)) => r.status.is_solved() && matches_optimum(r.f, d.f_opt),
                Err(_) => false,
            }
        })
        .filter(|&ok| ok)
        .count();
    ([solved, probs.len()], tn.elapsed().as_secs_f64())
}

/// Stage 4, the closed-loop scenes, in parallel, each into `out/NAME`.
fn scene_stage(
    model: &Model,
    scenes_toml: &[NamedScene],
    out: &Path,
    progress: ProgressFn<'_>,
) -> Result<Vec<SceneResult>, DemoError> {
    let b = StageCounter::start("closed-loop scenes", scenes_toml.len() as u64, progress);
    scenes_toml
        .par_iter()
        .map(|(name, toml)| {
            let r = run_scene(model, name, toml, &out.join(name));
            b.inc();
            r
        })
        .collect()
}

/// Stage 6, the primitive libraries, cached, and where they came from.
fn library_stage(
    model: &Model,
    s: &DemoSettings,
    progress: ProgressFn<'_>,
) -> Result<(DemoLibraries, String), DemoError> {
    let total = (s.sea_lengths.len() + s.rigid_lengths.len()) as u64;
    let b = StageCounter::start("primitive library", total, progress);
    let libs = demo_libraries(
        model,
        &s.cache,
        &s.library_gait,
        [&s.sea_lengths, &s.rigid_lengths],
        &b,
    )?;
    let library = if libs.solved_now == 0 {
        format!(
            "reused from the cache {} ({total} tasks)",
            libs.sea.dir().display()
        )
    } else {
        format!(
            "built into {}: {} of {total} tasks solved in {:.1} s",
            s.cache.display(),
            libs.solved_now,
            libs.wall_s
        )
    };
    Ok((libs, library))
}

/// `speed` is filtered out of the names when there is no rigid library.
fn unreachable_speed() -> Result<serde_json::Value, crate::walk::WalkError> {
    Err(crate::walk::WalkError::Primitive {
        reason: "speed: no rigid-optimal library".into(),
    })
}

/// The walking stage of the demo: the 0.14 m primitive of the SEA
/// library walks `flat` (18 m; 3 m quick; and Fig. 7 at 0.31 m/s with the
/// 0.248 m primitive), `seesaw` (quick), `push` (quick 2 N s scan; not in
/// quick), `speed` (both libraries; 4 s runs quick) and `mismatch` (3 m
/// runs) into `dir/NAME`.
fn walk_stage(
    model: &Model,
    s: &DemoSettings,
    libs: &DemoLibraries,
    dir: &std::path::Path,
    progress: ProgressFn<'_>,
) -> Result<serde_json::Value, DemoError> {
    use crate::library::Task;
    use crate::walk::experiment::{self, ExperimentOptions};
    let quick = s.walk_quick;
    let names: Vec<&str> = ["flat", "seesaw", "push", "speed", "mismatch"]
        .into_iter()
        .filter(|n| s.walk_experiments.iter().any(|e| e == n))
        .filter(|n| !((quick && *n == "push") || (libs.rigid.is_none() && *n == "speed")))
        .collect();
    let b = StageCounter::start("walking", names.len() as u64, progress);
    let step = step_error("walking");
    let p = libs
        .sea
        .primitive(Task::new(0.14, 0.0))
        .map_err(|e| step(&e))?;
    let mut out = serde_json::json!({
        "primitive": {"status": p.status, "step_length_m": p.step_length, "cost": p.cost,
                      "solve_time_s": p.solve_time_s, "library": libs.sea.dir().display().to_string()},
    });
    let o = ExperimentOptions {
        quick: true,
        seed: 1,
        adaptation: true,
    };
    for name in &names {
        let d = dir.join(name);
        let mut m = match *name {
            "flat" => {
                let mut m = experiment::flat(
                    model,
                    &p,
                    &ExperimentOptions { quick, ..o },
                    &d,
                    &mut |_| {},
                )
                .map_err(|e| step(&e))?;
                // Fig. 7 at 0.31 m/s: the library's 0.248 m primitive.
                if let Ok(pf) = libs.sea.primitive(Task::new(0.248, 0.0)) {
                    m["fast"] =
                        experiment::fast(model, &pf, &o, &d.join("fast")).map_err(|e| step(&e))?;
                }
                Ok(m)
            }
            "seesaw" => experiment::seesaw(model, &p, &o, &d, &mut |_| {}),
            "mismatch" if quick => experiment::mismatch_over(model, &p, &o, 1.0, &d, &mut |_| {}),
            "push" => experiment::push(model, &p, &o, &d, &mut |_| {}),
            "speed" => match &libs.rigid {
                Some(rigid) => experiment::speed(
                    model,
                    &libs.sea,
                    rigid,
                    &ExperimentOptions { quick, ..o },
                    &d,
                    &mut |_| {},
                ),
                None => unreachable_speed(),
            },
            _ => experiment::mismatch(model, &p, &o, &d, &mut |_| {}),
        }
        .map_err(|e| step(&e))?;
        experiment::mark_non_finite(&mut m);
        to_json(&m, &d.join("metrics.json"))?;
        out[*name] = m;
        b.inc();
    }
    Ok(out)
}
