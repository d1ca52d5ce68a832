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
        assert!(r.sea_feasible, "{r:?}");
        assert!(
            r.sea_peak_motor_speed <= c.motor_speed_limit + 1e-9,
            "{r:?}"
        );
        assert!(r.sea_peak_motor_torque <= 400.0);
        // The SEA optimum is feasible for the rigid OCP: the rigid optimum's link cost is lower.
        assert!(r.rigid_cost_link <= r.sea_cost_link * (1.0 + 1e-3), "{r:?}");
        // Where the rigid optimum is feasible on the SEA robot, the SEA optimum's motor cost is lower.
        if r.rigid_feasible {
            assert!(r.sea_cost <= r.rigid_cost_motor * (1.0 + 1e-3), "{r:?}");
        } else {
            assert!(!r.rigid_breaks.is_empty() || !r.rigid_status.is_solved());
        }
    }
    assert_eq!(c.fastest_sea_feasible, Some(0.175));
}
