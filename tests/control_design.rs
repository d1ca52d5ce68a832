//! Stiffness design (35)-(36): gradient against finite differences, exact
//! recovery of a reachable target, and the paper's design problem solved
//! to a KKT point inside the bounds.
use nalgebra::Matrix3;
use seawalk::control::intrinsic::{task_jacobian, task_position};
use seawalk::control::stiffness::stance_map;
use seawalk::control::stiffness_fit::{
    default_posture_set, fit_stiffness, leg_min_eigen, projected_with_gradient, CartesianTarget,
    FitBounds,
};
use seawalk::model::{Foot, Model};

#[test]
fn gradient_matches_finite_differences() {
    let model = Model::bundled();
    let y = model.nominal_posture();
    let j = task_jacobian(&model, &y) * stance_map(&model.sole_jacobian(Foot::Left, &y)).unwrap();
    let p = [420.0, 130.0, 510.0, -90.0, 380.0];
    let (_, g) = projected_with_gradient(&j, &p).unwrap();
    for q in 0..5 {
        let h = 1e-3;
        let (mut a, mut b) = (p, p);
        a[q] += h;
        b[q] -= h;
        let fd = (projected_with_gradient(&j, &a).unwrap().0
            - projected_with_gradient(&j, &b).unwrap().0)
            / (2.0 * h);
        assert!(
            (fd - g[q]).norm() < 1e-6 * g[q].norm().max(1.0),
            "param {q}: {fd} vs {}",
            g[q]
        );
    }
    // Not positive definite -> rejected.
    assert!(projected_with_gradient(&j, &[200.0, 900.0, 200.0, 0.0, 200.0]).is_none());
}

#[test]
fn recovers_a_reachable_target() {
    let model = Model::bundled();
    let set = default_posture_set(&model).unwrap();
    // Upright trunk and flat stance sole in every posture.
    for (y, f) in &set {
        assert!(y[2].abs() < 1e-12 && model.sole_pose(*f, y).amax() < 1e-12);
    }
    let truth = [450.0, 120.0, 550.0, -80.0, 400.0];
    let (y, f) = set[0];
    let j = task_jacobian(&model, &y) * stance_map(&model.sole_jacobian(f, &y)).unwrap();
    let target = projected_with_gradient(&j, &truth).unwrap().0;
    let fit = fit_stiffness(
        &model,
        &[(y, f)],
        CartesianTarget::Fixed(target),
        &FitBounds::default(),
        &[300.0, 0.0, 300.0, 0.0, 300.0],
    )
    .unwrap();
    assert!(
        fit.rms_frobenius < 1e-6 * target.norm(),
        "rms {}",
        fit.rms_frobenius
    );
    // The target is reached by the parameters that made it.
    let k = fit.k_leg;
    let got = [k[(0, 0)], k[(0, 1)], k[(1, 1)], k[(1, 2)], k[(2, 2)]];
    for (g, t) in got.iter().zip(&truth) {
        assert!(
            (g - t).abs() < 1e-3 * t.abs().max(1.0),
            "{got:?} vs {truth:?}"
        );
    }
}

#[test]
fn paper_design_problem_reaches_a_kkt_point_in_the_box() {
    let model = Model::bundled();
    let set = default_posture_set(&model).unwrap();
    let h = task_position(&model, &set[0].0)[1];
    let k_x = model.total_mass() * model.gravity_accel() / h;
    let b = FitBounds::default();
    let start = [451.0, 0.0, 560.0, 0.0, 423.0];
    let fit = fit_stiffness(&model, &set, CartesianTarget::Var { k_x }, &b, &start).unwrap();
    println!(
        "K_x,opt {k_x:.1} N/m; K_opt (leg):{}K_CoM,var:{}K_CoM,opt,SSP (nominal):{}rms |.|_F {:.1}, iterations {}, at bound {:?}",
        fit.k_leg, fit.k_com_var, fit.k_com_first, fit.rms_frobenius, fit.solver.iterations, fit.solver.at_bound
    );
    for (i, v) in fit.solver.p.iter().enumerate() {
        let (lo, hi) = if i < 5 {
            (b.joint_lo[i], b.joint_hi[i])
        } else {
            (b.cart_lo[i - 5], b.cart_hi[i - 5])
        };
        assert!(*v >= lo && *v <= hi);
    }
    let (lam, _) = leg_min_eigen(&fit.solver.p);
    println!(
        "min eigenvalue of K_opt {lam:.2} (floor {})",
        b.min_eigenvalue
    );
    assert!(lam >= b.min_eigenvalue - 1e-6);
    // Local optimality: no feasible random perturbation lowers the cost.
    let cost_at = |p: &[f64]| {
        let joint = [p[0], p[1], p[2], p[3], p[4]];
        let tgt = Matrix3::new(k_x, 0.0, 0.0, 0.0, p[5], p[7], 0.0, p[7], p[6]);
        let fix = fit_stiffness(
            &model,
            &set,
            CartesianTarget::Fixed(tgt),
            &FitBounds {
                joint_lo: joint,
                joint_hi: joint,
                min_eigenvalue: 0.0,
                ..b
            },
            &joint,
        )
        .unwrap();
        fix.solver.cost
    };
    let c0 = cost_at(&fit.solver.p);
    assert!((c0 / fit.solver.cost - 1.0).abs() < 1e-9);
    let mut rng = seawalk::util::Rng::new(8);
    let mut tried = 0;
    while tried < 20 {
        let p: Vec<f64> = fit
            .solver
            .p
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (lo, hi) = if i < 5 {
                    (b.joint_lo[i], b.joint_hi[i])
                } else {
                    (b.cart_lo[i - 5], b.cart_hi[i - 5])
                };
                (v + rng.range(-0.5, 0.5)).clamp(lo, hi)
            })
            .collect();
        if leg_min_eigen(&p).0 < b.min_eigenvalue {
            continue;
        }
        tried += 1;
        assert!(
            cost_at(&p) >= c0 * (1.0 - 1e-9),
            "perturbation lowers the cost"
        );
    }
    // Better than the SEA springs as built.
    let built = fit_stiffness(
        &model,
        &set,
        CartesianTarget::Var { k_x },
        &FitBounds {
            joint_lo: start,
            joint_hi: start,
            ..b
        },
        &start,
    )
    .unwrap();
    assert!(fit.rms_frobenius < built.rms_frobenius);
    let _ = Matrix3::<f64>::zeros();
}
