//! The demo pipeline end to end (small push sweep): every step runs, its
//! files are written, and the closed-loop outcomes are the expected ones.
use seawalk::demo::{run, DemoSettings, StageProgress};
use seawalk::model::Model;

#[test]
fn demo_runs_the_pipeline_and_writes_its_results() {
    let d = tempfile::tempdir().unwrap();
    let s = DemoSettings {
        out: d.path().join("demo"),
        urdf: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/c_runner.urdf"),
        scenes: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"),
        impulses: vec![5.0, 60.0],
        walk_quick: true,
    };
    let events = std::sync::Mutex::new(Vec::<StageProgress>::new());
    let r = run(&s, &Model::bundled(), &|p| events.lock().unwrap().push(p)).unwrap();
    // Every stage reports its start and ends with all its units done.
    let events = events.into_inner().unwrap();
    for stage in [
        "SQP: HS test set",
        "closed-loop scenes",
        "push-recovery sweep",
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
    assert_eq!(r.model_check, "ok");
    assert!((r.mass_kg - 67.0).abs() < 1e-9);
    assert!(r.nlp_solved[0] as f64 >= 0.95 * r.nlp_solved[1] as f64);
    let status = |n: &str| {
        r.scenes
            .iter()
            .find(|s| s.name == n)
            .unwrap()
            .status
            .clone()
    };
    assert_eq!(status("stand_balance"), "completed");
    assert_eq!(status("push"), "completed");
    assert_eq!(status("passive_fall"), "fell");
    // A small push is recovered, a 60 N s one (0.9 m/s on 67 kg) is not.
    assert!(!r.push_sweep[0].fell && r.push_sweep[1].fell);
    assert_eq!(r.max_impulse_survived_ns, 5.0);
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
