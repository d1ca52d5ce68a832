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
        ("[controller]\nkind = \"run\"\n".to_string(), "controller.kind", "unknown variant `run`"),
        ("[controller]\nkind = \"walk\"\n".to_string(), "controller.primitive", "either `primitive` or `library`"),
        ("[controller]\nkind = \"passive\"\nkp = 3.0\n".to_string(), "controller", "unknown field `kp`"),
        ("[controller]\nkind = \"stand\"\nkpp = 3.0\n".to_string(), "controller", "unknown field `kpp`"),
        ("[controller]\nkind = \"stand\"\nkp = nan\n".to_string(), "controller.kp", "finite"),
        ("[controller]\nkind = \"balance\"\ntorque_derivative_cutoff_hz = inf\n".to_string(), "controller.torque_derivative_cutoff_hz", "finite"),
        (format!("[sim]\nduration_s = nan\n{ctl}"), "sim.duration_s", "got NaN"),
        (format!("[robot]\nyd = [0.0, nan, 0, 0, 0, 0, 0, 0, 0]\n{ctl}"), "robot.yd[1]", "finite"),
        (format!("{ctl}[terrain]\nheight = inf\n"), "terrain.height", "finite"),
        (format!("{ctl}[[push]]\nstart_s = 1.0\nduration_s = 0.1\nforce_n = nan\n"), "push[0].force_n", "finite"),
        (format!("{ctl}[fall]\nknee_clearance = -inf\n"), "fall.knee_clearance", "finite"),
        (format!("[robot]\nq = [-0.3, 3.0, -0.3, -0.3, 0.6, -0.3]\n{ctl}"), "robot.q[1]", "l_knee = 3 rad is outside its URDF limits"),
        (format!("[robot]\ny = [0.0, 0.5, 0.0, -0.3, 0.6, -0.3, -0.3, 0.6, -0.3]\n{ctl}"), "robot.y", "below the surface"),
        (format!("[robot]\ny = [0.0, 0.92, 0.0, -0.3, 0.6, -0.3, -0.3, 0.6, -0.3]\nposture = \"nominal\"\n{ctl}"), "robot.y", "not both"),
        (format!("[robot]\nposture = \"squat\"\n{ctl}"), "robot.posture", "unknown variant `squat`"),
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

fn simulate(
    scene_text: &str,
    dir: &std::path::Path,
    out: &std::path::Path,
) -> std::process::Output {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--quiet", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Issue 14: a diverged simulation exits 1 (ran, did not succeed) and still
/// writes its results; a fall is a result (exit 0).
#[test]
fn a_diverged_run_exits_non_zero_and_a_fall_exits_zero() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("div");
    let st = simulate(
        "[sim]\nduration_s = 0.5\nmax_penetration = 0.0005\n\
         [robot]\nyd = [0.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         [controller]\nkind = \"stand\"\n",
        d.path(),
        &out,
    );
    let err = String::from_utf8_lossy(&st.stderr);
    assert_eq!(st.status.code(), Some(1), "{err}");
    assert!(
        err.contains("diverged") && !err.contains("panicked"),
        "{err}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "diverged");
    assert_eq!(s["end"]["detail"]["kind"], "tunnelling");
    let fall = simulate(
        "[sim]\nduration_s = 3.0\n[controller]\nkind = \"passive\"\n[log]\nanimation = false\nplot = false\n",
        d.path(),
        &d.path().join("fall"),
    );
    assert_eq!(fall.status.code(), Some(0));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("fall/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["status"], "fell");
    assert!(s["end"]["detail"]["kind"].is_string());
    assert_eq!(s["provenance"]["sea"]["file"], "urdf/c_runner.toml");
    assert_eq!(s["provenance"]["sea"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(s["provenance"]["urdf_sha256"].as_str().unwrap().len(), 64);
}

/// Issue 14: `--out` is checked before the work starts, and a rerun never
/// leaves an earlier run's files beside the new ones.
#[test]
fn out_is_checked_first_and_a_rerun_replaces_the_directory() {
    let d = tempfile::tempdir().unwrap();
    let long = "[sim]\nduration_s = 600.0\n[controller]\nkind = \"stand\"\n";
    let file = d.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    for (out, needle) in [
        (file.clone(), "not a directory"),
        (file.join("sub"), "a_file"),
        (d.path().to_path_buf(), "not written by seawalk"),
    ] {
        let t = std::time::Instant::now();
        let st = simulate(long, d.path(), &out);
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{err}");
        assert!(err.contains("--out") && err.contains(needle), "{err}");
        // Nothing was simulated: 600 s would take far longer than this.
        assert!(t.elapsed().as_secs_f64() < 30.0);
    }
    let out = d.path().join("run");
    let with_anim = "[sim]\nduration_s = 0.02\n[controller]\nkind = \"stand\"\n";
    assert!(simulate(with_anim, d.path(), &out).status.success());
    assert!(out.join("animation.html").is_file());
    std::fs::write(out.join("stale.txt"), "from an earlier run").unwrap();
    let no_anim = format!("{with_anim}[log]\nanimation = false\nplot = false\n");
    assert!(simulate(&no_anim, d.path(), &out).status.success());
    assert!(out.join("summary.json").is_file() && out.join("log.csv").is_file());
    assert!(!out.join("animation.html").exists(), "stale animation left");
    assert!(!out.join("stale.txt").exists(), "stale file left");
    let staging: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(staging.is_empty(), "staging directories left behind");
}

/// Issue 14: a long run (over 5 s simulated) shows its progress on stderr
/// when that is a terminal, and not with `--quiet` or when piped.
#[test]
fn progress_shows_on_a_terminal_only_and_never_with_quiet() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("long.toml");
    std::fs::write(
        &scene,
        "[sim]\nduration_s = 6.0\n[controller]\nkind = \"stand\"\n[log]\nanimation = false\nplot = false\n",
    )
    .unwrap();
    let bar = "simulating [";
    let piped = Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(d.path().join("piped"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&piped.stderr);
    assert_eq!(piped.status.code(), Some(0), "{err}");
    assert!(!err.contains(bar), "a bar on a pipe: {err}");
    // util-linux `script` runs the command on a pseudo-terminal.
    let on_tty = |extra: &str, out: &str| {
        let cmd = format!(
            "'{}' simulate {extra} --scene '{}' --out '{}'",
            env!("CARGO_BIN_EXE_seawalk"),
            scene.display(),
            d.path().join(out).display()
        );
        Command::new("script")
            .args(["-qec", &cmd, "/dev/null"])
            .output()
    };
    let Ok(shown) = on_tty("", "tty") else {
        eprintln!("no `script` command: the terminal half of this test did not run");
        return;
    };
    let text = String::from_utf8_lossy(&shown.stdout);
    assert_eq!(shown.status.code(), Some(0), "{text}");
    assert!(text.contains(bar), "no bar on a terminal: {text}");
    let quiet = on_tty("--quiet", "tty_quiet").unwrap();
    let text = String::from_utf8_lossy(&quiet.stdout);
    assert_eq!(quiet.status.code(), Some(0), "{text}");
    assert!(!text.contains(bar), "a bar despite --quiet: {text}");
}
