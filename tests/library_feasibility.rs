//! Phase 1 (`library::phase1`): a task no attempt solves gets a feasibility
//! solve with the cost dropped. On a task made infeasible on purpose (a
//! normal-force floor of twice the robot's weight: over a periodic step the
//! mean vertical ground force is the weight, so no gait holds it) the
//! library reports `locally_infeasible` with the group that cannot hold; on
//! a feasible task phase 1 finds a feasible point (the verdict is not a
//! foregone one).
use seawalk::gait::{GaitSettings, PrimitiveStatus};
use seawalk::library::{build, phase1, BuildSpec, Library, Task};
use seawalk::model::{Model, BUNDLED_SEA_TOML};
use seawalk::sqp::SqpStatus;

mod library_common;
use library_common::coarse;

/// A coarser discretisation than the other library tests' (a 20 ms grid,
/// fewer knots: the elastic QPs of an infeasible task go to clarabel) with
/// f_z >= 2 m g on every stance sole. 10 iterations: the two attempts before
/// phase 1 only have to fail (they end `max_iterations` either way), and
/// phase 1 reaches its verdict in 4 (measured: 31.9 s for the test at load
/// 5, against 77.9 s with 30).
fn impossible(model: &Model) -> GaitSettings {
    GaitSettings {
        fz_min: 2.0 * model.total_mass() * model.gravity_accel(),
        trunk_coeffs: 14,
        swing_coeffs: 12,
        grid_dt: 0.02,
        max_iter: 10,
        ..coarse()
    }
}

#[test]
fn a_task_no_gait_can_hold_is_reported_locally_infeasible_with_its_binding_group() {
    let model = Model::bundled();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("lib");
    let mut spec = BuildSpec::new(
        impossible(&model),
        vec![Task::new(0.12, 0.0)],
        BUNDLED_SEA_TOML.to_string(),
        "<bundled>".into(),
    );
    spec.max_attempts = 1;
    let report = build(&dir, &spec, &|_| {}).unwrap();
    assert_eq!(report.failed.len(), 1, "{report:?}");
    let lib = Library::open(&dir).unwrap();
    let e = &lib.entries()[0];
    assert_eq!(e.status, PrimitiveStatus::LocallyInfeasible, "{e:?}");
    let f = e.feasibility.as_ref().expect("a phase-1 record");
    assert_eq!(f.sqp_status, SqpStatus::LocallyInfeasible, "{f:?}");
    assert!(!f.feasible && f.max_violation_grid > 1e-3, "{f:?}");
    assert_eq!(f.binding_group.as_deref(), Some("unilateral"), "{f:?}");
    eprintln!("{e:?}");
    assert_eq!(e.binding_group.as_deref(), Some("unilateral"));
    // primitive.json says the same, and an unsolved task has no tangent.
    let p = lib.primitive(e.task()).unwrap();
    assert_eq!(p.status, PrimitiveStatus::LocallyInfeasible);
    assert_eq!(p.binding_group.as_deref(), Some("unilateral"));
    assert!(lib.tangent(e.task()).is_err());
}

#[test]
fn phase_one_finds_a_feasible_point_of_a_feasible_task() {
    let model = Model::bundled();
    let s = GaitSettings {
        step_length: 0.12,
        ..coarse()
    };
    let f = phase1(&model, &s, None).unwrap();
    assert!(f.feasible, "{f:?}");
    assert!(f.sqp_status.is_solved(), "{f:?}");
    assert!(f.max_violation_fine_grid <= s.tol, "{f:?}");
}
