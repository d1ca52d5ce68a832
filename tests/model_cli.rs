//! The model CLI: eval output shape, and bad SEA files / states get one
//! clear line naming file and field, exit code 2, no panic.
use std::process::Command;

fn seawalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn sea_toml() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/c_runner.toml")).unwrap()
}

fn assert_one_line_error(out: &std::process::Output, needles: &[&str]) {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "missing '{n}' in: {}", lines[0]);
    }
}

#[test]
fn model_check_passes_on_the_bundled_robot() {
    let out = seawalk(&["model", "check"]);
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn eval_prints_the_documented_json() {
    let out = seawalk(&["model", "eval", "--random", "3", "--seed", "7"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &v["samples"];
    assert_eq!(s.as_array().unwrap().len(), 3);
    let m = s[0]["M"].as_array().unwrap();
    assert_eq!(m.len(), 9);
    assert_eq!(m[0].as_array().unwrap().len(), 9);
    assert_eq!(s[0]["J_l"].as_array().unwrap().len(), 3);
    assert_eq!(s[0]["J_r"][0].as_array().unwrap().len(), 9);
    for f in ["y", "yd", "ydd", "h", "g"] {
        assert_eq!(s[0][f].as_array().unwrap().len(), 9, "{f}");
    }
    assert_eq!(s[0]["com"].as_array().unwrap().len(), 2);
    assert_eq!(s[0]["sole_l"].as_array().unwrap().len(), 3);
    // Same seed, same states.
    let again = seawalk(&["model", "eval", "--random", "3", "--seed", "7"]);
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn bad_sea_files_are_named_errors() {
    let d = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "wrong_size.toml",
            sea_toml().replacen("  [0.0,  0.0,  0.0,  0.0,  0.0,  1.62],\n", "", 1),
            &["wrong_size.toml", "B", "6x6", "5 rows"],
        ),
        (
            "negative.toml",
            sea_toml().replacen("560.0", "-560.0", 1),
            &["negative.toml", "K[1][1]", "positive"],
        ),
        (
            "asym.toml",
            sea_toml().replacen("[451.0,   0.0", "[451.0,  50.0", 1),
            &["asym.toml", "K[1][0]", "symmetric"],
        ),
        (
            "syntax.toml",
            sea_toml().replacen("kp = 66.83", "kp = ", 1),
            &["syntax.toml", "toml"],
        ),
    ];
    for (name, text, needles) in cases {
        assert_ne!(text, sea_toml(), "{name}: mutation did not apply");
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        let out = seawalk(&["model", "check", "--sea", p.to_str().unwrap()]);
        assert_one_line_error(&out, needles);
    }
}

#[test]
fn bad_state_files_are_named_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("state.json");
    std::fs::write(&p, r#"{"samples": [{"y": [0, 1, 2]}]}"#).unwrap();
    let out = seawalk(&["model", "eval", "--state", p.to_str().unwrap()]);
    assert_one_line_error(&out, &["state.json", "samples[0].y", "9 numbers"]);
}

#[test]
fn stale_urdf_fails_the_check() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("c_runner.urdf");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/c_runner.urdf"))
        .unwrap();
    std::fs::write(&p, text.replace("10.5", "11.0")).unwrap();
    let out = seawalk(&["model", "check", "--urdf", p.to_str().unwrap()]);
    assert_one_line_error(&out, &["stale", "python3 -m codegen model"]);
}

/// A scratch checkout: the URDF, generated/model/mod.rs and codegen/*.py.
fn scratch_checkout() -> tempfile::TempDir {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = tempfile::tempdir().unwrap();
    for sub in ["urdf", "generated/model", "codegen"] {
        std::fs::create_dir_all(d.path().join(sub)).unwrap();
    }
    std::fs::copy(
        root.join("urdf/c_runner.urdf"),
        d.path().join("urdf/c_runner.urdf"),
    )
    .unwrap();
    std::fs::copy(
        root.join("generated/model/mod.rs"),
        d.path().join("generated/model/mod.rs"),
    )
    .unwrap();
    for e in std::fs::read_dir(root.join("codegen")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "py") {
            std::fs::copy(&p, d.path().join("codegen").join(p.file_name().unwrap())).unwrap();
        }
    }
    d
}

fn check_in(d: &std::path::Path, urdf: &str) -> std::process::Output {
    let root = d.to_str().unwrap();
    let urdf = d.join(urdf);
    seawalk(&[
        "model",
        "check",
        "--root",
        root,
        "--urdf",
        urdf.to_str().unwrap(),
    ])
}

#[test]
fn model_check_says_what_it_compared() {
    let d = scratch_checkout();
    let out = check_in(d.path(), "urdf/c_runner.urdf");
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "compiled into this binary",
        "c_runner.urdf",
        "source files",
        "same stamp as generated/",
    ] {
        assert!(text.contains(needle), "missing '{needle}' in:\n{text}");
    }
}

#[test]
fn a_changed_generator_file_is_named() {
    let d = scratch_checkout();
    let p = d.path().join("codegen/emit_rust.py");
    let mut text = std::fs::read_to_string(&p).unwrap();
    text.push(' ');
    std::fs::write(&p, text).unwrap();
    let out = check_in(d.path(), "urdf/c_runner.urdf");
    assert_one_line_error(
        &out,
        &[
            "generated/ is stale",
            "codegen/emit_rust.py changed",
            "python3 -m codegen model",
        ],
    );
}

/// A codegen commit that died between two renames leaves its journal; the
/// check says so and names the command that completes it.
#[test]
fn an_interrupted_codegen_commit_fails_the_check() {
    let d = scratch_checkout();
    std::fs::write(
        d.path().join("generated/.codegen-journal"),
        r#"{"moves": []}"#,
    )
    .unwrap();
    let out = check_in(d.path(), "urdf/c_runner.urdf");
    assert_one_line_error(&out, &["interrupted", "python3 -m codegen model"]);
}

#[test]
fn generated_newer_than_the_binary_asks_for_a_rebuild() {
    // The URDF and generated/ on disk agree with each other (as after a
    // regeneration) but not with the kernels compiled into this binary.
    let d = scratch_checkout();
    let urdf = d.path().join("urdf/c_runner.urdf");
    let text = std::fs::read_to_string(&urdf)
        .unwrap()
        .replace("10.5", "11.0");
    std::fs::write(&urdf, &text).unwrap();
    let new_sha = seawalk::model::stamp::sha256_file(&urdf).unwrap();
    let mod_rs = d.path().join("generated/model/mod.rs");
    let stamped = std::fs::read_to_string(&mod_rs)
        .unwrap()
        .replace(seawalk::model::stamp::generated_sha256(), &new_sha);
    std::fs::write(&mod_rs, stamped).unwrap();
    let out = check_in(d.path(), "urdf/c_runner.urdf");
    assert_one_line_error(&out, &["newer than this binary", "cargo build"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("stale"));
}

#[test]
fn a_missing_urdf_fails_the_check_by_name() {
    let d = scratch_checkout();
    let out = check_in(d.path(), "urdf/absent.urdf");
    assert_one_line_error(&out, &["absent.urdf"]);
}

/// Issue 14: a misspelt key is rejected (it used to be ignored and zeros
/// used), and an output that overflows is an error, not a `null`.
#[test]
fn state_files_reject_unknown_keys_and_overflowing_outputs() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("state.json");
    let y = "[0, 0.9, 0, -0.3, 0.6, -0.3, -0.3, 0.6, -0.3]";
    std::fs::write(&p, format!(r#"{{"samples": [{{"y": {y}, "ydd_": {y}}}]}}"#)).unwrap();
    let out = seawalk(&["model", "eval", "--state", p.to_str().unwrap()]);
    assert_one_line_error(&out, &["state.json", "unknown field `ydd_`"]);
    std::fs::write(&p, format!(r#"{{"samples": [{{"y": {y}}}], "extra": 1}}"#)).unwrap();
    let out = seawalk(&["model", "eval", "--state", p.to_str().unwrap()]);
    assert_one_line_error(&out, &["state.json", "unknown field `extra`"]);
    let huge = "[0, 0, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300, 1e300]";
    std::fs::write(
        &p,
        format!(r#"{{"samples": [{{"y": {y}, "yd": {huge}, "ydd": {huge}}}]}}"#),
    )
    .unwrap();
    let out = seawalk(&["model", "eval", "--state", p.to_str().unwrap()]);
    assert_one_line_error(&out, &["state.json", "samples[0]", "not finite"]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("null"));
}
