//! `index.json` and the per-task `result.json`.
//!
//! Layout of a library directory:
//! ```text
//! DIR/index.json             the table of every task (derived; rewritten atomically)
//! DIR/sea.toml               the SEA data the library was solved with
//! DIR/generalisation.json    the fitted regression task -> parameters
//! DIR/tasks/L+0.1400_H+0.0000/{primitive.json, trajectory.csv, fig5.svg, fig6.svg, result.json}
//! DIR/cost.svg, DIR/cot.svg  cost and cost of transport over the task space
//! ```
//! A task is finished when its `result.json` exists; it is written last and
//! atomically, so a killed run loses at most the tasks in flight, and the
//! task directories (not `index.json`) are the authority on resume.
use super::cot::CostOfTransport;
use super::feasibility::Feasibility;
use super::{LibraryError, Task};
use crate::gait::{Actuation, GaitSettings, PowerModel, PrimitiveStatus};
use crate::util::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format version of `index.json` and `result.json`.
pub const FORMAT: u32 = 1;
/// Sub-directory of the task directories.
pub const TASKS_DIR: &str = "tasks";
/// File name of the index.
pub const INDEX_FILE: &str = "index.json";
/// File that marks a finished task.
pub const RESULT_FILE: &str = "result.json";
/// SEA data copy.
pub const SEA_FILE: &str = "sea.toml";

/// One solve attempt of a task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// Warm start: the finished task it started from (`None`: the default
    /// guess; the task itself: continued from its previous attempt's iterate).
    pub warm_start_from: Option<Task>,
    /// The second task of a secant warm start (`None`: the nearest task's
    /// primitive shifted to this task; see `library::warm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub secant_with: Option<Task>,
    /// The share `s` of the carried start kept when it had to be pulled
    /// toward the default guess to evaluate (`z_0 + s (z - z_0)`,
    /// `library::warm::pull_to_default`); absent: used as carried.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carried_share: Option<f64>,
    /// Solved with the exact curvature (`GaitSettings::with_exact_curvature`)
    /// instead of the library's Gauss-Newton: the retry of a task Gauss-Newton
    /// left short of the tolerance.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub exact_curvature: bool,
    /// How it ended.
    pub status: PrimitiveStatus,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time [s].
    pub solve_time_s: f64,
}

/// One task in `index.json` (and its `result.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Step length L [m].
    pub step_length: f64,
    /// Step height H [m].
    pub step_height: f64,
    /// How the task ended (of its best attempt).
    pub status: PrimitiveStatus,
    /// Cost on the 1 ms grid [Nm^2 s].
    pub cost: f64,
    /// Largest violation on the 1 ms grid, relative to each group's limit.
    pub max_violation_fine_grid: f64,
    /// Task directory, relative to the library directory.
    pub dir: String,
    /// SQP iterations of the attempt kept.
    pub iterations: usize,
    /// KKT error at the end (scaled).
    pub kkt: f64,
    /// The functions' measured noise and the KKT error beyond it, when the
    /// SQP stopped short of its tolerance on a clean 1 ms grid (the status
    /// `solved_to_noise_floor` when that error is within the tolerance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<crate::sqp::NoiseFloor>,
    /// Wall time of every attempt together [s].
    pub solve_time_s: f64,
    /// Every attempt, in order.
    pub attempts: Vec<Attempt>,
    /// Cost of transport (`None` for a step in place).
    pub cot: Option<CostOfTransport>,
    /// The constraint group violated most of an unsolved task (for
    /// `locally_infeasible`: the one phase 1 could not satisfy).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub binding_group: Option<String>,
    /// The phase-1 feasibility solve of a task no attempt solved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feasibility: Option<Feasibility>,
    /// Why the task has no `tangent.json` (absent: it has one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_tangent: Option<String>,
}

impl Entry {
    /// The task.
    pub fn task(&self) -> Task {
        Task::new(self.step_length, self.step_height)
    }
    /// Solved with every constraint verified.
    pub fn is_solved(&self) -> bool {
        self.status.is_solved()
    }
}

/// The SEA data a library was solved with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeaRecord {
    /// The file read when the library was started.
    pub file: String,
    /// SHA-256 of its bytes (the copy is `sea.toml`).
    pub sha256: String,
}

/// `index.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Index {
    /// Format version.
    pub format: u32,
    /// Actuator model of every primitive.
    pub actuation: Actuation,
    /// Gait settings shared by every task (`step_length` is each task's own).
    pub settings: GaitSettings,
    /// The SEA data.
    pub sea: SeaRecord,
    /// Motor and driver model of the electrical cost of transport.
    pub power_model: PowerModel,
    /// Every finished task, sorted by (height, length).
    pub tasks: Vec<Entry>,
    /// How many of them ended how (derived from `tasks` on every write).
    #[serde(default)]
    pub counts: Counts,
}

/// Task counts of `index.json`: `solved` reached the KKT tolerance,
/// `solved_acceptable` stopped at the SQP's acceptable level,
/// `solved_to_noise_floor` is stationary to its functions' measured noise
/// (all three hold every constraint on the 1 ms grid, and the library
/// serves them), the rest did not solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Solved to the KKT tolerance.
    pub solved: usize,
    /// Solved to the acceptable level only.
    pub solved_acceptable: usize,
    /// Stationary to the functions' noise, not to the tolerance.
    #[serde(default)]
    pub solved_to_noise_floor: usize,
    /// Not solved (`max_iterations`, `locally_infeasible`, ...).
    pub unsolved: usize,
}

impl Counts {
    /// The counts of `tasks`.
    pub fn of(tasks: &[Entry]) -> Counts {
        let mut c = Counts::default();
        for e in tasks {
            match e.status {
                PrimitiveStatus::Solved => c.solved += 1,
                PrimitiveStatus::SolvedAcceptable => c.solved_acceptable += 1,
                PrimitiveStatus::SolvedToNoiseFloor => c.solved_to_noise_floor += 1,
                _ => c.unsolved += 1,
            }
        }
        c
    }
}

impl Index {
    /// Sorts the tasks by (height, length).
    pub fn sort(&mut self) {
        self.tasks.sort_by_key(|e| {
            let k = e.task().key();
            (k.1, k.0)
        });
    }

    /// The entry of `task`, if finished.
    pub fn find(&self, task: &Task) -> Option<&Entry> {
        self.tasks.iter().find(|e| e.task().same(task))
    }

    /// Adds or replaces the entry of its task.
    pub fn upsert(&mut self, e: Entry) {
        let t = e.task();
        self.tasks.retain(|x| !x.task().same(&t));
        self.tasks.push(e);
        self.sort();
    }

    /// Whether another index describes the same kind of library (settings
    /// other than the step length, actuation, SEA data); the reason if not.
    pub fn incompatibility(&self, o: &Index) -> Option<String> {
        let norm = |s: &GaitSettings| GaitSettings {
            step_length: 0.0,
            ..s.clone()
        };
        if self.actuation != o.actuation {
            return Some(format!(
                "actuation {} vs {}",
                self.actuation.as_str(),
                o.actuation.as_str()
            ));
        }
        if norm(&self.settings) != norm(&o.settings) {
            return Some(format!(
                "the gait settings differ ({})",
                settings_diff(&self.settings, &o.settings)
            ));
        }
        if self.sea.sha256 != o.sea.sha256 {
            return Some(format!(
                "the SEA data differ ({} sha256 {} vs {} sha256 {})",
                self.sea.file,
                &self.sea.sha256[..12.min(self.sea.sha256.len())],
                o.sea.file,
                &o.sea.sha256[..12.min(o.sea.sha256.len())]
            ));
        }
        None
    }

    /// Writes `DIR/index.json` atomically, with `counts` of the tasks.
    pub fn write(&self, dir: &Path) -> Result<(), LibraryError> {
        let p = dir.join(INDEX_FILE);
        let mut v = serde_json::to_value(self).map_err(|e| LibraryError::io(&p, e))?;
        let counts = serde_json::to_value(Counts::of(&self.tasks));
        v["counts"] = counts.map_err(|e| LibraryError::io(&p, e))?;
        let text = serde_json::to_string_pretty(&v).map_err(|e| LibraryError::io(&p, e))?;
        write_atomic(&p, text.as_bytes()).map_err(|e| LibraryError::io(&p, e))
    }

    /// Reads `DIR/index.json`.
    pub fn read(dir: &Path) -> Result<Index, LibraryError> {
        let p = dir.join(INDEX_FILE);
        let text = std::fs::read_to_string(&p).map_err(|e| LibraryError::io(&p, e))?;
        let idx: Index = parse_json(&text, &p)?;
        if idx.format != FORMAT {
            return Err(LibraryError::File {
                file: p.display().to_string(),
                field: "format".into(),
                reason: format!("format {} is not the supported {FORMAT}", idx.format),
            });
        }
        Ok(idx)
    }
}

/// The names of the settings fields that differ.
fn settings_diff(a: &GaitSettings, b: &GaitSettings) -> String {
    let (va, vb) = (
        serde_json::to_value(a).unwrap_or_default(),
        serde_json::to_value(b).unwrap_or_default(),
    );
    let mut d = Vec::new();
    if let (Some(oa), Some(ob)) = (va.as_object(), vb.as_object()) {
        for (k, x) in oa {
            if k != "step_length" && ob.get(k) != Some(x) {
                d.push(format!(
                    "{k}: {x} vs {}",
                    ob.get(k).cloned().unwrap_or_default()
                ));
            }
        }
    }
    d.join(", ")
}

/// Parses JSON, naming the file, line and column on error.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, LibraryError> {
    serde_json::from_str(text).map_err(|e| LibraryError::File {
        file: path.display().to_string(),
        field: format!("line {} column {}", e.line(), e.column()),
        reason: e.to_string(),
    })
}

/// Reads every finished task under `DIR/tasks` (a corrupt `result.json` is
/// an error naming its task; nothing is deleted).
pub fn scan_tasks(dir: &Path) -> Result<Vec<Entry>, LibraryError> {
    let root = dir.join(TASKS_DIR);
    let rd = match std::fs::read_dir(&root) {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(LibraryError::io(&root, e)),
    };
    let mut out = Vec::new();
    for d in rd {
        let d = d.map_err(|e| LibraryError::io(&root, e))?;
        let name = d.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || !d.path().is_dir() {
            continue;
        }
        let p = d.path().join(RESULT_FILE);
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(LibraryError::io(&p, e)),
        };
        let e: Entry = parse_json(&text, &p).map_err(|e| LibraryError::Task {
            task: format!("{TASKS_DIR}/{name}"),
            reason: format!(
                "{e} (the file is corrupt: remove that task directory to re-solve it; nothing was changed)"
            ),
        })?;
        if e.task().dir_name() != name {
            return Err(LibraryError::Task {
                task: format!("{TASKS_DIR}/{name}"),
                reason: format!(
                    "{} describes {}, not this directory (nothing was changed)",
                    p.display(),
                    e.task().label()
                ),
            });
        }
        out.push(e);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(l: f64, status: PrimitiveStatus) -> Entry {
        Entry {
            step_length: l,
            step_height: 0.0,
            status,
            cost: 1.0,
            max_violation_fine_grid: 0.0,
            dir: String::new(),
            iterations: 1,
            kkt: 0.0,
            noise_floor: None,
            solve_time_s: 0.0,
            attempts: Vec::new(),
            cot: None,
            binding_group: None,
            feasibility: None,
            no_tangent: None,
        }
    }

    /// `solved_acceptable` is served but counted apart from `solved`.
    #[test]
    fn counts_keep_the_acceptable_level_apart() {
        use PrimitiveStatus as P;
        let tasks = [
            entry(0.0, P::Solved),
            entry(0.02, P::SolvedAcceptable),
            entry(0.04, P::MaxIterations),
            entry(0.06, P::Solved),
            entry(0.08, P::SolvedToNoiseFloor),
        ];
        let c = Counts::of(&tasks);
        assert_eq!(
            c,
            Counts {
                solved: 2,
                solved_acceptable: 1,
                solved_to_noise_floor: 1,
                unsolved: 1
            }
        );
        assert!(tasks[1].is_solved() && tasks[4].is_solved());
    }
}
