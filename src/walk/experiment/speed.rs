//! `seawalk experiment speed`: the fastest speed walked for 10 s without
//! falling, with the SEA-optimal primitives against the rigid-optimal ones
//! (each from its own library over step length), both tracked by the same
//! SEA robot and walking controller. The paper: the rigid-optimal
//! trajectories fail on the SEA robot above 0.1 m/s.
use super::runs::{walk_into, walk_into_sub, write_svg};
use super::{base_metrics, set_known, ExperimentOptions};
use crate::gait::{Actuation, Primitive};
use crate::library::{Library, Task};
use crate::model::Model;
use crate::sim::simulation::Progress;
use crate::walk::error::WalkError;
use crate::walk::run::{WalkSpec, WalkStatus};
use serde_json::{json, Value};
use std::path::Path;

/// Walking time of each run \[s\] (the 10 s; 4 s quick).
pub const SPEED_RUN_S: f64 = 10.0;
/// The paper's fastest speed of the rigid-optimal trajectories on the SEA robot \[m/s\].
pub const PAPER_RIGID_LIMIT_M_S: f64 = 0.1;

/// The speed of a primitive \[m/s\]: step length over step time.
pub fn primitive_speed(p: &Primitive) -> f64 {
    p.step_length / (p.timing.t_ssp + p.timing.t_dsp)
}

fn lib_err(e: crate::library::LibraryError) -> WalkError {
    WalkError::Primitive {
        reason: e.to_string(),
    }
}

/// The step lengths (> 0) solved in either library, ascending.
fn step_lengths(libs: &[&Library]) -> Vec<f64> {
    let mut v: Vec<f64> = libs
        .iter()
        .flat_map(|l| l.solved().map(|e| e.step_length))
        .filter(|l| *l > 1e-6)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v
}

/// Runs the speed table (see the module doc) into `dir`: one subdirectory
/// per run (`sea_L0.140`, `rigid_L0.140`, ...), `speed.csv`, `speed.svg`,
/// and the fastest completed SEA run as the main run.
pub fn speed(
    model: &Model,
    sea: &Library,
    rigid: &Library,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let run_s = if o.quick { 4.0 } else { SPEED_RUN_S };
    speed_over(model, [sea, rigid], o, run_s, dir, progress)
}

/// [`speed`] with runs of `run_s` \[s\] of steps (shortened tests).
pub fn speed_over(
    model: &Model,
    [sea, rigid]: [&Library; 2],
    o: &ExperimentOptions,
    run_s: f64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let lengths = step_lengths(&[sea, rigid]);
    let total = (2 * lengths.len()) as f64;
    let mut rows = Vec::new();
    let mut best: Option<(f64, Primitive)> = None;
    for (k, &l) in lengths.iter().enumerate() {
        for (a, lib) in [(Actuation::Sea, sea), (Actuation::Rigid, rigid)] {
            let entry = lib.entry(Task::new(l, 0.0));
            let solved = entry.is_some_and(|e| e.is_solved());
            let mut row = json!({"actuation": a.as_str(), "step_length_m": l});
            // How the library's task ended (`solved_acceptable` is walked
            // like `solved`); for a missing primitive, which group bound.
            set_known(
                &mut row,
                "primitive_status",
                entry.map(|e| e.status.as_str()),
            );
            if !solved {
                row["status"] = json!("no_primitive");
                if entry.is_none() {
                    row["reason"] = json!("the library has no task at this step length");
                }
                let stored = entry.and_then(|_| lib.primitive(Task::new(l, 0.0)).ok());
                set_known(
                    &mut row,
                    "binding_group",
                    stored.and_then(|p| p.binding_group),
                );
                row["fell"] = json!(true);
                row["speed_m_s"] = json!(l / sea.settings_for(Task::new(l, 0.0)).duration());
            } else {
                let p = lib.primitive(Task::new(l, 0.0)).map_err(lib_err)?;
                let v = primitive_speed(&p);
                let steps = (run_s / (p.timing.t_ssp + p.timing.t_dsp)).ceil() as usize;
                let spec = WalkSpec::flat("speed", steps);
                let sub = format!("{}_L{l:.3}", a.as_str());
                let (r, sub_row) = walk_into_sub(model, &p, spec, o.adaptation, dir, &sub)?;
                row = merge(row, sub_row);
                row["speed_m_s"] = json!(v);
                row["dir"] = json!(sub);
                let ok = r.metrics.status == WalkStatus::Completed;
                if a == Actuation::Sea && ok && best.as_ref().map_or(true, |b| v > b.0) {
                    best = Some((v, p));
                }
            }
            rows.push(row);
            progress(Progress {
                t: (2 * k + usize::from(a == Actuation::Rigid) + 1) as f64,
                duration: total,
            });
        }
    }
    let fastest = |a: &str| {
        rows.iter()
            .filter(|r| r["actuation"] == a && r["status"] == "completed")
            .filter_map(|r| r["speed_m_s"].as_f64())
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    };
    let (fastest_sea, fastest_rigid) = (fastest("sea"), fastest("rigid"));
    write_svg(dir, "speed.svg", speed_svg(&rows, run_s))?;
    write_csv(dir, &rows)?;
    // The main run: the fastest SEA walk, with full-rate logs.
    let mut m = match best {
        Some((_, p)) => {
            let steps = (run_s / (p.timing.t_ssp + p.timing.t_dsp)).ceil() as usize;
            let spec = WalkSpec::flat("speed", steps);
            base_metrics(&walk_into(model, &p, spec, o.adaptation, dir, progress)?)
        }
        None => json!({"status": "fell", "fell": true, "reason": "no SEA primitive walked",
                       "distance_m": 0.0, "duration_s": 0.0}),
    };
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("speed"));
    v.insert("run_s".into(), json!(run_s));
    // No run of an actuation walked: the field is absent, not a null (a
    // null marks a non-finite number, `mark_non_finite`).
    for (key, fastest) in [
        ("fastest_sea_m_s", fastest_sea),
        ("fastest_rigid_m_s", fastest_rigid),
    ] {
        if let Some(x) = fastest {
            v.insert(key.into(), json!(x));
        }
    }
    v.insert("paper_rigid_limit_m_s".into(), json!(PAPER_RIGID_LIMIT_M_S));
    v.insert("sea_library".into(), json!(sea.dir().display().to_string()));
    v.insert(
        "rigid_library".into(),
        json!(rigid.dir().display().to_string()),
    );
    v.insert("rows".into(), json!(rows));
    Ok(m)
}

fn merge(mut a: Value, b: Value) -> Value {
    if let (Some(a), Value::Object(b)) = (a.as_object_mut(), b) {
        a.extend(b);
    }
    a
}

fn write_csv(dir: &Path, rows: &[Value]) -> Result<(), WalkError> {
    let mut csv = String::from(
        "actuation,step_length_m,speed_m_s,status,distance_m,duration_s,cot_mech,cot_elec\n",
    );
    let f = |r: &Value, k: &str| r[k].as_f64().map_or(String::new(), |v| format!("{v}"));
    for r in rows {
        csv += &format!(
            "{},{},{},{},{},{},{},{}\n",
            r["actuation"].as_str().unwrap_or(""),
            f(r, "step_length_m"),
            f(r, "speed_m_s"),
            r["status"].as_str().unwrap_or(""),
            f(r, "distance_m"),
            f(r, "duration_s"),
            f(r, "cot_mech"),
            f(r, "cot_elec"),
        );
    }
    let p = dir.join("speed.csv");
    crate::util::write_atomic(&p, csv.as_bytes()).map_err(|e| WalkError::File {
        file: p.display().to_string(),
        reason: e.to_string(),
    })
}

/// Distance walked in the run time against speed, SEA-optimal and
/// rigid-optimal primitives, with the paper's rigid limit marked.
pub fn speed_svg(rows: &[Value], run_s: f64) -> Result<String, String> {
    let curve = |a: &str| -> (String, Vec<(f64, f64)>) {
        (
            format!("{a}-optimal primitives"),
            rows.iter()
                .filter(|r| r["actuation"] == a)
                .filter_map(|r| Some((r["speed_m_s"].as_f64()?, r["distance_m"].as_f64()?)))
                .collect(),
        )
    };
    crate::library::line_chart(
        &format!("distance walked by the SEA robot in {run_s:.0} s (a fall ends a run early)"),
        "speed of the primitive [m/s]",
        "distance [m]",
        &[curve("sea"), curve("rigid")],
        &[(
            "paper: rigid fails above 0.1 m/s".to_string(),
            (PAPER_RIGID_LIMIT_M_S, 0.0),
        )],
    )
}
