//! `seawalk bench planner`: the step planner's solve time at touchdown,
//! cold and warm, over a walk's touchdowns and over pushed states (forward
//! and backward, mid-SSP and DSP), beside Ipopt on the same NLP
//! (`scripts/planner_ipopt.py`, built independently with CasADi) in the
//! same run, with the largest difference between the two solutions.
//!
//! Each solve is timed alone (`Instant` around [`Planner::solve`], on a
//! clone of the planner so every repeat starts from the same warm-start
//! data); a case's time is the median of its repeats; `median_ms` and
//! `max_ms` are over all cases, cold and warm. Ipopt's time is the median
//! wall time of repeated calls of its solver object (construction excluded).
use super::alloc_counter;
use super::external::BaselineError;
use super::stats::Stats;
use crate::planner::{
    Phase, Plan, PlanStatus, Planner, PlannerError, PlannerSettings, PlannerState, VerticalPlanner,
    VerticalSettings, VerticalState, WarmStart,
};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::time::Instant;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum PlannerBenchError {
    /// The planner rejected its settings.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// Ipopt (Python, casadi) could not be run.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    /// A benchmark state did not give a valid plan.
    #[error("bench planner: case `{0}` ended {1}")]
    NotSolved(String, &'static str),
}

/// One timed case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseTiming {
    /// What the state is.
    pub name: String,
    /// Median cold solve [ms].
    pub cold_ms: f64,
    /// Median warm solve [ms].
    pub warm_ms: f64,
    /// Active-set changes, cold and warm.
    pub iterations: [usize; 2],
    /// Ipopt's median solve [ms].
    pub ipopt_ms: f64,
    /// Largest |ours - Ipopt| over footholds and spline coefficients [m].
    pub max_abs_diff: f64,
}

/// The benchmark's result (`seawalk bench planner --json`).
#[derive(Debug, Clone, Serialize)]
pub struct PlannerBench {
    /// Median over all cases, cold and warm [ms].
    pub median_ms: f64,
    /// Largest case time, cold or warm [ms].
    pub max_ms: f64,
    /// Cold solves: median and max [ms].
    pub cold_median_ms: f64,
    /// Largest cold case [ms].
    pub cold_max_ms: f64,
    /// Warm solves: median [ms].
    pub warm_median_ms: f64,
    /// Largest warm case [ms].
    pub warm_max_ms: f64,
    /// Ipopt on the same NLP: median over cases [ms].
    pub ipopt_median_ms: f64,
    /// Ipopt: largest case [ms].
    pub ipopt_max_ms: f64,
    /// `median_ms / ipopt_median_ms`.
    pub ratio_median: f64,
    /// Largest |ours - Ipopt| over all cases [m].
    pub max_abs_diff_vs_ipopt: f64,
    /// Fallback (unsurvivable push) solve, median over its cases [ms].
    pub fallback_median_ms: f64,
    /// Heap allocations per solve after setup (`None`: counter not installed).
    pub allocations_per_solve: Option<f64>,
    /// The goal on `max_ms` [ms].
    pub goal_max_ms: f64,
    /// Every case.
    pub cases: Vec<CaseTiming>,
    /// The optional CoM height spline (SQP on the bilinear rows).
    pub height_spline: HeightSplineBench,
}

/// One timed height-spline case.
#[derive(Debug, Clone, Serialize)]
pub struct HeightCase {
    /// What the state and terrain are.
    pub name: String,
    /// Median solve [ms] (constant-height QP start + SQP).
    pub ms: f64,
    /// The constant-height QP alone on the same state [ms].
    pub constant_height_ms: f64,
    /// SQP iterations.
    pub sqp_iterations: usize,
    /// How the SQP ended.
    pub sqp_status: crate::sqp::SqpStatus,
}

/// Timing of [`VerticalPlanner::solve`] beside the constant-height QP on the
/// same states (the named baseline, same run).
#[derive(Debug, Clone, Serialize)]
pub struct HeightSplineBench {
    /// The baseline.
    pub baseline: &'static str,
    /// Median over the cases [ms].
    pub median_ms: f64,
    /// Largest case [ms].
    pub max_ms: f64,
    /// Baseline median [ms].
    pub constant_height_median_ms: f64,
    /// `median_ms / constant_height_median_ms`.
    pub ratio_median: f64,
    /// Every case (flat-ground pushes, steps up and down).
    pub cases: Vec<HeightCase>,
}

/// Time the height-spline planner: the pushed states on flat ground and
/// steps up and down, `repeats` cold solves each.
fn height_bench(
    s: &PlannerSettings,
    repeats: usize,
) -> Result<HeightSplineBench, PlannerBenchError> {
    let mut cases = Vec::new();
    let flat = VerticalState::default();
    let step = |z: f64| VerticalState {
        step_heights: vec![z],
        ..Default::default()
    };
    let mut list = Vec::new();
    for (t, dv) in [
        (0.3, -0.2),
        (0.3, 0.0),
        (0.3, 0.2),
        (0.7, -0.1),
        (0.7, 0.25),
    ] {
        let phase = if t < s.t_ssp { "mid-SSP" } else { "DSP" };
        list.push((format!("flat {phase} push {dv:+} m/s"), t, dv, flat.clone()));
    }
    for z in [0.1, -0.1, 0.05] {
        list.push((format!("step {z:+} m mid-SSP"), 0.3, 0.0, step(z)));
        list.push((format!("step {z:+} m DSP"), 0.7, 0.0, step(z)));
    }
    let mut vp = VerticalPlanner::new(*s, VerticalSettings::default())?;
    let mut qp = Planner::new(*s)?;
    for (name, t, dv, terrain) in list {
        let mut st = PlannerState::nominal(s, 0.175, t);
        st.com[1] += dv;
        let (mut times, mut base) = (Vec::new(), Vec::new());
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            qp.solve(&st, WarmStart::Cold);
            base.push(t0.elapsed().as_secs_f64() * 1e3);
            let t0 = Instant::now();
            vp.solve(&st, &terrain, WarmStart::Cold);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        let status = vp.plan().status();
        if !status.is_valid() {
            return Err(PlannerBenchError::NotSolved(name, status.as_str()));
        }
        let med = |v: &mut Vec<f64>| Stats::of(v).map_or(f64::NAN, |s| s.median);
        cases.push(HeightCase {
            name,
            ms: med(&mut times),
            constant_height_ms: med(&mut base),
            sqp_iterations: vp.plan().iterations(),
            sqp_status: vp.sqp_status(),
        });
    }
    let mut ms: Vec<f64> = cases.iter().map(|c| c.ms).collect();
    let mut base: Vec<f64> = cases.iter().map(|c| c.constant_height_ms).collect();
    let st = Stats::of(&mut ms);
    let median_ms = st.as_ref().map_or(f64::NAN, |s| s.median);
    let constant_height_median_ms = Stats::of(&mut base).map_or(f64::NAN, |s| s.median);
    Ok(HeightSplineBench {
        baseline: "constant-height QP on the same states (same run)",
        median_ms,
        max_ms: ms.iter().copied().fold(0.0, f64::max),
        constant_height_median_ms,
        ratio_median: median_ms / constant_height_median_ms,
        cases,
    })
}

/// Ipopt's solution of one state.
#[derive(Debug, Clone, Deserialize)]
pub struct IpoptPlan {
    /// Ipopt reported success.
    pub success: bool,
    /// Ipopt's return status.
    pub status: String,
    /// Ipopt iterations.
    pub iterations: usize,
    /// Median wall time of a solve [s].
    pub solve_time_s: f64,
    /// Objective value.
    pub f: f64,
    /// All spline coefficients (x relative to the stance sole) [m].
    pub coeffs: Vec<f64>,
    /// Footholds, world x [m].
    pub footholds: Vec<f64>,
}

/// The settings as the Python side reads them.
fn settings_json(s: &PlannerSettings) -> serde_json::Value {
    json!({
        "mass": s.mass, "gravity": s.gravity, "com_height": s.com_height,
        "heel": s.foot.heel, "toe": s.foot.toe, "mu": s.contact.mu,
        "cop_fraction": s.contact.cop_fraction, "margin_ramp": s.margin_ramp,
        "t_ssp": s.t_ssp, "t_dsp": s.t_dsp, "horizon": s.horizon,
        "degree": s.degree, "n_coeffs": s.n_free + crate::planner::N_FIXED,
        "grid_dt": s.grid_dt, "w_terminal_pos": s.w_terminal_pos,
        "w_terminal_vel": s.w_terminal_vel, "w_accel": s.w_accel,
        "w_tie_break": s.w_tie_break, "step_min": s.step_min, "step_max": s.step_max,
    })
}

/// Solve `states` with Ipopt on the independently built NLP
/// (`scripts/planner_ipopt.py` through `SEAWALK_PYTHON`), `repeat` timed
/// calls each.
pub fn ipopt_plans(
    s: &PlannerSettings,
    states: &[PlannerState],
    repeat: usize,
) -> Result<Vec<IpoptPlan>, BaselineError> {
    let req = json!({"settings": settings_json(s), "states": states, "repeat": repeat});
    #[derive(Deserialize)]
    struct Reply {
        results: Vec<IpoptPlan>,
    }
    let r: Reply = super::external::python_json("planner_ipopt.py", &req)?;
    Ok(r.results)
}

/// Largest |ours - Ipopt| over footholds and coefficients [m];
/// infinite when the shapes differ.
pub fn max_abs_diff(p: &Plan, ip: &IpoptPlan) -> f64 {
    if ip.footholds.len() != p.footholds().len() || ip.coeffs.len() != p.coefficients().len() {
        return f64::INFINITY;
    }
    let f = p.footholds().zip(&ip.footholds).map(|(a, b)| (a - b).abs());
    let c = p
        .coefficients()
        .iter()
        .zip(&ip.coeffs)
        .map(|(a, b)| (a - b).abs());
    f.chain(c).fold(0.0, f64::max)
}

/// The state at a plan's first touchdown, had the robot followed it.
pub fn state_at_touchdown(p: &Plan, st: &PlannerState) -> Option<(PlannerState, f64)> {
    let td = *p.touchdowns().first()?;
    let f1 = p.footholds().next()?;
    Some((
        PlannerState {
            phase: Phase::Dsp,
            t_in_phase: 0.0,
            com: p.com(td),
            stance_x: f1,
            previous_x: st.stance_x,
            v_des: st.v_des,
            com_z: st.com_z,
        },
        td,
    ))
}

/// The benchmark's states: (name, state, warm-start planner state to clone,
/// warm start). A walk's touchdowns come warm from the previous touchdown's
/// plan; a pushed state warm from the unpushed plan at the same instant.
fn cases(
    s: &PlannerSettings,
    touchdowns: usize,
) -> Result<Vec<(String, PlannerState, Planner, WarmStart)>, PlannerBenchError> {
    let v = 0.175;
    let mut out = Vec::new();
    let mut walker = Planner::new(*s)?;
    let mut st = PlannerState::nominal(s, v, 0.3);
    st.com[1] += 0.2;
    walker.solve(&st, WarmStart::Cold);
    for k in 0..touchdowns {
        let Some((next, elapsed)) = state_at_touchdown(walker.plan(), &st) else {
            break;
        };
        out.push((
            format!("walk touchdown {k}"),
            next,
            walker.clone(),
            WarmStart::Shift { elapsed },
        ));
        walker.solve(&next, WarmStart::Shift { elapsed });
        st = next;
    }
    for (t, dvs) in [
        (0.3, [-0.4, -0.2, 0.2, 0.4]),
        (0.7, [-0.2, -0.1, 0.1, 0.25]),
    ] {
        let nominal = PlannerState::nominal(s, v, t);
        let mut base = Planner::new(*s)?;
        base.solve(&nominal, WarmStart::Cold);
        for dv in dvs {
            let mut p = nominal;
            p.com[1] += dv;
            let phase = if t < s.t_ssp { "mid-SSP" } else { "DSP" };
            out.push((
                format!("{phase} push {dv:+} m/s"),
                p,
                base.clone(),
                WarmStart::Shift { elapsed: 0.0 },
            ));
        }
    }
    Ok(out)
}

/// Median time [ms] of `repeats` solves of `state`, each on a fresh clone
/// of `planner`.
fn time_solve(
    planner: &Planner,
    state: &PlannerState,
    warm: WarmStart,
    repeats: usize,
) -> (f64, PlanStatus, usize) {
    let mut times = Vec::with_capacity(repeats);
    let mut last = (PlanStatus::InvalidInput, 0);
    for _ in 0..repeats {
        let mut p = planner.clone();
        let t0 = Instant::now();
        let plan = p.solve(state, warm);
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        last = (plan.status(), plan.iterations());
        times.push(dt);
    }
    let med = Stats::of(&mut times).map_or(f64::NAN, |s| s.median);
    (med, last.0, last.1)
}

/// Run the benchmark: `touchdowns` walk touchdowns, `repeats` timed solves
/// per case; `progress` gets one line per stage.
pub fn run(
    touchdowns: usize,
    repeats: usize,
    mut progress: impl FnMut(&str),
) -> Result<PlannerBench, PlannerBenchError> {
    let s = PlannerSettings::default();
    progress("building cases");
    let cases = cases(&s, touchdowns)?;
    let mut timings = Vec::new();
    let mut states = Vec::new();
    let mut cold_plans = Vec::new();
    progress("timing our planner");
    for (name, st, planner, warm) in &cases {
        let (cold_ms, cold_status, it_cold) = time_solve(planner, st, WarmStart::Cold, repeats);
        let (warm_ms, warm_status, it_warm) = time_solve(planner, st, *warm, repeats);
        for status in [cold_status, warm_status] {
            if !status.is_valid() {
                return Err(PlannerBenchError::NotSolved(name.clone(), status.as_str()));
            }
        }
        let mut p = planner.clone();
        cold_plans.push(p.solve(st, WarmStart::Cold).clone());
        states.push(*st);
        timings.push(CaseTiming {
            name: name.clone(),
            cold_ms,
            warm_ms,
            iterations: [it_cold, it_warm],
            ipopt_ms: f64::NAN,
            max_abs_diff: f64::NAN,
        });
    }
    // Unsurvivable pushes: the fallback's time, reported apart.
    let mut fallback = Vec::new();
    let fresh = Planner::new(s)?;
    for dv in [1.0, 1.5, -1.0] {
        let mut st = PlannerState::nominal(&s, 0.175, 0.3);
        st.com[1] += dv;
        let (ms, status, _) = time_solve(&fresh, &st, WarmStart::Cold, repeats);
        if status != PlanStatus::Infeasible {
            return Err(PlannerBenchError::NotSolved(
                format!("unsurvivable push {dv}"),
                status.as_str(),
            ));
        }
        fallback.push(ms);
    }
    // Allocations: one long-lived planner (a clone's buffers are sized to
    // the contents, not the capacity), every case once for setup, then
    // every case again cold and warm, counted.
    let mut live = Planner::new(s)?;
    let mut pass = |count: bool| {
        let (mut n, mut solves) = (0, 0);
        for (_, st, _, warm) in &cases {
            for w in [WarmStart::Cold, *warm] {
                let a0 = alloc_counter::allocations();
                live.solve(st, w);
                n += alloc_counter::allocations() - a0;
                solves += count as u64;
            }
        }
        (n, solves.max(1))
    };
    pass(false);
    let allocs = pass(true);
    progress("timing the height spline (SQP)");
    let height_spline = height_bench(&s, repeats.clamp(1, 7))?;
    progress("running Ipopt on the same NLP");
    let ip = ipopt_plans(&s, &states, repeats.clamp(1, 5))?;
    for ((t, p), r) in timings.iter_mut().zip(&cold_plans).zip(&ip) {
        t.ipopt_ms = r.solve_time_s * 1e3;
        t.max_abs_diff = if r.success {
            max_abs_diff(p, r)
        } else {
            f64::INFINITY
        };
    }
    let stat = |v: Vec<f64>| {
        let mut v = v;
        Stats::of(&mut v).map_or((f64::NAN, f64::NAN), |s| (s.median, v[v.len() - 1]))
    };
    let (cold_median_ms, cold_max_ms) = stat(timings.iter().map(|t| t.cold_ms).collect());
    let (warm_median_ms, warm_max_ms) = stat(timings.iter().map(|t| t.warm_ms).collect());
    let (median_ms, max_ms) = stat(
        timings
            .iter()
            .flat_map(|t| [t.cold_ms, t.warm_ms])
            .collect(),
    );
    let (ipopt_median_ms, ipopt_max_ms) = stat(timings.iter().map(|t| t.ipopt_ms).collect());
    let (fallback_median_ms, _) = stat(fallback);
    Ok(PlannerBench {
        median_ms,
        max_ms,
        cold_median_ms,
        cold_max_ms,
        warm_median_ms,
        warm_max_ms,
        ipopt_median_ms,
        ipopt_max_ms,
        ratio_median: median_ms / ipopt_median_ms,
        max_abs_diff_vs_ipopt: timings.iter().map(|t| t.max_abs_diff).fold(0.0, f64::max),
        fallback_median_ms,
        allocations_per_solve: alloc_counter::installed()
            .then(|| allocs.0 as f64 / allocs.1.max(1) as f64),
        goal_max_ms: 0.5,
        cases: timings,
        height_spline,
    })
}
