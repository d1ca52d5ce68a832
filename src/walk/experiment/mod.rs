//! The paper's walking experiments (`seawalk experiment NAME`): each writes
//! `DIR/metrics.json` (`fell`, `distance_m`, `duration_s`, `status` and its
//! own figures), the main run's files (`log.csv` with the `simulate`
//! columns, plots, animation) and, for several runs, one subdirectory each.
mod flat;
mod mismatch;
mod push;
pub mod runs;
mod seesaw;
mod speed;

pub use flat::{
    fast, flat, flat_library, library_walk_into, FAST_RUN_S, FAST_SPEED_M_S, PREDICT_GRID_M,
};
pub use mismatch::{mismatch, mismatch_over, noise_toml, CASES, MAIN_CASE, MASS_ERROR};
pub use push::{
    max_impulse, push, push_run, push_spec, push_start, push_svg, push_table_spec, scan_impulse,
    set_push_adaptation, ImpulseScan, PushPhase, PUSH_DURATION_S, PUSH_RUN_STEPS, PUSH_STEP,
    SCAN_MAX_NS, SCAN_STEP_NS,
};
pub use seesaw::{
    seesaw, seesaw_spec, SEESAW_END_X, SEESAW_SCENE, SEESAW_START_X, SEESAW_SWING_LIFT_M,
};
pub use speed::{
    change_schedule, primitive_speed, speed, speed_change, speed_over, speed_svg, CHANGE_STEP_M,
    PAPER_RIGID_LIMIT_M_S, SPEED_RUN_S,
};

use super::error::WalkError;
use super::run::{WalkResult, WalkStatus};
use crate::gait::{verify, Curves, PowerModel, Primitive};
use crate::model::{Model, Vec6};
use serde_json::{json, Value};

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
    /// SEA-optimal vs rigid-optimal primitives over speed.
    Speed,
    /// Plant masses ±10 % and sensor noise.
    Mismatch,
    /// A walk from the library changing speed.
    SpeedChange,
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

/// Distance of the flat and mismatch walks \[m\] (the paper's 18 m).
pub const WALK_DISTANCE_M: f64 = 18.0;
/// The same with `quick` \[m\]: a few steps past the start transient.
pub const QUICK_WALK_DISTANCE_M: f64 = 3.0;

impl ExperimentOptions {
    /// Distance of the flat and mismatch walks under these options \[m\].
    pub fn walk_distance(&self) -> f64 {
        if self.quick {
            QUICK_WALK_DISTANCE_M
        } else {
            WALK_DISTANCE_M
        }
    }
}

/// Steps for `distance` \[m\] with step length `l` \[m\].
pub fn steps_for(distance: f64, l: f64) -> usize {
    (distance / l).ceil().max(1.0) as usize
}

/// The primitive's own cost of transport on its 1 ms verification grid
/// (the optimiser's figures, beside the simulator's).
pub fn primitive_cot(model: &Model, p: &Primitive) -> Result<crate::walk::cot::Cot, WalkError> {
    let curves = Curves::new(&p.settings).map_err(|e| WalkError::Primitive {
        reason: e.to_string(),
    })?;
    let v = verify(model, &p.settings, &curves, &p.coefficients());
    let mut acc = crate::walk::cot::CotAccumulator::new(PowerModel::default());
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

pub(crate) fn base_metrics(r: &WalkResult) -> Value {
    let m = &r.metrics;
    json!({
        "status": m.status,
        "fell": m.status != WalkStatus::Completed,
        "reason": m.reason,
        "distance_m": m.distance_m,
        "duration_s": m.duration_s,
    })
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

/// Sets `key` in a metrics object only when `value` is known. A null in
/// metrics marks a non-finite number ([`mark_non_finite`]), so an unknown
/// value is an absent key, never a null.
pub fn set_known<T: serde::Serialize>(m: &mut Value, key: &str, value: Option<T>) {
    if let Some(v) = value {
        m[key] = json!(v);
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_value_is_absent_and_does_not_mark_the_run_diverged() {
        let mut m = json!({"status": "completed", "fell": false});
        set_known(&mut m, "binding_group", None::<String>);
        set_known(&mut m, "primitive_status", Some("max_iterations"));
        mark_non_finite(&mut m);
        assert_eq!(m["status"], "completed");
        assert!(m.get("binding_group").is_none());
        assert_eq!(m["primitive_status"], "max_iterations");
        m["x"] = json!(f64::NAN);
        mark_non_finite(&mut m);
        assert_eq!(m["status"], "diverged");
    }
}
