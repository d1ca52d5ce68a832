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
    // Forward, centred on mid-SSP of the third step (0.1 s at the trunk).
    // On this primitive, with the plant's joint stops, balancing alone
    // survives every impulse to 8.5 N s and falls at each from 9.0 to 20;
    // with adaptation every one to 10.5 N s survives (`push_survival_scan`).
    // (The DSP backward row no longer separates them: 14.5 / 15.0 N s.)
    let impulse = 9.5;
    let without = push_run(&model, &p, PushPhase::MidSsp, impulse, false).unwrap();
    assert_eq!(
        without.metrics.status,
        WalkStatus::Fell,
        "balancing alone survived {impulse} N s: {}",
        without.metrics.reason
    );
    assert!(without.metrics.planner.is_none());
    let with = push_run(&model, &p, PushPhase::MidSsp, impulse, true).unwrap();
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

/// A trunk offset beyond the legs' reach (late in the DSP the rear leg
/// cannot follow a trunk far ahead with its sole flat) is cut to the
/// largest reached fraction instead of leaving a non-finite reference; a
/// reached offset is left alone.
#[test]
fn a_trunk_offset_beyond_reach_is_cut_to_the_largest_reached_fraction() {
    use seawalk::model::Foot;
    use seawalk::walk::{StepFrame, StepReference};
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let r = StepReference::new(&p).unwrap();
    let warp = [r.duration() - 0.01, 1.0, 0.0];
    let mut f = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
    // The first trunk offset (growing by half) the legs do not reach.
    let mut off = 0.02;
    loop {
        f.trunk_extra = [off, 0.1, 0.0, 0.0, 0.0];
        if !r.sample(&f, warp).is_finite() {
            break;
        }
        off *= 1.5;
        assert!(off < 3.0, "every trunk offset up to 3 m is reached");
    }
    let (s, scale) = r.reachable_sample(&mut f, warp);
    assert!(s.is_finite());
    assert!(scale > 0.0 && scale < 1.0, "{scale}");
    assert_eq!(f.trunk_extra[0], off * scale);
    assert_eq!(f.trunk_extra[1], 0.1 * scale);
    assert_eq!(r.sample(&f, warp), s);
    // The largest to 1/256: a little more is out of reach.
    f.trunk_extra = [
        off * (scale + 1.0 / 256.0),
        0.1 * (scale + 1.0 / 256.0),
        0.0,
        0.0,
        0.0,
    ];
    assert!(!r.sample(&f, warp).is_reached());
    // Within reach nothing changes.
    let mut g = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
    g.trunk_extra = [0.01, 0.0, 0.0, 0.0, 0.0];
    let (s, scale) = r.reachable_sample(&mut g, warp);
    assert_eq!(scale, 1.0);
    assert_eq!(g.trunk_extra[0], 0.01);
    assert_eq!(s, r.sample(&g, warp));
}

/// The scan's figure is what it claims: every grid impulse up to it walks,
/// the next one falls; and a scan that cannot run is an error, not a panic.
#[test]
fn the_push_scan_stops_at_the_first_fall_and_every_impulse_below_survives() {
    use seawalk::walk::experiment::max_impulse;
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let step = 4.0;
    let scan = max_impulse(&model, &p, PushPhase::Dsp, -1.0, false, 40.0, step).unwrap();
    let fall = scan.first_fall.expect("balancing alone falls below 40 N s");
    assert!((fall - scan.survived_to - step).abs() < 1e-12, "{scan:?}");
    assert!(scan.survived_to >= step, "{scan:?}");
    let mut j = step;
    while j <= scan.survived_to + 1e-9 {
        let r = push_run(&model, &p, PushPhase::Dsp, -j, false).unwrap();
        assert_eq!(r.metrics.status, WalkStatus::Completed, "{j} N s");
        j += step;
    }
    let r = push_run(&model, &p, PushPhase::Dsp, -fall, false).unwrap();
    assert_ne!(r.metrics.status, WalkStatus::Completed, "{fall} N s");
    assert!(max_impulse(&model, &p, PushPhase::Dsp, -1.0, false, 1.0, 2.0).is_err());
    assert!(max_impulse(&model, &p, PushPhase::Dsp, -1.0, false, 10.0, 0.0).is_err());
}

/// The push table for variants of step adaptation (which part helps, which
/// hurts: every impulse up to the figure survives, on a 0.5 N s grid), on the primitive in `SEAWALK_PUSH_PRIMITIVE` (a `primitive.json`)
/// or the coarse one; prints the table. Ignored: ~600 walks.
#[test]
#[ignore]
fn push_table_of_adaptation_variants() {
    use seawalk::walk::experiment::{push_spec, scan_impulse};
    let model = Model::bundled();
    let p = primitive(&model);
    // (name, heuristic, replan, early load transfer)
    let variants = [
        ("balancing only", false, false, false),
        ("heuristic only", true, false, false),
        ("planner only", false, true, false),
        ("planner + heuristic", true, true, false),
        ("both + early load", true, true, true),
    ];
    for (phase, sign) in push_rows() {
        for (name, h, r, early) in variants {
            let j = scan_impulse(&model, &p, 48.0, 0.5, &|j| {
                let mut s = push_spec(&p, phase, sign * j);
                s.walk.heuristic = h;
                s.walk.replan = r;
                s.pattern.early_load_transfer = early;
                s
            })
            .unwrap()
            .survived_to;
            eprintln!("| {phase:?} | {sign:+} | {name} | {j:.1} |");
        }
    }
}

/// Survival over a grid of impulses (it is not monotone, which is why the
/// experiment scans instead of bisecting), mid-SSP forward and DSP
/// backward, balancing alone and with adaptation; primitive as above.
/// Ignored: ~160 walks.
#[test]
#[ignore]
fn push_survival_scan() {
    let model = Model::bundled();
    let p = primitive(&model);
    for (phase, sign) in [(PushPhase::MidSsp, 1.0), (PushPhase::Dsp, -1.0)] {
        for adaptation in [false, true] {
            let mut line = String::new();
            for k in 1..=40 {
                let j = 0.5 * k as f64;
                let r = push_run(&model, &p, phase, sign * j, adaptation).unwrap();
                let ok = r.metrics.status == WalkStatus::Completed;
                line.push(if ok { '+' } else { '.' });
            }
            eprintln!("{phase:?} {sign:+} adaptation {adaptation:5}: 0.5..20 N s {line}");
        }
    }
}

/// The four push rows (phase, direction), or only row `SEAWALK_PUSH_ROW` (0-3).
fn push_rows() -> Vec<(PushPhase, f64)> {
    let rows = [
        (PushPhase::MidSsp, 1.0),
        (PushPhase::MidSsp, -1.0),
        (PushPhase::Dsp, 1.0),
        (PushPhase::Dsp, -1.0),
    ];
    let only: Option<usize> = std::env::var("SEAWALK_PUSH_ROW")
        .ok()
        .map(|v| v.parse().unwrap());
    rows.into_iter()
        .enumerate()
        .filter(|(i, _)| only.map_or(true, |o| o == *i))
        .map(|(_, r)| r)
        .collect()
}

/// The primitive in `SEAWALK_PUSH_PRIMITIVE` (a `primitive.json`), or the coarse one.
fn primitive(model: &Model) -> seawalk::gait::Primitive {
    match std::env::var("SEAWALK_PUSH_PRIMITIVE") {
        Ok(f) => {
            let text = std::fs::read_to_string(&f).unwrap();
            seawalk::gait::Primitive::from_json_str(&text, &f).unwrap()
        }
        Err(_) => walk_common::coarse_primitive(model),
    }
}

/// Prints one push run's touchdowns and its trace every 50 ms: the run in
/// `SEAWALK_PUSH_TRACE` = `phase,impulse,adaptation` (`ssp` or `dsp`, N s
/// signed forward positive, 0 or 1), primitive as above. Ignored: a
/// diagnosis aid, it asserts nothing but that the run returns.
#[test]
#[ignore]
fn push_trace() {
    let model = Model::bundled();
    let p = primitive(&model);
    let arg = std::env::var("SEAWALK_PUSH_TRACE").unwrap_or_else(|_| "dsp,-13,1".into());
    let f: Vec<&str> = arg.split(',').collect();
    let phase = if f[0] == "ssp" {
        PushPhase::MidSsp
    } else {
        PushPhase::Dsp
    };
    let j: f64 = f[1].parse().unwrap();
    // `SEAWALK_PUSH_VARIANT` (see [`apply_variant`]) and
    // `SEAWALK_PUSH_OFFSET` (s): the run as `push_table_over_offsets` has it.
    let mut spec = seawalk::walk::experiment::push_table_spec(&p, phase, j, f[2] == "1");
    spec.pushes[0].start_s +=
        std::env::var("SEAWALK_PUSH_OFFSET").map_or(0.0, |v| v.parse().unwrap());
    apply_variant(
        &std::env::var("SEAWALK_PUSH_VARIANT").unwrap_or_else(|_| "base".into()),
        &mut spec,
    );
    let r = seawalk::walk::run_walk(
        &model,
        &p,
        &spec,
        seawalk::sim::simulation::Recording::Off,
        &mut |_| {},
    )
    .unwrap();
    eprintln!(
        "{:?} {} planner {:?}",
        r.metrics.status, r.metrics.reason, r.metrics.planner
    );
    for t in &r.record.touchdowns {
        eprintln!(
            "touchdown t {:.3} step {} {:?} planned {:.3} target {:.3} measured {:.3} com {:.3} {:.3}",
            t.t, t.step, t.foot, t.planned_x, t.target_x, t.measured_x, t.com[0], t.com[1]
        );
    }
    let every: usize = std::env::var("SEAWALK_PUSH_TRACE_EVERY").map_or(5, |v| v.parse().unwrap());
    for row in r.record.trace.iter().step_by(every) {
        eprintln!(
            "t {:.2} {:?} {} com_d {:.3} {:.3} com_m {:.3} {:.3} vx {:.3} pitch {:.3} {:.3} adj {:.3} reach {:.2} {:.2}",
            row.t,
            row.phase,
            row.step,
            row.com_desired[0],
            row.com_desired[1],
            row.com_measured[0],
            row.com_measured[1],
            row.com_vx,
            row.pitch[0],
            row.pitch[1],
            row.adjust_x,
            row.reach[0],
            row.reach[1]
        );
    }
}

/// The push table with an out-of-reach sample held or cut toward the
/// primitive (`reach_base_cut`, the default for every walk), with step
/// adaptation (`SEAWALK_PUSH_ADAPTATION=0`: without) on a 0.5 N s grid;
/// primitive as above, rows as `SEAWALK_PUSH_ROW` (0-3) or all.
/// Ignored: ~200 walks.
#[test]
#[ignore]
fn push_table_of_reach_variants() {
    use seawalk::walk::experiment::{push_spec, scan_impulse, set_push_adaptation};
    let model = Model::bundled();
    let p = primitive(&model);
    let variants = [("held", false), ("cut toward the primitive", true)];
    let adaptation = std::env::var("SEAWALK_PUSH_ADAPTATION").map_or(true, |v| v == "1");
    for (phase, sign) in push_rows() {
        for (name, cut) in variants {
            let scan = scan_impulse(&model, &p, 64.0, 0.5, &|j| {
                let mut s = push_spec(&p, phase, sign * j);
                set_push_adaptation(&mut s, adaptation);
                s.pattern.reach_base_cut = cut;
                s
            })
            .unwrap();
            eprintln!(
                "| {phase:?} | {sign:+} | {adaptation} | {name} | {:.1} |",
                scan.survived_to
            );
        }
    }
}

/// A sample out of reach even without the plan's trunk offset (here the
/// step's own trunk ramp pushes the hip past the rear leg at lift-off) is
/// cut toward the primitive by the largest reached fraction; the bare
/// primitive is reached as it is.
#[test]
fn a_step_offset_beyond_reach_is_cut_toward_the_primitive() {
    use seawalk::model::Foot;
    use seawalk::walk::{Ramp, StepFrame, StepReference};
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let r = StepReference::new(&p).unwrap();
    let warp = [0.01, 1.0, 0.0];
    let bare = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
    let (s, b) = r
        .toward_primitive(&bare, warp)
        .expect("the primitive is reached");
    assert_eq!((s, b), (r.sample(&bare, warp), 1.0));
    let mut f = bare;
    let mut off = 0.02;
    loop {
        f.trunk[0] = Ramp::constant(off);
        if !r.sample(&f, warp).is_finite() {
            break;
        }
        off *= 1.5;
        assert!(off < 3.0, "every trunk ramp up to 3 m is reached");
    }
    f.trunk_extra = [0.05, 0.0, 0.0, 0.0, 0.0];
    let (s, b) = r.toward_primitive(&f, warp).expect("cut");
    assert!(s.is_finite() && b > 0.0 && b < 1.0, "{b}");
    let mut g = bare;
    g.trunk[0] = Ramp::constant(off * b);
    assert_eq!(r.sample(&g, warp), s, "the plan offset is left out");
    g.trunk[0] = Ramp::constant(off * (b + 1.0 / 256.0));
    assert!(!r.sample(&g, warp).is_reached());
}

/// Prints, tick by tick, what the balancing controller asked for in one
/// push run (`SEAWALK_PUSH_TRACE` as in [`push_trace`]; window
/// `SEAWALK_TORQUE_WINDOW` = `t0,t1` s, every `SEAWALK_TORQUE_EVERY`
/// ticks): contact weights, the distribution's status and wrenches, the
/// requested link torque `tau_d`, the motor command, motor and link
/// speeds and the saturation flags. Ignored: a diagnosis aid.
#[test]
#[ignore]
fn push_torque_trace() {
    use seawalk::sim::controller::{Controller, Sensed};
    use seawalk::sim::simulation::{Recording, Simulation};
    use seawalk::walk::experiment::{push_spec, set_push_adaptation};
    use seawalk::walk::{walk_scene, StepReference, WalkController};
    use std::cell::RefCell;
    use std::rc::Rc;
    struct Tap {
        inner: WalkController,
        rows: Rc<RefCell<Vec<String>>>,
        window: [f64; 2],
        every: usize,
        n: usize,
    }
    impl Controller for Tap {
        fn name(&self) -> &str {
            "walk"
        }
        fn tick(&mut self, s: &Sensed) -> seawalk::model::Vec6 {
            let tau_m = self.inner.step(s);
            self.n += 1;
            if std::env::var("SEAWALK_DUMP_QP").is_ok() {
                dump_failed_qp(&self.inner, s.t);
            }
            let inside = s.t >= self.window[0] && s.t <= self.window[1];
            if let (true, 0, Some(o), Some(w)) = (
                inside,
                self.n % self.every,
                self.inner.last_control(),
                self.inner.last_tick(),
            ) {
                let v = |x: &[f64]| {
                    x.iter()
                        .map(|a| format!("{a:7.1}"))
                        .collect::<Vec<_>>()
                        .join("")
                };
                self.rows.borrow_mut().push(format!(
                    "t {:.3} {:?} s{} w {:.2} {:.2} fz {:5.0} {:5.0} {:?} res {:.0} lim {} clamp {} sat {:06b}\n  W_l {} W_r {} W_x {}\n  tau_d {}\n  tau_m {}\n  tau   {}\n  thd   {}\n  qd    {}\n  ydd_d {}\n  yd_d  {}\n  base z {:.3} pitch {:.3} com_d {:.3} {:.3} com_m {:.3} {:.3}",
                    s.t,
                    w.pattern.phase,
                    w.pattern.step,
                    o.contact_weight[0],
                    o.contact_weight[1],
                    s.contact_fz[0],
                    s.contact_fz[1],
                    o.distribution,
                    o.residual_21.norm(),
                    o.flags.torque_limited as u8,
                    o.flags.torque_clamped as u8,
                    o.flags.sea_saturated,
                    v(o.w_bal[0].as_slice()),
                    v(o.w_bal[1].as_slice()),
                    v(o.w_x.as_slice()),
                    v(o.tau_d.as_slice()),
                    v(o.tau_m.as_slice()),
                    v(s.tau.as_slice()),
                    v(s.thetad.as_slice()),
                    v(&s.yd.as_slice()[3..]),
                    v(w.pattern.desired.ydd.as_slice()),
                    v(w.pattern.desired.yd.as_slice()),
                    s.y[1],
                    s.y[2],
                    w.com_desired[0],
                    w.com_desired[1],
                    w.com_measured[0],
                    w.com_measured[1],
                ));
            }
            tau_m
        }
    }
    let model = Model::bundled();
    let p = primitive(&model);
    let arg = std::env::var("SEAWALK_PUSH_TRACE").unwrap_or_else(|_| "dsp,-12,1".into());
    let f: Vec<&str> = arg.split(',').collect();
    let phase = if f[0] == "ssp" {
        PushPhase::MidSsp
    } else {
        PushPhase::Dsp
    };
    let mut spec = push_spec(&p, phase, f[1].parse().unwrap());
    set_push_adaptation(&mut spec, f[2] == "1");
    let window: Vec<f64> = std::env::var("SEAWALK_TORQUE_WINDOW")
        .unwrap_or_else(|_| "0,100".into())
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let every = std::env::var("SEAWALK_TORQUE_EVERY").map_or(5, |v| v.parse().unwrap());
    let r = StepReference::new(&p).unwrap();
    let (scene, pattern) = walk_scene(&model, r, &spec).unwrap();
    let inner = WalkController::new(&model, pattern, spec.walk).unwrap();
    let rows = Rc::new(RefCell::new(Vec::new()));
    let record = inner.record();
    let tap = Tap {
        inner,
        rows: Rc::clone(&rows),
        window: [window[0], window[1]],
        every,
        n: 0,
    };
    let mut sim = Simulation::with_controller(&scene, model.clone(), Box::new(tap)).unwrap();
    sim.set_recording(Recording::Off).unwrap();
    let out = sim.run();
    eprintln!("{:?} {}", out.status.label(), out.status.reason());
    for t in &record.borrow().touchdowns {
        eprintln!(
            "touchdown t {:.3} step {} {:?} planned {:.3} target {:.3} measured {:.3} com {:.3} {:.3}",
            t.t, t.step, t.foot, t.planned_x, t.target_x, t.measured_x, t.com[0], t.com[1]
        );
    }
    for row in rows.borrow().iter() {
        eprintln!("{row}");
    }
}

/// Prints the hard QP of the force distribution's last solve when its
/// torque rows were dropped or every QP failed (`SEAWALK_DUMP_QP` set in [`push_torque_trace`]):
/// the data of `control_distribution`'s captured lift-off.
fn dump_failed_qp(w: &seawalk::walk::WalkController, t: f64) {
    use seawalk::control::distribution::DistributionStatus;
    let Some(o) = w.last_control() else { return };
    if !matches!(o.distribution, DistributionStatus::Failed(_)) && !o.flags.torque_rows_dropped {
        return;
    }
    let q = w.balance().distribution().last_problem();
    let (n, m) = (q.n(), q.m());
    eprintln!(
        "HARDDUMP {:?} t {t:.3} n {n} n_eq {} n_ineq {}\nH {:?}\nc {:?}\nb {:?}",
        o.distribution,
        q.n_eq(),
        q.n_ineq(),
        (0..n).map(|i| q.h[i][..n].to_vec()).collect::<Vec<_>>(),
        &q.c[..n],
        &q.b[..m]
    );
    for a in &q.a[..m] {
        eprintln!("A {:?}", &a[..n]);
    }
}

/// At the edge of the legs' reach the kernel's IK is finite but singular:
/// raising the trunk until the stance leg is almost straight gives a
/// sample that is finite yet asks for joint speeds or accelerations beyond
/// the bounds, which `reached` refuses; the same sample with the trunk
/// lowered again (`trunk_drop`) is reached.
#[test]
fn a_singular_sample_is_not_reached_and_a_lowered_trunk_reaches_it() {
    use seawalk::model::Foot;
    use seawalk::walk::{Ramp, StepFrame, StepReference};
    let model = Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let free = StepReference::new(&p).unwrap();
    let r = StepReference::new(&p)
        .unwrap()
        .with_joint_bounds(5.2, 123.0);
    let warp = [0.5 * r.t_ssp(), 1.0, 0.0];
    let mut f = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
    assert!(r.reached(&r.sample(&f, warp)), "the primitive is reached");
    // Raise the trunk in 0.5 mm steps (a ramp that moves during the SSP,
    // so the legs move too) until the sample is no longer reached.
    let mut dz = 0.0;
    let s = loop {
        dz += 0.0005;
        assert!(dz < 0.3, "every raise up to 0.3 m is reached");
        f.trunk[1] = Ramp {
            from: 0.0,
            to: dz,
            t0: 0.0,
            duration: r.t_ssp(),
        };
        let s = r.sample(&f, warp);
        if !r.reached(&s) {
            break s;
        }
    };
    assert!(
        s.is_finite(),
        "refused while still finite (singular), dz {dz}"
    );
    assert!(free.reached(&s), "without bounds finite is enough");
    f.trunk_drop = [0.02, 0.0];
    assert!(r.reached(&r.sample(&f, warp)), "lowered 2 cm it is reached");
}

/// A named change of a push run's walk for [`push_table_over_offsets`]:
/// `base`; `window<mm>` (touchdown only within that distance of the target);
/// `xi<ratio>` (the balancing controller's damping ratio); `trunk<scale>`
/// (the distribution's trunk-residual weight); `mom<h|p|hp>` (the
/// heuristic's, the planner's or both CoM velocity without the angular
/// momentum's share); `interval<s>` (the shortest time between two plans,
/// `ReplanSettings::min_interval_s`); `mid[dsp][<mm>]` (mid-step plans on a detected push,
/// only in the DSP with `dsp`, capture-point threshold in mm); `a+b` both.
fn apply_variant(name: &str, s: &mut seawalk::walk::WalkSpec) {
    if let Some((a, b)) = name.split_once('+') {
        apply_variant(a, s);
        apply_variant(b, s);
    } else if let Some(v) = name.strip_prefix("interval") {
        s.walk.replan_settings.min_interval_s = v.parse().unwrap();
    } else if let Some(v) = name.strip_prefix("window") {
        s.pattern.touchdown_window_m = v.parse::<f64>().unwrap() * 1e-3;
    } else if let Some(v) = name.strip_prefix("xi") {
        s.walk.damping_ratio = v.parse().unwrap();
    } else if let Some(v) = name.strip_prefix("trunk") {
        s.walk.trunk_priority = v.parse().unwrap();
    } else if let Some(v) = name.strip_prefix("mid") {
        let r = &mut s.walk.replan_settings;
        r.mid_step = true;
        let v = match v.strip_prefix("dsp") {
            Some(rest) => {
                r.mid_step_dsp_only = true;
                rest
            }
            None => v,
        };
        if !v.is_empty() {
            r.push_threshold_m = v.parse::<f64>().unwrap() * 1e-3;
        }
    } else if let Some(v) = name.strip_prefix("mom") {
        s.walk.momentum_velocity = [v.contains('h'), v.contains('p')];
    } else {
        assert_eq!(name, "base", "unknown variant {name}");
    }
}

/// The whole push table (both modes, every row, 0.5 N s scan to 40 N s)
/// for each variant in `SEAWALK_PUSH_VARIANTS` (comma list, see
/// [`apply_variant`]; default `base`) and each push start offset in
/// `SEAWALK_PUSH_OFFSETS` (s, comma list; default `0,0.03`): a row moves
/// by 1-5 N s between neighbouring settings, so a change is judged over
/// several offsets. Primitive and rows as above. Ignored: a measurement.
#[test]
#[ignore]
fn push_table_over_offsets() {
    use seawalk::walk::experiment::{push_table_spec, scan_impulse};
    let model = Model::bundled();
    let p = primitive(&model);
    let list = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.into());
    let variants = list("SEAWALK_PUSH_VARIANTS", "base");
    let offsets: Vec<f64> = list("SEAWALK_PUSH_OFFSETS", "0,0.03")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // `SEAWALK_PUSH_MODES`: `0` balancing alone, `1` with adaptation (a
    // change to step adaptation alone leaves balancing alone as it was).
    let modes: Vec<bool> = list("SEAWALK_PUSH_MODES", "0,1")
        .split(',')
        .map(|v| v == "1")
        .collect();
    for v in variants.split(',') {
        for &off in &offsets {
            let mut line = format!("| {v} | {off:+.3} |");
            for (phase, sign) in push_rows() {
                let mut figs = [f64::NAN; 2];
                for adaptation in modes.iter().copied() {
                    figs[usize::from(adaptation)] = scan_impulse(&model, &p, 40.0, 0.5, &|j| {
                        let mut s = push_table_spec(&p, phase, sign * j, adaptation);
                        s.pushes[0].start_s += off;
                        apply_variant(v, &mut s);
                        s
                    })
                    .unwrap()
                    .survived_to;
                }
                line += &format!(
                    " {:.1} / {:.1} ({:.2}) |",
                    figs[0],
                    figs[1],
                    figs[1] / figs[0].max(0.5)
                );
            }
            eprintln!("{line}");
        }
    }
}

/// Newton-Euler about the CoM: the nominal momentum table's `dL/dσ` is the
/// moment of the primitive's planned wrenches about the CoM (gravity has
/// none), and the mirrored step has the same `L`.
#[test]
fn the_table_is_the_primitives_momentum_and_its_rate_is_the_wrench_moment() {
    let model = Model::bundled();
    let r = seawalk::walk::StepReference::new(&primitive(&model)).expect("reference");
    let table = seawalk::walk::NominalMomentum::new(&model, &r, 1e-3);
    let f = seawalk::walk::StepFrame::nominal(seawalk::model::Foot::Left, [0.0, 0.0]);
    let mut right = f;
    right.stance = seawalk::model::Foot::Right;
    let (h, mut largest) = (1e-4, 0.0_f64);
    for k in 1..20 {
        let t = k as f64 * r.duration() / 20.0;
        let l = |t: f64| {
            let s = r.sample(&f, [t, 1.0, 0.0]);
            let m = model.mass_matrix(&s.y);
            seawalk::control::capture::momentum_about_com(
                &(m.fixed_rows::<3>(0) * s.yd),
                &s.y,
                &model.com(&s.y),
            )
        };
        let rate = (l(t + h) - l(t - h)) / (2.0 * h);
        let s = r.sample(&f, [t, 1.0, 0.0]);
        let c = model.com(&s.y);
        let mut moment = 0.0;
        for foot in seawalk::model::Foot::ALL {
            let w = s.wrench[foot.index()];
            let p = model.sole_pose(foot, &s.y);
            moment += (p[1] - c[1]) * w[0] - (p[0] - c[0]) * w[1] + w[2];
        }
        assert!(
            (rate - moment).abs() < 1e-3 * (1.0 + moment.abs()),
            "t {t}: dL/dt {rate} vs wrench moment {moment}"
        );
        assert!(
            (table.at(t) - l(t)).abs() < 1e-3 * (1.0 + l(t).abs()),
            "t {t}"
        );
        let sr = r.sample(&right, [t, 1.0, 0.0]);
        let lr = seawalk::control::capture::centroidal_angular_momentum(
            &model.mass_matrix(&sr.y),
            &sr.y,
            &sr.yd,
            &model.com(&sr.y),
        );
        assert!(
            (lr - l(t)).abs() < 1e-9 * (1.0 + l(t).abs()),
            "mirrored at {t}"
        );
        largest = largest.max(l(t).abs());
    }
    // Not a vacuous check: the primitive does swing its legs.
    assert!(largest > 0.5, "largest |L| {largest}");
}
