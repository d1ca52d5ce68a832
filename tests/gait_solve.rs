//! Solved primitives (a coarse discretisation, so the tests stay quick):
//! every constraint holds on the 1 ms grid, the step is cyclic, two initial
//! guesses reach the same cost, and the rigid variant's torques satisfy
//! the inverse dynamics.
use nalgebra::Vector3;
use seawalk::gait::{
    motor_side, optimize, Actuation, GaitOcp, GaitSettings, PrimitiveStatus, TAU, W, Y, YD, YDD,
};
use seawalk::model::{Foot, Model, Vec9};

mod gait_common;

fn coarse(actuation: Actuation) -> GaitSettings {
    GaitSettings {
        trunk_coeffs: 12,
        swing_coeffs: 12,
        grid_dt: 0.02,
        // A 20 ms grid needs a wider safety margin than the default 5 ms one
        // for the motor limits to hold between grid points.
        margin: if actuation == Actuation::Sea {
            0.05
        } else {
            0.01
        },
        actuation,
        ..GaitSettings::default()
    }
}

#[test]
fn sea_primitive_holds_every_constraint_on_the_fine_grid_and_is_cyclic() {
    let model = Model::bundled();
    let s = coarse(Actuation::Sea);
    let (p, v) = optimize(&model, &s, None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "{:?} {:?}",
        p.sqp_status,
        p.violations_fine_grid
    );
    for g in &p.violations_fine_grid {
        assert_eq!(g.worst, 0.0, "{g:?}");
    }
    assert!(p.cyclic_error < 1e-8, "cyclic error {}", p.cyclic_error);
    assert!(p.stance_error < 1e-10, "stance error {}", p.stance_error);
    assert!(
        (p.cost - p.cost_grid).abs() < 0.01 * p.cost,
        "1 ms cost {} vs grid cost {}",
        p.cost,
        p.cost_grid
    );
    assert_eq!(v.samples.len(), 801);
    // A second, different initial guess reaches the same optimum.
    let ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
    let z1 = gait_common::perturbed_guess(&ocp);
    let (p2, _) = optimize(&model, &s, Some(z1), false).unwrap();
    assert_eq!(p2.status, PrimitiveStatus::Solved);
    assert!(
        (p2.cost_grid - p.cost_grid).abs() < 1e-4 * p.cost_grid,
        "costs {} vs {}",
        p2.cost_grid,
        p.cost_grid
    );
}

#[test]
fn rigid_primitive_torques_satisfy_the_inverse_dynamics() {
    let model = Model::bundled();
    let s = coarse(Actuation::Rigid);
    let (p, v) = optimize(&model, &s, None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "{:?}",
        p.violations_fine_grid
    );
    assert!(p.cyclic_error < 1e-8);
    // O(y, yd, ydd) = [0; tau] + J_l^T W_l + J_r^T W_r with the model's own kernels.
    for smp in v.samples.iter().step_by(7) {
        let g = |o: usize| Vec9::from_fn(|i, _| smp.out[o + i]);
        let (y, yd, ydd) = (g(Y), g(YD), g(YDD));
        let lhs = model.inverse_dynamics(&y, &yd, &ydd);
        let [wl, wr] = smp.wrenches();
        let mut rhs = model.sole_jacobian(Foot::Left, &y).transpose() * Vector3::from(wl)
            + model.sole_jacobian(Foot::Right, &y).transpose() * Vector3::from(wr);
        for i in 0..6 {
            rhs[3 + i] += smp.out[TAU + i];
        }
        assert!(
            (lhs - rhs).norm() < 1e-8 * (1.0 + lhs.norm()),
            "t {}",
            smp.t
        );
        assert!(smp.out[W + 1] > 0.0);
    }
    // The SEA groups are reported for the rigid trajectory, and it breaks
    // the motor-speed limit by what its own samples give (thetad = qd +
    // K^-1 taud against 60 % of the motor's maximum speed).
    assert_eq!(p.sea_limits_broken.len(), 2);
    let speed = (p.sea_limits_broken.iter())
        .find(|g| g.group.name() == "motor_speed")
        .unwrap();
    let limit = s.speed_fraction * model.sea().thetad_max;
    let excess = v.samples.iter().fold(0.0f64, |a, smp| {
        let (_, thetad, _) = motor_side(&model, &smp.out);
        a.max(thetad.amax() - limit)
    });
    assert!(
        excess > 0.0,
        "the rigid optimum needs no faster motor: {excess}"
    );
    assert!(
        (speed.worst - excess).abs() <= 1e-9 * limit,
        "{speed:?} vs {excess}"
    );
    // Rigid and SEA optima differ: the SEA cost is motor torque, not link torque.
    let (ps, _) = optimize(&model, &coarse(Actuation::Sea), None, false).unwrap();
    assert!(ps.cost > 0.0 && (ps.cost - p.cost).abs() > 1e-3 * p.cost);
}
