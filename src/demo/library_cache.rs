//! The demo's primitive libraries (SEA-optimal and rigid-optimal over step
//! length), built once into a cache directory keyed by everything they
//! depend on (SEA data, gait settings, task list) and reused afterwards; an
//! interrupted build resumes (the library build is resumable).
use super::{DemoError, StageCounter};
use crate::gait::{Actuation, GaitSettings};
use crate::library::{build, BuildEvent, BuildSpec, Library, Task};
use crate::model::Model;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The demo's two libraries and how they were obtained.
pub struct DemoLibraries {
    /// SEA-optimal primitives.
    pub sea: Library,
    /// Rigid-optimal primitives (`None` when no rigid step lengths are asked).
    pub rigid: Option<Library>,
    /// Tasks solved in this run (0: everything came from the cache).
    pub solved_now: usize,
    /// Wall time of the build (or of opening the cache) \[s\].
    pub wall_s: f64,
}

fn step(e: impl std::fmt::Display) -> DemoError {
    DemoError::Step {
        step: "primitive library",
        reason: e.to_string(),
    }
}

/// The SEA data's text (the library stores a copy and checks it on resume).
fn sea_text(model: &Model) -> Result<String, DemoError> {
    let src = &model.sea().source;
    if src.bundled {
        return Ok(crate::model::BUNDLED_SEA_TOML.to_string());
    }
    std::fs::read_to_string(&src.file).map_err(|e| DemoError::Write {
        file: src.file.clone(),
        reason: format!("cannot read the SEA data again for the library: {e}"),
    })
}

/// Cache directory of one library: `cache/library-ACTUATION-KEY`, the key
/// a hash of the SEA data, the gait settings and the step lengths.
pub fn cache_dir(cache: &Path, sea: &str, s: &GaitSettings, lengths: &[f64]) -> PathBuf {
    let mut h = Sha256::new();
    h.update(sea.as_bytes());
    h.update(serde_json::to_string(s).unwrap_or_default().as_bytes());
    for l in lengths {
        h.update(format!("{l:.6};").as_bytes());
    }
    let key: String = h
        .finalize()
        .iter()
        .take(6)
        .map(|b| format!("{b:02x}"))
        .collect();
    cache.join(format!("library-{}-{key}", s.actuation.as_str()))
}

/// Builds (or resumes, or reuses) both libraries under `cache`, reporting
/// one unit per task to `counter` (tasks found in the cache count at once).
pub fn demo_libraries(
    model: &Model,
    cache: &Path,
    gait: &GaitSettings,
    lengths: [&[f64]; 2],
    counter: &StageCounter<'_>,
) -> Result<DemoLibraries, DemoError> {
    let t0 = std::time::Instant::now();
    let sea = sea_text(model)?;
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut solved_now = 0;
    let mut libs = Vec::with_capacity(2);
    for (a, ls) in [(Actuation::Sea, lengths[0]), (Actuation::Rigid, lengths[1])] {
        if ls.is_empty() && a == Actuation::Rigid {
            continue;
        }
        let settings = GaitSettings {
            actuation: a,
            ..gait.clone()
        };
        let dir = cache_dir(cache, &sea, &settings, ls);
        let tasks: Vec<Task> = ls.iter().map(|&l| Task::new(l, 0.0)).collect();
        let mut spec = BuildSpec::new(
            settings,
            tasks,
            sea.clone(),
            model.sea().source.file.clone(),
        );
        spec.jobs = jobs;
        let r = build(&dir, &spec, &|e| match e {
            BuildEvent::Started { resumed, .. } => (0..*resumed).for_each(|_| counter.inc()),
            BuildEvent::TaskDone { .. } => counter.inc(),
        })
        .map_err(step)?;
        solved_now += r.total - r.resumed;
        libs.push(Library::open(&dir).map_err(step)?);
    }
    let mut libs = libs.into_iter();
    let sea = libs.next().ok_or_else(|| step("no SEA library"))?;
    let rigid = libs.next();
    Ok(DemoLibraries {
        sea,
        rigid,
        solved_now,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
