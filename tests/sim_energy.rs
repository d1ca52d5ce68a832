//! Energy checks of the robot body (link side + SEA springs + motors),
//! free-floating far above the ground.
//!
//! Integrator: classical RK4 at dt = 0.1 ms (the default semi-implicit
//! Euler is first order and only bounds the energy error).
use seawalk::model::{Model, Vec6};
use seawalk::sim::actuator::ActuatorParams;
use seawalk::sim::body::Multibody;
use seawalk::sim::contact::ContactParams;
use seawalk::sim::engine::{Engine, EngineSettings, Integrator, StepStatus};
use seawalk::sim::robot::RobotBody;
use seawalk::sim::terrain::Terrain;

fn swinging_state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let y = model.nominal_posture();
    let mut q = vec![0.0; 15];
    let mut v = vec![0.0; 15];
    q[..9].copy_from_slice(y.as_slice());
    // Motors displaced from the links (springs loaded), joints swinging.
    let dth = [0.05, -0.08, 0.06, -0.04, 0.07, -0.05];
    let qd = [1.0, -1.5, 2.0, -0.8, 1.2, -2.0];
    for i in 0..6 {
        q[9 + i] = y[3 + i] + dth[i];
        v[3 + i] = qd[i];
        v[9 + i] = -0.5 * qd[i];
    }
    v[2] = 0.3;
    (q, v)
}

fn engine(body: &RobotBody, dt: f64, integrator: Integrator) -> Engine {
    let (q, v) = swinging_state(body.model());
    let bodies: [&dyn Multibody; 1] = [body];
    Engine::new(
        &bodies,
        &q,
        &v,
        // Far below: no contact during the 2 s fall.
        Terrain::Flat { height: -1e3 },
        ContactParams::default(),
        EngineSettings {
            dt,
            integrator,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Largest |E(t) - E(0)| over 2 s relative to the initial internal energy
/// (kinetic + elastic with the CoM at rest: the fall adds kinetic energy
/// that every scheme here integrates almost exactly, so dividing by the
/// total would flatter the result).
fn drift(dt: f64, integrator: Integrator) -> (f64, f64) {
    let model = Model::bundled();
    let mut body = RobotBody::new(
        model.clone(),
        ActuatorParams::frictionless(model.sea()),
        None,
        4,
    );
    // The swing drives joints past their limits; the stops dissipate (their
    // energy balance is `tests/sim_joint_stops.rs`), so conservation is
    // checked on the joints without them.
    body.set_joint_stops(None);
    let mut e = engine(&body, dt, integrator);
    let bodies: [&dyn Multibody; 1] = [&body];
    let e0 = e.energy(&bodies);
    let internal = e0.kinetic + e0.elastic;
    let mut worst: f64 = 0.0;
    let mut moving: f64 = 0.0;
    let steps = (2.0 / dt).round() as usize;
    for _ in 0..steps {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let en = e.energy(&bodies);
        worst = worst.max((en.total() - e0.total()).abs());
        moving = moving.max(en.kinetic + en.elastic);
    }
    assert!(e.energy(&bodies).elastic > 0.0, "the springs were loaded");
    let rel = worst / internal;
    let rel_moving = worst / moving;
    eprintln!(
        "free-floating 2 s, {integrator:?} dt = {dt:e} s: max |dE| = {worst:.3e} J; \
         relative to the initial internal energy {internal:.3} J: {rel:.3e}; \
         to the largest kinetic + elastic energy {moving:.1} J: {rel_moving:.3e}"
    );
    (rel, rel_moving)
}

#[test]
fn free_floating_energy_is_conserved_to_1e6_with_rk4() {
    let (rel, _) = drift(1e-4, Integrator::Rk4);
    assert!(rel < 1e-6, "relative energy error {rel:e}");
}

#[test]
fn default_integrator_keeps_free_floating_energy_bounded() {
    // First order: no conservation claim (its error grows with the fall
    // speed, O(m g v dt)), but it must stay small against the energy in
    // motion at the default step: no blow-up, no large drift.
    let (_, rel) = drift(5e-4, Integrator::SemiImplicitEuler);
    assert!(rel < 1e-3, "relative energy error {rel:e}");
}

#[test]
fn motor_friction_makes_energy_decrease_monotonically() {
    let model = Model::bundled();
    let act = ActuatorParams {
        saturate: false,
        ..ActuatorParams::from_sea(model.sea())
    };
    assert!(act.viscous > 0.0 && act.coulomb > 0.0);
    let mut body = RobotBody::new(model.clone(), act, None, 4);
    body.set_motor_command(Vec6::zeros());
    let mut e = engine(&body, 1e-4, Integrator::Rk4);
    let bodies: [&dyn Multibody; 1] = [&body];
    let e0 = e.energy(&bodies).total();
    let mut prev = e0;
    let mut dissipated = 0.0;
    let mut p_prev = body.dissipation(e.q(), e.v());
    for _ in 0..10_000 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let en = e.energy(&bodies).total();
        assert!(en <= prev + 1e-9 * e0.abs(), "energy rose: {prev} -> {en}");
        prev = en;
        let p = body.dissipation(e.q(), e.v());
        dissipated += 0.5 * (p + p_prev) * e.settings().dt;
        p_prev = p;
    }
    let lost = e0 - prev;
    eprintln!("friction 1 s: lost {lost:.4} J, dissipated (quadrature) {dissipated:.4} J");
    assert!(lost > 0.1, "friction removed energy");
    // Energy balance: what was lost went into friction.
    assert!((lost - dissipated).abs() < 1e-3 * lost);
}

#[test]
fn parallel_link_damper_dissipates_exactly_its_power() {
    let model = Model::bundled();
    let act = ActuatorParams {
        damper: seawalk::model::Mat6::identity() * 5.0,
        ..ActuatorParams::frictionless(model.sea())
    };
    let body = RobotBody::new(model.clone(), act, None, 4);
    let mut e = engine(&body, 1e-4, Integrator::Rk4);
    let bodies: [&dyn Multibody; 1] = [&body];
    let e0 = e.energy(&bodies).total();
    let (mut prev, mut dissipated) = (e0, 0.0);
    let mut p_prev = body.dissipation(e.q(), e.v());
    for _ in 0..5_000 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        let en = e.energy(&bodies).total();
        assert!(en <= prev + 1e-9 * e0.abs(), "energy rose: {prev} -> {en}");
        prev = en;
        let p = body.dissipation(e.q(), e.v());
        dissipated += 0.5 * (p + p_prev) * e.settings().dt;
        p_prev = p;
    }
    let lost = e0 - prev;
    eprintln!("damper 0.5 s: lost {lost:.4} J, damper power integral {dissipated:.4} J");
    assert!(lost > 0.1);
    assert!((lost - dissipated).abs() < 1e-3 * lost);
}

#[test]
fn drives_hold_the_motor_speed_limit_under_full_torque() {
    let model = Model::bundled();
    let act = ActuatorParams::from_sea(model.sea());
    let (limit, band) = (act.thetad_max, act.speed_band);
    let mut body = RobotBody::new(model.clone(), act, None, 4);
    // Full torque on every motor, alternating sign: the motors run away
    // from the links until the drives' speed limiter holds them.
    body.set_motor_command(Vec6::from([1e3, -1e3, 1e3, -1e3, 1e3, -1e3]));
    let mut e = engine(&body, 5e-4, Integrator::SemiImplicitEuler);
    let bodies: [&dyn Multibody; 1] = [&body];
    let mut top: f64 = 0.0;
    for _ in 0..1000 {
        assert_eq!(e.step(&bodies), StepStatus::Ok);
        for i in 0..6 {
            top = top.max(e.v()[9 + i].abs());
        }
        assert!(body.applied_motor_torque(e.v()).amax() <= 400.0);
    }
    eprintln!("full torque 0.5 s: max |thetad| = {top:.3} rad/s (limit {limit}, band {band:.2})");
    assert!(top > limit - 0.1, "reached the limit");
    assert!(top <= limit + 2.0 * band, "limiter held: {top}");
}
