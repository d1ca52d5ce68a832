//! Regression (issue 15): standing under the balancing controller, a
//! -20 N s push at the trunk (0.1 s) was recovered, then an oscillation
//! grew by itself (the load swinging between the feet, motors to their
//! speed and torque limits, 85 J of kinetic energy) and the robot fell
//! forward. Cause: the quadratic soft fallback of (21) bought tiny residual
//! reductions with large internal forces through the micrometre lever
//! difference of the two feet (see docs/control.md). Now the -20 N s push
//! survives (8 s instead of the report's 5 s, so that the quiet phase is
//! long), and once the CoM is back within 5 mm and 1 cm/s of rest the
//! kinetic energy stays below 1 J.
use seawalk::model::{Model, Vec9};
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::Simulation;

const SCENE: &str = "[sim]\nduration_s = 8.0\n[controller]\nkind = \"balance\"\n\
    [[push]]\nstart_s = 1.0\nduration_s = 0.1\nforce_n = -200.0\noffset_m = 0.0\n\
    [log]\nanimation = false\nplot = false\n";

#[test]
fn backward_push_of_20_ns_is_recovered_and_stays_at_rest() {
    let model = Model::bundled();
    let scene = Scene::from_toml(SCENE, "backward_push.toml", &model).unwrap();
    let mut sim = Simulation::new(&scene, model.clone()).unwrap();
    let out = sim.run();
    assert!(!out.fell(), "fell: {}", out.status.reason());
    assert_eq!(out.status.label(), "completed");
    let log = &sim.log;
    let t = log.column("t").unwrap();
    let ke = sim.extra.column("energy_kinetic").unwrap();
    let y: Vec<Vec<f64>> = (0..9)
        .map(|k| log.column(&format!("y_{k}")).unwrap())
        .collect();
    let yd: Vec<Vec<f64>> = (0..9)
        .map(|k| log.column(&format!("yd_{k}")).unwrap())
        .collect();
    let at = |v: &[Vec<f64>], i: usize| Vec9::from_fn(|k, _| v[k][i]);
    let com0 = model.com(&at(&y, 0));
    // First sample after the push at which the CoM is back at rest.
    let mut settled = None;
    for (i, &ti) in t.iter().enumerate() {
        if ti < 1.1 {
            continue;
        }
        let yi = at(&y, i);
        let dx = (model.com(&yi) - com0).norm();
        let v = (model.com_jacobian(&yi) * at(&yd, i)).norm();
        if dx < 5e-3 && v < 1e-2 {
            settled = Some(i);
            break;
        }
    }
    let i0 = settled.expect("the CoM never returned to rest");
    let ke_max = ke[i0..].iter().copied().fold(0.0, f64::max);
    println!(
        "back at rest at t = {:.3} s; max kinetic energy after: {ke_max:.4} J",
        t[i0]
    );
    assert!(t[i0] < 6.0, "settled only at {}", t[i0]);
    assert!(ke_max < 1.0, "kinetic energy {ke_max} J after settling");
    // The push did need the whole foot: the check can fail.
    let ke_push = ke.iter().copied().fold(0.0, f64::max);
    assert!(ke_push > 1.0, "{ke_push}");
}
