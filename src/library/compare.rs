//! SEA-optimal vs rigid-optimal primitives over walking speed (the paper's
//! finding, Sec. VIII): can the SEA robot track each? `seawalk compare-actuation`.
//!
//! At each speed v the step length is `L = v (t_ssp + t_dsp)` at the nominal
//! timing. Both primitives are solved as a library build solves a task
//! (warm-started from the speeds solved before, with the build's retries);
//! the rigid one is then run through the
//! SEA model (3)-(4) on the 1 ms grid: it is feasible for the SEA robot when
//! it solved and its motor torque and speed stay within the same limits the
//! SEA OCP has (`speed_fraction` of the motor speed limit).
use super::attempt::{solve_attempts, Neighbours};
use super::fastest::{fastest_feasible, Fastest, SpeedProbe, Verdict};
use super::{LibraryError, Task};
use crate::gait::{
    Actuation, Curves, GaitError, GaitSettings, Primitive, PrimitiveStatus, Verification, TAU,
};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// Attempts per speed, as a library build's default (`BuildSpec::max_attempts`).
const MAX_ATTEMPTS: usize = 3;

/// One speed of the comparison. A side with no primitive (no attempt
/// could start, e.g. beyond the legs' reach) has no status, peaks or cost,
/// and its reason says why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompareRow {
    /// Walking speed [m/s].
    pub speed: f64,
    /// Step length [m].
    pub step_length: f64,
    /// The SEA-optimal primitive solved with every limit verified.
    pub sea_feasible: bool,
    /// The rigid-optimal primitive solved and the SEA robot's motor torque
    /// and speed along it stay within the limits.
    pub rigid_feasible: bool,
    /// Why the SEA-optimal primitive is not feasible (None when it is).
    #[serde(default)]
    pub sea_reason: Option<String>,
    /// Why the rigid-optimal primitive is not feasible on the SEA robot.
    #[serde(default)]
    pub rigid_reason: Option<String>,
    /// Status of the SEA-optimal solve.
    pub sea_status: Option<PrimitiveStatus>,
    /// Status of the rigid-optimal solve (its own, rigid, constraints).
    pub rigid_status: Option<PrimitiveStatus>,
    /// Scaled KKT error the SEA-optimal solve ended at (beside its status:
    /// a marginal task's status can move with rounding-level changes).
    pub sea_kkt: Option<f64>,
    /// Scaled KKT error the rigid-optimal solve ended at.
    pub rigid_kkt: Option<f64>,
    /// Peak |thetad| of the SEA-optimal primitive [rad/s].
    pub sea_peak_motor_speed: Option<f64>,
    /// Peak |thetad| the SEA robot needs for the rigid-optimal primitive [rad/s].
    pub rigid_peak_motor_speed: Option<f64>,
    /// Peak |tau_m| of the SEA-optimal primitive [Nm].
    pub sea_peak_motor_torque: Option<f64>,
    /// Peak |tau_m| the SEA robot needs for the rigid-optimal primitive [Nm].
    pub rigid_peak_motor_torque: Option<f64>,
    /// `∫ tau_m^T tau_m dt` of the SEA-optimal primitive [Nm^2 s].
    pub sea_cost: Option<f64>,
    /// `∫ tau^T tau dt` of the SEA-optimal primitive [Nm^2 s] (>= the
    /// rigid optimum's, whose constraints are a subset).
    pub sea_cost_link: Option<f64>,
    /// `∫ tau_m^T tau_m dt` along the rigid-optimal primitive [Nm^2 s].
    pub rigid_cost_motor: Option<f64>,
    /// `∫ tau^T tau dt` of the rigid-optimal primitive (its own cost) [Nm^2 s].
    pub rigid_cost_link: Option<f64>,
    /// SEA limits the rigid primitive breaks (group names).
    pub rigid_breaks: Vec<String>,
}

/// The fastest feasible speed of both actuations (`--fastest`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FastestBoth {
    /// SEA-optimal primitives.
    pub sea: Fastest,
    /// Rigid-optimal primitives, tracked by the SEA robot.
    pub rigid: Fastest,
}

/// `comparison.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// SEA data file and its SHA-256.
    pub sea: String,
    /// Joint stiffness diagonal [Nm/rad].
    pub stiffness_diagonal: [f64; 6],
    /// Motor speed limit used for feasibility [rad/s] (speed_fraction x max).
    pub motor_speed_limit: f64,
    /// One row per speed.
    pub rows: Vec<CompareRow>,
    /// Fastest speed with a feasible SEA-optimal primitive [m/s] (None: none).
    pub fastest_sea_feasible: Option<f64>,
    /// Fastest speed at which the rigid-optimal primitive is feasible on the SEA robot.
    pub fastest_rigid_feasible: Option<f64>,
    /// The bisection for the fastest feasible speed (`--fastest`), each
    /// probe solved to the tolerance and tracked by the SEA robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fastest_feasible_speed: Option<FastestBoth>,
}

/// One speed's solve: the best primitive, or why there is none.
type Solve = Result<(Primitive, Verification), String>;

/// Peak |thetad|, peak |tau_m|, `∫ tau_m^2`, `∫ tau^2` on the 1 ms grid
/// (rectangle rule on the periodic integrand, as the verification's cost).
fn peaks(v: &Verification) -> (f64, f64, f64, f64) {
    let (mut s, mut t, mut c, mut l) = (0.0f64, 0.0f64, 0.0, 0.0);
    for w in v.samples.windows(2) {
        let (a, dt) = (&w[0], w[1].t - w[0].t);
        s = a.thetad.iter().fold(s, |m, x| m.max(x.abs()));
        t = a.tau_m.iter().fold(t, |m, x| m.max(x.abs()));
        c += dt * a.tau_m.iter().map(|x| x * x).sum::<f64>();
        l += dt * (0..6).map(|i| a.out[TAU + i].powi(2)).sum::<f64>();
    }
    (s, t, c, l)
}

/// The SEA limits `p` breaks on the SEA robot, with their worst excess.
fn breaks(p: &Primitive) -> Vec<(String, f64)> {
    (p.sea_limits_broken.iter())
        .filter(|g| g.worst > 0.0)
        .map(|g| (g.group.name().to_string(), g.worst))
        .collect()
}

/// Why the primitive of a solve is not feasible on the SEA robot (None:
/// it is). `strict`: solved to the KKT tolerance, not only acceptably.
fn infeasible_because(sol: &Solve, strict: bool) -> Option<String> {
    let p = match sol {
        Err(reason) => return Some(format!("no primitive: {reason}")),
        Ok((p, _)) => p,
    };
    let solved = match strict {
        true => p.status.is_converged(),
        false => p.status.is_solved(),
    };
    if !solved {
        let group = p.binding_group.as_ref();
        let group = group.map_or(String::new(), |g| format!(", binding group {g}"));
        return Some(format!("{} (KKT {:.1e}{group})", p.status.as_str(), p.kkt));
    }
    let b = breaks(p);
    (!b.is_empty()).then(|| {
        let b: Vec<String> = b.iter().map(|(g, w)| format!("{g} by {w:.3}")).collect();
        format!("SEA limits broken: {}", b.join(", "))
    })
}

/// Solves one step length by the library build's attempts
/// (`attempt::solve_attempts`: warm starts from the solved lengths of
/// `done`, nearest first, carried by the library's secant or shift; the
/// default guess; the exact-curvature retry; phase 1), so a task here ends
/// as it would in a library. A task no attempt can start (every start out
/// of the legs' reach) is a solve without a primitive, not an error.
/// `decide`: a task left short of the tolerance is retried until it is
/// solved to it or certified infeasible (`attempt::solve_attempts`).
fn solve_length(
    model: &Model,
    base: &GaitSettings,
    l: f64,
    done: &[Solve],
    decide: bool,
) -> Result<Solve, LibraryError> {
    let task = Task::new(l, 0.0);
    let s = super::build::task_settings(base, &task);
    let solved_prims = || done.iter().filter_map(|d| d.as_ref().ok()).map(|(p, _)| p);
    let solved = || {
        let mut v: Vec<Task> = solved_prims()
            .filter(|p| p.status.is_solved())
            .map(|p| Task::new(p.step_length, p.step_height))
            .collect();
        v.sort_by(|a, b| task.distance(a).total_cmp(&task.distance(b)));
        v
    };
    let load = |n: &Task, curves: &Curves| {
        let p = solved_prims().find(|p| n.same(&Task::new(p.step_length, 0.0)))?;
        p.free_vector(curves).ok()
    };
    let nb = Neighbours {
        solved: &solved,
        load: &load,
    };
    let o = match solve_attempts(model, &s, task, MAX_ATTEMPTS, &nb, false, decide) {
        Ok(o) => o,
        Err(LibraryError::Gait(e @ GaitError::Unreachable { .. })) => {
            return Ok(Err(e.to_string()))
        }
        Err(e) => return Err(e),
    };
    Ok(match o.best {
        Some(b) => Ok((b.prim, b.ver)),
        None => Err(o
            .last_err
            .unwrap_or_else(|| "no attempt could start".into())),
    })
}

/// One actuation: the sweep over `lengths` in order, then with
/// `resolution` the bisection for the fastest feasible speed, each probe
/// warm-started from every length solved before it.
fn run_actuation(
    model: &Model,
    base: &GaitSettings,
    a: Actuation,
    speeds: &[f64],
    resolution: Option<f64>,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<Solve>, Option<Fastest>), LibraryError> {
    let base = GaitSettings {
        actuation: a,
        ..base.clone()
    };
    let mut done: Vec<Solve> = Vec::new();
    // The search judges the sweep's speeds too: decide them as its probes.
    let decide = resolution.is_some();
    for &v in speeds {
        let sol = solve_length(model, &base, step_length(&base, v), &done, decide)?;
        done.push(sol);
        progress();
    }
    let Some(resolution) = resolution else {
        return Ok((done, None));
    };
    let known = (speeds.iter().zip(&done))
        .map(|(&v, sol)| probe_of(&base, v, sol, true))
        .collect();
    let mut probes: Vec<Solve> = Vec::new();
    let f = fastest_feasible(known, resolution, &mut |v| {
        let all: Vec<Solve> = done.iter().chain(&probes).cloned().collect();
        let sol = solve_length(model, &base, step_length(&base, v), &all, true)?;
        let p = probe_of(&base, v, &sol, false);
        probes.push(sol);
        progress();
        Ok(p)
    })?;
    Ok((done, Some(f)))
}

/// The task a speed asks for, to the library's resolution: 0.10 m/s x
/// 0.8 s is 0.08000000000000002 m, a task that `optimize --step-length
/// 0.08` and a library do not solve (and whose rounding floor measured
/// above the acceptable level where 0.08 m's did not).
fn step_length(base: &GaitSettings, v: f64) -> f64 {
    super::task::round_task(v * base.duration())
}

/// A judged speed of the search: feasible when solved to the tolerance and
/// trackable by the SEA robot; certified infeasible when no start is within
/// the legs' reach, phase 1 found it `locally_infeasible`, or solved to the
/// tolerance it breaks a SEA limit; else undecided.
fn probe_of(base: &GaitSettings, v: f64, sol: &Solve, from_sweep: bool) -> SpeedProbe {
    let reason = infeasible_because(sol, true);
    let p = sol.as_ref().ok().map(|(p, _)| p);
    let verdict = match p {
        _ if reason.is_none() => Verdict::Feasible,
        None => Verdict::Infeasible,
        Some(p) if p.status.is_converged() => Verdict::Infeasible,
        Some(p) if p.status == PrimitiveStatus::LocallyInfeasible => Verdict::Infeasible,
        Some(_) => Verdict::Undecided,
    };
    SpeedProbe {
        speed: v,
        step_length: step_length(base, v),
        feasible: verdict == Verdict::Feasible,
        verdict,
        status: p.map(|p| p.status),
        kkt: p.map(|p| p.kkt),
        reason,
        from_sweep,
    }
}

/// Runs the comparison at `speeds` [m/s] (SEA and rigid sweeps in parallel).
pub fn compare_actuation(
    model: &Model,
    base: &GaitSettings,
    speeds: &[f64],
    progress: &(dyn Fn() + Sync),
) -> Result<Comparison, LibraryError> {
    compare_actuation_with(model, base, speeds, None, progress)
}

/// [`compare_actuation`], and with `fastest = Some(resolution)` the
/// bisection for the fastest feasible speed of each actuation
/// (`library::fastest`) after its sweep.
pub fn compare_actuation_with(
    model: &Model,
    base: &GaitSettings,
    speeds: &[f64],
    fastest: Option<f64>,
    progress: &(dyn Fn() + Sync),
) -> Result<Comparison, LibraryError> {
    if speeds.is_empty() || speeds.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(LibraryError::BadOption {
            option: "--speeds",
            text: format!("{speeds:?}"),
            reason: "need at least one speed, each finite and >= 0".into(),
        });
    }
    base.validate()?;
    let run = |a| run_actuation(model, base, a, speeds, fastest, progress);
    let (sea, rigid) = rayon::join(|| run(Actuation::Sea), || run(Actuation::Rigid));
    let ((sea, f_sea), (rigid, f_rigid)) = (sea?, rigid?);
    let rows: Vec<CompareRow> = (speeds.iter().enumerate())
        .map(|(k, &v)| row(v, step_length(base, v), &sea[k], &rigid[k]))
        .collect();
    let fastest = |f: fn(&CompareRow) -> bool| {
        rows.iter()
            .filter(|r| f(r))
            .map(|r| r.speed)
            .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
    };
    let src = &model.sea().source;
    Ok(Comparison {
        sea: format!(
            "{} (sha256 {})",
            src.file,
            &src.sha256[..12.min(src.sha256.len())]
        ),
        stiffness_diagonal: std::array::from_fn(|i| model.sea().K[(i, i)]),
        motor_speed_limit: base.speed_fraction * model.sea().thetad_max,
        fastest_sea_feasible: fastest(|r| r.sea_feasible),
        fastest_rigid_feasible: fastest(|r| r.rigid_feasible),
        fastest_feasible_speed: f_sea
            .zip(f_rigid)
            .map(|(sea, rigid)| FastestBoth { sea, rigid }),
        rows,
    })
}

/// The numbers of one side of a row.
struct Side {
    status: PrimitiveStatus,
    kkt: f64,
    peak_speed: f64,
    peak_torque: f64,
    cost_motor: f64,
    cost_link: f64,
}

/// One side's numbers (None: no primitive).
fn side(sol: &Solve) -> Option<Side> {
    let (p, v) = sol.as_ref().ok()?;
    let (peak_speed, peak_torque, cost_motor, cost_link) = peaks(v);
    Some(Side {
        status: p.status,
        kkt: p.kkt,
        peak_speed,
        peak_torque,
        cost_motor,
        cost_link,
    })
}

/// The table row of one speed from its two solves.
fn row(speed: f64, step_length: f64, sea: &Solve, rigid: &Solve) -> CompareRow {
    let sea_reason = infeasible_because(sea, false);
    let rigid_reason = infeasible_because(rigid, false);
    let (s, r) = (side(sea), side(rigid));
    let (s, r) = (s.as_ref(), r.as_ref());
    let rigid_prim = rigid.as_ref().ok().map(|(p, _)| p);
    CompareRow {
        speed,
        step_length,
        sea_feasible: sea_reason.is_none(),
        rigid_feasible: rigid_reason.is_none(),
        sea_reason,
        rigid_reason,
        sea_status: s.map(|x| x.status),
        rigid_status: r.map(|x| x.status),
        sea_kkt: s.map(|x| x.kkt),
        rigid_kkt: r.map(|x| x.kkt),
        sea_peak_motor_speed: s.map(|x| x.peak_speed),
        rigid_peak_motor_speed: r.map(|x| x.peak_speed),
        sea_peak_motor_torque: s.map(|x| x.peak_torque),
        rigid_peak_motor_torque: r.map(|x| x.peak_torque),
        sea_cost: s.map(|x| x.cost_motor),
        sea_cost_link: s.map(|x| x.cost_link),
        rigid_cost_motor: r.map(|x| x.cost_motor),
        // The rigid optimum's own cost (its objective).
        rigid_cost_link: rigid_prim.map(|p| p.cost),
        rigid_breaks: rigid_prim.map_or(Vec::new(), |p| {
            breaks(p).into_iter().map(|(g, _)| g).collect()
        }),
    }
}

/// `comparison.csv` (an empty cell: no primitive at that speed).
pub fn comparison_csv(c: &Comparison) -> String {
    let mut s = String::from(
        "speed,step_length,sea_feasible,rigid_feasible,sea_peak_motor_speed,rigid_peak_motor_speed,sea_peak_motor_torque,rigid_peak_motor_torque,sea_cost,rigid_cost_motor,rigid_cost_link\n",
    );
    let e = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.6e}"));
    for r in &c.rows {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.speed,
            r.step_length,
            r.sea_feasible,
            r.rigid_feasible,
            e(r.sea_peak_motor_speed),
            e(r.rigid_peak_motor_speed),
            e(r.sea_peak_motor_torque),
            e(r.rigid_peak_motor_torque),
            e(r.sea_cost),
            e(r.rigid_cost_motor),
            e(r.rigid_cost_link)
        );
    }
    s
}

/// `comparison.svg`: peak motor speed over walking speed for both, with the limit.
pub fn comparison_svg(c: &Comparison) -> Result<String, String> {
    let lim = c.motor_speed_limit;
    let (v0, v1) = (
        c.rows.first().map_or(0.0, |r| r.speed),
        c.rows.last().map_or(1.0, |r| r.speed),
    );
    super::plot::line_chart(
        "Peak motor speed the SEA robot needs: SEA-optimal vs rigid-optimal",
        "walking speed [m/s]",
        "peak |thetad| [rad/s]",
        &[
            (
                "SEA-optimal".into(),
                (c.rows.iter())
                    .filter_map(|r| Some((r.speed, r.sea_peak_motor_speed?)))
                    .collect(),
            ),
            (
                "rigid-optimal on the SEA robot".into(),
                (c.rows.iter())
                    .filter_map(|r| Some((r.speed, r.rigid_peak_motor_speed?)))
                    .collect(),
            ),
            ("limit".into(), vec![(v0, lim), (v1, lim)]),
        ],
        &[],
    )
}
