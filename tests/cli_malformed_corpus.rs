//! Issue 14: a corpus of malformed and unusual inputs through the binary.
//! Each case asserts the exit code (2 bad input, 1 ran but did not
//! succeed), exactly one `error:` line on stderr, and no panic or backtrace.
use std::path::Path;
use std::process::{Command, Output};

fn seawalk(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(args)
        .current_dir(cwd)
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap()
}

fn check(case: &str, out: &Output, code: i32, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{case}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{case}: {err}"
    );
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(errors.len(), 1, "{case}: {err}");
    assert!(
        errors[0].len() < 2000,
        "{case}: a {}-character error",
        errors[0].len()
    );
    for n in needles {
        assert!(
            errors[0].contains(n),
            "{case}: missing {n:?} in {}",
            errors[0]
        );
    }
}

const STAND: &str = "[controller]\nkind = \"stand\"\n";

#[test]
fn malformed_scenes_are_one_line_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("empty", String::new(), &["controller", "missing"]),
        ("binary", "\u{0}\u{1}\u{2}".into(), &["s.toml"]),
        ("not_toml", "this is not toml".into(), &["s.toml"]),
        ("unknown_table", format!("{STAND}[robots]\ny = 1\n"), &["unknown field `robots`"]),
        ("unknown_key", format!("{STAND}[log]\nrate = 10\n"), &["log.rate", "unknown field"]),
        ("string_number", format!("{STAND}[sim]\nduration_s = \"5\"\n"), &["sim.duration_s"]),
        ("negative_duration", format!("{STAND}[sim]\nduration_s = -1.0\n"), &["sim.duration_s"]),
        ("huge_duration", format!("{STAND}[sim]\nduration_s = 1e9\n"), &["sim.duration_s", "3600"]),
        ("inf_duration", format!("{STAND}[sim]\nduration_s = inf\n"), &["sim.duration_s"]),
        ("nan_dt", format!("{STAND}[sim]\ndt_s = nan\n"), &["sim.dt_s"]),
        ("big_dt", format!("{STAND}[sim]\ndt_s = 0.005\n"), &["sim.dt_s", "0.002"]),
        ("bad_integrator", format!("{STAND}[sim]\nintegrator = \"euler\"\n"), &["sim.integrator"]),
        ("short_y", format!("{STAND}[robot]\ny = [0.0]\n"), &["robot.y"]),
        ("nan_y", format!("{STAND}[robot]\ny = [0, nan, 0, 0, 0, 0, 0, 0, 0]\n"), &["robot.y"]),
        ("underground", format!("{STAND}[robot]\ny = [0, 0.2, 0, -0.3, 0.6, -0.3, -0.3, 0.6, -0.3]\n"), &["robot.y", "below the surface"]),
        ("beyond_limit", format!("{STAND}[robot]\nposture = \"nominal\"\nq = [0, 0, 0, 0, 0, 0]\n"), &["robot.q", "not both"]),
        ("knee_limit", format!("{STAND}[robot]\nq = [-0.3, -2.0, -0.3, -0.3, 0.6, -0.3]\n"), &["robot.q[1]", "l_knee", "URDF limits"]),
        ("bad_posture", format!("{STAND}[robot]\nposture = \"lying\"\n"), &["robot.posture"]),
        ("nan_feet", format!("{STAND}[robot]\nfeet_x = nan\n"), &["robot.feet_x", "finite"]),
        ("zero_mass_scale", format!("{STAND}[robot]\nmass_scale = [0.0]\n"), &["robot.mass_scale"]),
        ("few_points", format!("{STAND}[robot]\npoints_per_foot = 1\n"), &["robot.points_per_foot"]),
        ("no_kind", "[controller]\nkp = 1.0\n".into(), &["controller"]),
        ("kind_number", "[controller]\nkind = 3\n".into(), &["controller"]),
        ("passive_gain", "[controller]\nkind = \"passive\"\nkd = 1.0\n".into(), &["unknown field `kd`"]),
        ("balance_gain", "[controller]\nkind = \"balance\"\nkp = 1.0\n".into(), &["unknown field `kp`"]),
        ("negative_gain", "[controller]\nkind = \"stand\"\nkp = -1.0\n".into(), &["controller.kp"]),
        ("nan_contact", format!("{STAND}[contact]\nstiffness = nan\n"), &["contact.stiffness"]),
        ("friction", format!("{STAND}[contact]\nfriction = -0.5\n"), &["contact.friction"]),
        ("terrain_both", format!("{STAND}[terrain]\nheight = 0.0\npoints = [[0, 0], [1, 0]]\n"), &["terrain", "not both"]),
        ("terrain_nan", format!("{STAND}[terrain]\npoints = [[0, 0], [nan, 0]]\n"), &["terrain.points[1]", "finite"]),
        ("terrain_one", format!("{STAND}[terrain]\npoints = [[0, 0]]\n"), &["terrain.points"]),
        ("seesaw_nan", format!("{STAND}[[seesaw]]\npivot = [nan, 0.1]\nback = 0.5\nfront = 0.5\nthickness = 0.04\ntop = 0.02\nmass = 5.0\n"), &["seesaw[0].pivot"]),
        ("push_missing", format!("{STAND}[[push]]\nstart_s = 1.0\n"), &["push"]),
        ("push_inf", format!("{STAND}[[push]]\nstart_s = 1.0\nduration_s = 0.1\nforce_n = inf\n"), &["push[0].force_n"]),
        ("noise_negative", format!("{STAND}[noise]\nbase_pos = -1.0\n"), &["noise.base_pos"]),
        ("fall_pitch", format!("{STAND}[fall]\nmax_trunk_pitch = 0.0\n"), &["fall.max_trunk_pitch"]),
        ("fallen_start", format!("{STAND}[fall]\nmin_trunk_height = 5.0\n"), &["already counts as fallen"]),
        ("log_fps", format!("{STAND}[log]\nanimation_fps = 0.0\n"), &["log.animation_fps"]),
        ("damping_len", format!("{STAND}[actuator]\ndamping = [1.0, 2.0]\n"), &["actuator.damping"]),
    ];
    for (case, text, needles) in cases {
        let scene = d.path().join("s.toml");
        std::fs::write(&scene, &text).unwrap();
        let out = d.path().join(format!("out_{case}"));
        let o = seawalk(
            &[
                "simulate",
                "--quiet",
                "--scene",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            root,
        );
        check(case, &o, 2, needles);
        assert!(!out.exists(), "{case}: nothing is written for a bad scene");
    }
}

#[test]
fn malformed_command_lines_and_files_are_one_line_errors() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = tempfile::tempdir().unwrap();
    let p = |name: &str, text: &str| {
        let f = d.path().join(name);
        std::fs::write(&f, text).unwrap();
        f.to_str().unwrap().to_string()
    };
    let sea = std::fs::read_to_string(root.join("urdf/c_runner.toml")).unwrap();
    let sea_unknown = p("unknown.toml", &format!("{sea}\nextra_key = 1\n"));
    let sea_nan = p("nan.toml", &sea.replacen("451.0", "nan", 1));
    let sea_singular = p("singular.toml", &sea.replacen("451.0", "0.0", 1));
    let scene = p(
        "ok.toml",
        "[sim]\nduration_s = 0.01\n[controller]\nkind = \"stand\"\n",
    );
    let state_syntax = p("syntax.json", "{\"samples\": [");
    let state_type = p("type.json", "{\"samples\": [{\"y\": \"zero\"}]}");
    let state_empty = p("empty.json", "");
    let plan_bad = p("plan.json", "{\"phase\": \"flying\"}");
    let a_file = p("a_file", "x");
    let sub = format!("{a_file}/sub");
    let cases: Vec<(&str, Vec<&str>, i32, &[&str])> = vec![
        (
            "sea_missing",
            vec!["stiffness", "--sea", "no/such.toml"],
            2,
            &["no/such.toml"],
        ),
        (
            "sea_unknown_key",
            vec!["stiffness", "--sea", &sea_unknown],
            2,
            &["unknown.toml", "extra_key"],
        ),
        (
            "sea_nan",
            vec![
                "simulate",
                "--scene",
                &scene,
                "--out",
                "unused_out",
                "--sea",
                &sea_nan,
            ],
            2,
            &["nan.toml", "K[0][0]"],
        ),
        (
            "sea_singular",
            vec!["demo", "--sea", &sea_singular, "--out", "unused_out"],
            2,
            &["singular.toml", "K[0][0]"],
        ),
        (
            "scene_missing",
            vec!["simulate", "--scene", "no/such.toml", "--out", "unused_out"],
            2,
            &["no/such.toml"],
        ),
        (
            "out_is_file",
            vec!["simulate", "--scene", &scene, "--out", &a_file],
            2,
            &["--out", "not a directory"],
        ),
        (
            "out_under_file",
            vec!["simulate", "--scene", &scene, "--out", &sub],
            2,
            &["--out"],
        ),
        (
            "out_dot",
            vec!["simulate", "--scene", &scene, "--out", "."],
            2,
            &["--out"],
        ),
        (
            "demo_out_file",
            vec!["demo", "--out", &a_file],
            2,
            &["not a directory"],
        ),
        (
            "demo_urdf_missing",
            vec![
                "demo",
                "--urdf",
                "no/such.urdf",
                "--out",
                "unused_out",
                "--quiet",
            ],
            2,
            &["no/such.urdf"],
        ),
        (
            "posture",
            vec!["stiffness", "--posture", "sitting"],
            2,
            &["sitting"],
        ),
        ("eval_nothing", vec!["model", "eval"], 2, &["--random"]),
        (
            "eval_syntax",
            vec!["model", "eval", "--state", &state_syntax],
            2,
            &["syntax.json"],
        ),
        (
            "eval_type",
            vec!["model", "eval", "--state", &state_type],
            2,
            &["type.json"],
        ),
        (
            "eval_empty",
            vec!["model", "eval", "--state", &state_empty],
            2,
            &["empty.json"],
        ),
        (
            "eval_random_text",
            vec!["model", "eval", "--random", "many"],
            2,
            &["many"],
        ),
        ("nlp_unknown", vec!["nlp", "solve", "hs999"], 2, &["hs999"]),
        (
            "nlp_unsolved",
            vec!["nlp", "solve", "hs013"],
            1,
            &["hs013", "not solved"],
        ),
        (
            "plan_bad",
            vec!["plan", "--state", &plan_bad],
            2,
            &["plan.json"],
        ),
        ("unknown_command", vec!["walk"], 2, &["walk"]),
        (
            "unknown_flag",
            vec!["simulate", "--scene", &scene, "--out", "x", "--fast"],
            2,
            &["--fast"],
        ),
    ];
    for (case, args, code, needles) in cases {
        let o = seawalk(&args, d.path());
        check(case, &o, code, needles);
    }
    assert!(
        !d.path().join("unused_out").exists(),
        "nothing written for bad input"
    );
}
