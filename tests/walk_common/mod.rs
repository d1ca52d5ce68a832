//! A coarse step primitive solved in a few seconds (12 coefficients per
//! curve on a 20 ms grid, as tests/gait_solve.rs), for the walking tests.
#![allow(dead_code)]
use seawalk::gait::{optimize, Actuation, GaitSettings, Primitive, PrimitiveStatus};
use seawalk::model::Model;
use seawalk::sim::simulation::Recording;
use seawalk::walk::{run_walk, WalkResult, WalkSpec};

pub fn coarse_settings(step_length: f64, actuation: Actuation) -> GaitSettings {
    GaitSettings {
        step_length,
        trunk_coeffs: 12,
        swing_coeffs: 12,
        grid_dt: 0.02,
        margin: 0.05,
        actuation,
        ..GaitSettings::default()
    }
}

pub fn coarse_primitive(model: &Model) -> Primitive {
    let (p, _) = optimize(model, &coarse_settings(0.14, Actuation::Sea), None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "{:?}",
        p.violations_fine_grid
    );
    p
}

/// A walk with no recording and no progress output (the tests read its
/// metrics and outcome only).
pub fn walk_unrecorded(model: &Model, p: &Primitive, spec: &WalkSpec) -> WalkResult {
    run_walk(model, p, spec, Recording::Off, &mut |_| {}).unwrap()
}
