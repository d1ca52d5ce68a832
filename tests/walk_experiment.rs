//! `seawalk experiment flat --quick` end to end through the command line:
//! metrics.json has the required fields, log.csv the `simulate` columns,
//! the plots and the animation are written, and a rerun into the same
//! directory replaces it as a whole (no file of the earlier run survives).
use std::process::Command;

mod walk_common;

#[test]
fn flat_experiment_writes_metrics_logs_and_plots_and_reruns_cleanly() {
    let model = seawalk::model::Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let d = tempfile::tempdir().unwrap();
    let prim = d.path().join("primitive.json");
    std::fs::write(&prim, serde_json::to_string(&p).unwrap()).unwrap();
    let out = d.path().join("flat");
    let run = || {
        let o = Command::new(env!("CARGO_BIN_EXE_seawalk"))
            .args(["experiment", "flat", "--quick", "--primitive"])
            .arg(&prim)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["fell"], false, "{m:#}");
    assert_eq!(m["status"], "completed");
    assert!(m["distance_m"].as_f64().unwrap() >= 3.0);
    assert!(m["duration_s"].as_f64().unwrap() > 15.0);
    for k in ["cot_link", "cot_mech", "cot_elec"] {
        let v = m[k].as_f64().unwrap();
        assert!(v.is_finite() && v > 0.0, "{k} = {v}");
        assert!(m["cot_optimiser"][k].as_f64().unwrap() > 0.0);
        assert!(m["cot_paper"][k].as_f64().unwrap() > 0.0);
    }
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    assert!(header.starts_with("t,y_0,"), "{header}");
    assert!(
        header.contains("tau_m_5") && header.ends_with("W_r_2"),
        "{header}"
    );
    for f in [
        "summary.svg",
        "animation.html",
        "com.svg",
        "footholds.svg",
        "walk.csv",
        "footholds.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // A stray file in the output is gone after a rerun.
    std::fs::write(out.join("stale.txt"), "old").unwrap();
    run();
    assert!(
        !out.join("stale.txt").exists(),
        "the rerun kept a stale file"
    );
    assert!(out.join("metrics.json").is_file());
}
