//! Regression: with sensor noise, the balancing controller's filtered
//! second derivative of tau_d drove the motors into +-400 Nm chatter in
//! scenes/push.toml (rms 201 Nm). The scene now feeds only the first
//! derivative to the SEA; this keeps it so, and checks the option is
//! validated.
use seawalk::model::Model;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;

fn rms_motor_torque(toml: &str) -> (String, f64) {
    let model = Model::bundled();
    let scene = Scene::from_toml(toml, "push", &model).unwrap();
    let mut sim = Simulation::new(&scene, model).unwrap();
    let out = sim.run();
    let mut sum = 0.0;
    let mut n = 0usize;
    for j in 0..6 {
        for v in sim.log.column(&format!("tau_m_{j}")).unwrap() {
            sum += v * v;
            n += 1;
        }
    }
    (out.status.label().to_string(), (sum / n as f64).sqrt())
}

#[test]
fn noisy_push_does_not_chatter() {
    let text = include_str!("../scenes/push.toml");
    let (status, rms) = rms_motor_torque(text);
    assert_eq!(status, "completed");
    assert!(rms < 60.0, "rms motor torque {rms} Nm");
    // The same scene with the controller's default feedforward (both
    // derivatives at 30 Hz) chatters: the check can fail.
    let with_ff = text
        .replace(
            "torque_second_derivative = false",
            "torque_second_derivative = true",
        )
        .replace(
            "torque_derivative_cutoff_hz = 15.0",
            "torque_derivative_cutoff_hz = 30.0",
        );
    assert_ne!(with_ff, text);
    let (_, rms_ff) = rms_motor_torque(&with_ff);
    assert!(rms_ff > 2.0 * rms, "{rms_ff} vs {rms}");
}

#[test]
fn negative_cutoff_is_a_named_error() {
    let model = Model::bundled();
    let e = Scene::from_toml(
        "[controller]\nkind = \"balance\"\ntorque_derivative_cutoff_hz = -1.0\n",
        "bad.toml",
        &model,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("bad.toml") && e.contains("controller.torque_derivative_cutoff_hz"),
        "{e}"
    );
}
