//! The plant's hard stops at the URDF joint limits: they only take energy
//! out (checked against the energy balance), and under the motors' full
//! torque, a joint speed at the motor limit or a passive collapse no joint
//! goes more than [`MARGIN_RAD`] past its limit.
use seawalk::model::{Model, Vec6};
use seawalk::sim::actuator::ActuatorParams;
use seawalk::sim::body::Multibody;
use seawalk::sim::contact::ContactParams;
use seawalk::sim::engine::{Engine, EngineSettings, Integrator, StepStatus};
use seawalk::sim::joint_stop::largest_excess;
use seawalk::sim::robot::RobotBody;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;
use seawalk::sim::terrain::Terrain;

/// The most a joint may pass its limit in any of these runs \[rad\] (the
/// figure `docs/sim.md` states for the default stop).
const MARGIN_RAD: f64 = 0.02;

const KNEES: [usize; 2] = [1, 4];

/// Free-floating far above the ground in the nominal posture, both knees
/// straightening at `knee_rate` \[rad/s\] toward their lower limit.
fn engine(body: &RobotBody, knee_rate: f64, dt: f64, integrator: Integrator) -> Engine {
    let y = body.model().nominal_posture();
    let (mut q, mut v) = (vec![0.0; 15], vec![0.0; 15]);
    q[..9].copy_from_slice(y.as_slice());
    for i in 0..6 {
        q[9 + i] = y[3 + i];
    }
    for k in KNEES {
        v[3 + k] = knee_rate;
        v[9 + k] = knee_rate;
    }
    let bodies: [&dyn Multibody; 1] = [body];
    let settings = EngineSettings {
        dt,
        integrator,
        ..Default::default()
    };
    let terrain = Terrain::Flat { height: -1e3 };
    Engine::new(&bodies, &q, &v, terrain, ContactParams::default(), settings).unwrap()
}

fn excess(model: &Model, e: &Engine) -> f64 {
    let (lo, hi) = model.joint_limits();
    largest_excess(&lo, &hi, &e.q()[3..9])
}

#[test]
fn a_knee_striking_its_stop_only_loses_energy_and_the_loss_is_the_stop_dissipation() {
    let model = Model::bundled();
    let body = RobotBody::new(
        model.clone(),
        ActuatorParams::frictionless(model.sea()),
        None,
        4,
    );
    let dt = 1e-4;
    let mut e = engine(&body, -6.0, dt, Integrator::Rk4);
    let bodies: [&dyn Multibody; 1] = [&body];
    let e0 = e.energy(&bodies).total();
    let (mut prev, mut dissipated, mut worst_rise, mut deepest) = (e0, 0.0, 0.0f64, 0.0f64);
    let mut p_prev = body.dissipation(e.q(), e.v());
    for _ in 0..5_000 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let en = e.energy(&bodies).total();
        worst_rise = worst_rise.max(en - prev);
        prev = en;
        let p = body.dissipation(e.q(), e.v());
        dissipated += 0.5 * (p + p_prev) * dt;
        p_prev = p;
        deepest = deepest.max(excess(&model, &e));
    }
    let lost = e0 - prev;
    eprintln!(
        "knees into their stops at 6 rad/s, RK4 0.5 s: deepest {deepest:.4} rad, lost {lost:.3} J, \
         stop dissipation {dissipated:.3} J, largest one-step rise {worst_rise:.2e} J"
    );
    assert!(deepest > 1e-3, "the knees reached their stops");
    assert!(deepest < MARGIN_RAD, "deepest {deepest}");
    assert!(lost > 1.0, "the stops took energy out: {lost}");
    assert!(
        worst_rise < 1e-6 * e0.abs(),
        "energy rose by {worst_rise} J"
    );
    assert!(
        (lost - dissipated).abs() < 1e-3 * lost,
        "{lost} vs {dissipated}"
    );
}

#[test]
fn the_default_integrator_never_gains_energy_at_a_stop() {
    let model = Model::bundled();
    let body = RobotBody::new(
        model.clone(),
        ActuatorParams::frictionless(model.sea()),
        None,
        4,
    );
    let mut e = engine(&body, -6.0, 5e-4, Integrator::SemiImplicitEuler);
    let bodies: [&dyn Multibody; 1] = [&body];
    let (mut before, mut strikes, mut in_stop, mut deepest) = (0.0, 0, false, 0.0f64);
    for _ in 0..2_000 {
        let en = e.energy(&bodies).total();
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let x = excess(&model, &e);
        deepest = deepest.max(x);
        match (in_stop, x > 0.0) {
            (false, true) => (before, in_stop) = (en, true),
            (true, false) => {
                let after = e.energy(&bodies).total();
                eprintln!("stop episode {strikes}: energy {before:.4} -> {after:.4} J");
                assert!(after <= before + 1e-3, "{before} -> {after}");
                (strikes, in_stop) = (strikes + 1, false);
            }
            _ => {}
        }
    }
    assert!(strikes >= 1, "a joint struck and left a stop");
    assert!(deepest < MARGIN_RAD, "deepest {deepest}");
}

#[test]
fn full_motor_torque_into_the_knee_stops_presses_them_in_less_than_the_margin() {
    let model = Model::bundled();
    let mut body = RobotBody::new(
        model.clone(),
        ActuatorParams::from_sea(model.sea()),
        None,
        4,
    );
    let mut cmd = Vec6::zeros();
    for k in KNEES {
        cmd[k] = -1e3;
    }
    body.set_motor_command(cmd);
    let mut e = engine(&body, -5.0, 5e-4, Integrator::SemiImplicitEuler);
    let bodies: [&dyn Multibody; 1] = [&body];
    let mut deepest: f64 = 0.0;
    for _ in 0..2_000 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        deepest = deepest.max(excess(&model, &e));
    }
    let (lo, _) = model.joint_limits();
    let rest = lo[1] - e.q()[3 + 1];
    eprintln!(
        "knees driven at 400 N m into their stops: deepest {deepest:.4} rad, at rest {rest:.4} rad"
    );
    assert!(rest > 1e-3, "the knee is held in its stop");
    assert!(deepest < MARGIN_RAD, "deepest {deepest}");
}

#[test]
fn a_passive_collapse_keeps_every_joint_within_the_margin_of_its_limits() {
    let model = Model::bundled();
    let text = std::fs::read_to_string("scenes/passive_fall.toml").unwrap();
    let run = |stops: bool| {
        // The whole collapse, not only until the fall is detected.
        let text = format!("{text}\n[robot]\njoint_stops = {stops}\n[fall]\nstop = false\n");
        let scene = Scene::from_toml(&text, "passive_fall.toml", &model).unwrap();
        Simulation::new(&scene, model.clone()).unwrap().run()
    };
    let (with, without) = (run(true), run(false));
    eprintln!(
        "passive fall: largest joint-limit excess {:.4} rad with stops, {:.3} rad without",
        with.max_joint_limit_excess_rad, without.max_joint_limit_excess_rad
    );
    assert!(with.fell());
    assert!(with.max_joint_limit_excess_rad < MARGIN_RAD);
    assert!(without.max_joint_limit_excess_rad > with.max_joint_limit_excess_rad);
}
