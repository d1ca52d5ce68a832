//! [`Library`]: a finished (or partial) library opened for queries — the
//! API a pattern generator builds on (docs/library.md).
use super::blend::{Blend, BlendSettings};
use super::index::{parse_json, Entry, Index, SEA_FILE};
use super::regression::Regression;
use super::trajectory::StepTrajectory;
use super::{LibraryError, Task};
use crate::gait::{GaitSettings, Primitive, StoredTangent, TANGENT_FILE};
use crate::model::{Model, SeaParams};
use std::path::{Path, PathBuf};

/// File of the fitted regression.
pub const GENERALISATION_FILE: &str = "generalisation.json";

/// A library directory opened for queries.
#[derive(Debug, Clone)]
pub struct Library {
    dir: PathBuf,
    index: Index,
    model: Model,
    regression: Option<Regression>,
}

impl Library {
    /// Opens `dir` (its `index.json`, `sea.toml` and `generalisation.json`;
    /// the regression is refitted from the solved tasks when that file is
    /// missing or stale).
    pub fn open(dir: impl AsRef<Path>) -> Result<Library, LibraryError> {
        let dir = dir.as_ref().to_path_buf();
        let index = Index::read(&dir)?;
        let model = load_sea(&dir)?;
        let mut lib = Library {
            dir,
            index,
            model,
            regression: None,
        };
        let p = lib.dir.join(GENERALISATION_FILE);
        let stored: Option<Regression> = match std::fs::read_to_string(&p) {
            Ok(t) => Some(parse_json(&t, &p)?),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(LibraryError::io(&p, e)),
        };
        let solved: Vec<Task> = lib.solved().map(|e| e.task()).collect();
        lib.regression = match stored {
            Some(r)
                if r.tasks.len() == solved.len()
                    && r.tasks.iter().zip(&solved).all(|(a, b)| a.same(b)) =>
            {
                Some(r)
            }
            _ if solved.is_empty() => None,
            _ => Some(lib.fit(&solved)?),
        };
        Ok(lib)
    }

    /// Fits the regression to the given (solved) tasks of this library.
    pub fn fit(&self, tasks: &[Task]) -> Result<Regression, LibraryError> {
        let mut params = Vec::with_capacity(tasks.len());
        for t in tasks {
            params.push(self.trajectory(*t)?.free_vector());
        }
        Regression::fit(tasks, &params)
    }

    /// The library directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
    /// The index (settings, SEA record, every task).
    pub fn index(&self) -> &Index {
        &self.index
    }
    /// Every finished task (solved or not), sorted by (height, length).
    pub fn entries(&self) -> &[Entry] {
        &self.index.tasks
    }
    /// The solved tasks.
    pub fn solved(&self) -> impl Iterator<Item = &Entry> {
        self.index.tasks.iter().filter(|e| e.is_solved())
    }
    /// The robot (SEA data of `sea.toml`).
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The gait settings of `task` (the library's with its step length and height).
    pub fn settings_for(&self, task: Task) -> GaitSettings {
        super::build::task_settings(&self.index.settings, &task)
    }
    /// The entry of `task`, if it is finished.
    pub fn entry(&self, task: Task) -> Option<&Entry> {
        self.index.find(&task)
    }
    /// The solved task nearest to `task` in the task space.
    pub fn nearest_solved(&self, task: Task) -> Option<&Entry> {
        self.solved().min_by(|a, b| {
            task.distance(&a.task())
                .total_cmp(&task.distance(&b.task()))
        })
    }

    /// The stored `primitive.json` of `task`.
    pub fn primitive(&self, task: Task) -> Result<Primitive, LibraryError> {
        let e = self.entry(task).ok_or(LibraryError::NotInLibrary {
            step_length: task.step_length,
            step_height: task.step_height,
            dir: self.dir.display().to_string(),
        })?;
        let p = self.dir.join(&e.dir).join("primitive.json");
        let text = std::fs::read_to_string(&p).map_err(|err| LibraryError::Task {
            task: task.label(),
            reason: format!("{}: {err}", p.display()),
        })?;
        Primitive::from_json_str(&text, &p.display().to_string()).map_err(|err| {
            LibraryError::Task {
                task: task.label(),
                reason: err.to_string(),
            }
        })
    }

    /// The stored tangent of `task` (`tangent.json` beside its primitive,
    /// the online warm start's predictor: `gait::StepSolver::solve_online`),
    /// or why there is none (not in the library, not written, unreadable).
    pub fn tangent(&self, task: Task) -> Result<StoredTangent, String> {
        let e = self
            .entry(task)
            .ok_or_else(|| format!("{} is not a task of {}", task.label(), self.dir.display()))?;
        if let Some(why) = &e.no_tangent {
            return Err(format!("{}: no tangent stored: {why}", task.label()));
        }
        StoredTangent::read(&self.dir.join(&e.dir).join(TANGENT_FILE))
    }

    /// The stored primitive of `task` as an evaluable trajectory.
    pub fn trajectory(&self, task: Task) -> Result<StepTrajectory, LibraryError> {
        let p = self.primitive(task)?;
        StepTrajectory::from_primitive(&self.model, &p, task)
    }

    /// The regression over the solved tasks.
    pub fn regression(&self) -> Result<&Regression, LibraryError> {
        self.regression
            .as_ref()
            .ok_or_else(|| LibraryError::Unavailable {
                dir: self.dir.display().to_string(),
                reason: "no solved task to generalise from".into(),
            })
    }

    /// The predicted primitive for any step inside the solved task space
    /// (the regression's prediction, not re-optimised; at a solved task it
    /// reproduces the stored one).
    pub fn predict(
        &self,
        step_length: f64,
        step_height: f64,
    ) -> Result<StepTrajectory, LibraryError> {
        let task = Task::new(step_length, step_height);
        let r = self.regression()?;
        if !r.inside(&task) {
            let [[l0, l1], [h0, h1]] = r.bounds;
            return Err(LibraryError::Unavailable {
                dir: self.dir.display().to_string(),
                reason: format!(
                    "{} is outside the solved task space (L in [{l0}, {l1}] m, H in [{h0}, {h1}] m): no extrapolation",
                    task.label()
                ),
            });
        }
        StepTrajectory::from_free(
            &self.model,
            &self.settings_for(task),
            task,
            &r.predict(&task),
        )
    }

    /// The stored primitive of a solved task, else the prediction.
    pub fn stored_or_predicted(&self, task: Task) -> Result<StepTrajectory, LibraryError> {
        match self.entry(task) {
            Some(e) if e.is_solved() => self.trajectory(task),
            _ => self.predict(task.step_length, task.step_height),
        }
    }

    /// The transition (14) from step `from` to step `to` within one step
    /// (each the stored primitive when solved, else the prediction).
    pub fn blend(
        &self,
        from: Task,
        to: Task,
        settings: BlendSettings,
    ) -> Result<Blend, LibraryError> {
        Blend::new(
            self.stored_or_predicted(from)?,
            self.stored_or_predicted(to)?,
            settings,
        )
    }
}

/// The model with the library's `sea.toml`.
pub(crate) fn load_sea(dir: &Path) -> Result<Model, LibraryError> {
    let p = dir.join(SEA_FILE);
    let text = std::fs::read_to_string(&p).map_err(|e| LibraryError::io(&p, e))?;
    let sea = SeaParams::from_toml_str(&text, &p.display().to_string())?;
    Ok(Model::with_sea(sea)?)
}
