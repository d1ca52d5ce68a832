//! `seawalk experiment mismatch`: the flat walk with the plant's masses
//! 10 % above and below the controller's model, with and without sensor
//! noise (seeded): distance and cost of transport of each run.
use super::runs::{bars_svg, walk_into, walk_into_sub, write_svg, Bar};
use super::{base_metrics, steps_for, ExperimentOptions};
use crate::gait::Primitive;
use crate::model::Model;
use crate::sim::simulation::Progress;
use crate::walk::error::WalkError;
use crate::walk::run::WalkSpec;
use serde_json::{json, Value};
use std::path::Path;

/// Relative mass error of the plant (the issue's ±10 %).
pub const MASS_ERROR: f64 = 0.10;

/// The runs: name, plant mass scale, sensor noise on.
pub const CASES: [(&str, f64, bool); 6] = [
    ("nominal", 1.0, false),
    ("mass_plus10", 1.0 + MASS_ERROR, false),
    ("mass_minus10", 1.0 - MASS_ERROR, false),
    ("noise", 1.0, true),
    ("mass_plus10_noise", 1.0 + MASS_ERROR, true),
    ("mass_minus10_noise", 1.0 - MASS_ERROR, true),
];

/// The run written as the main run (`DIR/log.csv`, ...): the hardest case.
pub const MAIN_CASE: &str = "mass_plus10_noise";

/// Sensor noise of the noisy runs (standard deviations as in
/// `scenes/push.toml`: base pose and velocity estimate, encoders, torque).
pub fn noise_toml(seed: u64) -> String {
    format!(
        "\n[noise]\nseed = {seed}\nbase_pos = 0.0005\nbase_angle = 0.001\nbase_vel = 0.005\n\
         base_rate = 0.01\njoint_pos = 0.0002\njoint_vel = 0.005\nmotor_pos = 0.0002\n\
         motor_vel = 0.005\ntorque = 0.5\n"
    )
}

fn spec(
    p: &Primitive,
    o: &ExperimentOptions,
    distance: f64,
    (mass, noise): (f64, bool),
) -> WalkSpec {
    let mut s = WalkSpec::flat("mismatch", steps_for(distance, p.step_length));
    if noise {
        s.scene_toml.push_str(&noise_toml(o.seed));
    }
    if mass != 1.0 {
        s.mass_scale = Some(vec![mass]);
    }
    s
}

/// Runs every case of [`CASES`] over 18 m (3 m quick) into `dir/NAME/`,
/// then the main case into `dir`; `rows` and `mismatch_distance.svg`,
/// `mismatch_cot.svg`.
pub fn mismatch(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let distance = o.walk_distance();
    mismatch_over(model, p, o, distance, dir, progress)
}

/// [`mismatch`] with each run walking `distance` \[m\] (shortened tests).
pub fn mismatch_over(
    model: &Model,
    p: &Primitive,
    o: &ExperimentOptions,
    distance: f64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<Value, WalkError> {
    let mut rows = Vec::new();
    for (k, (name, mass, noise)) in CASES.iter().enumerate() {
        let s = spec(p, o, distance, (*mass, *noise));
        let (_, mut row) = walk_into_sub(model, p, s, o.adaptation, dir, name)?;
        row["case"] = json!(name);
        row["mass_scale"] = json!(mass);
        row["noise"] = json!(noise);
        rows.push(row);
        progress(Progress {
            t: (k + 1) as f64,
            duration: (CASES.len() + 1) as f64,
        });
    }
    let bars = |key: &str| -> Vec<Bar> {
        rows.iter()
            .map(|r| {
                (
                    r["case"].as_str().unwrap_or("").to_string(),
                    r[key].as_f64().unwrap_or(0.0),
                    r["status"] == "completed",
                )
            })
            .collect()
    };
    write_svg(
        dir,
        "mismatch_distance.svg",
        bars_svg(
            "distance walked [m] (blue: completed, red: fell)",
            &bars("distance_m"),
        ),
    )?;
    write_svg(
        dir,
        "mismatch_cot.svg",
        bars_svg(
            "electrical cost of transport (blue: completed, red: fell)",
            &bars("cot_elec"),
        ),
    )?;
    let (_, mass, noise) = CASES
        .iter()
        .find(|c| c.0 == MAIN_CASE)
        .copied()
        .unwrap_or(CASES[0]);
    let s = spec(p, o, distance, (mass, noise));
    let main = walk_into(model, p, s, o.adaptation, dir, progress)?;
    let mut m = base_metrics(&main);
    let v = m.as_object_mut().expect("object");
    v.insert("experiment".into(), json!("mismatch"));
    v.insert("main_case".into(), json!(MAIN_CASE));
    v.insert("seed".into(), json!(o.seed));
    v.insert("run_distance_m".into(), json!(distance));
    v.insert("mass_error".into(), json!(MASS_ERROR));
    v.insert("rows".into(), json!(rows));
    Ok(m)
}
