//! Hold-out evaluation of the generalisation (`seawalk library eval`):
//! refit without every K-th solved task and judge the prediction at each
//! held-out task against its optimum.
use super::warm::carry;
use super::{Library, LibraryError, Regression, StepTrajectory, Task};
use crate::gait::{optimize, verify, PrimitiveStatus};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One held-out task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalRow {
    /// Step length [m].
    pub step_length: f64,
    /// Step height [m].
    pub step_height: f64,
    /// `|z_pred - z_opt| / |z_opt|` of the free parameters.
    pub param_error: f64,
    /// `(cost_pred - cost_opt) / cost_opt` on the 1 ms grid.
    pub cost_increase: f64,
    /// Worst relative constraint violation of the prediction on the 1 ms grid.
    pub max_violation: f64,
    /// SQP iterations to re-optimise from the prediction.
    pub sqp_iterations: usize,
    /// How that re-optimisation ended.
    pub reoptimized_status: PrimitiveStatus,
    /// SQP iterations from the nearest training task instead (the baseline
    /// warm start the regression is compared with: the one the build uses,
    /// the secant of the nearest two tasks in line, else the nearest one
    /// shifted to this task; see `library::warm`).
    pub sqp_iterations_from_neighbour: usize,
    /// How that baseline re-optimisation ended.
    pub neighbour_status: PrimitiveStatus,
    /// The nearest training task.
    pub neighbour: Task,
    /// The second task of a secant baseline (None: the shift of `neighbour`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbour_secant_with: Option<Task>,
}

/// The hold-out table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Every K-th solved task was held out.
    pub holdout: usize,
    /// Regression method.
    pub method: String,
    /// Length scale chosen on the training tasks.
    pub length_scale: f64,
    /// Training tasks.
    pub n_train: usize,
    /// One row per held-out task.
    pub rows: Vec<EvalRow>,
    /// Largest `param_error`.
    pub max_param_error: f64,
    /// Largest `cost_increase`.
    pub max_cost_increase: f64,
    /// Mean SQP iterations from the prediction.
    pub mean_iterations_predicted: f64,
    /// Mean SQP iterations from the nearest training task.
    pub mean_iterations_neighbour: f64,
}

/// Holds out every `k`-th solved task (the k-th, 2k-th, ...; never the
/// first or last, so every prediction interpolates), refits, and evaluates.
pub fn holdout_eval(
    lib: &Library,
    k: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<EvalReport, LibraryError> {
    let solved: Vec<Task> = lib.solved().map(|e| e.task()).collect();
    let n = solved.len();
    if k < 2 {
        return Err(LibraryError::BadOption {
            option: "--holdout",
            text: k.to_string(),
            reason: "K must be at least 2 (every K-th task is held out)".into(),
        });
    }
    let held: Vec<usize> = (1..n.saturating_sub(1))
        .filter(|i| (i + 1) % k == 0)
        .collect();
    if held.is_empty() {
        return Err(LibraryError::Unavailable {
            dir: lib.dir().display().to_string(),
            reason: format!("{n} solved tasks: too few to hold out every {k}-th one"),
        });
    }
    let train: Vec<Task> = (0..n)
        .filter(|i| !held.contains(i))
        .map(|i| solved[i])
        .collect();
    let reg: Regression = lib.fit(&train)?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Result<Vec<EvalRow>, LibraryError> = held
        .par_iter()
        .map(|&i| {
            let task = solved[i];
            let row = eval_one(lib, &reg, &train, task);
            progress(
                done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1,
                held.len(),
            );
            row
        })
        .collect();
    let rows = rows?;
    let mean = |f: fn(&EvalRow) -> usize| {
        rows.iter().map(|r| f(r) as f64).sum::<f64>() / rows.len() as f64
    };
    Ok(EvalReport {
        holdout: k,
        method: reg.method.clone(),
        length_scale: reg.length_scale,
        n_train: train.len(),
        max_param_error: rows.iter().map(|r| r.param_error).fold(0.0, f64::max),
        max_cost_increase: rows
            .iter()
            .map(|r| r.cost_increase)
            .fold(f64::NEG_INFINITY, f64::max),
        mean_iterations_predicted: mean(|r| r.sqp_iterations),
        mean_iterations_neighbour: mean(|r| r.sqp_iterations_from_neighbour),
        rows,
    })
}

fn eval_one(
    lib: &Library,
    reg: &Regression,
    train: &[Task],
    task: Task,
) -> Result<EvalRow, LibraryError> {
    let model = lib.model();
    let s = lib.settings_for(task);
    let opt = lib.trajectory(task)?;
    let z_opt = opt.free_vector();
    let z_pred = reg.predict(&task);
    let pred = StepTrajectory::from_free(model, &s, task, &z_pred)?;
    let v = verify(model, &s, pred.curves(), pred.coefficients());
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = z_pred.iter().zip(&z_opt).map(|(a, b)| a - b).collect();
    let cost_opt = lib.entry(task).map(|e| e.cost).unwrap_or(f64::NAN);
    let (p, _) = optimize(model, &s, Some(z_pred.clone()), false)?;
    // The baseline: the warm start the build would use from the training
    // tasks (secant of the nearest two in line, else the shifted nearest).
    let mut by_distance = train.to_vec();
    by_distance.sort_by(|a, b| task.distance(a).total_cmp(&task.distance(b)));
    let mut load = |t: &Task| lib.trajectory(*t).ok().map(|x| x.free_vector());
    let (c, zn) =
        carry(&lib.index().settings, &by_distance, &mut load, &task)?.ok_or_else(|| {
            LibraryError::Task {
                task: task.label(),
                reason: "no readable training task to warm-start from".into(),
            }
        })?;
    let (pn, _) = optimize(model, &s, Some(zn), false)?;
    Ok(EvalRow {
        step_length: task.step_length,
        step_height: task.step_height,
        param_error: norm(&diff) / norm(&z_opt).max(1e-300),
        cost_increase: (v.cost - cost_opt) / cost_opt,
        max_violation: v.max_relative(),
        sqp_iterations: p.iterations,
        reoptimized_status: p.status,
        sqp_iterations_from_neighbour: pn.iterations,
        neighbour_status: pn.status,
        neighbour: c.from,
        neighbour_secant_with: c.with,
    })
}
