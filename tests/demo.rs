//! The demo pipeline end to end (small push sweep): every step runs, its
//! files are written, and the closed-loop outcomes are the expected ones.
use seawalk::demo::{run, DemoSettings, StageProgress};
use seawalk::model::Model;

#[path = "walk_common/mod.rs"]
mod walk_common;

#[test]
fn demo_runs_the_pipeline_and_writes_its_results() {
    let d = tempfile::tempdir().unwrap();
    let s = DemoSettings {
        out: d.path().join("demo"),
        urdf: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/c_runner.urdf"),
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        impulses: vec![5.0, 60.0],
        walk_quick: true,
        cache: d.path().join("cache"),
        library_gait: walk_common::coarse_settings(0.14, seawalk::gait::Actuation::Sea),
        sea_lengths: vec![0.12, 0.14],
        rigid_lengths: vec![],
        walk_experiments: vec!["flat".into(), "seesaw".into()],
    };
    let events = std::sync::Mutex::new(Vec::<StageProgress>::new());
    let r = run(&s, &Model::bundled(), &|p| events.lock().unwrap().push(p)).unwrap();
    stages_report_every_unit(&events.into_inner().unwrap());
    assert_eq!(r.model_check, "ok");
    assert!((r.mass_kg - 67.0).abs() < 1e-9);
    assert!(r.nlp_solved[0] as f64 >= 0.95 * r.nlp_solved[1] as f64);
    let status = |n: &str| {
        r.scenes
            .iter()
            .find(|s| s.name == n)
            .unwrap()
            .status
            .label()
    };
    assert_eq!(status("stand_balance"), "completed");
    assert_eq!(status("push"), "completed");
    assert_eq!(status("passive_fall"), "fell");
    // A small push is recovered, a 60 N s one (0.9 m/s on 67 kg) is not.
    assert!(!r.push_sweep[0].fell && r.push_sweep[1].fell);
    assert_eq!(r.max_impulse_survived_ns, 5.0);
    // The bound printed beside the sweep is the one for the height the
    // sweep pushes at (the hip axis), not the plain `m omega d`.
    let m = Model::bundled();
    let h_push = seawalk::control::capture::push_height(&m, &m.nominal_posture(), 0.0);
    assert!((r.ankle_bound.push_height_m - h_push).abs() < 1e-12);
    assert!((r.ankle_bound.push_height_m - r.ankle_bound.com_height_m).abs() > 1e-3);
    for f in [
        "summary.json",
        "stiffness.json",
        "push_sweep/push_sweep.csv",
        "push_sweep/push_sweep.svg",
        "push_sweep/push_sweep.json",
        "push/log.csv",
        "push/summary.json",
    ] {
        assert!(s.out.join(f).is_file(), "{f} missing");
    }
    report_is_self_contained(&s.out);
    assert!(r.library.starts_with("built into"), "{}", r.library);
    second_run_solves_nothing(&s);
    assert_eq!(r.walking["flat"]["status"], "completed");
    // A figure that does not exist (no run walked) is absent, never a null
    // that marks the experiment's numbers as non-finite.
    for (name, m) in r.walking.as_object().unwrap() {
        assert!(m.get("non_finite").is_none(), "{name}: {m}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(j["scenes"].as_array().unwrap().len(), 5);
    // The sweep's own file carries the provenance of every result file.
    let sweep: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(s.out.join("push_sweep/push_sweep.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(sweep["provenance"], j["provenance"]);
    assert_eq!(
        sweep["provenance"]["sea"]["sha256"].as_str().unwrap().len(),
        64
    );
    assert_eq!(
        sweep["results"].as_array().unwrap().len(),
        r.push_sweep.len()
    );
}

/// Every stage reports its start and ends with all its units done.
fn stages_report_every_unit(events: &[StageProgress]) {
    for stage in [
        "SQP: HS test set",
        "closed-loop scenes",
        "push-recovery sweep",
        "primitive library",
        "walking",
    ] {
        let of: Vec<_> = events.iter().filter(|p| p.stage == stage).collect();
        assert_eq!(of.first().map(|p| p.done), Some(0), "{stage} start");
        let last = of.iter().map(|p| p.done).max().unwrap();
        assert_eq!(last, of[0].total, "{stage} end");
        assert_eq!(
            of.len() as u64,
            of[0].total + 1,
            "{stage}: one report per unit"
        );
    }
}

/// The walking report: self-contained HTML (plots inline, no external
/// source), the key figures beside the paper's, links to the files.
fn report_is_self_contained(out: &std::path::Path) {
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for w in [
        "Key figures beside the paper",
        "0.13 / 1.21 / 3.16",
        "<svg",
        "walk/flat/metrics.json",
        "srcdoc=",
    ] {
        assert!(html.contains(w), "report.html lacks {w}");
    }
    assert!(
        !html.contains("src=\"http") && !html.contains("<script src"),
        "report.html loads something"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("| flat walk at 0.175 m/s (closed loop) | completed"),
        "{md}"
    );
}

/// A second demo finds both libraries in the cache: nothing is solved.
fn second_run_solves_nothing(s: &DemoSettings) {
    let c = seawalk::demo::StageCounter::start("cache", 2, &|_| {});
    let again = seawalk::demo::demo_libraries(
        &Model::bundled(),
        &s.cache,
        &s.library_gait,
        [&s.sea_lengths, &s.rigid_lengths],
        &c,
    )
    .unwrap();
    assert_eq!(again.solved_now, 0);
}

#[test]
fn a_missing_urdf_fails_the_demo_instead_of_skipping_the_check() {
    let d = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["demo", "--quiet", "--urdf", "no/such.urdf", "--out"])
        .arg(d.path().join("demo"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no/such.urdf") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!err.contains("skipped"), "{err}");
}
