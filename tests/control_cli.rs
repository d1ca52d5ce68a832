//! `seawalk stiffness` and `seawalk bench control` through the binary.
use std::process::Command;

fn seawalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(args)
        .output()
        .expect("run seawalk")
}

fn mat(v: &serde_json::Value, n: usize) -> Vec<Vec<f64>> {
    let rows = v.as_array().expect("matrix rows");
    assert_eq!(rows.len(), n);
    rows.iter()
        .map(|r| {
            let r: Vec<f64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(r.len(), n);
            r
        })
        .collect()
}

#[test]
fn stiffness_json_has_the_documented_fields() {
    let out = seawalk(&["stiffness", "--posture", "nominal", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["y"].as_array().unwrap().len(), 9);
    assert_eq!(v["stance"], "left");
    let kj = mat(&v["K_joint"], 6);
    assert_eq!(kj[1][1], 560.0);
    let k = mat(&v["K_com_ssp"], 3);
    for i in 0..3 {
        assert!(k[i][i] > 0.0);
        for j in 0..3 {
            assert!((k[i][j] - k[j][i]).abs() < 1e-9 * k[1][1]);
        }
    }
    let kx = v["K_x_opt"].as_f64().unwrap();
    let h = v["com_height"].as_f64().unwrap();
    assert!((kx - 67.0 * 9.81 / h).abs() < 1.0, "{kx}");
    assert!((v["K_x_opt_numeric"].as_f64().unwrap() / kx - 1.0).abs() < 1e-6);
    mat(&v["K_opt"], 3);
    mat(&v["K_com_opt_ssp"], 3);
    mat(&v["K_com_dsp_sum"], 3);
}

#[test]
fn unknown_posture_is_a_clean_error() {
    let out = seawalk(&["stiffness", "--posture", "handstand"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("handstand") && err.contains("nominal"),
        "{err}"
    );
}

/// Issue 14: the SEA file is read at run time, so an edited stiffness is
/// what `stiffness` computes with, and the JSON says which file (and hash).
#[test]
fn a_changed_k_in_a_copied_sea_file_changes_the_stiffness_output() {
    let d = tempfile::tempdir().unwrap();
    let orig = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/c_runner.toml"))
        .unwrap();
    let stiff = orig.replacen("451.0", "902.0", 2);
    assert_ne!(stiff, orig, "the hip stiffness entry was found");
    let p = d.path().join("stiff.toml");
    std::fs::write(&p, &stiff).unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["stiffness", "--json"];
        args.extend_from_slice(extra);
        let out = seawalk(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let base = run(&[]);
    let changed = run(&["--sea", p.to_str().unwrap()]);
    assert_eq!(mat(&base["K_joint"], 6)[0][0], 451.0);
    assert_eq!(mat(&changed["K_joint"], 6)[0][0], 902.0);
    assert_ne!(
        mat(&base["K_com_ssp"], 3),
        mat(&changed["K_com_ssp"], 3),
        "K_CoM (25) follows the joint stiffness"
    );
    assert_eq!(base["provenance"]["sea"]["file"], "urdf/c_runner.toml");
    assert_eq!(changed["provenance"]["sea"]["file"], p.to_str().unwrap());
    assert_ne!(
        base["provenance"]["sea"]["sha256"],
        changed["provenance"]["sea"]["sha256"]
    );
    // A missing --sea file is bad input, one line, exit 2.
    let out = seawalk(&["stiffness", "--sea", "no/such.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.toml"));
}

/// Issue 10: the designed stiffness is directly usable as `--sea`:
/// `stiffness --out FILE` writes the SEA file with K_opt on each leg, and
/// `stiffness --sea FILE` runs with exactly that K (and the rest unchanged).
#[test]
fn the_designed_stiffness_file_round_trips_to_the_same_k() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("k_opt.toml");
    let run = |args: &[&str]| {
        let out = seawalk(args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let design = run(&["stiffness", "--json", "--out", p.to_str().unwrap()]);
    assert_eq!(design["sea_file_written"], p.to_str().unwrap());
    let k_opt = mat(&design["K_opt"], 3);
    let used = run(&["stiffness", "--json", "--sea", p.to_str().unwrap()]);
    let k = mat(&used["K_joint"], 6);
    for i in 0..6 {
        for j in 0..6 {
            let want = if i / 3 == j / 3 {
                k_opt[i % 3][j % 3]
            } else {
                0.0
            };
            assert_eq!(k[i][j], want, "K[{i}][{j}]");
        }
    }
    assert_ne!(k[0][0], 451.0, "K_opt differs from the bundled K");
    // Every other datum is the source's.
    let text = std::fs::read_to_string(&p).unwrap();
    let (a, b) = (
        seawalk::model::SeaParams::from_toml_str(&text, "k_opt.toml").unwrap(),
        seawalk::model::SeaParams::bundled(),
    );
    assert_eq!(a.B, b.B);
    assert_eq!(
        (a.tau_m_max, a.thetad_max, a.tau_max, a.kp, a.kvi, a.kvp),
        (b.tau_m_max, b.thetad_max, b.tau_max, b.kp, b.kvi, b.kvp)
    );
    assert_eq!(
        (a.motor_viscous, a.motor_coulomb),
        (b.motor_viscous, b.motor_coulomb)
    );
    // An unwritable --out (under a regular file) is bad input naming the path.
    let bad = p.join("k.toml");
    let out = seawalk(&["stiffness", "--out", bad.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains(bad.to_str().unwrap()));
}
