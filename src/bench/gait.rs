//! `seawalk bench gait`: the 0.14 m primitive (0.175 m/s) solved cold (from
//! the default guess) and warm (from the 0.12 m solution), the cost of one
//! NLP evaluation (values and both Jacobians, what an SQP iteration needs
//! besides its QP), the peak resident memory of the process, and in the same
//! run Ipopt on the identical NLP (`scripts/gait_ipopt.py` through
//! `SEAWALK_PYTHON`: the same kernel graph from the codegen, the same input
//! maps, rows and residuals exported by [`GaitOcp::export`]; f and g agree
//! to 1e-9 at two points before it solves). Ipopt runs with the exact
//! Hessian, then with limited-memory BFGS capped at the exact run's time
//! (it can only be the better one by finishing sooner), and the better
//! successful run is reported.
use super::external::BaselineError;
pub use super::gait_warm::{SqpSplit, StoredBench, WarmBench, WarmRun};
use crate::gait::{
    optimize, optimize_with_tangent, verify, Curves, GaitError, GaitOcp, GaitSettings,
};
use crate::model::Model;
use crate::sqp::Problem;
use crate::util::cpu_clock::CpuClock;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Goal for the cold solve [s].
pub const GOAL_COLD_S: f64 = 1.0;
/// Goal for the warm solve [s].
pub const GOAL_WARM_S: f64 = 0.1;

/// Result of the benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct GaitBench {
    /// Cold solve of the 0.14 m step [s].
    pub ours_cold_s: f64,
    /// Warm solve of the 0.14 m step from the 0.12 m solution's free
    /// vector by `optimize` (Gauss-Newton, its construction outside) [s].
    pub ours_warm_s: f64,
    /// The online warm solve: from the tangent stored with the 0.12 m
    /// primitive, the built solver with the online settings (exact
    /// curvature at every second Hessian, `GaitSettings::for_online_warm`)
    /// re-targeted to 0.14 m: re-target, reload, prediction, start
    /// evaluation and iterations; not the construction (once per settings)
    /// nor the tangent's computation (done when the source was solved) [s].
    pub ours_warm_online_s: f64,
    /// The same plus computing that tangent (what it costs when nothing is
    /// stored) [s].
    pub ours_warm_online_with_tangent_s: f64,
    /// Cold solve of the 0.12 m step (the warm start's source) [s].
    pub ours_012_s: f64,
    /// Cost of the cold and the warm 0.14 m solutions on the 1 ms grid [Nm^2 s].
    pub cost_ours: f64,
    /// Cost of the warm solution [Nm^2 s].
    pub cost_ours_warm: f64,
    /// Status of the cold and the warm solve.
    pub status: [String; 2],
    /// SQP iterations of the cold and the warm solve.
    pub iterations: [usize; 2],
    /// Scaled KKT error of the cold and the warm solve.
    pub kkt: [f64; 2],
    /// Ipopt on the identical NLP, the better successful run [s] (None
    /// when Ipopt could not be run or did not succeed; see `ipopt`).
    pub ipopt_s: Option<f64>,
    /// Cost of Ipopt's solution on the 1 ms grid [Nm^2 s].
    pub cost_ipopt: Option<f64>,
    /// `ipopt_s / ours_cold_s`.
    pub ratio_ipopt_over_ours: Option<f64>,
    /// Both reached their KKT tolerance 1e-6 (ours: scaled KKT; Ipopt:
    /// `Solve_Succeeded` at tol 1e-6) and the NLP costs agree to 1e-4 relative.
    pub same_optimum: Option<bool>,
    /// Relative difference of the NLP costs (optimiser's grid), ours cold vs Ipopt.
    pub cost_rel_diff: Option<f64>,
    /// Every Ipopt run, or why none ran.
    pub ipopt: Result<IpoptRuns, String>,
    /// One evaluation of values, cost, gradient and both Jacobians of the
    /// default NLP at a fresh iterate, on one thread (median of 20) [ms].
    pub eval_ms: f64,
    /// Its thread CPU time (median of 20): the work, whatever the load [ms].
    pub eval_cpu_ms: f64,
    /// The same evaluation on rayon's pool, the grid split over its
    /// threads as in a solve: wall time (median of 20) [ms].
    pub eval_par_ms: f64,
    /// Process CPU time of one parallel evaluation, every thread (median
    /// of 20) [ms].
    pub eval_par_cpu_ms: f64,
    /// One exact Lagrangian Hessian (compiled curvature, Gauss-Newton,
    /// assembly) of the default NLP on one thread (median of 20) [ms].
    pub curvature_ms: f64,
    /// The same with the curvature sweep on rayon's pool, alternated with
    /// the one-thread runs (median of 20) [ms].
    pub curvature_par_ms: f64,
    /// Peak resident set size of this process [MB].
    pub peak_rss_mb: f64,
    /// The warm solve on the online path: one NLP and solver re-targeted
    /// from 0.12 to 0.14 m (no construction), from several starts.
    pub warm_online: WarmBench,
}

/// Ipopt on the identical NLP: the agreement check and each run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IpoptRuns {
    /// Largest relative (floor 1) difference of f and g at seawalk's points.
    pub agreement: Agreement,
    /// One entry per Hessian mode.
    pub solves: Vec<IpoptSolve>,
}

/// How well the CasADi NLP reproduces seawalk's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Agreement {
    /// Objective.
    pub f: f64,
    /// Constraints (worst row).
    pub g: f64,
    /// The tolerance both must meet.
    pub tol: f64,
    /// Number of points compared.
    pub points: usize,
}

/// One Ipopt run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IpoptSolve {
    /// `exact` or `limited-memory`.
    pub hessian: String,
    /// Ipopt's return status.
    pub status: String,
    /// Whether Ipopt reports success.
    pub success: bool,
    /// Ipopt iterations.
    pub iterations: i64,
    /// Wall time of the solver call [s].
    pub time_s: f64,
    /// Final objective (the grid cost) [Nm^2 s].
    pub f: f64,
    /// Final primal infeasibility (Ipopt's measure).
    pub inf_pr: Option<f64>,
    /// Final dual infeasibility (Ipopt's measure).
    pub inf_du: Option<f64>,
    /// Largest constraint violation of the solution, evaluated by seawalk.
    #[serde(default)]
    pub max_violation: f64,
    /// The solution (free coefficients).
    #[serde(skip_serializing)]
    pub x: Vec<f64>,
}

/// Wall-time cap of one Ipopt run [s].
pub const IPOPT_MAX_WALL_S: f64 = 1800.0;

/// Runs `scripts/gait_ipopt.py` on this NLP (module doc): the agreement
/// check, then one solve per entry of `hessians`, each capped at `max_wall_s`.
pub fn ipopt(
    ocp: &mut GaitOcp,
    hessians: &[(&str, f64)],
    max_iter: usize,
) -> Result<IpoptRuns, BaselineError> {
    let err = |reason: String| BaselineError::Python {
        what: "Ipopt baseline: exporting the NLP".into(),
        reason,
    };
    let mut z0 = vec![0.0; ocp.n()];
    ocp.initial_point(&mut z0);
    // A second point off the initial guess, smooth in the coefficient index.
    let z1: Vec<f64> = z0
        .iter()
        .enumerate()
        .map(|(i, v)| v + 2e-3 * (0.7 * i as f64).sin())
        .collect();
    let nlp = ocp.export(&[z0, z1]);
    let mut req = serde_json::to_value(&nlp).map_err(|e| err(e.to_string()))?;
    req["urdf"] = crate::model::stamp::DEFAULT_URDF.into();
    req["urdf_sha256"] = seawalk_generated::gait::URDF_SHA256.into();
    req["tol"] = ocp.settings().tol.into();
    req["max_iter"] = max_iter.into();
    req["hessians"] = serde_json::to_value(hessians).map_err(|e| err(e.to_string()))?;
    let mut r: IpoptRuns = super::external::python_json("gait_ipopt.py", &req)?;
    let (mut xl, mut xu) = (vec![0.0; ocp.n()], vec![0.0; ocp.n()]);
    let (mut gl, mut gu, mut g) = (vec![0.0; ocp.m()], vec![0.0; ocp.m()], vec![0.0; ocp.m()]);
    ocp.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    for s in &mut r.solves {
        if s.x.len() == ocp.n() {
            ocp.constraints(&s.x, &mut g);
            s.max_violation = (0..g.len())
                .map(|i| (gl[i] - g[i]).max(g[i] - gu[i]).max(0.0))
                .fold(0.0, f64::max);
        } else {
            s.max_violation = f64::INFINITY;
        }
    }
    Ok(r)
}

/// The iterate and output buffers of one full evaluation of the gait NLP
/// (values, cost, gradient, both Jacobians: what an SQP iteration asks of
/// it besides the QP), shared by [`eval_ms`] and the allocation test.
#[derive(Debug, Clone)]
pub struct OcpEval {
    /// The iterate, starting at the OCP's initial point.
    pub z: Vec<f64>,
    /// Constraint values.
    pub g: Vec<f64>,
    /// Cost gradient.
    pub grad: Vec<f64>,
    /// Constraint Jacobian values (the OCP's pattern).
    pub jac: Vec<f64>,
    /// Residual Jacobian values (the OCP's pattern).
    pub jr: Vec<f64>,
}

impl OcpEval {
    /// Buffers sized for `ocp`, the iterate at its initial point (allocates).
    pub fn new(ocp: &mut GaitOcp) -> Self {
        let (n, m) = (ocp.n(), ocp.m());
        let (jp, rp) = (ocp.jacobian_pattern(), ocp.residual_jacobian_pattern());
        let mut z = vec![0.0; n];
        ocp.initial_point(&mut z);
        OcpEval {
            z,
            g: vec![0.0; m],
            grad: vec![0.0; n],
            jac: vec![0.0; jp.nnz()],
            jr: vec![0.0; rp.nnz()],
        }
    }

    /// Every callback at `self.z`; returns the objective.
    pub fn eval(&mut self, ocp: &mut GaitOcp) -> f64 {
        let f = ocp.objective(&self.z);
        ocp.constraints(&self.z, &mut self.g);
        ocp.gradient(&self.z, &mut self.grad);
        ocp.jacobian(&self.z, &mut self.jac);
        ocp.residual_jacobian(&self.z, &mut self.jr);
        f
    }
}

/// Median wall and `clock` CPU time of one full evaluation (values, cost,
/// gradient, both Jacobians) at fresh iterates [ms].
pub fn eval_ms(ocp: &mut GaitOcp, clock: CpuClock) -> (f64, f64) {
    let mut e = OcpEval::new(ocp);
    let n = e.z.len();
    let (mut wall, mut cpu) = (Vec::with_capacity(20), Vec::with_capacity(20));
    for k in 0..21 {
        e.z[k % n] += 1e-7;
        let (t, c) = (Instant::now(), clock.now_s());
        let f = e.eval(ocp);
        std::hint::black_box((f, &e));
        if k > 0 {
            cpu.push((clock.now_s() - c) * 1e3);
            wall.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let median = |v: &mut Vec<f64>| super::stats::Stats::of(v).map_or(f64::NAN, |s| s.median);
    (median(&mut wall), median(&mut cpu))
}

/// Median wall time of one exact Lagrangian Hessian (the compiled
/// curvature of every grid point, Gauss-Newton and assembly; values and
/// Jacobians cached) of the default NLP at its initial point, on this
/// thread and on rayon's pool (the curvature sweep split over its
/// threads), the two alternated 20 times each [ms].
pub fn curvature_ms(model: &Model) -> Result<(f64, f64), GaitError> {
    let s = GaitSettings {
        step_length: 0.14,
        hessian: crate::gait::HessianModel::Exact,
        ..GaitSettings::default()
    };
    let mut ocp = GaitOcp::new(model, s, None)?;
    let mut z = vec![0.0; ocp.n()];
    ocp.initial_point(&mut z);
    // Every row weighted, as at an iterate with all rows active.
    let lambda = vec![1e-3; ocp.m()];
    let mut h = vec![0.0; ocp.hessian_pattern().nnz()];
    let (mut one, mut pool) = (Vec::with_capacity(20), Vec::with_capacity(20));
    for k in 0..21 {
        let t = Instant::now();
        ocp.hessian(&z, 1.0, &lambda, &mut h);
        let t1 = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        rayon::scope(|_| ocp.hessian(&z, 1.0, &lambda, &mut h));
        let t2 = t.elapsed().as_secs_f64() * 1e3;
        std::hint::black_box(&h);
        if k > 0 {
            one.push(t1);
            pool.push(t2);
        }
    }
    let median = |v: &mut Vec<f64>| super::stats::Stats::of(v).map_or(f64::NAN, |s| s.median);
    Ok((median(&mut one), median(&mut pool)))
}

/// Peak resident set size of this process [MB] (Linux `VmHWM`; 0 elsewhere).
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(0.0)
}

/// Runs the benchmark; `progress` is told what is being solved.
pub fn run(
    model: &Model,
    with_ipopt: bool,
    mut progress: impl FnMut(&str),
) -> Result<GaitBench, GaitError> {
    let at = |l: f64| GaitSettings {
        step_length: l,
        ..GaitSettings::default()
    };
    progress("0.14 m cold");
    let (cold, _) = optimize(model, &at(0.14), None, false)?;
    progress("0.12 m cold (warm-start source) and its tangent");
    let (p012, _, tan012) = optimize_with_tangent(model, &at(0.12), None, false)?;
    let curves = crate::gait::Curves::new(&at(0.14))?;
    let z = p012.free_vector(&curves)?;
    progress("0.14 m warm");
    let (warm, _) = optimize(model, &at(0.14), Some(z), false)?;
    progress("0.14 m warm on the online path (re-targeted solver, tangent predictor)");
    let warm_online = super::gait_warm::warm_online(model, &cold, &p012, &tan012)?;
    let online = warm_online.runs.last().map_or(f64::NAN, |r| r.online_s);
    let tangent_s = tan012.as_ref().map_or(f64::NAN, |t| t.tangent_s);
    let mut ocp = GaitOcp::new(model, at(0.14), None)?;
    let (eval, eval_cpu) = eval_ms(&mut ocp, CpuClock::Thread);
    // On a worker of rayon's global pool, as `optimize` runs the SQP.
    let (eval_par, eval_par_cpu) = rayon::scope(|_| eval_ms(&mut ocp, CpuClock::Process));
    let (curvature, curvature_par) = curvature_ms(model)?;
    let ipopt_runs = if with_ipopt {
        progress("0.14 m with Ipopt on the identical NLP (exact Hessian)");
        ipopt(&mut ocp, &[("exact", IPOPT_MAX_WALL_S)], 3000).and_then(|mut r| {
            let cap = r.solves[0].time_s.min(IPOPT_MAX_WALL_S);
            progress(&format!(
                "0.14 m with Ipopt (limited-memory, capped at the exact run's {cap:.0} s)"
            ));
            let lm = ipopt(&mut ocp, &[("limited-memory", cap)], 100_000)?;
            r.solves.extend(lm.solves);
            Ok(r)
        })
    } else {
        Err(BaselineError::Python {
            what: "Ipopt baseline".into(),
            reason: "skipped (--no-ipopt)".into(),
        })
    };
    let best = ipopt_runs.as_ref().ok().and_then(|r| {
        r.solves
            .iter()
            .filter(|s| s.success)
            .min_by(|a, b| a.time_s.total_cmp(&b.time_s))
            .cloned()
    });
    let curves = Curves::new(&at(0.14))?;
    let cost_ipopt = best
        .as_ref()
        .map(|b| verify(model, &at(0.14), &curves, &curves.expand(&b.x)).cost);
    let cost_rel_diff = best
        .as_ref()
        .map(|b| (b.f - cold.cost_grid).abs() / cold.cost_grid.abs().max(1e-300));
    let ours_kkt = cold.kkt <= at(0.14).tol && cold.status.is_solved();
    Ok(GaitBench {
        ours_cold_s: cold.solve_time_s,
        ours_warm_s: warm.solve_time_s,
        ours_warm_online_s: online,
        ours_warm_online_with_tangent_s: online + tangent_s,
        ours_012_s: p012.solve_time_s,
        cost_ours: cold.cost,
        cost_ours_warm: warm.cost,
        status: [format!("{:?}", cold.status), format!("{:?}", warm.status)],
        iterations: [cold.iterations, warm.iterations],
        kkt: [cold.kkt, warm.kkt],
        ipopt_s: best.as_ref().map(|b| b.time_s),
        cost_ipopt,
        ratio_ipopt_over_ours: best.as_ref().map(|b| b.time_s / cold.solve_time_s),
        same_optimum: cost_rel_diff.map(|d| d <= 1e-4 && ours_kkt),
        cost_rel_diff,
        ipopt: ipopt_runs.map_err(|e| e.to_string()),
        eval_ms: eval,
        eval_cpu_ms: eval_cpu,
        eval_par_ms: eval_par,
        eval_par_cpu_ms: eval_par_cpu,
        curvature_ms: curvature,
        curvature_par_ms: curvature_par,
        peak_rss_mb: peak_rss_mb(),
        warm_online,
    })
}
