//! Bad gait settings and unreachable steps give clear errors, never a panic.
use seawalk::gait::{initial_guess, Curves, GaitError, GaitOcp, GaitSettings};
use seawalk::model::Foot;
use seawalk::model::Model;
use seawalk::sqp::Problem;

#[test]
fn bad_settings_name_the_field_and_reason() {
    let cases: [(GaitSettings, &str); 6] = [
        (
            GaitSettings {
                t_ssp: -0.6,
                ..Default::default()
            },
            "t_ssp",
        ),
        (
            GaitSettings {
                t_dsp: 0.0,
                ..Default::default()
            },
            "t_dsp",
        ),
        (
            GaitSettings {
                degree: 4,
                ..Default::default()
            },
            "degree",
        ),
        (
            GaitSettings {
                grid_dt: 0.007,
                ..Default::default()
            },
            "grid_dt",
        ),
        (
            GaitSettings {
                trunk_coeffs: 200,
                ..Default::default()
            },
            "grid_dt",
        ),
        (
            GaitSettings {
                cop_fraction: 1.5,
                ..Default::default()
            },
            "cop_fraction",
        ),
    ];
    for (s, field) in cases {
        match s.validate() {
            Err(GaitError::InvalidSetting { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let e = GaitSettings::from_toml_str("t_ssp = 0.5\nspeed = 3\n", "cfg.toml").unwrap_err();
    assert!(
        e.to_string().starts_with("cfg.toml:") && e.to_string().contains("speed"),
        "{e}"
    );
    assert!(GaitSettings::from_toml_str("t_ssp = 0.5\n", "cfg.toml").is_ok());
}

#[test]
fn an_unreachable_step_is_an_error_naming_the_time() {
    let model = Model::bundled();
    let s = GaitSettings {
        step_length: 1.2,
        ..Default::default()
    };
    let e = GaitOcp::new(&model, s, None).unwrap_err();
    assert!(matches!(e, GaitError::Unreachable { .. }), "{e}");
    assert!(e.to_string().contains("cannot reach"), "{e}");
}

/// Trunk height of the default guess at mid-SSP, above the stance sole.
fn guess_height(l: f64) -> f64 {
    let s = GaitSettings {
        step_length: l,
        ..Default::default()
    };
    let curves = Curves::new(&s).unwrap();
    let c = curves.expand(&initial_guess(&curves, &s));
    curves.trunk().eval(&c.trunk[1], 0.5 * s.t_ssp, 0)
}

/// Steps the nominal-height guess reaches keep it exactly (2 cm below the
/// nominal standing height); 0.48 m, out of its reach, gets a lower trunk
/// that the OCP accepts.
#[test]
fn only_an_out_of_reach_step_gets_a_lowered_guess() {
    let model = Model::bundled();
    let ny = model.nominal_posture();
    let nominal = ny[1] - model.sole_pose(Foot::Left, &ny)[1] - 0.02;
    for k in 0..=22 {
        let l = 0.02 * k as f64;
        assert!((guess_height(l) - nominal).abs() < 1e-12, "L {l}");
    }
    assert!(guess_height(0.48) < nominal - 0.01);
    // The OCP lowers its default guess only after finding the nominal one
    // unreachable, and starts from exactly the guess `initial_guess` gives.
    for l in [0.0, 0.2, 0.44, 0.48] {
        let s = GaitSettings {
            step_length: l,
            ..Default::default()
        };
        let ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
        let mut z = vec![0.0; ocp.n()];
        ocp.initial_point(&mut z);
        let guess = initial_guess(ocp.curves(), &s);
        let same = z
            .iter()
            .zip(&guess)
            .all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same && z.len() == guess.len(), "L {l}");
    }
}

#[test]
fn a_knee_minimum_above_the_urdf_limit_names_the_setting() {
    let model = Model::bundled();
    let s = GaitSettings {
        knee_min: 3.0,
        ..Default::default()
    };
    // Valid on its own (positive); it contradicts the URDF's knee limit.
    assert!(s.validate().is_ok());
    match GaitOcp::new(&model, s, None).unwrap_err() {
        GaitError::InvalidSetting { field, reason, .. } => {
            assert_eq!(field, "knee_min");
            assert!(reason.contains("URDF"), "{reason}");
        }
        e => panic!("{e}"),
    }
}

/// Every command that reads a gait `--config` names the file (and the
/// field) when a value in it is out of range, before any solve starts.
#[test]
fn every_config_reading_command_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad_gait.toml");
    std::fs::write(&cfg, "t_ssp = -0.5\n").unwrap();
    let (c, out) = (cfg.to_str().unwrap(), dir.path().join("out"));
    let out = out.to_str().unwrap();
    let commands: [&[&str]; 3] = [
        &[
            "optimize",
            "--step-length",
            "0.1",
            "--config",
            c,
            "--out",
            out,
        ],
        &["compare-actuation", "--config", c, "--out", out, "--quiet"],
        &[
            "library",
            "--step-lengths",
            "0.1",
            "--config",
            c,
            "--out",
            out,
            "--quiet",
        ],
    ];
    for args in commands {
        let r = std::process::Command::new(env!("CARGO_BIN_EXE_seawalk"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(c) && err.contains("t_ssp"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
