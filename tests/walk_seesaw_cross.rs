//! The see-saw crossing, shortened: the Fig. 1 obstacle (up
//! 100 mm in two rises, then the plank that tips under the robot; nothing
//! of it in the planner or the controller) walked with the see-saw
//! experiment's settings by the default 0.14 m primitive (the one `seawalk
//! optimize --step-length 0.14` writes), 21 steps, from six start
//! positions.
//!
//! Results per start position are chaotic (a last-digit change moves a
//! run by tenths of a metre), so the test asks for a count of crossings,
//! not for given starts. Measured from -0.16 to 0.04 m every 0.04 m: with
//! the foot reaching for the ground below the planned touchdown and the
//! 40 mm touchdown window 4 of 6 cross (-0.04 m falls at the first rise,
//! CoM 0.59 m; 0.04 m past the end, CoM 2.20 m), 5 of 6 with a 30 mm
//! window; without the reach 2 of 6 (-0.16 and -0.12 m fell stepping off
//! the plank's front edge, CoM 2.04 / 2.01 m).
use seawalk::gait::{optimize, GaitSettings};
use seawalk::model::{Model, Vec9};
use seawalk::walk::experiment::{seesaw_spec, SEESAW_END_X};
use seawalk::walk::WalkStatus;

mod walk_common;

#[test]
fn the_seesaw_is_crossed_from_most_of_six_starts() {
    let model = Model::bundled();
    let settings = GaitSettings {
        step_length: 0.14,
        ..GaitSettings::default()
    };
    let (p, _) = optimize(&model, &settings, None, false).unwrap();
    let mut crossed = Vec::new();
    for start in [-0.16, -0.12, -0.08, -0.04, 0.0, 0.04] {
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
    // Measured 4 of 6; without the reach below the touchdown 2 of 6.
    assert!(crossed.len() >= 3, "crossed from {crossed:?} only");
}

/// The primitive in `SEAWALK_SEESAW_PRIMITIVE` (a `primitive.json`), or the
/// default 0.14 m one solved here.
fn sweep_primitive(model: &Model) -> seawalk::gait::Primitive {
    match std::env::var("SEAWALK_SEESAW_PRIMITIVE") {
        Ok(f) => {
            let text = std::fs::read_to_string(&f).unwrap();
            seawalk::gait::Primitive::from_json_str(&text, &f).unwrap()
        }
        Err(_) => {
            let settings = GaitSettings {
                step_length: 0.14,
                ..GaitSettings::default()
            };
            optimize(model, &settings, None, false).unwrap().0
        }
    }
}

/// The experiment's see-saw spec with the overrides in `SEAWALK_SEESAW_SET`
/// (`key=value,...` of the touchdown options; `flat=1` first walks flat
/// ground with the default settings instead), so that one build compares
/// settings.
fn swept_spec(start: f64, steps: usize) -> seawalk::walk::WalkSpec {
    let mut spec = seesaw_spec(start, steps);
    let set = std::env::var("SEAWALK_SEESAW_SET").unwrap_or_default();
    for kv in set.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').expect("key=value");
        let x: f64 = v.parse().expect("a number");
        match k {
            // Flat ground with the default settings (the keys after it
            // change them): what a touchdown rule does where nothing is.
            "flat" => {
                if x != 0.0 {
                    spec = seawalk::walk::WalkSpec::flat("flat", steps);
                    spec.start_x = start;
                }
            }
            "step_down_fraction" => spec.pattern.step_down_fraction = x,
            "reach_down_speed" => spec.pattern.reach_down_speed = x,
            "touchdown_window_m" => spec.pattern.touchdown_window_m = x,
            "swing_lift_m" => spec.pattern.swing_lift_m = x,
            "hold_early_contact" => spec.pattern.hold_early_contact = x != 0.0,
            "measured_support" => spec.walk.measured_support = x != 0.0,
            "heuristic" => spec.walk.heuristic = x != 0.0,
            "replan" => spec.walk.replan = x != 0.0,
            _ => panic!("unknown key {k}"),
        }
    }
    spec
}

/// The see-saw walked from 8 start positions (-0.16 to 0.05 m every
/// 0.03 m, or `SEAWALK_SEESAW_STARTS` = `a,b,..`), 21 steps: per start the
/// status, the largest CoM x reached and the reason, then the count of
/// crossings and the mean largest CoM x. Ignored: a measurement (the
/// criterion is the count over starts, not one start).
#[test]
#[ignore]
fn seesaw_over_start_positions() {
    let model = Model::bundled();
    let p = sweep_primitive(&model);
    let starts: Vec<f64> = match std::env::var("SEAWALK_SEESAW_STARTS") {
        Ok(s) => s.split(',').map(|v| v.parse().unwrap()).collect(),
        Err(_) => (0..8).map(|i| -0.16 + 0.03 * i as f64).collect(),
    };
    let (mut crossed, mut past, mut sum) = (0, 0, 0.0);
    for &start in &starts {
        let r = walk_common::walk_unrecorded(&model, &p, &swept_spec(start, 21));
        let com_x = model.com(&Vec9::from_column_slice(&r.outcome.final_y))[0];
        let most = r
            .record
            .trace
            .iter()
            .map(|row| row.com_measured[0])
            .fold(com_x, f64::max);
        let m = &r.metrics;
        let done = m.status == WalkStatus::Completed && com_x > SEESAW_END_X;
        crossed += usize::from(done);
        past += usize::from(most > SEESAW_END_X);
        sum += most;
        let cot = m
            .cot
            .map_or([f64::NAN; 3], |c| [c.cot_link, c.cot_mech, c.cot_elec]);
        eprintln!(
            "start {start:+.2}: {:?} at {:.2} s, largest CoM x {most:.3} m, final {com_x:.3} m, \
             {} touchdowns, CoT {:.3} / {:.3} / {:.2} ({})",
            m.status, m.duration_s, m.touchdowns, cot[0], cot[1], cot[2], m.reason
        );
    }
    eprintln!(
        "crossed {crossed} of {}, past the end {past}, mean largest CoM x {:.3} m",
        starts.len(),
        sum / starts.len() as f64
    );
}

/// Prints one see-saw walk tick by tick (every `SEAWALK_SEESAW_EVERY` ms,
/// default 10, from `SEAWALK_SEESAW_FROM` s): phase, contact flags, each
/// sole's pose, load and touching extent, the CoM and the pitch. The start
/// is `SEAWALK_SEESAW_STARTS`' first (default the experiment's). Ignored: a
/// diagnosis aid, it asserts nothing.
#[test]
#[ignore]
fn seesaw_trace() {
    use seawalk::model::Foot;
    use seawalk::sim::controller::{Controller, Sensed};
    use seawalk::sim::simulation::{Recording, Simulation};
    use seawalk::walk::experiment::SEESAW_START_X;
    use seawalk::walk::{walk_scene, StepReference, WalkController};
    struct Traced {
        inner: WalkController,
        model: Model,
        every: usize,
        from: f64,
        n: usize,
    }
    impl Controller for Traced {
        fn name(&self) -> &str {
            "traced"
        }
        fn tick(&mut self, s: &Sensed) -> seawalk::model::Vec6 {
            let tau = self.inner.tick(s);
            self.n += 1;
            if s.t >= self.from && self.n % self.every == 0 {
                let w = self.inner.last_tick().unwrap();
                let c = self.inner.last_control();
                let mut line = format!(
                    "t {:.3} {:?} st {} sg {:.3} com {:+.3}/{:+.3} d {:+.3}/{:+.3} pitch {:+.3} ",
                    s.t,
                    w.pattern.phase,
                    w.pattern.step,
                    w.pattern.sigma,
                    w.com_measured[0],
                    w.com_measured[1],
                    w.com_desired[0],
                    w.com_desired[1],
                    s.y[2]
                );
                for (i, f) in Foot::ALL.iter().enumerate() {
                    let p = self.model.sole_pose(*f, &s.y);
                    let e = s.contact_extent[i]
                        .map_or("-".to_string(), |e| format!("{:+.3}..{:+.3}", e[0], e[1]));
                    let cw = c.map_or(f64::NAN, |c| c.contact_weight[i]);
                    let d = self.model.sole_pose(*f, &w.pattern.desired.y);
                    line += &format!(
                        "| {} c{} w{cw:.2} x {:+.3} z {:+.3} ({:+.3}) phi {:+.3} fz {:5.0} ext {e} ",
                        if i == 0 { "L" } else { "R" },
                        u8::from(w.pattern.desired.contact[i]),
                        p.x,
                        p.y,
                        d.y,
                        p.z,
                        s.contact_fz[i]
                    );
                }
                if let Some(c) = c {
                    line += &format!("| {:?} tau_m {:.0}", c.distribution, c.tau_m.amax());
                }
                let rs = self.inner.pattern().reach_scale();
                let pg = self.inner.pattern();
                let depth = pg
                    .frame()
                    .swing_lift
                    .reach_depth(w.pattern.sigma, pg.reference().t_ssp());
                line += &format!(
                    " reach {} {:.2}/{:.2} depth {depth:.4} knees {:+.2}/{:+.2}",
                    u8::from(w.pattern.reached),
                    rs[0],
                    rs[1],
                    w.pattern.desired.y[4],
                    w.pattern.desired.y[7]
                );
                eprintln!("{line}");
            }
            tau
        }
    }
    let model = Model::bundled();
    let p = sweep_primitive(&model);
    let start = std::env::var("SEAWALK_SEESAW_STARTS")
        .ok()
        .and_then(|s| s.split(',').next().map(|v| v.parse().unwrap()))
        .unwrap_or(SEESAW_START_X);
    let env = |k: &str, d: f64| std::env::var(k).map_or(d, |v| v.parse().unwrap());
    let spec = swept_spec(start, 21);
    let reference = StepReference::new(&p).unwrap();
    let (scene, pattern) = walk_scene(&model, reference, &spec).unwrap();
    let inner = WalkController::new(&model, pattern, spec.walk).unwrap();
    let record = inner.record();
    let ctl = Traced {
        inner,
        model: model.clone(),
        every: env("SEAWALK_SEESAW_EVERY", 10.0) as usize,
        from: env("SEAWALK_SEESAW_FROM", 0.0),
        n: 0,
    };
    let mut sim = Simulation::with_controller(&scene, model.clone(), Box::new(ctl)).unwrap();
    sim.set_recording(Recording::Off).unwrap();
    let out = sim.run();
    for td in &record.borrow().touchdowns {
        eprintln!("{td:?}");
    }
    eprintln!(
        "{} at {:.3} s: {}",
        out.status.label(),
        out.duration_s,
        out.status.reason()
    );
}
