//! `seawalk experiment flat`: the 18 m walk on flat ground.
use super::runs::walk_into;
use super::{base_metrics, primitive_cot, steps_for, ExperimentOptions, PAPER_COT};
use crate::gait::Primitive;
use crate::library::{Library, Task};
use crate::model::Model;
use crate::sim::simulation::{Progress, Recording};
use crate::walk::error::WalkError;
use crate::walk::output::write_walk;
use crate::walk::run::{run_sequence_walk, WalkResult, WalkSpec};
use crate::walk::sequence::{blend_margins, library_reference, Selection, StepSequence};
use serde_json::{json, Value};
use std::path::Path;

/// `flat`: walk 18 m (3 m quick) on flat ground; CoT beside the paper's and
/// the optimiser's, CoM tracking error, Fig. 7/8 plots.
pub fn flat(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let distance = o.walk_distance();
    let steps = steps_for(distance, p.step_length);
    let spec = WalkSpec::flat("flat", steps);
    let r = walk_into(model, p, spec, o.adaptation, dir, progress)?;
    flat_metrics(model, p, &r, steps)
}

/// The library's predictions between its entries every this far \[m\]
/// (a step task picks the nearest of entries and predictions).
pub const PREDICT_GRID_M: f64 = 0.01;

fn lib_err(e: crate::library::LibraryError) -> WalkError {
    WalkError::Primitive {
        reason: e.to_string(),
    }
}

/// `flat` walked from the library `lib`: the step task of every step (at
/// `step_length`, an entry, plus the planner's foothold difference) picks
/// its primitive, blended into inside the SSP.
pub fn flat_library(
    model: &Model,
    lib: &Library,
    step_length: f64,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let p = lib
        .primitive(Task::new(step_length, 0.0))
        .map_err(lib_err)?;
    let steps = steps_for(o.walk_distance(), p.step_length);
    let spec = WalkSpec::flat("flat", steps);
    let r = library_walk_into(
        model,
        lib,
        vec![step_length],
        spec,
        o.adaptation,
        dir,
        progress,
    )?;
    let mut m = flat_metrics(model, &p, &r, steps)?;
    m["library"] = json!(r.metrics.library);
    Ok(m)
}

/// A walk over the primitives of `lib` (entries and predictions every
/// [`PREDICT_GRID_M`]) at the `commanded` step lengths (per step, the last
/// one holding), step adaptation on or off, its files written to `dir`
/// with the walked blends' limit margins in `walk_metrics.json`.
pub fn library_walk_into(
    model: &Model,
    lib: &Library,
    commanded: Vec<f64>,
    mut spec: WalkSpec,
    adaptation: bool,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<WalkResult, WalkError> {
    spec.walk.set_adaptation(adaptation);
    let selection = Selection::Predict {
        grid: PREDICT_GRID_M,
    };
    let window = [0.0, 1.0];
    let reference = library_reference(lib, selection, commanded[0])
        .map_err(lib_err)?
        .with_blend_window(window)
        .map_err(|e| WalkError::Primitive {
            reason: e.to_string(),
        })?;
    let sequence = StepSequence::new(&reference, commanded)
        .map_err(|reason| WalkError::Primitive { reason })?;
    let mut r = run_sequence_walk(
        model,
        reference,
        sequence,
        &spec,
        Recording::Memory,
        progress,
    )?;
    if let (Some(rec), Some(rep)) = (&r.sequence, r.metrics.library.as_mut()) {
        rep.blends = blend_margins(lib, rec, window).map_err(lib_err)?;
    }
    write_walk(&mut r, dir)?;
    Ok(r)
}

/// The flat experiment's figures of the walk `r` of `steps` steps of `p`.
fn flat_metrics(
    model: &Model,
    p: &Primitive,
    r: &WalkResult,
    steps: usize,
) -> Result<Value, WalkError> {
    let mut m = base_metrics(r);
    let own = primitive_cot(model, p)?;
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("flat"));
    v.insert(
        "speed_m_s".into(),
        json!(p.step_length / (p.timing.t_ssp + p.timing.t_dsp)),
    );
    v.insert("steps".into(), json!(steps));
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
    if let Some(ps) = r.metrics.planner {
        v.insert("planner_max_solve_ms".into(), json!(ps.max_solve_ms));
        v.insert(
            "planner_max_solve_cpu_ms".into(),
            json!(ps.max_solve_cpu_ms),
        );
        v.insert("planner".into(), json!(ps));
    }
    v.insert("com_error_rms_m".into(), json!(r.metrics.com_error_rms_m));
    v.insert("com_error_max_m".into(), json!(r.metrics.com_error_max_m));
    v.insert("max_pitch_rad".into(), json!(r.metrics.max_pitch_rad));
    v.insert("wall_s".into(), json!(r.metrics.wall_s));
    Ok(m)
}

/// Walking time of the fast run of Fig. 7 \[s\].
pub const FAST_RUN_S: f64 = 10.0;

/// The paper's second speed of Fig. 7 \[m/s\].
pub const FAST_SPEED_M_S: f64 = 0.31;

/// Fig. 7 at a second speed: `fast` (a primitive near 0.31 m/s) walked
/// for 10 s on flat ground into `dir` (footholds, CoM, logs).
pub fn fast(
    model: &Model,
    fast: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
) -> Result<Value, WalkError> {
    let steps = (FAST_RUN_S / (fast.timing.t_ssp + fast.timing.t_dsp)).ceil() as usize;
    let spec = WalkSpec::flat("flat-fast", steps);
    let r = walk_into(model, fast, spec, o.adaptation, dir, &mut |_| {})?;
    let mut m = super::runs::run_row(&r);
    m["speed_m_s"] = json!(super::primitive_speed(fast));
    m["step_length_m"] = json!(fast.step_length);
    m["com_error_max_m"] = json!(r.metrics.com_error_max_m);
    Ok(m)
}
