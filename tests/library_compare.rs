//! SEA-optimal vs rigid-optimal at two speeds: each optimum beats the other
//! on its own cost where the other is feasible for it (the rigid
//! constraints are a subset of the SEA ones), and the SEA-optimal primitive
//! respects the motor limits it was solved for.
use seawalk::library::compare_actuation;
use seawalk::model::Model;

mod library_common;

#[test]
fn each_optimum_wins_on_its_own_cost_and_feasibility_is_measured_on_the_sea_model() {
    let model = Model::bundled();
    let c = compare_actuation(&model, &library_common::coarse(), &[0.1, 0.175], &|| {}).unwrap();
    assert_eq!(c.rows.len(), 2);
    for r in &c.rows {
        assert!((r.step_length - r.speed * 0.8).abs() < 1e-12);
        assert!(r.sea_feasible && r.sea_reason.is_none(), "{r:?}");
        let v = |x: Option<f64>| x.expect("both solves gave a primitive");
        assert!(
            v(r.sea_peak_motor_speed) <= c.motor_speed_limit + 1e-9,
            "{r:?}"
        );
        assert!(v(r.sea_peak_motor_torque) <= 400.0);
        // The SEA optimum is feasible for the rigid OCP: the rigid optimum's link cost is lower.
        assert!(
            v(r.rigid_cost_link) <= v(r.sea_cost_link) * (1.0 + 1e-3),
            "{r:?}"
        );
        // Where the rigid optimum is feasible on the SEA robot, the SEA optimum's motor cost is lower.
        if r.rigid_feasible {
            assert!(
                v(r.sea_cost) <= v(r.rigid_cost_motor) * (1.0 + 1e-3),
                "{r:?}"
            );
        } else {
            let solved = r.rigid_status.is_some_and(|s| s.is_solved());
            assert!(!r.rigid_breaks.is_empty() || !solved);
            assert!(r.rigid_reason.is_some(), "{r:?}");
        }
    }
    assert_eq!(c.fastest_sea_feasible, Some(0.175));
}

/// A speed the legs cannot reach is a row, not the end of the sweep: the
/// table is complete, that row is infeasible for both with the reason, and
/// the row before it is what the sweep without it gives.
#[test]
fn an_unreachable_last_speed_is_an_infeasible_row_with_its_reason() {
    let model = Model::bundled();
    let s = library_common::coarse();
    let alone = compare_actuation(&model, &s, &[0.1], &|| {}).unwrap();
    let c = compare_actuation(&model, &s, &[0.1, 1.5], &|| {}).unwrap();
    assert_eq!(c.rows.len(), 2);
    assert_eq!(c.rows[0], alone.rows[0]);
    let r = &c.rows[1];
    assert!(!r.sea_feasible && !r.rigid_feasible, "{r:?}");
    for why in [&r.sea_reason, &r.rigid_reason] {
        let why = why.as_deref().unwrap_or_default();
        assert!(why.contains("cannot reach") && why.contains("1.2"), "{why}");
    }
    assert_eq!((r.sea_status, r.sea_peak_motor_speed), (None, None));
    assert_eq!(c.fastest_sea_feasible, Some(0.1));
}
