//! The paper's walking experiments (`seawalk experiment NAME`): each writes
//! `DIR/metrics.json` (`fell`, `distance_m`, `duration_s`, `status` and its
//! own figures), the main run's files (`log.csv` with the `simulate`
//! columns, plots, animation) and, for several runs, one subdirectory each.
use super::error::WalkError;
use super::output::write_walk;
use super::run::{run_walk, WalkResult, WalkSpec, WalkStatus};
use crate::gait::{verify, Curves, PowerModel, Primitive};
use crate::model::{Model, Vec6};
use crate::sim::simulation::{Progress, Recording};
use serde_json::{json, Value};
use std::path::Path;

/// The paper's cost of transport at 0.175 m/s (link, mechanical, electrical).
pub const PAPER_COT: [f64; 3] = [0.13, 1.21, 3.16];

/// Which experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// Flat ground, 18 m (3 m with `quick`).
    Flat,
    /// Push recovery table.
    Push,
    /// The unmodelled see-saw obstacle.
    Seesaw,
}

/// Options shared by the experiments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentOptions {
    /// Shortened runs (tests, the demo).
    pub quick: bool,
    /// Seed of the sensor noise where an experiment uses noise.
    pub seed: u64,
    /// Step adaptation (heuristic (17) and the step planner) on.
    pub adaptation: bool,
}

/// Steps for `distance` \[m\] with step length `l` \[m\].
pub fn steps_for(distance: f64, l: f64) -> usize {
    (distance / l).ceil().max(1.0) as usize
}

/// The primitive's own cost of transport on its 1 ms verification grid
/// (the optimiser's figures, beside the simulator's).
pub fn primitive_cot(model: &Model, p: &Primitive) -> Result<super::cot::Cot, WalkError> {
    let curves = Curves::new(&p.settings).map_err(|e| WalkError::Primitive {
        reason: e.to_string(),
    })?;
    let v = verify(model, &p.settings, &curves, &p.coefficients());
    let mut acc = super::cot::CotAccumulator::new(PowerModel::default());
    let n = v.samples.len();
    for (i, s) in v.samples.iter().enumerate() {
        // Trapezoid on the closed grid: the end points count half.
        let dt = if i == 0 || i + 1 == n { 0.5e-3 } else { 1e-3 };
        let qd = Vec6::from_fn(|j, _| s.out[crate::gait::YD + 3 + j]);
        let tau = Vec6::from_fn(|j, _| s.out[crate::gait::TAU + j]);
        let thetad = Vec6::from_column_slice(&s.thetad);
        let tau_m = Vec6::from_column_slice(&s.tau_m);
        acc.add(dt, &qd, &tau, &thetad, &tau_m);
    }
    Ok(acc.cot(model.total_mass(), model.gravity_accel(), p.step_length))
}

fn base_metrics(r: &WalkResult) -> Value {
    let m = &r.metrics;
    json!({
        "status": m.status,
        "fell": m.status != WalkStatus::Completed,
        "reason": m.reason,
        "distance_m": m.distance_m,
        "duration_s": m.duration_s,
    })
}

/// `flat`: walk 18 m (3 m quick) on flat ground; CoT beside the paper's and
/// the optimiser's, CoM tracking error, Fig. 7/8 plots.
pub fn flat(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let distance = if o.quick { 3.0 } else { 18.0 };
    let mut spec = WalkSpec::flat("flat", steps_for(distance, p.step_length));
    spec.walk.heuristic = o.adaptation;
    let mut r = run_walk(model, p, &spec, Recording::Memory, progress)?;
    write_walk(&mut r, dir)?;
    let mut m = base_metrics(&r);
    let own = primitive_cot(model, p)?;
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("flat"));
    v.insert(
        "speed_m_s".into(),
        json!(p.step_length / (p.timing.t_ssp + p.timing.t_dsp)),
    );
    v.insert("steps".into(), json!(spec.steps));
    v.insert("touchdowns".into(), json!(r.metrics.touchdowns));
    if let Some(c) = r.metrics.cot {
        v.insert("cot_link".into(), json!(c.cot_link));
        v.insert("cot_mech".into(), json!(c.cot_mech));
        v.insert("cot_elec".into(), json!(c.cot_elec));
        v.insert("cot_distance_m".into(), json!(c.distance_m));
    }
    v.insert(
        "cot_paper".into(),
        json!({"cot_link": PAPER_COT[0], "cot_mech": PAPER_COT[1], "cot_elec": PAPER_COT[2]}),
    );
    v.insert(
        "cot_optimiser".into(),
        json!({"cot_link": own.cot_link, "cot_mech": own.cot_mech, "cot_elec": own.cot_elec}),
    );
    v.insert("com_error_rms_m".into(), json!(r.metrics.com_error_rms_m));
    v.insert("com_error_max_m".into(), json!(r.metrics.com_error_max_m));
    v.insert("max_pitch_rad".into(), json!(r.metrics.max_pitch_rad));
    v.insert("wall_s".into(), json!(r.metrics.wall_s));
    Ok(m)
}

/// Paths of the `null`s in `v` (serde_json writes NaN and infinity as `null`).
pub fn null_paths(v: &Value) -> Vec<String> {
    fn walk(v: &Value, path: &str, out: &mut Vec<String>) {
        match v {
            Value::Null => out.push(path.to_string()),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{path}[{i}]"), out);
                }
            }
            Value::Object(o) => {
                for (k, x) in o {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(x, &p, out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

/// A metrics object with non-finite numbers says so: `"non_finite"` lists
/// their paths and a `completed` status becomes `diverged` (the run is a
/// result, never a panic or a missing file).
pub fn mark_non_finite(m: &mut Value) {
    let bad = null_paths(m);
    if bad.is_empty() {
        return;
    }
    if let Some(o) = m.as_object_mut() {
        if o.get("status") == Some(&json!("completed")) {
            o.insert("status".into(), json!("diverged"));
            o.insert("fell".into(), json!(true));
        }
        o.insert("non_finite".into(), json!(bad));
    }
}

/// Where in the gait a push starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PushPhase {
    /// Centred on the middle of a single support.
    MidSsp,
    /// Centred on the middle of a double support.
    Dsp,
}

/// Step (1-based, after the start) whose phase is pushed.
pub const PUSH_STEP: usize = 3;
/// Steps walked in a push run.
pub const PUSH_RUN_STEPS: usize = 8;
/// Push duration \[s\] (the issue's 0.1 s at the trunk).
pub const PUSH_DURATION_S: f64 = 0.1;

/// Start time of a push centred on `phase` of step [`PUSH_STEP`].
pub fn push_start(
    p: &Primitive,
    phase: PushPhase,
    settings: &super::pattern::PatternSettings,
) -> f64 {
    let step0 = settings.hold_s
        + 2.0 * p.timing.t_dsp
        + (PUSH_STEP - 1) as f64 * (p.timing.t_ssp + p.timing.t_dsp);
    let centre = match phase {
        PushPhase::MidSsp => step0 + 0.5 * p.timing.t_ssp,
        PushPhase::Dsp => step0 + p.timing.t_ssp + 0.5 * p.timing.t_dsp,
    };
    centre - 0.5 * PUSH_DURATION_S
}

/// One push run: does the robot survive `impulse` \[N s\] (signed, forward positive)?
pub fn push_run(
    model: &Model,
    p: &Primitive,
    phase: PushPhase,
    impulse: f64,
    adaptation: bool,
) -> Result<WalkResult, WalkError> {
    let mut spec = WalkSpec::flat("push", PUSH_RUN_STEPS);
    spec.walk.heuristic = adaptation;
    spec.pushes.push(crate::sim::scene::Push {
        start_s: push_start(p, phase, &spec.pattern),
        duration_s: PUSH_DURATION_S,
        force_n: impulse / PUSH_DURATION_S,
        force_z_n: 0.0,
        offset_m: 0.0,
    });
    run_walk(model, p, &spec, Recording::Off, &mut |_| {})
}

/// Largest impulse magnitude \[N s\] survived in `direction` (+1 forward,
/// -1 backward), by bisection to `resolution` between 0 and `max`.
pub fn max_impulse(
    model: &Model,
    p: &Primitive,
    phase: PushPhase,
    direction: f64,
    adaptation: bool,
    max: f64,
    resolution: f64,
) -> Result<f64, WalkError> {
    let survives = |j: f64| -> Result<bool, WalkError> {
        let r = push_run(model, p, phase, direction * j, adaptation)?;
        Ok(r.metrics.status == WalkStatus::Completed)
    };
    if survives(max)? {
        return Ok(max);
    }
    let (mut lo, mut hi) = (0.0, max);
    while hi - lo > resolution {
        let mid = 0.5 * (lo + hi);
        if survives(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// `push`: the largest survived push (0.1 s at the trunk) mid-SSP and in
/// DSP, forward and backward, with and without step adaptation, by
/// bisection to 0.5 N s (2 N s quick); then the main run (the largest
/// forward mid-SSP push survived with adaptation) is written to `dir`.
pub fn push(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let (max, res) = if o.quick { (48.0, 2.0) } else { (64.0, 0.5) };
    let mut rows = Vec::new();
    let cases = [
        (PushPhase::MidSsp, 1.0),
        (PushPhase::MidSsp, -1.0),
        (PushPhase::Dsp, 1.0),
        (PushPhase::Dsp, -1.0),
    ];
    let total = (cases.len() * 2) as f64;
    let mut done = 0.0;
    for (phase, dir_sign) in cases {
        for adaptation in [false, true] {
            let j = max_impulse(model, p, phase, dir_sign, adaptation, max, res)?;
            rows.push(json!({
                "phase": phase,
                "direction": if dir_sign > 0.0 { "forward" } else { "backward" },
                "adaptation": adaptation,
                "max_impulse_ns": j,
            }));
            done += 1.0;
            progress(Progress {
                t: done,
                duration: total,
            });
        }
    }
    let best = rows
        .iter()
        .find(|r| {
            r["phase"] == json!("mid_ssp") && r["direction"] == "forward" && r["adaptation"] == true
        })
        .and_then(|r| r["max_impulse_ns"].as_f64())
        .unwrap_or(0.0);
    let mut main = push_run(model, p, PushPhase::MidSsp, best, true)?;
    write_walk(&mut main, dir)?;
    let svg = push_svg(&rows).map_err(|e| WalkError::File {
        file: dir.join("push.svg").display().to_string(),
        reason: e,
    })?;
    crate::util::write_atomic(&dir.join("push.svg"), svg.as_bytes()).map_err(|e| {
        WalkError::File {
            file: dir.join("push.svg").display().to_string(),
            reason: e.to_string(),
        }
    })?;
    let mut m = base_metrics(&main);
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("push"));
    v.insert("push_duration_s".into(), json!(PUSH_DURATION_S));
    v.insert("resolution_ns".into(), json!(res));
    v.insert("search_max_ns".into(), json!(max));
    v.insert("main_run_impulse_ns".into(), json!(best));
    v.insert("rows".into(), json!(rows));
    Ok(m)
}

/// Bar chart of the push table: one group per phase and direction, with and
/// without adaptation.
pub fn push_svg(rows: &[Value]) -> Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let top = rows
            .iter()
            .filter_map(|r| r["max_impulse_ns"].as_f64())
            .fold(1.0_f64, f64::max);
        let n = rows.len();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "largest survived push, 0.1 s at the trunk [N s]",
                ("sans-serif", 16),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n as f64, 0.0..top * 1.15)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, r) in rows.iter().enumerate() {
            let j = r["max_impulse_ns"].as_f64().unwrap_or(0.0);
            let adapt = r["adaptation"] == json!(true);
            let c = if adapt { BLUE } else { RED };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(i as f64 + 0.15, 0.0), (i as f64 + 0.85, j)],
                    c.filled(),
                )))
                .map_err(|e| e.to_string())?;
            let label = format!(
                "{} {} {}",
                r["phase"].as_str().unwrap_or(""),
                if r["direction"] == "forward" {
                    "fwd"
                } else {
                    "back"
                },
                if adapt { "adapt" } else { "bal." }
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (i as f64 + 0.1, j + top * 0.04),
                    ("sans-serif", 11),
                )))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The see-saw obstacle of Fig. 1 (as `scenes/seesaw_obstacle.toml`): a
/// 50 mm block at x = 0.5 m, then a plank on a pivot at 100 mm that tips
/// forward under the robot; neither the planner nor the controller knows it.
pub const SEESAW_SCENE: &str = r#"
[terrain]
points = [
  [-5.0, 0.0], [0.5, 0.0], [0.5, 0.05], [0.85, 0.05], [0.85, 0.06],
  [1.0, 0.06], [1.0, 0.0], [8.0, 0.0],
]

[[seesaw]]
pivot = [1.45, 0.08]
back = 0.55
front = 0.45
thickness = 0.04
top = 0.02
mass = 8.0
damping = 0.5
"#;

/// Extra swing height at mid-swing on the see-saw walk \[m\]: the optimal
/// primitive clears the ground by 20 mm, the block is 50 mm high.
pub const SEESAW_SWING_LIFT_M: f64 = 0.07;

/// x where the see-saw obstacle ends (the plank's front end) \[m\].
pub const SEESAW_END_X: f64 = 1.9;

/// `seesaw`: walk from 0.6 m before the obstacle to 1 m past its end.
pub fn seesaw(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let start_x = -0.1;
    let end = SEESAW_END_X + if o.quick { 0.3 } else { 1.0 };
    let mut spec = WalkSpec::flat("seesaw", steps_for(end - start_x, p.step_length));
    spec.scene_toml = SEESAW_SCENE.to_string();
    spec.start_x = start_x;
    spec.walk.heuristic = o.adaptation;
    spec.pattern.swing_lift_m = SEESAW_SWING_LIFT_M;
    let mut r = run_walk(model, p, &spec, Recording::Memory, progress)?;
    write_walk(&mut r, dir)?;
    let y_end = crate::model::Vec9::from_column_slice(&r.outcome.final_y);
    let com_end = model.com(&y_end)[0];
    let mut m = base_metrics(&r);
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("seesaw"));
    v.insert("obstacle_end_x".into(), json!(SEESAW_END_X));
    v.insert("final_com_x".into(), json!(com_end));
    v.insert(
        "crossed".into(),
        json!(r.metrics.status == WalkStatus::Completed && com_end > SEESAW_END_X),
    );
    v.insert("max_com_error_m".into(), json!(r.metrics.com_error_max_m));
    v.insert("max_pitch_rad".into(), json!(r.metrics.max_pitch_rad));
    v.insert(
        "seesaw_angle_end_rad".into(),
        json!(r.outcome.seesaw_angles_rad),
    );
    v.insert("touchdowns".into(), json!(r.metrics.touchdowns));
    Ok(m)
}
