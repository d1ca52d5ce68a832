//! `seawalk plan` end to end: the JSON alone is enough to check the plan
//! (point-mass Newton-Euler and (6) per loaded foot), bad input names the
//! file and field, an unsurvivable push exits 1 (not succeeded) with the
//! fallback.
mod planner_common;

use planner_common::{check_instants, Instant, Params};
use serde_json::Value;
use std::process::Command;

fn run(state: &str, extra: &[&str]) -> (i32, String, String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("state.json");
    std::fs::write(&f, state).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .arg("plan")
        .arg("--state")
        .arg(&f)
        .args(extra)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
        dir,
    )
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

/// Max residuals (Newton-Euler [N, Nm], friction [N], CoP beyond the
/// margin range [m]) from the samples of a `plan --json` object alone.
fn residuals(js: &Value) -> [f64; 4] {
    let (lo, hi) = (num(&js["cop_range"][0]), num(&js["cop_range"][1]));
    let bounds = |_t: f64| (lo, hi);
    let p = Params {
        mass: num(&js["mass"]),
        gravity: num(&js["gravity"]),
        mu: num(&js["mu"]),
        cop_bounds: &bounds,
        foot: (f64::NEG_INFINITY, f64::INFINITY),
    };
    let samples = js["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 201, "10 ms grid over 2 s");
    let instants = samples.iter().map(|smp| Instant {
        t: num(&smp["t"]),
        com: ["com_x", "com_z", "com_xdd", "com_zdd"].map(|k| num(&smp[k])),
        feet: smp["feet"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                let w: Vec<f64> = f["W"].as_array().unwrap().iter().map(num).collect();
                (
                    num(&f["x"]),
                    f.get("z").map_or(0.0, num),
                    [w[0], w[1], w[2]],
                )
            })
            .collect(),
    });
    let c = check_instants(instants, &p);
    assert!(c.fz_min >= 0.0, "{c:?}");
    [c.newton, c.moment, c.friction, c.cop]
}

#[test]
fn plan_json_is_checkable_from_its_samples() {
    let (code, out, err, _d) = run(
        r#"{"phase": "ssp", "t_in_phase": 0.3, "com": [1.04, 0.475, 0.0], "stance_x": 1.0, "previous_x": 0.86, "v_des": 0.175}"#,
        &["--json"],
    );
    assert_eq!(code, 0, "{err}");
    let js: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(js["status"], "solved");
    for key in [
        "solve_time_ms",
        "iterations",
        "next_step_length",
        "max_violation",
    ] {
        assert!(js[key].is_number(), "{key}");
    }
    let f = js["footholds"].as_array().unwrap();
    assert_eq!(f.len(), 3);
    // World x: footholds ahead of the stance sole at 1.0 m after a forward push.
    assert!((num(&f[0]) - 1.0 - num(&js["next_step_length"])).abs() < 1e-12);
    assert!(num(&js["next_step_length"]) > 0.2);
    let [ne, mom, fr, cop] = residuals(&js);
    assert!(ne < 1e-8 && mom < 1e-8 && fr < 1e-4, "{ne} {mom} {fr}");
    assert!(cop <= 0.0, "CoP outside the foot: {cop}");
}

#[test]
fn plan_writes_json_csv_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let (code, stdout, err, _d) = run(
        r#"{"phase": "dsp", "t_in_phase": 0.05, "com": [0.1, 0.2, 0.0], "stance_x": 0.14, "previous_x": 0.0, "v_des": 0.175, "com_z": 0.9}"#,
        &["--out", out.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("solved"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    assert_eq!(csv.lines().count(), 202);
    assert!(std::fs::read_to_string(out.join("plan.svg"))
        .unwrap()
        .contains("<svg"));
    let js: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(num(&js["samples"][0]["com_z"]), 0.9);
}

#[test]
fn unsurvivable_push_exits_1_with_the_fallback() {
    let (code, out, _, _d) = run(
        r#"{"phase": "ssp", "t_in_phase": 0.3, "com": [0.04, 2.5, 0.0], "stance_x": 0.0, "previous_x": -0.14, "v_des": 0.175}"#,
        &["--json"],
    );
    assert_eq!(code, 1, "not succeeded");
    let js: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(js["status"], "infeasible");
    assert_eq!(js["valid"], false);
    assert!(num(&js["max_violation"]) > 0.0);
    assert!((num(&js["next_step_length"]) - 0.45).abs() < 1e-9);
}

#[test]
fn bad_state_files_name_the_file_and_field() {
    let (code, _, err, _d) = run(
        r#"{"phase": "ssp", "t_in_phase": 0.3, "com": [0.0, 0.1], "stance_x": 0, "previous_x": 0, "v_des": 0.1}"#,
        &[],
    );
    assert_eq!(code, 2);
    assert!(err.contains("state.json:1:"), "{err}");
    let (code, _, err, _d) = run(
        r#"{"phase": "walk", "t_in_phase": 0.3, "com": [0, 0, 0], "stance_x": 0, "previous_x": 0, "v_des": 0.1}"#,
        &[],
    );
    assert_eq!(code, 2);
    assert!(err.contains("state.json") && err.contains("walk"), "{err}");
    let (code, _, err, _d) = run(
        r#"{"phase": "ssp", "t_in_phase": 0.3, "com": [0, 0, 0], "stance_x": 0, "previous_x": 0, "v_des": 0.1, "com_z": -1}"#,
        &[],
    );
    assert_eq!(code, 2);
    assert!(err.contains("state.json") && err.contains("com_z"), "{err}");
}

#[test]
fn a_vertical_object_plans_the_com_height_for_a_step_up() {
    let state = |vertical: &str| {
        format!(
            r#"{{"phase": "ssp", "t_in_phase": 0.3, "com": [0.05, 0.175, 0.0],
                "stance_x": 0.0, "previous_x": -0.14, "v_des": 0.175, "vertical": {vertical}}}"#
        )
    };
    let (code, out, err, _d) = run(&state(r#"{"step_heights": [0.1]}"#), &["--json"]);
    assert_eq!(code, 0, "{err}");
    let j: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["status"], "solved");
    assert_eq!(j["height_spline"], true);
    let s = j["samples"].as_array().unwrap();
    let (z0, z_end) = (num(&s[0]["com_z"]), num(&s[s.len() - 1]["com_z"]));
    assert!(
        (z_end - z0 - 0.1).abs() < 0.01,
        "CoM rises with the step: {z0} -> {z_end}"
    );
    assert!(s.iter().any(|m| m["feet"][0]["z"].as_f64() == Some(0.1)));
    // A misspelt key inside "vertical" is an error naming it, exit 2.
    let (code, _, err, _d) = run(&state(r#"{"step_height": [0.1]}"#), &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("vertical") && err.contains("step_height"),
        "{err}"
    );
}
