//! The see-saw crossing, shortened: the Fig. 1 obstacle (up
//! 100 mm in two rises, then the plank that tips under the robot; nothing
//! of it in the planner or the controller) walked with the see-saw
//! experiment's settings by the default 0.14 m primitive (the one `seawalk
//! optimize --step-length 0.14` writes), 21 steps, from three start
//! positions.
//!
//! Results per start position are chaotic (a last-digit change moves a
//! run by tenths of a metre), so the test asks for a crossing from one of
//! three starts, not from a given one. Measured with the trunk brought down
//! over 0.6 of the SSP after a step down: -0.10 m fell past the obstacle's
//! end (CoM 2.20 m), -0.07 m completed (CoM 3.01 m), -0.01 m fell past the
//! end (CoM 2.11 m); with the trunk brought down over the whole SSP none
//! of the three crossed (1.18, 1.92, 0.98 m).
use seawalk::gait::{optimize, GaitSettings};
use seawalk::model::{Model, Vec9};
use seawalk::walk::experiment::{seesaw_spec, SEESAW_END_X};
use seawalk::walk::WalkStatus;

mod walk_common;

#[test]
fn the_seesaw_is_crossed_from_one_of_three_starts() {
    let model = Model::bundled();
    let settings = GaitSettings {
        step_length: 0.14,
        ..GaitSettings::default()
    };
    let (p, _) = optimize(&model, &settings, None, false).unwrap();
    let mut crossed = Vec::new();
    for start in [-0.10, -0.07, -0.01] {
        let r = walk_common::walk_unrecorded(&model, &p, &seesaw_spec(start, 21));
        let com_x = model.com(&Vec9::from_column_slice(&r.outcome.final_y))[0];
        let m = &r.metrics;
        eprintln!(
            "start {start:+.2}: {:?} {:.3} m, final CoM x {com_x:.3} m, {} touchdowns, \
             joint-limit excess {:.4} rad ({})",
            m.status, m.distance_m, m.touchdowns, r.outcome.max_joint_limit_excess_rad, m.reason
        );
        if m.status == WalkStatus::Completed && com_x > SEESAW_END_X {
            crossed.push(start);
        }
        // The plant's joint stops hold every joint near its limit.
        assert!(r.outcome.max_joint_limit_excess_rad < 0.02);
    }
    assert!(!crossed.is_empty(), "no start crossed the see-saw");
}
