//! Closed-loop walking on flat ground with the walking controller: a
//! shortened flat walk covers at least 3 m without falling, its cost of
//! transport figures are finite and positive, the CoM tracks the plan, and
//! the walk starts from and stops at rest.
use seawalk::model::Model;
use seawalk::walk::{WalkPhase, WalkSpec, WalkStatus};

mod walk_common;

#[test]
fn flat_walk_covers_three_metres_and_stops_at_rest() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let steps = (3.05 / p.step_length).ceil() as usize;
    let spec = WalkSpec::flat("flat-test", steps);
    let r = walk_common::walk_unrecorded(&model, &p, &spec);
    let m = &r.metrics;
    eprintln!(
        "flat: {:?} {:.3} m in {:.2} s, {} touchdowns, CoM rms {:.2e} m, max {:?}, cot {:?}, wall {:.2} s",
        m.status, m.distance_m, m.duration_s, m.touchdowns, m.com_error_rms_m, m.com_error_max_m, m.cot, m.wall_s
    );
    assert_eq!(m.status, WalkStatus::Completed, "{}", m.reason);
    assert!(m.distance_m >= 3.0, "walked {} m", m.distance_m);
    // Every step but the last (whose touchdown starts the stop) registered.
    assert_eq!(m.touchdowns, steps - 1);
    let cot = m.cot.expect("CoT over the steps");
    for (name, v) in [
        ("link", cot.cot_link),
        ("mech", cot.cot_mech),
        ("elec", cot.cot_elec),
    ] {
        assert!(v.is_finite() && v > 0.0, "cot_{name} = {v}");
    }
    assert!(cot.cot_elec > cot.cot_mech, "copper losses come on top");
    assert!(
        m.com_error_max_m[0] < 0.05,
        "CoM x error {:?}",
        m.com_error_max_m
    );
    // Start and stop at rest: the first rows stand, the last rows stopped
    // with the CoM at rest.
    let tr = &r.record.trace;
    assert_eq!(tr[0].phase, WalkPhase::Stand);
    let last = tr.last().unwrap();
    assert_eq!(last.phase, WalkPhase::Stopped);
    assert!(
        last.com_vx.abs() < 0.02,
        "CoM still moving at {} m/s",
        last.com_vx
    );
    let y = &r.outcome.final_y;
    assert!(y.iter().all(|v| v.is_finite()));
    // The footholds follow the plan: each measured touchdown is within 3 cm
    // of its target.
    for d in &r.record.touchdowns {
        assert!(
            (d.measured_x - d.target_x).abs() < 0.03,
            "step {}: measured {} vs target {}",
            d.step,
            d.measured_x,
            d.target_x
        );
    }
}
