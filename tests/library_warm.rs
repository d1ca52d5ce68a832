//! A neighbour's warm start that the OCP cannot evaluate (a rigid optimum,
//! standing on nearly straight knees, carried to a longer step: the leg IK
//! has no solution) is pulled toward the default guess until it can be,
//! keeps the new task's ends, and the solve from it starts and solves.
use seawalk::gait::{initial_guess, optimize, Actuation, GaitOcp, GaitSettings};
use seawalk::library::{optimize_carried, pull_to_default, shift, Task};
use seawalk::model::Model;
use seawalk::sqp::Problem;

fn rigid(l: f64) -> GaitSettings {
    GaitSettings {
        step_length: l,
        actuation: Actuation::Rigid,
        ..GaitSettings::default()
    }
}

/// Objective and constraints finite at `z`.
fn evaluates(ocp: &mut GaitOcp, z: &[f64]) -> bool {
    let mut g = vec![0.0; ocp.m()];
    ocp.constraints(z, &mut g);
    ocp.objective(z).is_finite() && g.iter().all(|v| v.is_finite())
}

#[test]
fn a_rigid_neighbour_out_of_reach_is_pulled_toward_the_default_guess() {
    let model = Model::bundled();
    let (from, to) = (Task::new(0.14, 0.0), Task::new(0.18, 0.0));
    let (p, _) = optimize(&model, &rigid(0.14), None, false).unwrap();
    assert!(p.status.is_solved(), "{p:?}");
    let s = rigid(0.18);
    let mut ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
    let curves = ocp.curves().clone();
    let z = shift(&s, &from, &p.free_vector(&curves).unwrap(), &to).unwrap();
    // Measured: the shift of the rigid 0.14 m optimum to 0.18 m cannot be
    // evaluated (optimize refuses it), half of it can.
    assert!(!evaluates(&mut ocp, &z));
    assert!(optimize(&model, &s, Some(z.clone()), false).is_err());
    let (zp, share) = pull_to_default(&model, &s, &z).unwrap().unwrap();
    assert!((1.0 / 64.0..1.0).contains(&share), "{share}");
    assert!(evaluates(&mut ocp, &zp));
    // The largest share of the halvings that evaluates.
    let z0 = initial_guess(&curves, &s);
    let twice: Vec<f64> = z0
        .iter()
        .zip(&z)
        .map(|(a, b)| a + 2.0 * share * (b - a))
        .collect();
    assert!(!evaluates(&mut ocp, &twice));
    // Exactly the new task's ends.
    let c = curves.expand(&zp);
    for k in 0..3 {
        let (s0, s1) = curves.swing_ends(k);
        let sw = &c.swing[k];
        assert!((sw[0] - s0).abs() < 1e-12 && (sw[sw.len() - 1] - s1).abs() < 1e-12);
    }
    // The solve from the pulled start (measured 90 iterations, solved).
    let (r, kept) = optimize_carried(&model, &s, Some(z), false).unwrap();
    assert_eq!(kept, Some(share));
    let q = r.unwrap().prim;
    assert!(
        q.status.is_solved(),
        "{:?} after {}",
        q.status,
        q.iterations
    );
    assert!(q.max_violation_fine_grid <= s.tol, "{q:?}");
}

#[test]
fn an_evaluable_start_is_used_as_carried() {
    let model = Model::bundled();
    let s = GaitSettings {
        trunk_coeffs: 20,
        swing_coeffs: 16,
        grid_dt: 0.01,
        ..rigid(0.14)
    };
    let ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
    let z0 = initial_guess(ocp.curves(), &s);
    let (z, share) = pull_to_default(&model, &s, &z0).unwrap().unwrap();
    assert_eq!((z, share), (z0, 1.0));
}
