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
use super::{LibraryError, Task};
use crate::gait::{Actuation, Curves, GaitSettings, Primitive, PrimitiveStatus, Verification, TAU};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// Attempts per speed, as a library build's default (`BuildSpec::max_attempts`).
const MAX_ATTEMPTS: usize = 3;

/// One speed of the comparison.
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
    /// Status of the SEA-optimal solve.
    pub sea_status: PrimitiveStatus,
    /// Status of the rigid-optimal solve (its own, rigid, constraints).
    pub rigid_status: PrimitiveStatus,
    /// Scaled KKT error the SEA-optimal solve ended at (beside its status:
    /// a marginal task's status can move with rounding-level changes).
    #[serde(default)]
    pub sea_kkt: f64,
    /// Scaled KKT error the rigid-optimal solve ended at.
    #[serde(default)]
    pub rigid_kkt: f64,
    /// Peak |thetad| of the SEA-optimal primitive [rad/s].
    pub sea_peak_motor_speed: f64,
    /// Peak |thetad| the SEA robot needs for the rigid-optimal primitive [rad/s].
    pub rigid_peak_motor_speed: f64,
    /// Peak |tau_m| of the SEA-optimal primitive [Nm].
    pub sea_peak_motor_torque: f64,
    /// Peak |tau_m| the SEA robot needs for the rigid-optimal primitive [Nm].
    pub rigid_peak_motor_torque: f64,
    /// `∫ tau_m^T tau_m dt` of the SEA-optimal primitive [Nm^2 s].
    pub sea_cost: f64,
    /// `∫ tau^T tau dt` of the SEA-optimal primitive [Nm^2 s] (>= the
    /// rigid optimum's, whose constraints are a subset).
    pub sea_cost_link: f64,
    /// `∫ tau_m^T tau_m dt` along the rigid-optimal primitive [Nm^2 s].
    pub rigid_cost_motor: f64,
    /// `∫ tau^T tau dt` of the rigid-optimal primitive (its own cost) [Nm^2 s].
    pub rigid_cost_link: f64,
    /// SEA limits the rigid primitive breaks (group names).
    pub rigid_breaks: Vec<String>,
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
}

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

/// Solves one actuation over all step lengths in order, each by the
/// library build's attempts (`attempt::solve_attempts`: warm starts from
/// the lengths solved so far, nearest first, carried to the new length by
/// the library's secant or shift; the default guess; the exact-curvature
/// retry; phase 1), so a task here ends as it would in a library.
fn sweep(
    model: &Model,
    base: &GaitSettings,
    a: Actuation,
    lengths: &[f64],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<(Primitive, Verification)>, LibraryError> {
    let base = GaitSettings {
        actuation: a,
        ..base.clone()
    };
    let mut out: Vec<(Primitive, Verification)> = Vec::new();
    for &l in lengths {
        let task = Task::new(l, 0.0);
        let s = super::build::task_settings(&base, &task);
        let solved = || {
            let mut v: Vec<Task> = (out.iter())
                .filter(|(p, _)| p.status.is_solved())
                .map(|(p, _)| Task::new(p.step_length, p.step_height))
                .collect();
            v.sort_by(|a, b| task.distance(a).total_cmp(&task.distance(b)));
            v
        };
        let load = |n: &Task, curves: &Curves| {
            let (p, _) = out
                .iter()
                .find(|(p, _)| n.same(&Task::new(p.step_length, 0.0)))?;
            p.free_vector(curves).ok()
        };
        let nb = Neighbours {
            solved: &solved,
            load: &load,
        };
        let o = solve_attempts(model, &s, task, MAX_ATTEMPTS, &nb, false)?;
        let best = o.best.ok_or_else(|| LibraryError::Task {
            task: task.label(),
            reason: o
                .last_err
                .unwrap_or_else(|| "no attempt could start".into()),
        })?;
        out.push((best.prim, best.ver));
        progress();
    }
    Ok(out)
}

/// Runs the comparison at `speeds` [m/s] (SEA and rigid sweeps in parallel).
pub fn compare_actuation(
    model: &Model,
    base: &GaitSettings,
    speeds: &[f64],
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
    // The task each speed asks for, to the library's resolution: 0.10 m/s
    // x 0.8 s is 0.08000000000000002 m, a task that `optimize
    // --step-length 0.08` and a library do not solve (and whose rounding
    // floor measured above the acceptable level where 0.08 m's did not).
    let lengths: Vec<f64> = speeds
        .iter()
        .map(|v| super::task::round_task(v * base.duration()))
        .collect();
    let (sea, rigid) = rayon::join(
        || sweep(model, base, Actuation::Sea, &lengths, progress),
        || sweep(model, base, Actuation::Rigid, &lengths, progress),
    );
    let (sea, rigid) = (sea?, rigid?);
    let mut rows = Vec::new();
    for (k, &v) in speeds.iter().enumerate() {
        let (ps, vs) = &sea[k];
        let (pr, vr) = &rigid[k];
        let (s_speed, s_torque, s_cost, s_link) = peaks(vs);
        let (r_speed, r_torque, r_cost, _) = peaks(vr);
        let breaks: Vec<String> = pr
            .sea_limits_broken
            .iter()
            .filter(|g| g.worst > 0.0)
            .map(|g| g.group.name().to_string())
            .collect();
        rows.push(CompareRow {
            speed: v,
            step_length: lengths[k],
            sea_feasible: ps.status.is_solved(),
            rigid_feasible: pr.status.is_solved() && breaks.is_empty(),
            sea_status: ps.status,
            rigid_status: pr.status,
            sea_kkt: ps.kkt,
            rigid_kkt: pr.kkt,
            sea_peak_motor_speed: s_speed,
            rigid_peak_motor_speed: r_speed,
            sea_peak_motor_torque: s_torque,
            rigid_peak_motor_torque: r_torque,
            sea_cost: s_cost,
            sea_cost_link: s_link,
            rigid_cost_motor: r_cost,
            rigid_cost_link: pr.cost,
            rigid_breaks: breaks,
        });
    }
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
        rows,
    })
}

/// `comparison.csv`.
pub fn comparison_csv(c: &Comparison) -> String {
    let mut s = String::from(
        "speed,step_length,sea_feasible,rigid_feasible,sea_peak_motor_speed,rigid_peak_motor_speed,sea_peak_motor_torque,rigid_peak_motor_torque,sea_cost,rigid_cost_motor,rigid_cost_link\n",
    );
    for r in &c.rows {
        s += &format!(
            "{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
            r.speed,
            r.step_length,
            r.sea_feasible,
            r.rigid_feasible,
            r.sea_peak_motor_speed,
            r.rigid_peak_motor_speed,
            r.sea_peak_motor_torque,
            r.rigid_peak_motor_torque,
            r.sea_cost,
            r.rigid_cost_motor,
            r.rigid_cost_link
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
                c.rows
                    .iter()
                    .map(|r| (r.speed, r.sea_peak_motor_speed))
                    .collect(),
            ),
            (
                "rigid-optimal on the SEA robot".into(),
                c.rows
                    .iter()
                    .map(|r| (r.speed, r.rigid_peak_motor_speed))
                    .collect(),
            ),
            ("limit".into(), vec![(v0, lim), (v1, lim)]),
        ],
        &[],
    )
}
