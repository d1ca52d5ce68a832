//! Phase 1 of a task that no attempt solved: is the task feasible at all?
//!
//! The cost is dropped and replaced by a small proximal term
//! `zeta/2 |D (z - z_R)|^2` around the best attempt's end `z_R`
//! (`D = 1 / max(1, |z_R|)`, Ipopt's restoration phase does the same), under
//! the OCP's own constraints. The SQP's elastic mode then minimises the l1
//! constraint violation whenever the linearisation is inconsistent, and its
//! local-infeasibility test (the feasibility QP predicts no reduction of the
//! violation) is the verdict. Three ends:
//!
//! - a point holding every constraint: the task is feasible, and that point
//!   starts one more attempt of the real problem;
//! - `locally_infeasible`: no feasible point near; the group violated most
//!   at the end, on the 1 ms grid, is the binding group;
//! - neither (the budget ran out): no verdict, the task's status stands.
use super::LibraryError;
use crate::gait::{sqp_settings, verify, Curves, GaitError, GaitOcp, GaitSettings, Group};
use crate::model::Model;
use crate::sqp::{CscPattern, HessianMode, Problem, Solver, SqpStatus};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Weight of the proximal term: small against the violations it competes
/// with (the unit-scaled rows), large enough to make the Hessian definite.
const ZETA: f64 = 1e-4;

/// The phase-1 problem around `z_r` (module doc).
struct Phase1<P> {
    inner: P,
    z_r: Vec<f64>,
    /// `sqrt(zeta) D`, the residual weights.
    w: Vec<f64>,
}

impl<P: Problem> Phase1<P> {
    fn new(inner: P, z_r: Vec<f64>) -> Self {
        let w = z_r.iter().map(|z| ZETA.sqrt() / z.abs().max(1.0)).collect();
        Phase1 { inner, z_r, w }
    }
}

impl<P: Problem> Problem for Phase1<P> {
    fn n(&self) -> usize {
        self.inner.n()
    }
    fn m(&self) -> usize {
        self.inner.m()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.inner.bounds(xl, xu, gl, gu)
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.z_r);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        let r = x.iter().zip(&self.z_r).zip(&self.w);
        0.5 * r.map(|((x, z), w)| (w * (x - z)).powi(2)).sum::<f64>()
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        for (k, g) in grad.iter_mut().enumerate() {
            *g = self.w[k] * self.w[k] * (x[k] - self.z_r[k]);
        }
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        self.inner.constraints(x, g)
    }
    fn jacobian_pattern(&self) -> CscPattern {
        self.inner.jacobian_pattern()
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        self.inner.jacobian(x, jac)
    }
    fn n_residuals(&self) -> usize {
        self.z_r.len()
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        let n = self.z_r.len();
        CscPattern::new(n, n, (0..=n).collect(), (0..n).collect())
            .expect("a diagonal is a valid pattern")
    }
    fn residual_jacobian(&mut self, _x: &[f64], jr: &mut [f64]) {
        jr.copy_from_slice(&self.w);
    }
    fn name(&self) -> &str {
        "phase1"
    }
}

/// What phase 1 found (`result.json`'s `feasibility`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feasibility {
    /// How the phase-1 SQP ended (`locally_infeasible`: the verdict).
    pub sqp_status: SqpStatus,
    /// Its end holds every constraint on the 1 ms grid (to `tol` of each
    /// group's limit, the primitives' own test) and the SQP did not find
    /// the task infeasible.
    pub feasible: bool,
    /// Largest constraint violation at its end on the optimiser's grid, in
    /// the SQP's scaled rows (Ipopt's gradient-based scaling: comparable
    /// across groups).
    pub max_violation_grid: f64,
    /// Largest violation at its end on the 1 ms grid, relative to each
    /// group's limit (at an infeasible end this can be huge: a centre of
    /// pressure over a vanishing normal force).
    pub max_violation_fine_grid: f64,
    /// Unless feasible: the group of the row violated most (scaled) at the
    /// end, the constraint phase 1 could not satisfy.
    pub binding_group: Option<String>,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time [s].
    pub solve_time_s: f64,
    /// Its end point (the free vector).
    #[serde(skip)]
    pub z: Vec<f64>,
}

/// Largest violation of `g` against `[gl, gu]` and its row, each row's
/// violation scaled as Ipopt scales the row (`min(1, 100 / |grad g_i|_inf)`,
/// here at the end point `x`): comparable across groups of other units.
fn worst_row<P: Problem>(p: &mut P, x: &[f64], g: &[f64]) -> (f64, Option<usize>) {
    let (m, n) = (p.m(), p.n());
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    p.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let pat = p.jacobian_pattern();
    let mut jac = vec![0.0; pat.nnz()];
    p.jacobian(x, &mut jac);
    let mut row_norm = vec![0.0f64; m];
    for j in 0..n {
        for k in pat.col(j) {
            let i = pat.rowval()[k];
            row_norm[i] = row_norm[i].max(jac[k].abs());
        }
    }
    let mut worst = (0.0, None);
    for (i, v) in g.iter().enumerate() {
        let e = (gl[i] - v).max(v - gu[i]) * (100.0 / row_norm[i]).min(1.0);
        if e > worst.0 {
            worst = (e, Some(i));
        }
    }
    worst
}

/// Phase 1 of the task with settings `s` around `start` (None: the
/// default guess), with the task's iteration budget.
pub fn phase1(
    model: &Model,
    s: &GaitSettings,
    start: Option<Vec<f64>>,
) -> Result<Feasibility, LibraryError> {
    let t0 = Instant::now();
    // Set up at the start itself: a start can be evaluable where the
    // default guess is not (the legs' reach).
    let ocp = GaitOcp::new(model, s.clone(), start)?;
    let groups: Vec<Group> = ocp.row_groups();
    let mut z_r = vec![0.0; ocp.n()];
    ocp.initial_point(&mut z_r);
    let sqp = sqp_settings(s, false).hessian(HessianMode::GaussNewton);
    let mut solver = Solver::new(Phase1::new(ocp, z_r), sqp).map_err(GaitError::from)?;
    let r = rayon::scope(|_| solver.solve().clone());
    let (max_violation_grid, row) = worst_row(solver.problem_mut(), &r.x, &r.g);
    let curves = Curves::new(s)?;
    let v = verify(model, s, &curves, &curves.expand(&r.x));
    let feasible = !r.status.is_infeasible() && v.worst_group().is_none();
    Ok(Feasibility {
        sqp_status: r.status,
        feasible,
        max_violation_grid,
        max_violation_fine_grid: v.max_relative(),
        binding_group: row
            .filter(|_| !feasible)
            .map(|i| groups[i].name().to_string()),
        iterations: r.iterations,
        solve_time_s: t0.elapsed().as_secs_f64(),
        z: r.x,
    })
}
