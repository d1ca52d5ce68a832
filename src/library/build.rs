//! Building a library: every task solved in parallel (rayon), each warm-
//! started from its nearest finished neighbour, resumable and crash-safe.
//!
//! Scheduling: a worker takes the pending task nearest to a solved one (so
//! its warm start is as close as possible); while nothing is solved yet it
//! takes the task nearest the centre of the task space, then those farthest
//! from the tasks in flight. A task that does not solve is retried from the
//! next-nearest solved neighbour, then from the default initial guess, with
//! the exact curvature, and after a phase-1 feasibility solve, and only then
//! reported failed (its best attempt is kept; `attempt::solve_attempts`).
//!
//! Crash safety: each task's files are written atomically into its own
//! directory, `result.json` last; `index.json` is rewritten atomically after
//! every task. A killed run loses at most the tasks in flight; a restart
//! skips every task with a `result.json`.
use super::attempt::{solve_attempts, Neighbours};
use super::cot::cost_of_transport;
use super::feasibility::Feasibility;
use super::index::{
    scan_tasks, Attempt, Entry, Index, SeaRecord, FORMAT, RESULT_FILE, SEA_FILE, TASKS_DIR,
};
use super::open::GENERALISATION_FILE;
use super::regression::Regression;
use super::warm::Solved;
use super::{plot, LibraryError, Task};
use crate::gait::{
    fig5_svg, fig6_svg, trajectory_csv, Curves, GaitOcp, GaitSettings, PowerModel, Primitive,
    PrimitiveStatus, TANGENT_FILE,
};
use crate::model::{Model, SeaParams};
use crate::util::write_atomic;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

/// What to build.
#[derive(Debug, Clone)]
pub struct BuildSpec {
    /// Gait settings of every task (`step_length` is replaced by each task's).
    pub settings: GaitSettings,
    /// The tasks (already restricted to this shard).
    pub tasks: Vec<Task>,
    /// Text of the SEA data file (copied into the library as `sea.toml`).
    pub sea_toml: String,
    /// Where it was read from (for the record).
    pub sea_file: String,
    /// Worker threads (>= 1).
    pub jobs: usize,
    /// Solve again the tasks that finished unsolved in an earlier run.
    pub retry_failed: bool,
    /// Attempts per task before it is reported failed (default 3: nearest
    /// neighbour, next-nearest neighbour, default guess).
    pub max_attempts: usize,
    /// Motor/driver model of the electrical cost of transport.
    pub power: PowerModel,
}

impl BuildSpec {
    /// A spec with the defaults (1 job, 3 attempts, default power model).
    pub fn new(
        settings: GaitSettings,
        tasks: Vec<Task>,
        sea_toml: String,
        sea_file: String,
    ) -> Self {
        BuildSpec {
            settings,
            tasks,
            sea_toml,
            sea_file,
            jobs: 1,
            retry_failed: false,
            max_attempts: 3,
            power: PowerModel::default(),
        }
    }
}

/// Progress of a build, for a progress bar.
#[derive(Debug, Clone)]
pub enum BuildEvent {
    /// Before the first solve.
    Started {
        /// Tasks of this run.
        total: usize,
        /// Of these, finished in an earlier run (skipped).
        resumed: usize,
    },
    /// One task finished.
    TaskDone {
        /// Its entry.
        entry: Box<Entry>,
        /// Tasks finished so far (including the resumed ones).
        done: usize,
        /// Tasks of this run.
        total: usize,
        /// Failed tasks so far.
        failures: usize,
    },
}

/// Summary of a build.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildReport {
    /// Tasks of this run.
    pub total: usize,
    /// Skipped: finished in an earlier run.
    pub resumed: usize,
    /// Solved in this run.
    pub solved: usize,
    /// Of those, solved to the SQP's acceptable level only.
    pub solved_acceptable: usize,
    /// Of those, stationary to the functions' noise only.
    pub solved_to_noise_floor: usize,
    /// Finished unsolved in this run (after every retry).
    pub failed: Vec<Task>,
    /// Wall time [s].
    pub wall_s: f64,
    /// Wall time of each task solved in this run (all attempts) [s].
    pub task_s: Vec<f64>,
}

struct State {
    pending: Vec<Task>,
    in_flight: Vec<Task>,
    index: Index,
    done: usize,
    failures: usize,
    report: BuildReport,
    error: Option<LibraryError>,
}

/// The model of the spec's SEA data.
pub fn spec_model(spec: &BuildSpec) -> Result<Model, LibraryError> {
    let sea = SeaParams::from_toml_str(&spec.sea_toml, &spec.sea_file)?;
    Ok(Model::with_sea(sea)?)
}

/// Settings of one task: the base settings with its step length and height.
pub fn task_settings(base: &GaitSettings, t: &Task) -> GaitSettings {
    GaitSettings {
        step_length: t.step_length,
        step_height: t.step_height,
        ..base.clone()
    }
}

/// Checks that every task can be set up (reach, settings) before any solve.
fn precheck(model: &Model, spec: &BuildSpec, pool: &rayon::ThreadPool) -> Result<(), LibraryError> {
    if spec.tasks.is_empty() {
        return Err(LibraryError::BadOption {
            option: "--step-lengths",
            text: "-".into(),
            reason: "no task to solve (empty task space or shard)".into(),
        });
    }
    if spec.jobs == 0 || spec.max_attempts == 0 {
        return Err(LibraryError::BadOption {
            option: "--jobs",
            text: spec.jobs.to_string(),
            reason: "jobs and attempts must be at least 1".into(),
        });
    }
    spec.settings.validate()?;
    // Setting up every task's OCP (the reach check) costs a fraction of a
    // solve each: in parallel, on the build's workers.
    let check = |t: &Task| {
        let err = |reason: String| LibraryError::Task {
            task: t.label(),
            reason,
        };
        let s = task_settings(&spec.settings, t);
        GaitOcp::new(model, s, None).map_err(|e| err(e.to_string()))?;
        Ok(())
    };
    let errors: Vec<(usize, LibraryError)> = pool.install(|| {
        spec.tasks
            .par_iter()
            .enumerate()
            .filter_map(|(k, t)| check(t).err().map(|e| (k, e)))
            .collect()
    });
    // The first bad task in task order, whatever the threads' timing.
    match errors.into_iter().min_by_key(|(k, _)| *k) {
        Some((_, e)) => Err(e),
        None => Ok(()),
    }
}

/// Creates or reopens the library directory; the index of what is there.
fn prepare(dir: &Path, spec: &BuildSpec, model: &Model) -> Result<Index, LibraryError> {
    std::fs::create_dir_all(dir.join(TASKS_DIR)).map_err(|e| LibraryError::io(dir, e))?;
    let sha = model.sea().source.sha256.clone();
    let fresh = Index {
        format: FORMAT,
        actuation: spec.settings.actuation,
        settings: task_settings(&spec.settings, &Task::new(0.0, 0.0)),
        sea: SeaRecord {
            file: spec.sea_file.clone(),
            sha256: sha,
        },
        power_model: spec.power,
        tasks: Vec::new(),
        counts: Default::default(),
    };
    let idx_path = dir.join(super::index::INDEX_FILE);
    let mut index = if idx_path.exists() {
        let old = Index::read(dir)?;
        if let Some(why) = old.incompatibility(&fresh) {
            return Err(LibraryError::Mismatch {
                dir: dir.display().to_string(),
                reason: format!(
                    "holds a library built otherwise: {why}; use another --out (nothing was changed)"
                ),
            });
        }
        Index {
            tasks: Vec::new(),
            ..old
        }
    } else {
        fresh
    };
    let sea_path = dir.join(SEA_FILE);
    match std::fs::read_to_string(&sea_path) {
        Ok(t) if SeaParams::from_toml_str(&t, SEA_FILE)?.source.sha256 != index.sea.sha256 => {
            return Err(LibraryError::Mismatch {
                dir: dir.display().to_string(),
                reason: format!(
                    "{SEA_FILE} differs from the SEA data of index.json (nothing was changed)"
                ),
            })
        }
        Ok(_) => {}
        Err(_) => write_atomic(&sea_path, spec.sea_toml.as_bytes())
            .map_err(|e| LibraryError::io(&sea_path, e))?,
    }
    for e in scan_tasks(dir)? {
        index.upsert(e);
    }
    index.write(dir)?;
    Ok(index)
}

/// Builds (or resumes) the library in `dir`; `progress` is called from the
/// worker threads. Errors: bad input (before any solve) and I/O; a task that
/// does not solve is a result (its status), not an error.
pub fn build(
    dir: &Path,
    spec: &BuildSpec,
    progress: &(dyn Fn(&BuildEvent) + Sync),
) -> Result<BuildReport, LibraryError> {
    let t0 = Instant::now();
    let model = spec_model(spec)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.jobs.clamp(1, spec.tasks.len().max(1)))
        .build()
        .map_err(|e| LibraryError::io(dir, e))?;
    precheck(&model, spec, &pool)?;
    let index = prepare(dir, spec, &model)?;
    let mut pending = Vec::new();
    let mut resumed = 0;
    for t in &spec.tasks {
        match index.find(t) {
            Some(e) if e.is_solved() || !spec.retry_failed => resumed += 1,
            _ => {
                if !pending.iter().any(|p: &Task| p.same(t)) {
                    pending.push(*t)
                }
            }
        }
    }
    let total = resumed + pending.len();
    progress(&BuildEvent::Started { total, resumed });
    let state = Mutex::new(State {
        pending,
        in_flight: Vec::new(),
        index,
        done: resumed,
        failures: 0,
        report: BuildReport {
            total,
            resumed,
            solved: 0,
            solved_acceptable: 0,
            solved_to_noise_floor: 0,
            failed: Vec::new(),
            wall_s: 0.0,
            task_s: Vec::new(),
        },
        error: None,
    });
    let jobs = spec.jobs.min(total.max(1));
    pool.scope(|sc| {
        for _ in 0..jobs {
            sc.spawn(|_| worker(dir, spec, &model, &state, progress));
        }
    });
    let st = state.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = st.error {
        return Err(e);
    }
    finish(dir, &st.index)?;
    let mut report = st.report;
    report.wall_s = t0.elapsed().as_secs_f64();
    Ok(report)
}

/// Regression and plots of a finished index (also used by `merge`).
pub fn finish(dir: &Path, index: &Index) -> Result<(), LibraryError> {
    index.write(dir)?;
    let lib = super::Library::open(dir)?;
    let solved: Vec<Task> = lib.solved().map(|e| e.task()).collect();
    if !solved.is_empty() {
        let r: Regression = lib.fit(&solved)?;
        let p = dir.join(GENERALISATION_FILE);
        let text = serde_json::to_string(&r).map_err(|e| LibraryError::io(&p, e))?;
        write_atomic(&p, text.as_bytes()).map_err(|e| LibraryError::io(&p, e))?;
    }
    for (name, svg) in [
        ("cost.svg", plot::cost_svg(&index.tasks)),
        ("cot.svg", plot::cot_svg(&index.tasks)),
    ] {
        let p = dir.join(name);
        let svg = svg.map_err(|e| LibraryError::io(&p, e))?;
        write_atomic(&p, svg.as_bytes()).map_err(|e| LibraryError::io(&p, e))?;
    }
    Ok(())
}

/// The solved tasks of an index.
fn solved_tasks(index: &Index) -> Vec<Task> {
    index
        .tasks
        .iter()
        .filter(|e| e.is_solved())
        .map(|e| e.task())
        .collect()
}

/// The next task (marked in flight).
fn pick(st: &mut State) -> Option<Task> {
    if st.pending.is_empty() || st.error.is_some() {
        return None;
    }
    let solved = solved_tasks(&st.index);
    let nearest = |t: &Task, set: &[Task]| {
        set.iter()
            .map(|s| t.distance(s))
            .fold(f64::INFINITY, f64::min)
    };
    let k = if !solved.is_empty() {
        (0..st.pending.len()).min_by(|&a, &b| {
            nearest(&st.pending[a], &solved).total_cmp(&nearest(&st.pending[b], &solved))
        })
    } else if st.in_flight.is_empty() {
        let n = st.pending.len() as f64;
        let c = st.pending.iter().fold((0.0, 0.0), |a, t| {
            (a.0 + t.step_length / n, a.1 + t.step_height / n)
        });
        let c = Task::new(c.0, c.1);
        (0..st.pending.len()).min_by(|&a, &b| {
            st.pending[a]
                .distance(&c)
                .total_cmp(&st.pending[b].distance(&c))
        })
    } else {
        (0..st.pending.len()).max_by(|&a, &b| {
            nearest(&st.pending[a], &st.in_flight)
                .total_cmp(&nearest(&st.pending[b], &st.in_flight))
        })
    }?;
    let task = st.pending.remove(k);
    st.in_flight.push(task);
    Some(task)
}

fn worker(
    dir: &Path,
    spec: &BuildSpec,
    model: &Model,
    state: &Mutex<State>,
    progress: &(dyn Fn(&BuildEvent) + Sync),
) {
    loop {
        let next = {
            let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
            pick(&mut st)
        };
        let Some(task) = next else { return };
        let t0 = Instant::now();
        // The solved tasks nearest first, as they are when an attempt starts.
        let solved = || {
            let mut v = solved_tasks(&state.lock().unwrap_or_else(|e| e.into_inner()).index);
            v.sort_by(|a, b| task.distance(a).total_cmp(&task.distance(b)));
            v
        };
        let r = solve_task(dir, spec, model, task, &solved);
        let mut st = state.lock().unwrap_or_else(|e| e.into_inner());
        st.in_flight.retain(|t| !t.same(&task));
        match r {
            Err(e) => {
                st.error.get_or_insert(e);
                return;
            }
            Ok(entry) => {
                st.done += 1;
                if entry.is_solved() {
                    st.report.solved += 1;
                    let s = entry.status;
                    st.report.solved_acceptable +=
                        usize::from(s == PrimitiveStatus::SolvedAcceptable);
                    st.report.solved_to_noise_floor +=
                        usize::from(s == PrimitiveStatus::SolvedToNoiseFloor);
                } else {
                    st.failures += 1;
                    st.report.failed.push(task);
                }
                st.report.task_s.push(t0.elapsed().as_secs_f64());
                st.index.upsert(entry.clone());
                if let Err(e) = st.index.write(dir) {
                    st.error.get_or_insert(e);
                    return;
                }
                progress(&BuildEvent::TaskDone {
                    entry: Box::new(entry),
                    done: st.done,
                    total: st.report.total,
                    failures: st.failures,
                });
            }
        }
    }
}

/// Free vector of a finished task's stored primitive (None when unreadable).
fn stored_free(dir: &Path, n: &Task, curves: &Curves) -> Option<Vec<f64>> {
    let p = dir
        .join(TASKS_DIR)
        .join(n.dir_name())
        .join("primitive.json");
    let text = std::fs::read_to_string(&p).ok()?;
    let prim = Primitive::from_json_str(&text, &p.display().to_string()).ok()?;
    prim.free_vector(curves).ok()
}

/// Solves one task (`attempt::solve_attempts`, warm-started from the
/// library's finished tasks) and writes its directory; `result.json` last.
fn solve_task(
    dir: &Path,
    spec: &BuildSpec,
    model: &Model,
    task: Task,
    solved: &dyn Fn() -> Vec<Task>,
) -> Result<Entry, LibraryError> {
    let s = task_settings(&spec.settings, &task);
    let load = |n: &Task, curves: &Curves| stored_free(dir, n, curves);
    let nb = Neighbours {
        solved,
        load: &load,
    };
    let o = solve_attempts(model, &s, task, spec.max_attempts, &nb, true, false)?;
    let Some(best) = o.best else {
        return Err(LibraryError::Task {
            task: task.label(),
            reason: o
                .last_err
                .unwrap_or_else(|| "no attempt could start".into()),
        });
    };
    write_task(dir, spec, model, task, best, o.attempts, o.feasibility)
}

/// Writes a finished task's directory: primitive, trajectory, plots, its
/// stored tangent when it has one, and `result.json` last.
fn write_task(
    dir: &Path,
    spec: &BuildSpec,
    model: &Model,
    task: Task,
    best: Solved,
    attempts: Vec<Attempt>,
    feasibility: Option<Feasibility>,
) -> Result<Entry, LibraryError> {
    let Solved { prim, ver, tangent } = best;
    let rel = format!("{TASKS_DIR}/{}", task.dir_name());
    let tdir = dir.join(&rel);
    std::fs::create_dir_all(&tdir).map_err(|e| LibraryError::io(&tdir, e))?;
    let io = |p: &Path, e: &dyn std::fmt::Display| LibraryError::io(p, e);
    let cot = cost_of_transport(
        &ver.samples,
        task.step_length,
        model.total_mass(),
        model.gravity_accel(),
        &spec.power,
    );
    let phase1_s = feasibility.as_ref().map_or(0.0, |f| f.solve_time_s);
    let entry = Entry {
        step_length: task.step_length,
        step_height: task.step_height,
        status: prim.status,
        cost: prim.cost,
        max_violation_fine_grid: prim.max_violation_fine_grid,
        dir: rel,
        iterations: prim.iterations,
        kkt: prim.kkt,
        noise_floor: prim.noise_floor,
        solve_time_s: attempts.iter().map(|a| a.solve_time_s).sum::<f64>() + phase1_s,
        attempts,
        cot,
        binding_group: prim.binding_group.clone(),
        feasibility,
        no_tangent: tangent.as_ref().err().cloned(),
    };
    // A tangent left by an earlier run of this task would be stale.
    let tangent_path = tdir.join(TANGENT_FILE);
    if tangent.is_err() && tangent_path.exists() {
        std::fs::remove_file(&tangent_path).map_err(|e| io(&tangent_path, &e))?;
    }
    let mut files: Vec<(&str, Result<String, String>)> = vec![
        (
            "primitive.json",
            serde_json::to_string_pretty(&prim).map_err(|e| e.to_string()),
        ),
        (
            "trajectory.csv",
            Ok(trajectory_csv(&ver.samples, &spec.power)),
        ),
        ("fig5.svg", fig5_svg(&ver.samples)),
        ("fig6.svg", fig6_svg(&ver.samples, &spec.power)),
    ];
    if let Ok(t) = &tangent {
        files.push((
            TANGENT_FILE,
            serde_json::to_string(t).map_err(|e| e.to_string()),
        ));
    }
    files.push((
        RESULT_FILE,
        serde_json::to_string_pretty(&entry).map_err(|e| e.to_string()),
    ));
    for (name, text) in files {
        let p = tdir.join(name);
        let text = text.map_err(|e| io(&p, &e))?;
        write_atomic(&p, text.as_bytes()).map_err(|e| io(&p, &e))?;
    }
    Ok(entry)
}
