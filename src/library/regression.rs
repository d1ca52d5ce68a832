//! Generalisation (the paper's [4]): a regression from the task (step
//! length, step height) to the primitive's free parameters — the spline
//! coefficients after the cyclic projector, so every prediction is cyclic
//! and lifts off and lands exactly where its task says.
//!
//! Method: Gaussian-process regression with a linear mean. The task
//! coordinates are normalised by the task space's extent; the mean is a
//! least-squares plane `[1, l, h] B` through the solved tasks; the residuals
//! get a GP with the squared-exponential kernel
//! `k(a, b) = exp(-|a - b|^2 / (2 ell^2))` plus a small nugget, one kernel
//! shared by every parameter (so one factorisation serves all of them).
//! The length scale `ell` is the one of a fixed grid that minimises the
//! closed-form leave-one-out error (`r_i = [K^-1 R]_i / [K^-1]_ii`).
//! A prediction at the training tasks reproduces them up to the nugget.
use super::{LibraryError, Task};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Candidate length scales (in normalised task units).
const LENGTH_SCALES: [f64; 9] = [0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];
/// Nugget added to the kernel's diagonal (relative to its unit variance).
const NUGGET: f64 = 1e-9;

/// A fitted regression (stored as `generalisation.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Regression {
    /// `"gp_squared_exponential_linear_mean"`.
    pub method: String,
    /// Training tasks.
    pub tasks: Vec<Task>,
    /// Centre of the task coordinates (length, height) [m].
    pub centre: [f64; 2],
    /// Scale of the task coordinates (length, height) [m] (1 for a constant one).
    pub scale: [f64; 2],
    /// Length scale in normalised units.
    pub length_scale: f64,
    /// Nugget.
    pub nugget: f64,
    /// Linear mean: rows for 1, l, h; one column per parameter.
    pub mean: Vec<Vec<f64>>,
    /// GP weights `K^-1 R`: one row per training task.
    pub weights: Vec<Vec<f64>>,
    /// Leave-one-out RMS parameter error of the chosen length scale; `None`
    /// for a single training task, which has nothing to leave out (a NaN here
    /// would be written as `null` and make the file unreadable).
    pub loo_rms: Option<f64>,
    /// Smallest and largest training step length and height [m].
    pub bounds: [[f64; 2]; 2],
}

impl Regression {
    /// Fits to `params[i]` (free parameter vectors) at `tasks[i]`.
    pub fn fit(tasks: &[Task], params: &[Vec<f64>]) -> Result<Regression, LibraryError> {
        let n = tasks.len();
        let bad = |reason: String| LibraryError::Unavailable {
            dir: "generalisation".into(),
            reason,
        };
        if n == 0 || params.len() != n {
            return Err(bad("needs at least one solved task".into()));
        }
        let d = params[0].len();
        if params.iter().any(|p| p.len() != d) {
            return Err(bad("parameter vectors of different lengths".into()));
        }
        let coord = |f: fn(&Task) -> f64| {
            let lo = tasks.iter().map(f).fold(f64::INFINITY, f64::min);
            let hi = tasks.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let (l0, l1) = coord(|t| t.step_length);
        let (h0, h1) = coord(|t| t.step_height);
        let sc = |lo: f64, hi: f64| if hi - lo > 1e-9 { hi - lo } else { 1.0 };
        let centre = [0.5 * (l0 + l1), 0.5 * (h0 + h1)];
        let scale = [sc(l0, l1), sc(h0, h1)];
        let x: Vec<[f64; 2]> = tasks.iter().map(|t| norm(t, centre, scale)).collect();
        // Linear mean over the columns that vary.
        let cols: Vec<usize> = std::iter::once(0)
            .chain(
                (0..2)
                    .filter(|&c| n > 2 && [l1 - l0, h1 - h0][c] > 1e-9)
                    .map(|c| c + 1),
            )
            .collect();
        let phi = DMatrix::from_fn(n, cols.len(), |i, j| feature(&x[i], cols[j]));
        let z = DMatrix::from_fn(n, d, |i, j| params[i][j]);
        let beta_sub = phi
            .clone()
            .svd(true, true)
            .solve(&z, 1e-12)
            .map_err(|e| bad(format!("mean fit: {e}")))?;
        let mut mean = vec![vec![0.0; d]; 3];
        for (j, &c) in cols.iter().enumerate() {
            for k in 0..d {
                mean[c][k] = beta_sub[(j, k)];
            }
        }
        let r = &z - &phi * &beta_sub;
        let mut best: Option<(f64, f64, DMatrix<f64>)> = None;
        for &ell in &LENGTH_SCALES {
            let k = kernel_matrix(&x, ell);
            let Some(ch) = k.cholesky() else { continue };
            let kinv = ch.inverse();
            let w = &kinv * &r;
            let mut loo = 0.0;
            for i in 0..n {
                for c in 0..d {
                    loo += (w[(i, c)] / kinv[(i, i)]).powi(2);
                }
            }
            let loo = (loo / (n * d) as f64).sqrt();
            if best.as_ref().map_or(true, |b| loo < b.0) {
                best = Some((loo, ell, w));
            }
        }
        let (loo_rms, length_scale, w) =
            best.ok_or_else(|| bad("the kernel matrix is singular (duplicate tasks?)".into()))?;
        Ok(Regression {
            method: "gp_squared_exponential_linear_mean".into(),
            tasks: tasks.to_vec(),
            centre,
            scale,
            length_scale,
            nugget: NUGGET,
            mean,
            weights: (0..n).map(|i| w.row(i).iter().copied().collect()).collect(),
            loo_rms: (n > 1).then_some(loo_rms),
            bounds: [[l0, l1], [h0, h1]],
        })
    }

    /// Number of parameters predicted.
    pub fn n_params(&self) -> usize {
        self.mean[0].len()
    }

    /// Whether `task` lies inside the box of the training tasks (up to 1e-9 m).
    pub fn inside(&self, task: &Task) -> bool {
        let [[l0, l1], [h0, h1]] = self.bounds;
        let e = 1e-9;
        task.step_length >= l0 - e
            && task.step_length <= l1 + e
            && task.step_height >= h0 - e
            && task.step_height <= h1 + e
    }

    /// Predicted free parameters at `task`.
    pub fn predict(&self, task: &Task) -> Vec<f64> {
        let x = norm(task, self.centre, self.scale);
        let d = self.n_params();
        let mut p = vec![0.0; d];
        for (c, row) in self.mean.iter().enumerate() {
            let f = feature(&x, c);
            for (pk, m) in p.iter_mut().zip(row) {
                *pk += f * m;
            }
        }
        for (t, w) in self.tasks.iter().zip(&self.weights) {
            let k = se(&x, &norm(t, self.centre, self.scale), self.length_scale);
            for (pk, wk) in p.iter_mut().zip(w) {
                *pk += k * wk;
            }
        }
        p
    }
}

fn norm(t: &Task, c: [f64; 2], s: [f64; 2]) -> [f64; 2] {
    [(t.step_length - c[0]) / s[0], (t.step_height - c[1]) / s[1]]
}

fn feature(x: &[f64; 2], c: usize) -> f64 {
    match c {
        0 => 1.0,
        _ => x[c - 1],
    }
}

fn se(a: &[f64; 2], b: &[f64; 2], ell: f64) -> f64 {
    let d2 = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    (-d2 / (2.0 * ell * ell)).exp()
}

fn kernel_matrix(x: &[[f64; 2]], ell: f64) -> DMatrix<f64> {
    let n = x.len();
    DMatrix::from_fn(n, n, |i, j| {
        se(&x[i], &x[j], ell) + if i == j { NUGGET } else { 0.0 }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A library with one solved task must still write a generalisation that
    /// reads back (it predicts that task's parameters everywhere).
    #[test]
    fn a_single_task_fit_round_trips_through_json() {
        let tasks = [Task::new(0.14, 0.0)];
        let params = vec![vec![0.5, -1.25, 3.0]];
        let fit = Regression::fit(&tasks, &params).expect("one task fits");
        assert_eq!(fit.loo_rms, None);
        let text = serde_json::to_string(&fit).unwrap();
        let back: Regression = serde_json::from_str(&text).expect("reads back");
        assert_eq!(back, fit);
        let p = back.predict(&Task::new(0.14, 0.0));
        for (a, b) in p.iter().zip(&params[0]) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
    }

    #[test]
    fn several_tasks_report_a_leave_one_out_error() {
        let tasks = [
            Task::new(0.10, 0.0),
            Task::new(0.14, 0.0),
            Task::new(0.18, 0.0),
        ];
        let params = vec![vec![1.0], vec![1.4], vec![1.8]];
        let fit = Regression::fit(&tasks, &params).unwrap();
        assert!(fit.loo_rms.is_some_and(f64::is_finite));
    }
}
