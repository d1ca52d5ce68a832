//! Warm starts across step lengths, for the online path (issue 9: warm
//! <= 100 ms): one NLP and one SQP solver built per settings and re-targeted
//! to each step length ([`StepSolver`]: no construction in a warm solve),
//! and a first-order predictor of the solution ([`tangent`]).
//!
//! The predictor: at a solution `(z, lambda)` for step length `L0` with the
//! active rows `A` (nonzero multipliers), the KKT conditions
//! `grad_z Lag(z, lambda, L) = 0`, `g_A(z, L) = b_A` hold along the
//! solution path while `A` stays the active set, so differentiating in L
//! gives the linear system
//! `[H J_A^T; J_A 0] [dz; dlambda_A] = -[d grad_z Lag / dL; d g_A / dL]`
//! with H the exact Hessian of the Lagrangian. Then `z + dL dz`,
//! `lambda + dL dlambda` is the solution at `L0 + dL` up to O(dL^2)
//! (`tests/gait_warm.rs`). `d g / dL` is exact ([`GaitOcp::step_derivatives`]);
//! the mixed derivative is a central difference in L of the Lagrangian's
//! gradient (two Jacobian sweeps, error O(1e-10)).
//!
//! The tangent depends only on the source solution, so it is computed when
//! that primitive is solved and stored beside it ([`StoredTangent`]); the
//! online solve ([`StepSolver::solve_online`]) then pays the prediction
//! and the iterations only.
mod stored;

pub use stored::{ActiveRow, StoredTangent, TANGENT_FILE, TANGENT_FORMAT, TANGENT_VERSION};

use super::{sqp_settings, GaitError, GaitOcp, GaitSettings, Primitive};
use crate::model::Model;
use crate::sqp::{Kkt, Problem, Solver, SqpResult};
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

/// A row is taken as active when its multiplier exceeds this fraction of
/// the largest one.
const ACTIVE_REL: f64 = 1e-9;
/// Step in L of the mixed derivative's central difference [m].
const DL_FD: f64 = 1e-5;

/// The solution's derivative with respect to the step length at one solution.
#[derive(Debug, Clone)]
pub struct StepTangent {
    /// Step length of the solution it was taken at [m].
    pub step_length: f64,
    /// `dz / dL`.
    pub dz: Vec<f64>,
    /// `dlambda / dL` (zero on inactive rows).
    pub dlambda: Vec<f64>,
    /// Number of active rows.
    pub active: usize,
    /// The active rows (the tangent's constraints).
    pub active_rows: Vec<usize>,
    /// Wall time of the exact Hessian (most of the tangent's) [s].
    pub hessian_s: f64,
}

impl StepTangent {
    /// The predicted solution `(z, lambda)` at `step_length` from the
    /// solution `(z, lambda)` the tangent was taken at. A multiplier the
    /// prediction would carry across zero is 0 (its row leaves the active set).
    pub fn predict(&self, z: &[f64], lambda: &[f64], step_length: f64) -> (Vec<f64>, Vec<f64>) {
        let dl = step_length - self.step_length;
        let z1 = z.iter().zip(&self.dz).map(|(v, d)| v + dl * d).collect();
        let l1 = lambda
            .iter()
            .zip(&self.dlambda)
            .map(|(&v, &d)| predicted_multiplier(v, d, dl))
            .collect();
        (z1, l1)
    }
}

/// A multiplier `lambda` carried `dl` along its derivative `dlambda`; one
/// that would change sign (its row leaving the active set) is cut to 0.
fn predicted_multiplier(lambda: f64, dlambda: f64, dl: f64) -> f64 {
    let w = lambda + dl * dlambda;
    if w * lambda < 0.0 {
        0.0
    } else {
        w
    }
}

/// The tangent of the solution path at the solution `(z, lambda)` of
/// `ocp` (module doc). The OCP is left at its step length. An error when
/// the KKT matrix on the active set is singular.
pub fn tangent(ocp: &mut GaitOcp, z: &[f64], lambda: &[f64]) -> Result<StepTangent, GaitError> {
    let (n, m) = (ocp.n(), ocp.m());
    let l0 = ocp.settings().step_length;
    let lmax = lambda.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let active: Vec<usize> = (0..m)
        .filter(|&i| lambda[i].abs() > ACTIVE_REL * lmax)
        .collect();
    let na = active.len();
    let t = Instant::now();
    let k = kkt_matrix(ocp, z, lambda, &active);
    let hessian_s = t.elapsed().as_secs_f64();
    let mut rhs = DVector::<f64>::zeros(n + na);
    let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
    ocp.retarget(l0 + DL_FD)?;
    ocp.lagrangian_gradient(z, lambda, &mut gp);
    ocp.retarget(l0 - DL_FD)?;
    ocp.lagrangian_gradient(z, lambda, &mut gm);
    ocp.retarget(l0)?;
    for j in 0..n {
        rhs[j] = -(gp[j] - gm[j]) / (2.0 * DL_FD);
    }
    let (mut dg, mut dr) = (vec![0.0; m], vec![0.0; ocp.n_residuals()]);
    ocp.step_derivatives(z, &mut dg, &mut dr);
    for (a, &i) in active.iter().enumerate() {
        rhs[n + a] = -dg[i];
    }
    let sol = solve_equilibrated(k, rhs).ok_or_else(|| GaitError::InvalidSetting {
        field: "warm start",
        value: na as f64,
        reason: "the KKT matrix on the active rows is singular: no tangent".into(),
    })?;
    let mut dlambda = vec![0.0; m];
    for (a, &i) in active.iter().enumerate() {
        dlambda[i] = sol[n + a];
    }
    Ok(StepTangent {
        step_length: l0,
        dz: sol.rows(0, n).iter().copied().collect(),
        dlambda,
        active: na,
        active_rows: active,
        hessian_s,
    })
}

/// Solves `k x = rhs` after a symmetric diagonal equilibration (the
/// Hessian's diagonal spans ~1e13: the spline's fourth derivative enters
/// tau_m), by LU with partial pivoting; None when singular or not finite.
fn solve_equilibrated(mut k: DMatrix<f64>, mut rhs: DVector<f64>) -> Option<DVector<f64>> {
    let dim = k.nrows();
    let d: Vec<f64> = (0..dim)
        .map(|i| {
            let c = k.column(i).amax();
            if c > 0.0 {
                1.0 / c.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    for j in 0..dim {
        for i in 0..dim {
            k[(i, j)] *= d[i] * d[j];
        }
        rhs[j] *= d[j];
    }
    let mut x = k.lu().solve(&rhs)?;
    for (v, s) in x.iter_mut().zip(&d) {
        *v *= s;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The dense KKT matrix `[H J_A^T; J_A 0]` at `(z, lambda)`.
fn kkt_matrix(ocp: &mut GaitOcp, z: &[f64], lambda: &[f64], active: &[usize]) -> DMatrix<f64> {
    let (n, m) = (ocp.n(), ocp.m());
    let mut k = DMatrix::<f64>::zeros(n + active.len(), n + active.len());
    let hp = ocp.hessian_pattern();
    let mut hv = vec![0.0; hp.nnz()];
    ocp.exact_hessian(z, lambda, &mut hv);
    for (i, j, q) in hp.entries() {
        k[(i, j)] = hv[q];
        k[(j, i)] = hv[q];
    }
    let jp = ocp.jacobian_pattern();
    let mut jv = vec![0.0; jp.nnz()];
    ocp.jacobian(z, &mut jv);
    let mut pos = vec![usize::MAX; m];
    for (a, &i) in active.iter().enumerate() {
        pos[i] = n + a;
    }
    for (i, j, q) in jp.entries() {
        if pos[i] != usize::MAX {
            k[(pos[i], j)] = jv[q];
            k[(j, pos[i])] = jv[q];
        }
    }
    k
}

/// One solve of a [`StepSolver`].
#[derive(Debug, Clone)]
pub struct WarmSolve {
    /// The SQP's result.
    pub result: SqpResult,
    /// Sweeps of the compiled curvature kernels in the solve (the
    /// load-independent part of its cost that the online settings cut).
    pub curvature_sweeps: usize,
    /// The KKT error at the start, before the first iteration.
    pub start: Kkt,
    /// Wall time of the SQP solve [s].
    pub solve_s: f64,
}

/// How an online warm solve started.
#[derive(Debug, Clone, PartialEq)]
pub enum StartKind {
    /// From the stored tangent's prediction (free vector and multipliers).
    Predicted,
    /// From the source primitive's free vector without multipliers, with
    /// the reason the stored tangent was not used.
    Plain(String),
}

/// One online warm solve ([`StepSolver::solve_online`]) and what it paid.
#[derive(Debug, Clone)]
pub struct OnlineSolve {
    /// The solve itself.
    pub solve: WarmSolve,
    /// How it started.
    pub start_kind: StartKind,
    /// Re-target of the NLP, then reload of the solver [s].
    pub retarget_s: [f64; 2],
    /// Checking the tangent and predicting (or taking the plain start) [s].
    pub predict_s: f64,
    /// Everything from the call: re-target, prediction, the start's
    /// evaluation and the solve [s].
    pub total_s: f64,
}

/// The gait NLP and its SQP solver, built once per settings and
/// re-targeted to each step length: patterns, maps and the QP's structure
/// are kept, so a solve after [`StepSolver::retarget`] pays no construction.
/// No grid refinement here ([`crate::gait::optimize`] adds points where the
/// 1 ms check fails); verify the result on the 1 ms grid.
pub struct StepSolver {
    solver: Solver<GaitOcp>,
    /// Wall times of the construction [s]: the NLP, then the SQP solver.
    pub construction_s: [f64; 2],
}

impl StepSolver {
    /// Builds the NLP and the solver for `settings` (the construction a
    /// warm solve no longer pays).
    pub fn new(model: &Model, settings: &GaitSettings, verbose: bool) -> Result<Self, GaitError> {
        let t = Instant::now();
        let ocp = GaitOcp::new(model, settings.clone(), None)?;
        let t_ocp = t.elapsed().as_secs_f64();
        let solver = Solver::new(ocp, sqp_settings(settings, verbose))?;
        Ok(StepSolver {
            solver,
            construction_s: [t_ocp, t.elapsed().as_secs_f64() - t_ocp],
        })
    }

    /// The NLP at its current step length.
    pub fn ocp(&self) -> &GaitOcp {
        self.solver.problem()
    }

    /// The same NLP for another step length; the solver re-scales at its
    /// default guess, as a fresh one would. Returns the wall times [s] of
    /// the NLP's re-target and of the solver's reload (scaling, first
    /// evaluation).
    pub fn retarget(&mut self, step_length: f64) -> Result<[f64; 2], GaitError> {
        let t = Instant::now();
        self.solver.problem_mut().retarget(step_length)?;
        let t_ocp = t.elapsed().as_secs_f64();
        // On rayon's pool, as the solve: the scaling's evaluation at the
        // default guess sweeps the grid in parallel there.
        let solver = &mut self.solver;
        rayon::scope(|_| solver.reload())?;
        Ok([t_ocp, t.elapsed().as_secs_f64() - t_ocp])
    }

    /// Evaluate the curvature at every `k`-th Hessian from the next solve
    /// on ([`GaitSettings::curvature_every`]); an error for 0.
    pub fn set_curvature_every(&mut self, k: usize) -> Result<(), GaitError> {
        self.solver.problem_mut().set_curvature_every(k)
    }

    /// The tangent at the solution `(z, lambda)` of the current step length.
    pub fn tangent(&mut self, z: &[f64], lambda: &[f64]) -> Result<StepTangent, GaitError> {
        let ocp = self.solver.problem_mut();
        let t = rayon::scope(|_| tangent(ocp, z, lambda));
        // The solver's first-order data are of the step lengths tangent visited.
        self.solver.reload()?;
        t
    }

    /// The online warm solve for `step_length` from the solved primitive
    /// `source`: from the prediction of its stored tangent when that is
    /// usable ([`StoredTangent::check`]; `tangent` is the tangent, or why
    /// there is none), from the source's free vector otherwise.
    pub fn solve_online(
        &mut self,
        source: &Primitive,
        tangent: Result<&StoredTangent, String>,
        step_length: f64,
    ) -> Result<OnlineSolve, GaitError> {
        let t = Instant::now();
        let retarget_s = self.retarget(step_length)?;
        let tp = Instant::now();
        let usable = tangent.and_then(|s| s.check(source, self.ocp()).map(|()| s));
        let (z, lambda, start_kind) = match usable {
            Ok(s) => {
                let (z, l) = s.predict(step_length);
                (z, Some(l), StartKind::Predicted)
            }
            Err(why) => {
                let z = source.free_vector(self.ocp().curves())?;
                (z, None, StartKind::Plain(why))
            }
        };
        let predict_s = tp.elapsed().as_secs_f64();
        let solve = self.solve(Some((&z, lambda.as_deref())))?;
        Ok(OnlineSolve {
            solve,
            start_kind,
            retarget_s,
            predict_s,
            total_s: t.elapsed().as_secs_f64(),
        })
    }

    /// Solves from `(z, lambda)` (multipliers optional: they also seed the
    /// QP's working set) or from the default guess.
    pub fn solve(
        &mut self,
        start: Option<(&[f64], Option<&[f64]>)>,
    ) -> Result<WarmSolve, GaitError> {
        match start {
            Some((z, lambda)) => self.solver.warm_start(z, lambda, None)?,
            None => {
                let mut z0 = vec![0.0; self.ocp().n()];
                self.ocp().initial_point(&mut z0);
                self.solver.warm_start(&z0, None, None)?;
            }
        }
        self.solver.problem_mut().reset_curvature();
        let start = self.solver.start_kkt();
        let t0 = Instant::now();
        let solver = &mut self.solver;
        // On rayon's pool, as `optimize` runs it (parallel grid sweeps).
        let result = rayon::scope(|_| solver.solve().clone());
        Ok(WarmSolve {
            result,
            curvature_sweeps: self.solver.problem_mut().curvature_sweeps(),
            start,
            solve_s: t0.elapsed().as_secs_f64(),
        })
    }
}
