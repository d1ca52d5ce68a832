//! Step adaptation (the MPC step planner at every touchdown from the
//! measured CoM state, the re-based reference, the heuristic (17)) keeps
//! the robot up after a push that makes balancing alone fall.
use seawalk::model::Model;
use seawalk::walk::experiment::{push_run, PushPhase};
use seawalk::walk::WalkStatus;

mod walk_common;

#[test]
fn step_adaptation_survives_a_push_that_balancing_alone_does_not() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    // Backward, centred on mid-DSP of the third step (0.1 s at the trunk).
    // On this primitive balancing alone falls from 16 N s on, with
    // adaptation the robot walks on up to at least 18 N s.
    let impulse = -17.0;
    let without = push_run(&model, &p, PushPhase::Dsp, impulse, false).unwrap();
    assert_eq!(
        without.metrics.status,
        WalkStatus::Fell,
        "balancing alone survived {impulse} N s: {}",
        without.metrics.reason
    );
    assert!(without.metrics.planner.is_none());
    let with = push_run(&model, &p, PushPhase::Dsp, impulse, true).unwrap();
    assert_eq!(
        with.metrics.status,
        WalkStatus::Completed,
        "with adaptation: {}",
        with.metrics.reason
    );
    let ps = with.metrics.planner.expect("planner stats");
    eprintln!("planner: {ps:?}");
    assert!(ps.plans >= 4, "one plan per touchdown: {ps:?}");
    assert_eq!(ps.failed, 0);
    assert!(ps.max_solve_cpu_ms.is_finite() && ps.max_solve_cpu_ms > 0.0);
}
