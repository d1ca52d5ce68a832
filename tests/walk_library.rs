//! Walking from the primitive library: the reference blends (14) from the
//! current primitive into the next inside the SSP and is C² across the
//! blend's seams and across the step boundary; with equal primitives it is
//! the single primitive's reference bit for bit. A walk from the library at
//! one entry is the single primitive's walk; a walk whose commanded step
//! changes blends through the library without a fall.
use seawalk::library::{Library, Task};
use seawalk::model::Foot;
use seawalk::sim::simulation::Recording;
use seawalk::walk::experiment::change_schedule;
use seawalk::walk::{
    blend_margins, library_reference, run_sequence_walk, run_walk, RefSample, Selection, StepFrame,
    StepReference, StepSequence, WalkSpec, WalkStatus,
};

mod library_common;
use library_common::shared;

fn lib() -> Library {
    Library::open(shared().0).unwrap()
}

/// Largest difference of y, yd, ydd and the planned wrenches per foot
/// (scaled by 1/1000 N: the wrench is ~600 N) of two samples.
fn world_diff(a: &RefSample, b: &RefSample) -> f64 {
    let mut d = 0.0f64;
    for (x, y) in [(&a.y, &b.y), (&a.yd, &b.yd), (&a.ydd, &b.ydd)] {
        d = d.max((x - y).amax());
    }
    for f in 0..2 {
        d = d.max((a.wrench[f] - b.wrench[f]).amax() / 1e3);
    }
    d
}

/// [`world_diff`] and the stance foot's share `alpha` (within one step:
/// across the boundary the stance foot changes).
fn diff(a: &RefSample, b: &RefSample) -> f64 {
    world_diff(a, b).max((a.alpha - b.alpha).abs())
}

fn at(r: &StepReference, f: &StepFrame, t: f64) -> RefSample {
    r.sample(f, [t, 1.0, 0.0])
}

#[test]
fn the_blended_reference_is_c2_at_its_seams_and_across_the_step() {
    let lib = lib();
    let r = library_reference(&lib, Selection::Nearest, 0.12).unwrap();
    assert_eq!(r.n_primitives(), 3);
    let idx = |l: f64| {
        (0..3)
            .find(|&i| (r.step_length_of(i) - l).abs() < 1e-12)
            .unwrap()
    };
    let (a, b, c) = (idx(0.12), idx(0.14), idx(0.16));
    assert_eq!(a, 0, "the first commanded length is primitive 0");
    let t_ssp = r.t_ssp();
    for window in [[0.0, 1.0], [0.25, 0.75]] {
        let r = r.clone().with_blend_window(window).unwrap();
        let o = [0.3, 0.01];
        let blend = StepFrame::nominal(Foot::Left, o).blending(a, c);
        let only = |i: usize| StepFrame::nominal(Foot::Left, o).blending(i, i);
        let (t0, t1) = (window[0] * t_ssp, window[1] * t_ssp);
        // At each seam the blend's own formula (beta's spline branch) meets
        // the primitive it leaves or enters: y, yd, ydd, wrenches, alpha.
        let d0 = diff(&at(&r, &blend, t0), &at(&r, &only(a), t0));
        let d1 = diff(&at(&r, &blend, t1), &at(&r, &only(c), t1));
        eprintln!("window {window:?}: seam differences {d0:.2e} / {d1:.2e}");
        assert!(d0 < 1e-9 && d1 < 1e-9, "{d0:e} {d1:e}");
        // Approaching each seam from inside the window the blend meets that
        // primitive faster than h^2 (beta is C^4: y, yd, ydd continuous,
        // and the kernel's tau_m too).
        let near = |h: f64| {
            let a0 = diff(&at(&r, &blend, t0 + h), &at(&r, &only(a), t0 + h));
            let a1 = diff(&at(&r, &blend, t1 - h), &at(&r, &only(c), t1 - h));
            [a0, a1]
        };
        let (coarse, fine) = (near(1e-2), near(1e-3));
        eprintln!("window {window:?}: inside the seams at 10 / 1 ms {coarse:?} / {fine:?}");
        for s in 0..2 {
            assert!(
                fine[s] < 1e-2 * coarse[s],
                "seam {s}: {coarse:?} -> {fine:?}"
            );
        }
        // Outside the window it is one primitive exactly.
        assert_eq!(at(&r, &blend, 0.5 * t0), at(&r, &only(a), 0.5 * t0));
        assert_eq!(at(&r, &blend, 0.7), at(&r, &only(c), 0.7));
        // Inside, the derivatives are those of y (central differences).
        let h = 1e-5;
        for k in 1..8 {
            let t = t0 + (t1 - t0) * k as f64 / 8.0;
            let (m, p, s) = (
                at(&r, &blend, t - h),
                at(&r, &blend, t + h),
                at(&r, &blend, t),
            );
            let fd_v = (p.y - m.y) / (2.0 * h);
            let fd_a = (p.yd - m.yd) / (2.0 * h);
            let (ev, ea) = ((fd_v - s.yd).amax(), (fd_a - s.ydd).amax());
            assert!(ev < 1e-5 && ea < 1e-3, "t {t}: yd {ev:e}, ydd {ea:e}");
        }
        // The swing sole lifts off at -0.12 m and lands at +0.16 m.
        let model = lib.model();
        let sw = |t: f64| model.sole_pose(Foot::Right, &at(&r, &blend, t).y);
        assert!((sw(0.0).x - (o[0] - 0.12)).abs() < 1e-9);
        assert!((sw(t_ssp).x - (o[0] + 0.16)).abs() < 1e-9);
        // Across the step boundary: the next step stands on the right sole
        // where this one landed and blends 0.16 -> 0.14.
        let next = StepFrame::nominal(Foot::Right, [o[0] + 0.16, o[1]]).blending(c, b);
        let d = world_diff(&at(&r, &blend, r.duration()), &at(&r, &next, 0.0));
        eprintln!("window {window:?}: step boundary {d:.2e}");
        assert!(d < 1e-9, "step boundary {d:e}");
    }
}

#[test]
fn equal_primitives_give_the_single_primitive_reference_bit_for_bit() {
    let lib = lib();
    let p = lib.primitive(Task::new(0.14, 0.0)).unwrap();
    let single = StepReference::new(&p).unwrap();
    let mut twice = StepReference::new(&p).unwrap();
    let second = twice.add_primitive(&p).unwrap();
    let many = library_reference(&lib, Selection::Predict { grid: 0.01 }, 0.14).unwrap();
    assert!(many.n_primitives() >= 5, "{}", many.n_primitives());
    assert_eq!(many.step_length_of(0), 0.14);
    let n = 200;
    for stance in [Foot::Left, Foot::Right] {
        let f = StepFrame::nominal(stance, [1.0, 0.02]);
        for k in 0..=n {
            let t = single.duration() * k as f64 / n as f64;
            let s = at(&single, &f, t);
            assert_eq!(s, at(&many, &f, t), "library reference, t {t}");
            assert_eq!(s, at(&twice, &f.blending(0, second), t), "t {t}");
        }
    }
}

/// A short flat walk from the library (`commanded` per step) with step
/// adaptation, unrecorded.
fn library_walk(lib: &Library, commanded: Vec<f64>, steps: usize) -> seawalk::walk::WalkResult {
    let model = lib.model().clone();
    let r = library_reference(lib, Selection::Predict { grid: 0.01 }, commanded[0]).unwrap();
    let seq = StepSequence::new(&r, commanded).unwrap();
    let spec = WalkSpec::flat("library-walk", steps);
    run_sequence_walk(&model, r, seq, &spec, Recording::Off, &mut |_| {}).unwrap()
}

#[test]
fn a_library_walk_at_one_entry_is_the_single_primitive_walk() {
    let lib = lib();
    let steps = 8;
    let from_lib = library_walk(&lib, vec![0.14], steps);
    let p = lib.primitive(Task::new(0.14, 0.0)).unwrap();
    let spec = WalkSpec::flat("library-walk", steps);
    let single = run_walk(lib.model(), &p, &spec, Recording::Off, &mut |_| {}).unwrap();
    let (a, b) = (&from_lib.metrics, &single.metrics);
    let rep = a.library.as_ref().unwrap();
    eprintln!(
        "library {:?} {:.4} m, single {:?} {:.4} m; {:?}",
        a.status, a.distance_m, b.status, b.distance_m, rep.stats
    );
    assert_eq!(b.status, WalkStatus::Completed, "{}", b.reason);
    assert_eq!(rep.stats.choices, steps);
    assert_eq!(
        rep.stats.blended_steps, 0,
        "the planner's differences stay under 5 mm"
    );
    assert_eq!(rep.stats.clamped, 0);
    assert_eq!(a.status, b.status);
    assert_eq!(a.distance_m, b.distance_m);
    assert_eq!(a.cot.map(|c| c.cot_elec), b.cot.map(|c| c.cot_elec));
    assert_eq!(from_lib.outcome.final_y, single.outcome.final_y);
}

#[test]
fn a_library_walk_changes_speed_through_blends_without_a_fall() {
    let lib = lib();
    // To 0.15 m, a prediction inside the library's range (0.12-0.16 m), so
    // no step is clamped.
    let commanded = change_schedule(0.12, 0.15, 2, 4);
    let steps = commanded.len();
    let r = library_walk(&lib, commanded, steps);
    let m = &r.metrics;
    let rep = m.library.as_ref().unwrap();
    eprintln!(
        "change: {:?} {:.3} m, {} touchdowns, CoM err max {:?}, {:?}",
        m.status, m.distance_m, m.touchdowns, m.com_error_max_m, rep.stats
    );
    assert_eq!(m.status, WalkStatus::Completed, "{}", m.reason);
    assert_eq!(rep.stats.choices, steps);
    assert!(rep.stats.blended_steps >= 2, "{:?}", rep.stats);
    assert_eq!(rep.stats.clamped, 0);
    assert!(rep.stats.max_residual_m <= 0.0051 + 0.01, "{:?}", rep.stats);
    // The walk got faster: the last steps are 0.15 m long.
    let td = &r.record.touchdowns;
    let last = td[td.len() - 1].measured_x - td[td.len() - 2].measured_x;
    assert!((last - 0.15).abs() < 0.01, "last step {last} m");
    let rec = r.sequence.as_ref().unwrap();
    let blends = rec.blends();
    assert!(!blends.is_empty());
    let margins = blend_margins(&lib, rec, [0.0, 1.0]).unwrap();
    for b in &margins {
        eprintln!(
            "blend {} -> {}: within {} (min rel {:.3}, {:?}), peak tau_m {:.1} Nm, thetad {:.2} rad/s",
            b.from_m, b.to_m, b.within_limits, b.min_relative_margin, b.worst_group, b.peak_motor[0], b.peak_motor[1]
        );
        assert!(b.peak_motor.iter().all(|v| v.is_finite() && *v > 0.0));
        assert!(!b.groups.is_empty());
    }
}

#[test]
fn a_step_asked_beyond_the_library_is_clamped_and_counted() {
    let lib = lib();
    let r = library_reference(&lib, Selection::Nearest, 0.14).unwrap();
    let mut seq = StepSequence::new(&r, vec![0.14, 0.30]).unwrap();
    let longest = (0..3)
        .find(|&i| (r.step_length_of(i) - 0.16).abs() < 1e-12)
        .unwrap();
    assert_eq!(seq.choose(1, 0.004, 0), (0, 0.0));
    let (i, offset) = seq.choose(2, -0.01, 0);
    assert_eq!(i, longest);
    assert!((offset - 0.14).abs() < 1e-12, "{offset}");
    let s = seq.record().borrow().stats;
    assert_eq!((s.choices, s.clamped, s.blended_steps), (2, 1, 1));
    assert!((s.max_residual_m - 0.13).abs() < 1e-12);
    assert!(StepSequence::new(&r, vec![]).is_err());
    assert!(StepSequence::new(&r, vec![f64::NAN]).is_err());
}
