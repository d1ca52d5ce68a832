//! `seawalk nlp list|solve` as a user sees them: the JSON contract of
//! `nlp solve --json` and one-line errors with exit code 2.
use std::process::Command;

fn seawalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(args)
        .output()
        .expect("run seawalk")
}

#[test]
fn nlp_solve_json_has_the_documented_fields() {
    let out = seawalk(&["nlp", "solve", "hs071", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "name",
        "status",
        "f",
        "x",
        "iterations",
        "solve_time_s",
        "kkt",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    assert_eq!(v["name"], "hs071");
    assert_eq!(v["status"], "solved");
    assert!((v["f"].as_f64().unwrap() - 17.0140173).abs() < 1e-6);
    assert_eq!(v["x"].as_array().unwrap().len(), 4);
    for key in ["primal", "dual", "compl"] {
        assert!(
            v["kkt"][key].as_f64().unwrap() <= 1e-6,
            "kkt.{key} = {}",
            v["kkt"][key]
        );
    }
}

#[test]
fn nlp_list_names_every_generated_problem() {
    let out = seawalk(&["nlp", "list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().count() >= 60);
    assert!(text.contains("hs071") && text.contains("hs113"));
}

#[test]
fn unknown_problem_is_a_one_line_error_with_exit_code_2() {
    let out = seawalk(&["nlp", "solve", "hs999"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("hs999") && err.contains("nlp list"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// Issue 14: an `nlp solve` that ends unsolved (hs013's degenerate optimum
/// ends in `qp_failure`) exits 1, with its result still printed.
#[test]
fn an_unsolved_problem_exits_with_code_1() {
    let out = seawalk(&["nlp", "solve", "hs013", "--json"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_ne!(v["status"], "solved");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("hs013") && err.contains("not solved"), "{err}");
    assert!(!err.contains("panicked"));
}
