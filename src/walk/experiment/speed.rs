//! `seawalk experiment speed`: the fastest speed walked for 10 s without
//! falling, with the SEA-optimal primitives against the rigid-optimal ones
//! (each from its own library over step length), both tracked by the same
//! SEA robot and walking controller. The paper: the rigid-optimal
//! trajectories fail on the SEA robot above 0.1 m/s.
use super::runs::{walk_into, walk_into_sub, write_svg};
use super::{base_metrics, set_known, ExperimentOptions};
use crate::gait::{Actuation, Primitive, PrimitiveStatus};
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
            // The SEA library's timing gives a missing task's speed.
            let timing = sea.settings_for(Task::new(l, 0.0)).duration();
            let (row, walked) = speed_row(model, lib, a, l, timing, o, run_s, dir)?;
            if let Some((v, p)) = walked {
                if a == Actuation::Sea && best.as_ref().map_or(true, |b| v > b.0) {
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
    write_svg(dir, "speed.svg", speed_svg(&rows, run_s))?;
    write_csv(dir, &rows)?;
    let mut m = main_run(model, best.map(|b| b.1), o, run_s, dir, progress)?;
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("speed"));
    v.insert("run_s".into(), json!(run_s));
    // No run of an actuation walked: the field is absent, not a null (a
    // null marks a non-finite number, `mark_non_finite`).
    for (key, a) in [("fastest_sea_m_s", "sea"), ("fastest_rigid_m_s", "rigid")] {
        if let Some(x) = fastest(&rows, a) {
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

/// One row of the table: actuation `a` at step length `l` from `lib`
/// (`duration` the step time for a row without a primitive). The speed
/// and primitive of a run that completed, if it did.
#[allow(clippy::too_many_arguments)]
fn speed_row(
    model: &Model,
    lib: &Library,
    a: Actuation,
    l: f64,
    duration: f64,
    o: &ExperimentOptions,
    run_s: f64,
    dir: &Path,
) -> Result<(Value, Option<(f64, Primitive)>), WalkError> {
    let entry = lib.entry(Task::new(l, 0.0));
    let mut row = json!({"actuation": a.as_str(), "step_length_m": l});
    // How the library's task ended (`solved_acceptable` is walked like
    // `solved`); for a missing primitive, which group bound.
    set_known(
        &mut row,
        "primitive_status",
        entry.map(|e| e.status.as_str()),
    );
    if !entry.is_some_and(|e| e.is_solved()) {
        row["status"] = json!("no_primitive");
        let stored = entry.and_then(|_| lib.primitive(Task::new(l, 0.0)).ok());
        let group = stored.and_then(|p| p.binding_group);
        row["reason"] = json!(no_primitive_reason(
            entry.map(|e| e.status),
            group.as_deref()
        ));
        set_known(&mut row, "binding_group", group);
        row["fell"] = json!(true);
        row["speed_m_s"] = json!(l / duration);
        return Ok((row, None));
    }
    let p = lib.primitive(Task::new(l, 0.0)).map_err(lib_err)?;
    let v = primitive_speed(&p);
    let steps = (run_s / (p.timing.t_ssp + p.timing.t_dsp)).ceil() as usize;
    let spec = WalkSpec::flat("speed", steps);
    let sub = format!("{}_L{l:.3}", a.as_str());
    let (r, sub_row) = walk_into_sub(model, &p, spec, o.adaptation, dir, &sub)?;
    let mut row = merge(row, sub_row);
    row["speed_m_s"] = json!(v);
    row["dir"] = json!(sub);
    let walked = (r.metrics.status == WalkStatus::Completed).then_some((v, p));
    Ok((row, walked))
}

/// Largest change of the commanded step length from one step to the
/// next in a speed change \[m\] (half the demo library's spacing).
pub const CHANGE_STEP_M: f64 = 0.02;

/// The commanded step lengths of a change from `from` to `to`: `hold`
/// steps at `from`, equal increments of at most [`CHANGE_STEP_M`], then
/// `after` steps at `to`.
pub fn change_schedule(from: f64, to: f64, hold: usize, after: usize) -> Vec<f64> {
    // Less a rounding margin: 0.04 / 0.02 is 2.0000000000000004.
    let n = ((to - from).abs() / CHANGE_STEP_M - 1e-9).ceil().max(1.0) as usize;
    let ramp = (1..=n).map(|k| from + (to - from) * k as f64 / n as f64);
    std::iter::repeat(from)
        .take(hold)
        .chain(ramp)
        .chain(std::iter::repeat(to).take(after))
        .collect()
}

/// `seawalk experiment speed-change`: a flat walk from the SEA library
/// `lib` whose commanded step changes from `from` to `to` \[m\] (3 steps
/// at `from`, the ramp, then 10 s at `to`; 2.5 s quick), each step's
/// primitive chosen from the library's entries and predictions and blended
/// into inside the SSP; `walk_metrics.json`'s `library` lists the blends
/// walked with their limit margins.
pub fn speed_change(
    model: &Model,
    lib: &Library,
    [from, to]: [f64; 2],
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let t_step = lib.settings_for(Task::new(to, 0.0)).duration();
    let after = ((if o.quick { 2.5 } else { SPEED_RUN_S }) / t_step).ceil() as usize;
    let commanded = change_schedule(from, to, 3, after);
    let steps = commanded.len();
    let spec = WalkSpec::flat("speed-change", steps);
    let r = super::flat::library_walk_into(
        model,
        lib,
        commanded.clone(),
        spec,
        o.adaptation,
        dir,
        progress,
    )?;
    let mut m = super::runs::run_row(&r);
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("speed_change"));
    v.insert("speed_from_m_s".into(), json!(from / t_step));
    v.insert("speed_to_m_s".into(), json!(to / t_step));
    v.insert("commanded_m".into(), json!(commanded));
    v.insert("steps".into(), json!(steps));
    v.insert("library".into(), json!(r.metrics.library));
    v.insert("sea_library".into(), json!(lib.dir().display().to_string()));
    Ok(m)
}

/// Why a row has no primitive: no task, or how its task ended.
fn no_primitive_reason(status: Option<PrimitiveStatus>, group: Option<&str>) -> String {
    match (status, group) {
        (None, _) => "the library has no task at this step length".into(),
        (Some(s), Some(g)) => format!(
            "the library's task ended {}, binding constraint group {g}",
            s.as_str()
        ),
        // E.g. `max_iterations` at a point that holds on the fine grid.
        (Some(s), None) => format!(
            "the library's task ended {} with every constraint holding on the 1 ms grid (not certified optimal)",
            s.as_str()
        ),
    }
}

/// The fastest completed speed of actuation `a` in the rows.
fn fastest(rows: &[Value], a: &str) -> Option<f64> {
    rows.iter()
        .filter(|r| r["actuation"] == a && r["status"] == "completed")
        .filter_map(|r| r["speed_m_s"].as_f64())
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

/// The main run: the fastest SEA walk, with full-rate logs.
fn main_run(
    model: &Model,
    best: Option<Primitive>,
    o: &ExperimentOptions,
    run_s: f64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    Ok(match best {
        Some(p) => {
            let steps = (run_s / (p.timing.t_ssp + p.timing.t_dsp)).ceil() as usize;
            let spec = WalkSpec::flat("speed", steps);
            base_metrics(&walk_into(model, &p, spec, o.adaptation, dir, progress)?)
        }
        None => json!({"status": "fell", "fell": true, "reason": "no SEA primitive walked",
                       "distance_m": 0.0, "duration_s": 0.0}),
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_ramps_in_equal_steps_no_larger_than_the_bound() {
        let c = change_schedule(0.14, 0.248, 3, 2);
        assert_eq!(&c[..3], &[0.14; 3]);
        assert_eq!(&c[c.len() - 2..], &[0.248; 2]);
        let ramp = &c[2..c.len() - 2];
        assert_eq!(ramp.len(), 7, "{c:?}");
        for w in ramp.windows(2) {
            assert!(w[1] - w[0] <= CHANGE_STEP_M + 1e-12 && w[1] > w[0], "{c:?}");
        }
    }

    /// A row without a primitive says why: no task, the binding group, or
    /// an unsolved task that holds on the fine grid.
    #[test]
    fn a_row_without_a_primitive_says_why() {
        assert!(no_primitive_reason(None, None).contains("no task"));
        let g = no_primitive_reason(Some(PrimitiveStatus::MaxIterations), Some("clearance"));
        assert!(
            g.contains("max_iterations") && g.contains("clearance"),
            "{g}"
        );
        let n = no_primitive_reason(Some(PrimitiveStatus::MaxIterations), None);
        assert!(
            n.contains("max_iterations") && n.contains("not certified"),
            "{n}"
        );
    }
}
