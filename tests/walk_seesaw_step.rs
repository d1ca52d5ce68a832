//! Issue 12, the see-saw's first rise: what the walking controller needs to
//! step onto ground nobody modelled. The pressure-sensing soles report the
//! part of a foot that touches (a foot overhanging an edge touches only in
//! part), and the measured-support option of the walking controller, which
//! limits the CoP to it, leaves a flat walk unchanged in outcome; and an
//! early contact held until the planned touchdown walks over a 50 mm step
//! where switching the foot to balancing at the contact falls.
use seawalk::model::Model;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::{Recording, Simulation};
use seawalk::walk::{WalkSpec, WalkStatus};

mod walk_common;

/// The robot standing (joint PD) with its sole frames at `feet_x` on a
/// 50 mm block whose edge is at x = 0; the sensed contact extent of the
/// left sole after 30 ms.
fn extent_on_block(feet_x: f64) -> Option<[f64; 2]> {
    let model = Model::bundled();
    let text = format!(
        "[sim]\nduration_s = 0.03\n[controller]\nkind = \"stand\"\n\
         [robot]\nposture = \"nominal\"\nfeet_x = {feet_x}\n\
         [terrain]\npoints = [[-5.0, 0.0], [0.0, 0.0], [0.0, 0.05], [5.0, 0.05]]\n"
    );
    let scene = Scene::from_toml(&text, "edge.toml", &model).unwrap();
    let mut sim = Simulation::new(&scene, model).unwrap();
    sim.set_recording(Recording::Off).unwrap();
    let out = sim.run();
    assert!(!out.fell(), "{}", out.status.reason());
    sim.engine().segment_contact_extent(0, 0)
}

#[test]
fn a_sole_overhanging_an_edge_senses_only_the_part_on_the_block() {
    let g = Model::bundled().foot();
    // Fully on the block: heel to toe.
    let full = extent_on_block(0.12).expect("the sole touches");
    assert!((full[0] - g.heel).abs() < 1e-12 && (full[1] - g.toe).abs() < 1e-12);
    // Sole frame 40 mm past the edge: the heel (90 mm behind it) overhangs
    // by 50 mm; the first touching point lies within one point spacing
    // (26 cm / 9) in front of the edge.
    let part = extent_on_block(0.04).expect("the front touches");
    let edge = -0.04;
    let spacing = (g.toe - g.heel) / 9.0;
    assert!(
        part[0] > edge && part[0] < edge + spacing + 1e-9,
        "extent {part:?} against the edge at {edge}"
    );
    assert!((part[1] - g.toe).abs() < 1e-12, "{part:?}");
}

#[test]
fn a_flat_walk_with_the_seesaw_touchdown_options_completes() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let mut spec = WalkSpec::flat("flat-measured-support", 8);
    spec.walk.measured_support = true;
    spec.pattern.swing_lift_m = 0.07;
    spec.pattern.touchdown_window_m = 0.03;
    spec.pattern.hold_early_contact = true;
    let r = walk_common::walk_unrecorded(&model, &p, &spec);
    let m = &r.metrics;
    eprintln!(
        "flat with measured support: {:?} {:.3} m, {} touchdowns, CoM max {:?}",
        m.status, m.distance_m, m.touchdowns, m.com_error_max_m
    );
    assert_eq!(m.status, WalkStatus::Completed, "{}", m.reason);
    assert_eq!(m.touchdowns, 7);
    assert!(
        m.distance_m > 7.0 * 0.9 * p.step_length,
        "{} m",
        m.distance_m
    );
}

/// The walk of `steps` steps from `start_x` over a 50 mm step at x = 0.5 m
/// (block to the end), with the see-saw's touchdown options and the early
/// contact held or not; the largest CoM x reached and whether it completed.
fn over_a_step(p: &seawalk::gait::Primitive, start_x: f64, hold: bool) -> (bool, f64) {
    let model = Model::bundled();
    let mut spec = WalkSpec::flat("step-50mm", 8);
    spec.scene_toml =
        "[terrain]\npoints = [[-5.0, 0.0], [0.5, 0.0], [0.5, 0.05], [8.0, 0.05]]\n".to_string();
    spec.start_x = start_x;
    spec.walk.measured_support = true;
    spec.pattern.swing_lift_m = 0.07;
    spec.pattern.touchdown_window_m = 0.03;
    spec.pattern.hold_early_contact = hold;
    let r = walk_common::walk_unrecorded(&model, p, &spec);
    let m = &r.metrics;
    eprintln!(
        "start {start_x:+.2} hold {hold}: {:?} {:.3} m, {} touchdowns ({})",
        m.status, m.distance_m, m.touchdowns, m.reason
    );
    (m.status == WalkStatus::Completed, m.distance_m)
}

#[test]
fn holding_an_early_contact_walks_over_a_step_nobody_modelled() {
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let starts = [-0.1, -0.04, 0.02, 0.08];
    let held: Vec<(bool, f64)> = starts.iter().map(|&x| over_a_step(&p, x, true)).collect();
    let free: Vec<(bool, f64)> = starts.iter().map(|&x| over_a_step(&p, x, false)).collect();
    eprintln!("held {held:?}\nswitched at contact {free:?}");
    let done = |v: &[(bool, f64)]| v.iter().filter(|r| r.0).count();
    // Measured: 3 of 4 held, 1 of 4 switched at the contact.
    assert!(
        done(&held) >= 3 && done(&held) > done(&free),
        "held {held:?}, switched {free:?}"
    );
    for r in held.iter().filter(|r| r.0) {
        assert!(r.1 > 0.9, "a completed walk ends on the block: {r:?}");
    }
}

/// A trunk raised until the stance knee is nearly straight gives a finite
/// sample whose rates run away (the see-saw's fall: a 9 mm height offset
/// asked for 2e9 rad/s² at the knee): such a sample is not reached, and the
/// cut toward the primitive gives one with the knees bent and bounded
/// rates.
#[test]
fn a_nearly_straight_knee_is_out_of_reach_and_cut_toward_the_primitive() {
    use seawalk::model::Foot;
    use seawalk::walk::MIN_KNEE_RAD;
    use seawalk::walk::{Ramp, StepFrame, StepReference};
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let r = StepReference::new(&p).unwrap();
    let warp = [0.5 * r.t_ssp(), 1.0, 0.0];
    let bare = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
    let nominal = r.sample(&bare, warp);
    assert!(nominal.is_reached(), "stance knee {}", nominal.y[4]);
    // Raise the trunk in 0.1 mm steps until the stance knee is below the
    // bound while the sample is still finite.
    let mut f = bare;
    let mut dz = 0.0;
    let straight = loop {
        dz += 1e-4;
        assert!(dz < 0.2, "the stance leg straightens within 0.2 m");
        f.trunk[1] = Ramp::constant(dz);
        let s = r.sample(&f, warp);
        if s.y[4] < MIN_KNEE_RAD {
            break s;
        }
    };
    assert!(straight.is_finite(), "finite at knee {}", straight.y[4]);
    assert!(!straight.is_reached());
    let (cut, b) = r
        .toward_primitive(&f, warp)
        .expect("the primitive is reached");
    assert!(cut.is_reached() && b > 0.0 && b < 1.0, "fraction {b}");
    let rate = |s: &seawalk::walk::RefSample| s.ydd.amax();
    eprintln!(
        "trunk +{:.1} mm: knee {:.3} rad, |ydd| {:.0}; cut to {b:.3}: knee {:.3}, |ydd| {:.0}; primitive knee {:.3}, |ydd| {:.0}",
        dz * 1e3,
        straight.y[4],
        rate(&straight),
        cut.y[4],
        rate(&cut),
        nominal.y[4],
        rate(&nominal)
    );
    assert!(rate(&cut) < rate(&straight));
}
