//! A small library on a coarse discretisation (seconds per task), built
//! once per test binary.
#![allow(dead_code)]
use seawalk::gait::{Actuation, GaitSettings};
use seawalk::library::{build, BuildReport, BuildSpec, Task};
use seawalk::model::BUNDLED_SEA_TOML;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A shortened discretisation: half the default knots (20 trunk, 16 swing
/// coefficients), a 10 ms grid and a 2 % margin so that the limits hold
/// between grid points. (The 12-coefficient setting of tests/gait_solve.rs
/// solves to a step with almost no normal force mid-swing: no room for
/// blends.)
pub fn coarse() -> GaitSettings {
    GaitSettings {
        trunk_coeffs: 20,
        swing_coeffs: 16,
        grid_dt: 0.01,
        margin: 0.02,
        actuation: Actuation::Sea,
        ..GaitSettings::default()
    }
}

/// A build spec over step lengths `lengths` (height 0), one job.
pub fn spec(lengths: &[f64]) -> BuildSpec {
    let tasks = lengths.iter().map(|&l| Task::new(l, 0.0)).collect();
    let mut s = BuildSpec::new(
        coarse(),
        tasks,
        BUNDLED_SEA_TOML.to_string(),
        "<bundled urdf/c_runner.toml>".into(),
    );
    s.jobs = 2;
    s
}

/// The shared library: L = 0.12, 0.14, 0.16 m.
pub const LENGTHS: [f64; 3] = [0.12, 0.14, 0.16];

struct Shared {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    report: BuildReport,
}

static SHARED: OnceLock<Shared> = OnceLock::new();

/// The shared library's directory and the report of its build.
pub fn shared() -> (&'static Path, &'static BuildReport) {
    let s = SHARED.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("lib");
        let report = build(&dir, &spec(&LENGTHS), &|_| {}).unwrap();
        Shared {
            _tmp: tmp,
            dir,
            report,
        }
    });
    (&s.dir, &s.report)
}

/// Copies a library directory tree.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}
