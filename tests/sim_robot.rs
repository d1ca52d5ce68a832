//! Closed-loop checks of the robot in the simulator: standing holds its
//! pose, a passive robot falls with a clear status, model mismatch, pushes
//! and saturation.
use seawalk::model::Model;
use seawalk::sim::scene::Scene;
use seawalk::sim::simulation::{Outcome, Simulation};

fn run(text: &str) -> (Simulation, Outcome) {
    let model = Model::bundled();
    let scene = Scene::from_toml(text, "test.toml", &model).unwrap();
    let mut sim = Simulation::new(&scene, model).unwrap();
    let out = sim.run();
    (sim, out)
}

/// Row index of time `t` in the log (1 kHz rows).
fn at(sim: &Simulation, t: f64) -> usize {
    let ts = sim.log.column("t").unwrap();
    ts.iter().position(|&x| x >= t - 1e-9).unwrap()
}

#[test]
fn standing_under_joint_pd_holds_its_pose_for_10_s() {
    let (sim, out) = run(r#"
[sim]
duration_s = 10.0
[controller]
kind = "stand"
"#);
    assert_eq!(out.status.label(), "completed", "{}", out.status.reason());
    // Drift = change of the mean pose between the second and the last
    // second (the springs start relaxed, theta = q, and load up first).
    let mean = |col: &str, t0: f64| {
        let (a, b) = (at(&sim, t0), at(&sim, t0 + 0.999));
        let v = sim.log.column(col).unwrap();
        v[a..b].iter().sum::<f64>() / (b - a) as f64
    };
    let dx = mean("y_0", 9.0) - mean("y_0", 1.0);
    let dz = mean("y_1", 9.0) - mean("y_1", 1.0);
    let dphi = mean("y_2", 9.0) - mean("y_2", 1.0);
    let x = sim.log.column("y_0").unwrap();
    let tail = &x[at(&sim, 5.0)..];
    let m = tail.iter().sum::<f64>() / tail.len() as f64;
    let amp = tail.iter().map(|v| (v - m).abs()).fold(0.0, f64::max);
    eprintln!(
        "standing, mean pose [1,2] s -> [9,10] s: hip dx {dx:.3e} m, dz {dz:.3e} m, dphi {dphi:.3e} rad; \
         rocking amplitude after 5 s {amp:.3e} m; foot slip {:.3e} m",
        out.max_foot_slip_m
    );
    assert!(dx.abs() < 1e-3 && dz.abs() < 1e-3, "drift {dx} {dz}");
    assert!(dphi.abs() < 2e-3);
    assert!(amp < 5e-3, "rocking amplitude {amp}");
    assert!(
        out.max_foot_slip_m < 1e-3,
        "feet slipped {}",
        out.max_foot_slip_m
    );
    let r10 = sim.log.row(sim.log.rows() - 1);
    // Centre of pressure p = -tau_y / f_z (sole frame at x = 0) sits under
    // the CoM in static balance: checks the wrench sign convention.
    let last = at(&sim, 9.0);
    let avg = |c: &str| {
        let v = sim.extra.column(c).unwrap();
        v[last..].iter().sum::<f64>() / (v.len() - last) as f64
    };
    let (cop_l, cop_r, com_x) = (avg("cop_l"), avg("cop_r"), avg("com_x"));
    let sole_x = sim.engine().frame_pose(0, 0).x;
    eprintln!("CoP left {cop_l:.4} m, right {cop_r:.4} m, CoM {com_x:.4} m, sole {sole_x:.4} m");
    assert!((cop_l - (com_x - sole_x)).abs() < 5e-3);
    assert!((cop_r - (com_x - sole_x)).abs() < 5e-3);
    // The feet carry the weight.
    let w = r10[44] + r10[47];
    let mg = 67.0 * 9.81;
    assert!((w - mg).abs() < 0.01 * mg, "support {w} vs m g {mg}");
}

#[test]
fn passive_robot_falls_with_status_fell() {
    let (sim, out) = run(r#"
[sim]
duration_s = 5.0
[controller]
kind = "passive"
"#);
    assert_eq!(out.status.label(), "fell");
    assert!(out.fell());
    assert!(out.duration_s < 5.0, "the run stops at the fall");
    assert!(
        out.status.reason().contains("trunk") || out.status.reason().contains("knee"),
        "{}",
        out.status.reason()
    );
    for i in 0..sim.log.rows() {
        assert!(sim.log.row(i).iter().all(|x| x.is_finite()), "row {i}");
    }
}

#[test]
fn heavier_plant_than_model_still_stands_and_loads_the_feet_more() {
    let (sim, out) = run(r#"
[sim]
duration_s = 3.0
[robot]
mass_scale = [1.1]
[controller]
kind = "stand"
"#);
    assert_eq!(out.status.label(), "completed", "{}", out.status.reason());
    let r = sim.log.row(sim.log.rows() - 1);
    let w = r[44] + r[47];
    let mg = 1.1 * 67.0 * 9.81;
    assert!((w - mg).abs() < 0.01 * mg, "support {w} vs 1.1 m g {mg}");
}

#[test]
fn a_push_moves_the_trunk_forward_and_motor_torques_stay_saturated() {
    let (sim, out) = run(r#"
[sim]
duration_s = 2.0
[controller]
kind = "stand"
[[push]]
start_s = 1.0
duration_s = 0.1
force_n = 150.0
"#);
    let before = sim.log.row(at(&sim, 1.0))[1];
    let during = sim.log.row(at(&sim, 1.1))[1];
    assert!(
        during > before + 1e-3,
        "pushed forward: {before} -> {during}"
    );
    let px = sim.extra.column("push_x").unwrap();
    assert!(px.contains(&150.0));
    for i in 0..sim.log.rows() {
        let r = sim.log.row(i);
        assert!(r[37..43].iter().all(|t| t.abs() <= 400.0 + 1e-9));
    }
    assert_ne!(out.status.label(), "diverged");
}

#[test]
fn robot_standing_on_a_seesaw_tips_it_onto_the_ground() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/seesaw_tip.toml"
    ))
    .unwrap()
    .replace("duration_s = 3.0", "duration_s = 0.6");
    let (sim, out) = run(&text);
    // Front-bottom corner (0.6, -0.02) from the pivot at z = 0.08 lands:
    // 0.08 - 0.6 sin psi - 0.02 cos psi = 0.
    let psi = out.seesaw_angles_rad[0];
    let g = 0.08 - 0.6 * psi.sin() - 0.02 * psi.cos();
    eprintln!(
        "see-saw under the robot: psi = {psi:.4} rad, corner height {g:.2e} m, status {}",
        out.status
    );
    assert!(psi > 0.05, "tipped forward: {psi}");
    assert!(g.abs() < 2e-3, "front end rests on the ground: {g}");
    // The plank carries the robot: the soles see about its weight.
    let r = sim.log.row(sim.log.rows() - 1);
    assert!(r[44] + r[47] > 0.5 * 67.0 * 9.81);
}

#[test]
fn balancing_controller_holds_the_pose_through_the_controller_trait() {
    let (sim, out) = run(r#"
[sim]
duration_s = 10.0
[controller]
kind = "balance"
"#);
    assert_eq!(out.status.label(), "completed", "{}", out.status.reason());
    assert_eq!(out.controller, "balance");
    let x = sim.log.column("y_0").unwrap();
    let tail = &x[at(&sim, 5.0)..];
    let m = tail.iter().sum::<f64>() / tail.len() as f64;
    let amp = tail.iter().map(|v| (v - m).abs()).fold(0.0, f64::max);
    let [dx, dz] = out.hip_displacement_m;
    eprintln!(
        "balance standing 10 s: hip displacement ({dx:.2e}, {dz:.2e}) m from t = 0, \
         amplitude after 5 s {amp:.2e} m, foot slip {:.2e} m",
        out.max_foot_slip_m
    );
    assert!(dx.abs() < 1e-3 && dz.abs() < 1e-3);
    assert!(amp < 1e-4, "settled: {amp}");
    assert!(out.max_foot_slip_m < 1e-3);
}
