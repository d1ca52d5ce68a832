//! A solved step primitive: what `primitive.json` holds, and how it is
//! solved ([`optimize`]) and reloaded ([`Primitive::from_json_str`]).
use super::curves::{Coefficients, Curves};
use super::verify::{verify, GroupViolation, Verification};
use super::{GaitError, GaitOcp, GaitSettings, HessianModel, StoredTangent};
use crate::model::Model;
use crate::sqp::{HessianMode, NoiseFloor, NoiseSettings, Solver, SqpSettings, SqpStatus};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How the optimisation of a primitive ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrimitiveStatus {
    /// The SQP converged and every constraint holds on the 1 ms grid (to
    /// the SQP's tolerance relative to the limit, `Verification::tol`).
    Solved,
    /// Every constraint holds on the 1 ms grid, but the SQP stopped at its
    /// acceptable level (KKT error <= 10 tol for 15 iterations) instead of
    /// reaching `tol`. Feasible and near-optimal: the library, the demo
    /// and the experiments use it like `Solved` ([`Self::is_solved`]), and
    /// count it apart ([`Self::is_converged`]).
    SolvedAcceptable,
    /// Every constraint holds on the 1 ms grid and the SQP did not reach
    /// `tol`, but the point is stationary to the accuracy of the functions:
    /// the scaled KKT error with each dual residual component reduced by
    /// `kappa` times its measured noise is <= `tol` (`noise_floor` in
    /// `primitive.json`, `sqp::Solver::noise_floor`). Served like `Solved`,
    /// counted apart.
    SolvedToNoiseFloor,
    /// The SQP converged on its grid, but a constraint is still violated
    /// between grid points after the refinement (see `violations_fine_grid`).
    GridViolation,
    /// No feasible point near the iterate: `binding_group` names the
    /// constraint group violated most.
    LocallyInfeasible,
    /// Iteration limit reached.
    MaxIterations,
    /// The solver failed otherwise (QP, line search, numerics).
    Failed,
}

impl PrimitiveStatus {
    /// Usable: every constraint verified on the 1 ms grid and the SQP
    /// converged to `tol` or stopped at its acceptable level.
    pub fn is_solved(&self) -> bool {
        matches!(
            self,
            PrimitiveStatus::Solved
                | PrimitiveStatus::SolvedAcceptable
                | PrimitiveStatus::SolvedToNoiseFloor
        )
    }
    /// Solved to the KKT tolerance itself (not only the acceptable level).
    pub fn is_converged(&self) -> bool {
        *self == PrimitiveStatus::Solved
    }
    /// snake_case name, as in `primitive.json`.
    pub fn as_str(&self) -> &'static str {
        match self {
            PrimitiveStatus::Solved => "solved",
            PrimitiveStatus::SolvedAcceptable => "solved_acceptable",
            PrimitiveStatus::SolvedToNoiseFloor => "solved_to_noise_floor",
            PrimitiveStatus::GridViolation => "grid_violation",
            PrimitiveStatus::LocallyInfeasible => "locally_infeasible",
            PrimitiveStatus::MaxIterations => "max_iterations",
            PrimitiveStatus::Failed => "failed",
        }
    }
}

/// The primitive's status from the SQP's and the 1 ms check's verdicts and
/// whether the end point is stationary to its functions' noise.
fn primitive_status(sqp: SqpStatus, fine_grid_holds: bool, to_noise: bool) -> PrimitiveStatus {
    match sqp {
        SqpStatus::Solved if fine_grid_holds => PrimitiveStatus::Solved,
        _ if fine_grid_holds && to_noise => PrimitiveStatus::SolvedToNoiseFloor,
        SqpStatus::SolvedAcceptable if fine_grid_holds => PrimitiveStatus::SolvedAcceptable,
        s if s.is_solved() => PrimitiveStatus::GridViolation,
        SqpStatus::LocallyInfeasible => PrimitiveStatus::LocallyInfeasible,
        SqpStatus::MaxIterations => PrimitiveStatus::MaxIterations,
        _ => PrimitiveStatus::Failed,
    }
}

/// Step timing in `primitive.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Single-support duration [s].
    pub t_ssp: f64,
    /// Double-support duration [s].
    pub t_dsp: f64,
}

/// The spline coefficients, enough to reload the primitive exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Splines {
    /// Degree of every curve.
    pub degree: usize,
    /// Trunk x, z, phi coefficients (clamped uniform on [0, t_ssp + t_dsp]).
    pub trunk: [Vec<f64>; 3],
    /// Right-sole x, z, phi coefficients (clamped uniform on [0, t_ssp]).
    pub swing: [Vec<f64>; 3],
}

/// One optimised step primitive (the content of `primitive.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    /// How it ended.
    pub status: PrimitiveStatus,
    /// The SQP's own status.
    pub sqp_status: crate::sqp::SqpStatus,
    /// Cost on the 1 ms grid [Nm^2 s]: (5) for `sea`, `∫ tau^T tau` for `rigid`.
    pub cost: f64,
    /// Cost on the optimiser's grid [Nm^2 s].
    pub cost_grid: f64,
    /// Step length L [m].
    pub step_length: f64,
    /// Step height h [m] (0 on flat ground; absent in older files).
    #[serde(default)]
    pub step_height: f64,
    /// `sea` or `rigid`.
    pub actuation: super::Actuation,
    /// Largest violation on the 1 ms grid, relative to each group's limit.
    pub max_violation_fine_grid: f64,
    /// Worst violation per group on the 1 ms grid, in the group's unit.
    pub violations_fine_grid: Vec<GroupViolation>,
    /// Rigid variant only: SEA motor torque and speed the trajectory needs
    /// beyond their limits (`worst` > 0 means broken).
    pub sea_limits_broken: Vec<GroupViolation>,
    /// Group violated most when the status is not `solved`.
    pub binding_group: Option<String>,
    /// Largest stance-sole pose error on the 1 ms grid [m].
    pub stance_error: f64,
    /// Cyclicity error of y, yd, ydd (end vs mirrored, shifted start).
    pub cyclic_error: f64,
    /// SQP iterations (all refinement rounds).
    pub iterations: usize,
    /// Times [s] between grid points added as constraint points because the
    /// 1 ms check failed there (empty: the grid sufficed; absent in older files).
    #[serde(default)]
    pub refinement_points: Vec<f64>,
    /// Scaled KKT error at the end.
    pub kkt: f64,
    /// The functions' measured noise and the KKT error beyond it where the
    /// SQP stopped short of `tol` with the 1 ms grid clean: at the end, or
    /// at the stall a continuation started from (absent otherwise and in
    /// older files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<NoiseFloor>,
    /// Wall time of the SQP solve [s].
    pub solve_time_s: f64,
    /// Step timing.
    pub timing: Timing,
    /// The settings it was solved with.
    pub settings: GaitSettings,
    /// The spline coefficients.
    pub splines: Splines,
}

impl Primitive {
    /// Reads a `primitive.json` (e.g. for `--init`).
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, GaitError> {
        serde_json::from_str(text).map_err(|e| GaitError::File {
            file: file.to_string(),
            field: format!("line {} column {}", e.line(), e.column()),
            reason: e.to_string(),
        })
    }

    /// The full coefficients.
    pub fn coefficients(&self) -> Coefficients {
        Coefficients {
            trunk: self.splines.trunk.clone(),
            swing: self.splines.swing.clone(),
        }
    }

    /// Free vector of this primitive for OCP `settings` (an initial guess);
    /// an error when the spline sizes differ.
    pub fn free_vector(&self, curves: &Curves) -> Result<Vec<f64>, GaitError> {
        let (nt, ns) = (curves.trunk().n_coeffs(), curves.swing().n_coeffs());
        let ok = self.splines.trunk.iter().all(|v| v.len() == nt)
            && self.splines.swing.iter().all(|v| v.len() == ns)
            && self.splines.degree == curves.trunk().degree();
        if !ok {
            return Err(GaitError::InvalidSetting {
                field: "initial guess",
                value: self.splines.trunk[0].len() as f64,
                reason: format!(
                    "its splines (degree {}, {} trunk / {} swing coefficients) do not match the settings (degree {}, {nt} / {ns})",
                    self.splines.degree,
                    self.splines.trunk[0].len(),
                    self.splines.swing[0].len(),
                    curves.trunk().degree()
                ),
            });
        }
        Ok(curves.free_of(&self.coefficients()))
    }
}

/// SQP settings of the gait OCP: Gauss-Newton (the cost is a sum of
/// squares), KKT tolerance from the gait settings. Gauss-Newton converges
/// linearly here (about x0.7 per iteration near the optimum: the residual
/// and constraint curvature are missing), so the acceptable level (10 tol)
/// must persist for 15 iterations before it stops the solve: enough to
/// reach `tol` itself (`solved`) rather than stop at `solved_acceptable`.
pub fn sqp_settings(s: &GaitSettings, verbose: bool) -> SqpSettings {
    let hessian = match s.hessian {
        HessianModel::GaussNewton => HessianMode::GaussNewton,
        HessianModel::PartitionedSr1 | HessianModel::FiniteDifference | HessianModel::Exact => {
            HessianMode::Exact
        }
    };
    SqpSettings::default()
        .hessian(hessian)
        .max_iter(s.max_iter)
        .tol(s.tol)
        .acceptable_tol(s.tol.max(1e-12) * 10.0)
        .acceptable_iter(15)
        .verbose(verbose)
}

/// The SQP's wall-time split, per iteration (`--verbose`).
fn print_timings(t: &crate::sqp::Timings, iterations: usize) {
    let per = |s: f64| 1e3 * s / iterations.max(1) as f64;
    let other = t.total_s - t.eval_s - t.hessian_s - t.qp_s;
    println!(
        "sqp time per iteration: {:.2} ms = callbacks {:.2} + Hessian {:.2} + QP {:.2} ({:.1} solves) + other {:.2}",
        per(t.total_s),
        per(t.eval_s),
        per(t.hessian_s),
        per(t.qp_s),
        t.qp_solves as f64 / iterations.max(1) as f64,
        per(other)
    );
}

/// Rounds of grid refinement ([`optimize`]) before a primitive that still
/// dips between grid points is reported `grid_violation`.
pub const MAX_REFINEMENTS: usize = 4;

/// The last solve of [`solve_refined`] and what the refinement added.
struct Refined {
    /// The solver of the round this is the end of, its NLP at the solution.
    solver: Solver<GaitOcp>,
    r: crate::sqp::SqpResult,
    curves: Curves,
    v: Verification,
    extra: Vec<f64>,
    iterations: usize,
    solve_time_s: f64,
    noise: Option<NoiseFloor>,
}

/// Solves the OCP, and while the SQP converges but the 1 ms check finds a
/// constraint violated between grid points, adds those fine-grid times as
/// constraint points and re-solves from the solution (its multipliers
/// extended by zeros), at most [`MAX_REFINEMENTS`] times. A fixed margin
/// cannot do this: a bound at exactly the ground (the swing heel outside
/// the clearance window) has no size to scale a margin by, and a solution
/// resting on it at two grid points dips between them.
fn solve_refined(
    model: &Model,
    settings: &GaitSettings,
    init: Option<Vec<f64>>,
    verbose: bool,
) -> Result<Refined, GaitError> {
    let dt = settings.grid_dt;
    let on_grid = |t: f64| ((t / dt).round() * dt - t).abs() < 1e-9;
    let (mut extra, mut start, mut lambda) = (Vec::<f64>::new(), init, None::<Vec<f64>>);
    let (mut iterations, mut solve_time_s) = (0, 0.0);
    // The Armijo test's floor of the objective noise: 0 (its rounding
    // model), then the measured noise for one continuation (below), and the
    // stall that continuation started from.
    let (mut armijo_noise, mut stalled) = (None::<f64>, None::<Refined>);
    for round in 0.. {
        let mut solver = round_solver(
            model,
            settings,
            &extra,
            &start,
            &mut lambda,
            armijo_noise,
            verbose,
        )?;
        let t0 = Instant::now();
        // On a rayon worker the OCP splits its grid sweeps over the pool's
        // threads (`GaitOcp`); on one already (a library build) this runs
        // in place.
        let r = rayon::scope(|_| solver.solve().clone());
        solve_time_s += t0.elapsed().as_secs_f64();
        if verbose {
            print_timings(&r.timings, r.iterations);
        }
        iterations += r.iterations;
        let curves = solver.problem().curves().clone();
        let v = verify(model, settings, &curves, &curves.expand(&r.x));
        let new: Vec<f64> = (v.violated_at.iter().copied())
            .filter(|&t| !on_grid(t) && !extra.contains(&t))
            .collect();
        // Short of `tol` but feasible on the 1 ms grid: is it the functions'
        // noise that stops it (docs/library.md)?
        let noise = (r.status != SqpStatus::Solved && v.worst_group().is_none())
            .then(|| solver.noise_floor(&NoiseSettings::default()));
        let mut end = Refined {
            solver,
            r,
            curves,
            v,
            extra: extra.clone(),
            iterations,
            solve_time_s,
            noise,
        };
        if end
            .noise
            .is_some_and(|n| armijo_noise.is_none() && continue_at_noise(&n))
        {
            // The line search could not resolve the decrease the step offers:
            // continue once from the iterate, the test tolerating the noise
            // measured (a `solved` still means KKT <= tol).
            armijo_noise = end.noise.map(|n| n.objective);
            start = Some(end.r.x.clone());
            lambda = Some(end.r.lambda_g.clone());
            stalled = Some(end);
            continue;
        }
        let refinements = round - usize::from(armijo_noise.is_some());
        if !end.r.status.is_solved() || new.is_empty() || refinements == MAX_REFINEMENTS {
            end.noise = end.noise.or(stalled.as_ref().and_then(|s| s.noise));
            return Ok(match stalled {
                // The continuation did not reach `tol` either: the stall's
                // own end stands, with the work of both counted.
                Some(s) if end.r.status != SqpStatus::Solved => Refined {
                    iterations,
                    solve_time_s,
                    ..s
                },
                _ => end,
            });
        }
        extra.extend(new);
        start = Some(end.r.x.clone());
        lambda = Some(end.r.lambda_g.clone());
    }
    unreachable!("the loop returns")
}

/// The solver of one round of [`solve_refined`]: the OCP with the `extra`
/// points, warm-started at `start` (the multipliers `lambda` extended by
/// zeros to the round's rows) and, in a noise continuation, with the
/// measured objective noise in the Armijo test on a quarter of the budget.
fn round_solver(
    model: &Model,
    settings: &GaitSettings,
    extra: &[f64],
    start: &Option<Vec<f64>>,
    lambda: &mut Option<Vec<f64>>,
    armijo_noise: Option<f64>,
    verbose: bool,
) -> Result<Solver<GaitOcp>, GaitError> {
    use crate::sqp::Problem;
    // The SQP's gradient-based scaling is fixed where `Solver::new` starts:
    // always at the default guess, and the warm start comes after. Scaled at
    // the warm start itself, the KKT tolerance meant something else for
    // every start (an infeasible neighbour's huge gradient put the objective
    // factor at its 1e-8 floor, a near-optimal prediction at 4e-5, against
    // 4e-7 cold), and the near-optimal starts were the ones held to the
    // strictest test: 192 iterations at one optimum where the cold start
    // needed 35 (docs/library.md).
    let ocp = GaitOcp::with_extra_points(model, settings.clone(), None, extra)?;
    let m = ocp.m();
    let mut sqp = sqp_settings(settings, verbose);
    if let Some(noise) = armijo_noise {
        // A continuation starts near the acceptable level already: only
        // `tol` or its budget ends it. A quarter of the limit: Gauss-Newton's
        // ~x0.7 per iteration covers a KKT error 1e3 x tol in ~20 (K_opt
        // 0.24 m: 21), and where it does not, the stall's end stands.
        let budget = (settings.max_iter / 4).max(1);
        sqp = (sqp.objective_noise(noise).max_iter(budget)).acceptable_iter(budget + 1);
    }
    let mut solver = Solver::new(ocp, sqp)?;
    if let Some(z) = start {
        if let Some(l) = lambda {
            l.resize(m, 0.0);
        }
        // A wrong length is the SQP's DimensionMismatch (x, expected n).
        solver.warm_start(z, lambda.as_deref(), None)?;
    }
    Ok(solver)
}

/// Whether a stalled end is worth one continuation with the measured
/// objective noise in the Armijo test: its KKT error is not within the
/// functions' noise, and the objective's measured noise exceeds the line
/// search's rounding model (so that model, not the step, may be what
/// stopped it).
fn continue_at_noise(n: &NoiseFloor) -> bool {
    n.kkt_beyond_noise > 0.0 && n.objective > n.objective_model
}

/// Solves one primitive from `init` (a free vector, or the default guess),
/// refining the grid where the 1 ms check fails (`solve_refined`), then
/// verifies it on the 1 ms grid. Also returns the verification (samples
/// for trajectory.csv and the plots).
pub fn optimize(
    model: &Model,
    settings: &GaitSettings,
    init: Option<Vec<f64>>,
    verbose: bool,
) -> Result<(Primitive, Verification), GaitError> {
    let (refined, p) = solve_primitive(model, settings, init, verbose)?;
    Ok((p, refined.v))
}

/// [`optimize`], and the solution's tangent in the step length to store
/// beside the primitive (`tangent.json`, [`StoredTangent`]), or why there is
/// none: the online warm solve's predictor, computed here once instead of
/// in every online solve. Only for a solved primitive on the plain grid
/// (the online NLP has no refinement points).
pub fn optimize_with_tangent(
    model: &Model,
    settings: &GaitSettings,
    init: Option<Vec<f64>>,
    verbose: bool,
) -> Result<(Primitive, Verification, Result<StoredTangent, String>), GaitError> {
    let (mut refined, p) = solve_primitive(model, settings, init, verbose)?;
    let tangent = if !p.status.is_solved() {
        Err(format!("the primitive ended {}", p.status.as_str()))
    } else if !p.refinement_points.is_empty() {
        Err(format!(
            "the primitive needed {} grid refinement points, the online NLP has none",
            p.refinement_points.len()
        ))
    } else {
        let r = &refined.r;
        let ocp = refined.solver.problem_mut();
        StoredTangent::compute(ocp, &r.x, &r.lambda_g).map_err(|e| e.to_string())
    };
    Ok((p, refined.v, tangent))
}

/// [`optimize`]'s solve and the primitive it gives.
fn solve_primitive(
    model: &Model,
    settings: &GaitSettings,
    init: Option<Vec<f64>>,
    verbose: bool,
) -> Result<(Refined, Primitive), GaitError> {
    let refined = solve_refined(model, settings, init, verbose)?;
    let Refined {
        r,
        curves,
        v,
        extra,
        iterations,
        solve_time_s,
        noise,
        ..
    } = &refined;
    let c = curves.expand(&r.x);
    let worst = v.worst_group().map(|g| g.group.name().to_string());
    let to_noise = noise
        .as_ref()
        .is_some_and(|n| n.kkt_beyond_noise <= settings.tol);
    let status = primitive_status(r.status, v.worst_group().is_none(), to_noise);
    let p = Primitive {
        status,
        sqp_status: r.status,
        cost: v.cost,
        cost_grid: r.f,
        step_length: settings.step_length,
        step_height: settings.step_height,
        actuation: settings.actuation,
        max_violation_fine_grid: v.max_relative(),
        violations_fine_grid: v.groups.clone(),
        sea_limits_broken: v.sea_groups.clone(),
        binding_group: if status.is_solved() { None } else { worst },
        stance_error: v.stance_error,
        cyclic_error: v.cyclic_error,
        iterations: *iterations,
        refinement_points: extra.clone(),
        kkt: r.kkt.scaled,
        noise_floor: *noise,
        solve_time_s: *solve_time_s,
        timing: Timing {
            t_ssp: settings.t_ssp,
            t_dsp: settings.t_dsp,
        },
        settings: settings.clone(),
        splines: Splines {
            degree: settings.degree,
            trunk: c.trunk,
            swing: c.swing,
        },
    };
    Ok((refined, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An SQP that stopped at its acceptable level is said so, not `solved`.
    #[test]
    fn an_acceptable_end_is_reported_as_such() {
        use PrimitiveStatus as P;
        assert_eq!(primitive_status(SqpStatus::Solved, true, false), P::Solved);
        let acc = primitive_status(SqpStatus::SolvedAcceptable, true, false);
        assert_eq!(acc, P::SolvedAcceptable);
        assert!(acc.is_solved() && !acc.is_converged());
        assert!(P::Solved.is_converged());
        for s in [SqpStatus::Solved, SqpStatus::SolvedAcceptable] {
            assert_eq!(primitive_status(s, false, false), P::GridViolation);
            assert_eq!(primitive_status(s, false, true), P::GridViolation);
        }
        assert_eq!(
            primitive_status(SqpStatus::LocallyInfeasible, true, false),
            P::LocallyInfeasible
        );
        assert_eq!(
            primitive_status(SqpStatus::MaxIterations, true, false),
            P::MaxIterations
        );
        assert_eq!(
            primitive_status(SqpStatus::LineSearchFailure, true, false),
            P::Failed
        );
        // Stationary to the noise: served, counted apart, never over a
        // dirty fine grid and never in place of `tol` itself.
        for s in [SqpStatus::MaxIterations, SqpStatus::SolvedAcceptable] {
            let n = primitive_status(s, true, true);
            assert_eq!(n, P::SolvedToNoiseFloor);
            assert!(n.is_solved() && !n.is_converged());
        }
        assert_eq!(primitive_status(SqpStatus::Solved, true, true), P::Solved);
        for s in [
            P::Solved,
            P::SolvedAcceptable,
            P::SolvedToNoiseFloor,
            P::GridViolation,
            P::LocallyInfeasible,
            P::MaxIterations,
            P::Failed,
        ] {
            let j = serde_json::to_string(&s).unwrap();
            assert_eq!(j, format!("\"{}\"", s.as_str()));
            assert_eq!(serde_json::from_str::<P>(&j).unwrap(), s);
        }
    }
}
