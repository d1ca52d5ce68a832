//! `seawalk simulate` end to end, the shipped scenes, and scene-file
//! errors that name the file, the field and the reason.
use seawalk::model::Model;
use seawalk::sim::scene::{Scene, SceneError};
use std::process::Command;

#[test]
fn simulate_writes_the_exact_log_columns_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(
        &scene,
        "[sim]\nduration_s = 0.05\n[controller]\nkind = \"stand\"\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let st = Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    let mut want = vec!["t".to_string()];
    for (name, n) in [
        ("y", 9),
        ("yd", 9),
        ("theta", 6),
        ("thetad", 6),
        ("tau", 6),
        ("tau_m", 6),
        ("W_l", 3),
        ("W_r", 3),
    ] {
        want.extend((0..n).map(|i| format!("{name}_{i}")));
    }
    assert_eq!(header, want.join(","));
    assert_eq!(log.lines().count(), 1 + 50, "1 kHz rows over 50 ms");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["fell"], false);
    assert!((summary["duration_s"].as_f64().unwrap() - 0.05).abs() < 1e-9);
    assert!(out.join("animation.html").exists());
    let svg = std::fs::read_to_string(out.join("summary.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
}

#[test]
fn bad_scene_on_the_command_line_is_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    std::fs::write(
        &scene,
        "[sim]\ndt_s = -1.0\n[controller]\nkind = \"stand\"\n",
    )
    .unwrap();
    let st = Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--scene"])
        .arg(&scene)
        .args(["--out", "unused"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("sim.dt_s"),
        "{err}"
    );
}

#[test]
fn every_shipped_scene_parses() {
    let model = Model::bundled();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            Scene::from_file(&p, &model).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 6);
}

fn err(text: &str) -> SceneError {
    Scene::from_toml(text, "scene.toml", &Model::bundled()).unwrap_err()
}

#[test]
fn scene_errors_name_file_field_and_reason() {
    let ctl = "[controller]\nkind = \"stand\"\n";
    let cases: Vec<(String, &str, &str)> = vec![
        // (text, field, part of the reason)
        (format!("[sim]\nduration = 3.0\n{ctl}"), "sim.duration", "unknown field"),
        (format!("[sim]\ndt_s = \"fast\"\n{ctl}"), "sim.dt_s", "invalid type"),
        (format!("[sim]\ndt_s = 0.01\n{ctl}"), "sim.dt_s", "(0, 0.002]"),
        (format!("[sim]\ncontrol_dt_s = 0.0007\n{ctl}"), "sim.control_dt_s", "multiple"),
        (format!("[robot]\ny = [0.0, 1.0]\n{ctl}"), "robot.y", "length"),
        (format!("[robot]\nmass_scale = [1.0, 2.0]\n{ctl}"), "robot.mass_scale", "1 or 7"),
        ("[sim]\nduration_s = 1.0\n".to_string(), "controller", "missing"),
        ("[controller]\nkind = \"walk\"\n".to_string(), "controller.kind", "unknown controller"),
        (format!("{ctl}[contact]\nexponent = 0.5\n"), "contact.exponent", "[1, 3]"),
        (format!("{ctl}[terrain]\npoints = [[0.0, 0.0], [-1.0, 0.0]]\n"), "terrain.points", "decrease"),
        (format!("{ctl}[terrain]\nheight = 0.0\npoints = [[0.0, 0.0], [1.0, 0.0]]\n"), "terrain", "not both"),
        (format!("{ctl}[[push]]\nstart_s = 1.0\nduration_s = 0.0\nforce_n = 10.0\n"), "push[0].duration_s", "> 0"),
        (format!("{ctl}[[seesaw]]\npivot = [0.0, 0.1]\nback = 0.5\nfront = 0.5\nthickness = -0.1\ntop = 0.02\nmass = 5.0\n"), "seesaw[0].thickness", "> 0"),
        (format!("{ctl}[actuator]\nmotor_viscous = -1.0\n"), "actuator.motor_viscous", ">= 0"),
        (format!("{ctl}[noise]\njoint_pos = -0.1\n"), "noise.joint_pos", ">= 0"),
        (format!("{ctl}[log]\nrate_hz = 5000.0\n"), "log.rate_hz", "1/dt_s"),
    ];
    for (text, field, reason) in cases {
        let e = err(&text);
        let msg = e.to_string();
        assert!(msg.starts_with("scene.toml"), "{msg}");
        let (f, r) = match &e {
            SceneError::Parse { field, reason, .. } | SceneError::Invalid { field, reason, .. } => {
                (field.clone(), reason.clone())
            }
            SceneError::Io { .. } => panic!("io"),
        };
        assert_eq!(f, field, "text {text:?}: {msg}");
        assert!(
            r.contains(reason),
            "text {text:?}: reason {r:?} lacks {reason:?}"
        );
    }
    let missing = Scene::from_file(std::path::Path::new("no/such.toml"), &Model::bundled());
    assert!(matches!(missing, Err(SceneError::Io { .. })));
}
