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
