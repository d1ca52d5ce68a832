//! `seawalk experiment push`: the push-recovery table, by a scan of impulses.
use super::runs::walk_into;
use super::{base_metrics, ExperimentOptions};
use crate::gait::Primitive;
use crate::model::Model;
use crate::sim::simulation::{Progress, Recording};
use crate::walk::error::WalkError;
use crate::walk::run::{run_walk, WalkResult, WalkSpec, WalkStatus};
use serde_json::{json, Value};
use std::path::Path;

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
/// Push duration \[s\] (the 0.1 s at the trunk).
pub const PUSH_DURATION_S: f64 = 0.1;

/// Start time of a push centred on `phase` of step [`PUSH_STEP`].
pub fn push_start(
    p: &Primitive,
    phase: PushPhase,
    settings: &crate::walk::pattern::PatternSettings,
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

/// The walk of a push run: `impulse` \[N s\] (signed, forward positive)
/// in `phase` of step [`PUSH_STEP`].
pub fn push_spec(p: &Primitive, phase: PushPhase, impulse: f64) -> WalkSpec {
    let mut spec = WalkSpec::flat("push", PUSH_RUN_STEPS);
    spec.pushes.push(crate::sim::scene::Push {
        start_s: push_start(p, phase, &spec.pattern),
        duration_s: PUSH_DURATION_S,
        force_n: impulse / PUSH_DURATION_S,
        force_z_n: 0.0,
        offset_m: 0.0,
    });
    spec
}

/// Step adaptation of a push run on or off: the heuristic (17), the MPC
/// re-plan, the load transfer from the measured touchdown (an adapted
/// step often lands early, and the primitive would keep the load on the
/// rear foot until `t_ssp`; measured with the planner and the heuristic:
/// mid-SSP forward 8.5 -> 11.5 N s, DSP backward 9.5 -> 11.5), and a plan
/// from the measured CoM state as soon as a push is detected in the double
/// support (capture-point error against the plan above 15 mm,
/// `ReplanSettings::mid_step_dsp_only`): a DSP push comes after that
/// touchdown's plan, and without it nothing re-plans until the next
/// touchdown (lowest ratio to balancing alone over the table 1.00 -> 1.18
/// at push offsets 0 and +0.03 s; docs/walking.md). The other experiments
/// leave both off (the see-saw with the load transfer fell earlier, CoM x
/// 0.63 m instead of 0.76; the DSP plans were not measured there).
pub fn set_push_adaptation(spec: &mut WalkSpec, on: bool) {
    spec.walk.set_adaptation(on);
    spec.pattern.early_load_transfer = on;
    let r = &mut spec.walk.replan_settings;
    r.mid_step = on;
    r.mid_step_dsp_only = on;
}

/// The walk of one run of the push table: [`push_spec`] with
/// [`set_push_adaptation`]. The scan, single runs and the logged main run
/// all build it here, so they are the same walk.
pub fn push_table_spec(
    p: &Primitive,
    phase: PushPhase,
    impulse: f64,
    adaptation: bool,
) -> WalkSpec {
    let mut spec = push_spec(p, phase, impulse);
    set_push_adaptation(&mut spec, adaptation);
    spec
}

/// One push run: does the robot survive `impulse` \[N s\] (signed, forward positive)?
pub fn push_run(
    model: &Model,
    p: &Primitive,
    phase: PushPhase,
    impulse: f64,
    adaptation: bool,
) -> Result<WalkResult, WalkError> {
    let spec = push_table_spec(p, phase, impulse, adaptation);
    run_walk(model, p, &spec, Recording::Off, &mut |_| {})
}

/// What a scan of push impulses found: survival is not monotone in the
/// impulse (a larger push can be survived where a smaller one falls), so
/// the figure is the largest impulse up to which *every* scanned impulse
/// survives, and a bisection would land on whichever island it meets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpulseScan {
    /// Every impulse `step, 2 step, ..` up to this one survived \[N s\]
    /// (0 when the first fell; `max` when none fell).
    pub survived_to: f64,
    /// The first scanned impulse that fell \[N s\], if any up to `max`.
    pub first_fall: Option<f64>,
}

/// [`scan_impulse`] of the push row `phase` and `direction` (+1 forward,
/// -1 backward), with step adaptation on or off.
pub fn max_impulse(
    model: &Model,
    p: &Primitive,
    phase: PushPhase,
    direction: f64,
    adaptation: bool,
    max: f64,
    step: f64,
) -> Result<ImpulseScan, WalkError> {
    scan_impulse(model, p, max, step, &|j| {
        push_table_spec(p, phase, direction * j, adaptation)
    })
}

/// Walks `spec(j)` for `j = step, 2 step, ..` up to `max` and stops at the
/// first that is not completed: the scan behind [`max_impulse`], open to
/// other controller settings.
pub fn scan_impulse(
    model: &Model,
    p: &Primitive,
    max: f64,
    step: f64,
    spec: &dyn Fn(f64) -> WalkSpec,
) -> Result<ImpulseScan, WalkError> {
    if !(step > 0.0 && max >= step) {
        return Err(WalkError::Scene {
            reason: format!(
                "push scan: step {step} N s must be positive and at most max {max} N s"
            ),
        });
    }
    let n = (max / step + 1e-9).floor() as usize;
    for k in 1..=n {
        let j = k as f64 * step;
        let r = run_walk(model, p, &spec(j), Recording::Off, &mut |_| {})?;
        if r.metrics.status != WalkStatus::Completed {
            return Ok(ImpulseScan {
                survived_to: j - step,
                first_fall: Some(j),
            });
        }
    }
    Ok(ImpulseScan {
        survived_to: n as f64 * step,
        first_fall: None,
    })
}

/// Scan step of the push table \[N s\] (the 0.5 N s) and of the
/// quick variant (the demo's; coarser, so its figure is a lower bound of
/// the full scan's only where the two grids agree).
pub const SCAN_STEP_NS: [f64; 2] = [0.5, 2.0];
/// Largest impulse scanned \[N s\] (full, quick).
pub const SCAN_MAX_NS: [f64; 2] = [64.0, 48.0];

/// `push`: for each of mid-SSP and DSP, forward and backward, with and
/// without step adaptation, the largest push (0.1 s at the trunk) up to
/// which every impulse on a 0.5 N s grid is survived (2 N s quick; a scan,
/// because survival is not monotone); then the main run (that figure for
/// the forward mid-SSP push with adaptation) is written to `dir`.
pub fn push(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let q = usize::from(o.quick);
    let (max, res) = (SCAN_MAX_NS[q], SCAN_STEP_NS[q]);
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
            let scan = max_impulse(model, p, phase, dir_sign, adaptation, max, res)?;
            let mut row = json!({
                "phase": phase,
                "direction": if dir_sign > 0.0 { "forward" } else { "backward" },
                "adaptation": adaptation,
                "max_impulse_ns": scan.survived_to,
            });
            if let Some(f) = scan.first_fall {
                row["first_fall_ns"] = json!(f);
            }
            rows.push(row);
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
    // The very run the scan judged (its adaptation includes the early load
    // transfer), so the logged run replays the table's figure.
    let spec = push_table_spec(p, PushPhase::MidSsp, best, true);
    let main = walk_into(model, p, spec, true, dir, &mut |_| {})?;
    super::runs::write_svg(dir, "push.svg", push_svg(&rows))?;
    let mut m = base_metrics(&main);
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("push"));
    v.insert("push_duration_s".into(), json!(PUSH_DURATION_S));
    v.insert("search".into(), json!("scan"));
    v.insert("resolution_ns".into(), json!(res));
    v.insert("search_max_ns".into(), json!(max));
    v.insert("main_run_impulse_ns".into(), json!(best));
    v.insert("rows".into(), json!(rows));
    Ok(m)
}

/// Bar chart of the push table: one bar per phase, direction and
/// adaptation (blue with, red without).
pub fn push_svg(rows: &[Value]) -> Result<String, String> {
    let bars: Vec<super::runs::Bar> = rows
        .iter()
        .map(|r| {
            let adapt = r["adaptation"] == json!(true);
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
            (label, r["max_impulse_ns"].as_f64().unwrap_or(0.0), adapt)
        })
        .collect();
    super::runs::bars_svg(
        "every push up to this survived, 0.1 s at the trunk [N s]",
        &bars,
    )
}
