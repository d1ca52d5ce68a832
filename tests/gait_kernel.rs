//! The gait chain kernel against the model kernels: IK reaches the soles,
//! time derivatives match finite differences along the trajectory, the
//! wrench resolution satisfies the dynamics (2) with the alpha split (9).
use nalgebra::{SVector, Vector3};
use seawalk::gait::{Curves, GaitOcp, GaitSettings, TAU, W, Y, YD, YDD};
use seawalk::model::{Foot, Model, Vec9};

mod gait_common;

fn setup() -> (Model, GaitOcp, Vec<f64>) {
    let model = Model::bundled();
    let ocp = GaitOcp::new(&model, GaitSettings::default(), None).unwrap();
    let z = gait_common::perturbed_guess(&ocp);
    (model, ocp, z)
}

fn out_at(curves: &Curves, z: &[f64], t: f64) -> [f64; 50] {
    let c = curves.expand(z);
    let u = curves.input(&c, t);
    let mut out = [0.0; 50];
    seawalk_generated::gait::gait_point(&u, &mut out);
    out
}

fn v9(o: &[f64; 50], at: usize) -> Vec9 {
    Vec9::from_fn(|i, _| o[at + i])
}

#[test]
fn leg_ik_puts_both_soles_where_the_curves_say() {
    let (model, ocp, z) = setup();
    let curves = ocp.curves();
    let c = curves.expand(&z);
    for t in [0.0, 0.05, 0.21, 0.4, 0.59, 0.6, 0.7, 0.8] {
        let u = curves.input(&c, t);
        let o = out_at(curves, &z, t);
        let y = v9(&o, Y);
        let l = model.sole_pose(Foot::Left, &y);
        assert!(l.norm() < 1e-12, "left sole at {l} (t {t})");
        let r = model.sole_pose(Foot::Right, &y);
        let want = Vector3::new(u[15], u[16], u[17]);
        assert!(
            (r - want).norm() < 1e-12,
            "right sole {r} vs {want} (t {t})"
        );
        assert!((y[0] - u[0]).abs() + (y[1] - u[1]).abs() + (y[2] - u[2]).abs() < 1e-14);
    }
}

#[test]
fn time_derivatives_match_finite_differences_along_the_trajectory() {
    let (_, ocp, z) = setup();
    let h = 1e-4;
    for t in [0.1, 0.33, 0.55, 0.65, 0.75] {
        let o = |s: f64| out_at(ocp.curves(), &z, s);
        let (m2, lo, mid, hi, p2) = (o(t - 2.0 * h), o(t - h), o(t), o(t + h), o(t + 2.0 * h));
        // (value block, derivative block): y->yd, yd->ydd, tau->taud, taud->taudd.
        for (a, b) in [(Y, YD), (YD, YDD), (TAU, TAU + 6), (TAU + 6, TAU + 12)] {
            let n = if a == Y || a == YD { 9 } else { 6 };
            for i in 0..n {
                // Fourth-order central difference.
                let fd = (m2[a + i] - 8.0 * lo[a + i] + 8.0 * hi[a + i] - p2[a + i]) / (12.0 * h);
                let ex = mid[b + i];
                assert!(
                    (fd - ex).abs() <= 1e-6 * (1.0 + ex.abs()),
                    "t {t} out {} -> {}: fd {fd} exact {ex}",
                    a + i,
                    b + i
                );
            }
        }
    }
}

#[test]
fn wrench_resolution_satisfies_the_dynamics_with_the_alpha_split() {
    let (model, ocp, z) = setup();
    for t in [0.0, 0.2, 0.45, 0.6, 0.62, 0.7, 0.79] {
        let o = out_at(ocp.curves(), &z, t);
        let (y, yd, ydd) = (v9(&o, Y), v9(&o, YD), v9(&o, YDD));
        let lhs = model.inverse_dynamics(&y, &yd, &ydd);
        let a = ocp.curves().alpha(t)[0];
        let w = Vector3::new(o[W], o[W + 1], o[W + 2]);
        let ja = a * model.sole_jacobian(Foot::Left, &y)
            + (1.0 - a) * model.sole_jacobian(Foot::Right, &y);
        let mut rhs = ja.transpose() * w;
        for i in 0..6 {
            rhs[3 + i] += o[TAU + i];
        }
        let err = (lhs - rhs).norm();
        assert!(
            err < 1e-9 * (1.0 + lhs.norm()),
            "t {t}: |O - [0; tau] - J_a^T W| = {err}"
        );
    }
}

#[test]
fn mean_contact_force_over_a_cyclic_step_is_the_weight() {
    // The CoM velocity is periodic, so the impulse of the contact forces
    // over one step is m g T upwards and 0 along x.
    let (model, ocp, z) = setup();
    let n = 800;
    let (mut fx, mut fz) = (0.0, 0.0);
    for k in 0..n {
        let o = out_at(ocp.curves(), &z, k as f64 * 0.001);
        fx += o[W] / n as f64;
        fz += o[W + 1] / n as f64;
    }
    let mg = model.total_mass() * model.gravity_accel();
    assert!((fz - mg).abs() < 1e-3 * mg, "mean f_z {fz} vs m g {mg}");
    assert!(fx.abs() < 1e-3 * mg, "mean f_x {fx}");
}

#[test]
fn single_support_torques_agree_with_the_model_chain() {
    // In the SSP (alpha = 1) the kernel's tau, taud, taudd must equal the
    // model's single-support chain fed with y..y'''' (from finite differences
    // of ydd along the trajectory).
    let (model, ocp, z) = setup();
    let h = 1e-4;
    for t in [0.15, 0.3, 0.5] {
        let o = |s: f64| out_at(ocp.curves(), &z, s);
        let (m2, m1, c, p1, p2) = (o(t - 2.0 * h), o(t - h), o(t), o(t + h), o(t + 2.0 * h));
        let yddd = SVector::<f64, 9>::from_fn(|i, _| (p1[YDD + i] - m1[YDD + i]) / (2.0 * h));
        let ydddd = SVector::<f64, 9>::from_fn(|i, _| {
            (p1[YDD + i] - 2.0 * c[YDD + i] + m1[YDD + i]) / (h * h)
        });
        let _ = (m2, p2);
        let d = [v9(&c, Y), v9(&c, YD), v9(&c, YDD), yddd, ydddd];
        let st = model
            .single_support_torques(Foot::Left, &d)
            .expect("regular stance");
        for i in 0..6 {
            assert!((st.tau[0][i] - c[TAU + i]).abs() < 1e-8 * (1.0 + c[TAU + i].abs()));
            assert!((st.tau[1][i] - c[TAU + 6 + i]).abs() < 1e-4 * (1.0 + c[TAU + 6 + i].abs()));
            assert!(
                (st.tau[2][i] - c[TAU + 12 + i]).abs() < 2e-2 * (1.0 + c[TAU + 12 + i].abs()),
                "taudd {i}: {} vs {}",
                st.tau[2][i],
                c[TAU + 12 + i]
            );
        }
    }
}

#[test]
fn gait_kernels_come_from_the_same_urdf_as_the_model() {
    assert_eq!(
        seawalk_generated::gait::URDF_SHA256,
        seawalk_generated::model::URDF_SHA256,
        "generated/gait is stale: regenerate with `{}`",
        seawalk_generated::model::REGENERATE
    );
}
