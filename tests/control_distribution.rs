//! Force distribution (20)-(21) under (6): equality to 1e-9, contact rows,
//! uniqueness in single support, dense-KKT optimum in double support, soft
//! fallback when infeasible.
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use seawalk::control::contact::{violation, ContactLimits};
use seawalk::control::distribution::{
    DistributionSettings, DistributionStatus, FootInput, ForceDistribution,
};
use seawalk::util::Rng;

const HEEL: f64 = -0.07;
const TOE: f64 = 0.17;

/// `G = J_b^T` of a sole at offset (rx, rz) from the base.
fn g_of(rng: &mut Rng) -> Matrix3<f64> {
    let (rx, rz) = (rng.range(-0.4, 0.4), rng.range(-1.0, -0.7));
    Matrix3::new(1.0, 0.0, rz, 0.0, 1.0, -rx, 0.0, 0.0, 1.0).transpose()
}

/// An admissible wrench well inside (6) (control limits).
fn inside(rng: &mut Rng, lim: &ContactLimits) -> Vector3<f64> {
    let fz = rng.range(50.0, 600.0);
    let (pmin, pmax) = lim.cop_bounds(HEEL, TOE);
    let p = rng.range(pmin + 0.01, pmax - 0.01);
    Vector3::new(rng.range(-0.5, 0.5) * lim.mu * fz, fz, -p * fz)
}

fn foot(g: Matrix3<f64>, w_des: Vector3<f64>, weight: f64) -> FootInput {
    FootInput {
        weight,
        g,
        w_des,
        heel: HEEL,
        toe: TOE,
        fz_cap: f64::INFINITY,
    }
}

#[test]
fn single_support_gives_the_unique_solution() {
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let mut rng = Rng::new(11);
    for _ in 0..2000 {
        let g = g_of(&mut rng);
        let w_true = inside(&mut rng, &s.limits);
        let b = g * w_true;
        let w_des = inside(&mut rng, &s.limits);
        let off = foot(Matrix3::identity(), Vector3::zeros(), 0.0);
        let d = fd.solve(&[foot(g, w_des, 1.0), off], &b);
        assert_eq!(d.status, DistributionStatus::Optimal);
        assert!(d.residual.abs().max() < 1e-9, "{}", d.residual);
        assert!((d.w[0] - w_true).abs().max() < 1e-9 * w_true.norm());
        assert_eq!(d.w[1], Vector3::zeros());
    }
}

#[test]
fn double_support_minimises_20_like_a_dense_kkt_solve() {
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let mut rng = Rng::new(12);
    let mut compared = 0;
    for _ in 0..3000 {
        let (g1, g2) = (g_of(&mut rng), g_of(&mut rng));
        let (a, bw) = (inside(&mut rng, &s.limits), inside(&mut rng, &s.limits));
        let b = g1 * a + g2 * bw;
        let (d1, d2) = (inside(&mut rng, &s.limits), inside(&mut rng, &s.limits));
        let d = fd.solve(&[foot(g1, d1, 1.0), foot(g2, d2, 1.0)], &b);
        // Always: (21) to 1e-9 and every contact row.
        assert_eq!(d.status, DistributionStatus::Optimal);
        assert!(d.residual.abs().max() < 1e-9, "{}", d.residual);
        for w in &d.w {
            assert!(violation(&s.limits, HEEL, TOE, 1.0, &[w[0], w[1], w[2]]) < 1e-9);
        }
        // Dense KKT of (20)-(21) without inequalities.
        let mut kkt = SMatrix::<f64, 9, 9>::zeros();
        let mut rhs = SVector::<f64, 9>::zeros();
        for i in 0..6 {
            kkt[(i, i)] = 2.0 * s.q_diag[i % 3];
            rhs[i] = 2.0 * s.q_diag[i % 3] * if i < 3 { d1[i] } else { d2[i - 3] };
        }
        let gg =
            SMatrix::<f64, 3, 6>::from_fn(|r, c| if c < 3 { g1[(r, c)] } else { g2[(r, c - 3)] });
        kkt.fixed_view_mut::<3, 6>(6, 0).copy_from(&gg);
        kkt.fixed_view_mut::<6, 3>(0, 6).copy_from(&gg.transpose());
        rhs.fixed_view_mut::<3, 1>(6, 0).copy_from(&b);
        let sol = kkt.lu().solve(&rhs).unwrap();
        let w1 = Vector3::new(sol[0], sol[1], sol[2]);
        let w2 = Vector3::new(sol[3], sol[4], sol[5]);
        let strictly_inside = [w1, w2].iter().all(|w| {
            let (pmin, pmax) = s.limits.cop_bounds(HEEL, TOE);
            let p = -w[2] / w[1];
            w[1] > s.limits.fz_min + 1.0
                && w[1] < s.limits.fz_max - 1.0
                && w[0].abs() < s.limits.mu * w[1] - 1.0
                && p > pmin + 1e-3
                && p < pmax - 1e-3
        });
        if strictly_inside {
            let scale = w1.norm() + w2.norm();
            assert!(
                (d.w[0] - w1).abs().max() < 1e-9 * scale,
                "{} vs {}",
                d.w[0],
                w1
            );
            assert!((d.w[1] - w2).abs().max() < 1e-9 * scale);
            compared += 1;
        }
    }
    assert!(compared > 300, "only {compared} inactive cases");
}

#[test]
fn infeasible_request_falls_back_to_soft_constraints() {
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let g = Matrix3::identity();
    // CoP 0.5 m in front of the sole and an upward pull: impossible.
    for b in [
        Vector3::new(0.0, 600.0, -300.0),
        Vector3::new(0.0, -100.0, 0.0),
        Vector3::new(900.0, 600.0, 0.0),
    ] {
        let d = fd.solve(
            &[
                foot(g, Vector3::zeros(), 1.0),
                foot(g, Vector3::zeros(), 0.0),
            ],
            &b,
        );
        let DistributionStatus::Soft { residual } = d.status else {
            panic!("{:?}", d.status);
        };
        assert!(residual > 1.0 && residual.is_finite());
        let w = d.w[0];
        assert!(w.iter().all(|v| v.is_finite()));
        assert!(violation(&s.limits, HEEL, TOE, 1.0, &[w[0], w[1], w[2]]) < 1e-9);
    }
}

#[test]
fn contact_weight_scales_the_normal_force_bound() {
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let g = Matrix3::identity();
    // Asking 700 N through a foot at weight 0.1 (bound 200 N) and a full foot.
    let b = Vector3::new(0.0, 700.0, -20.0);
    let d = fd.solve(
        &[
            foot(g, Vector3::new(0.0, 700.0, 0.0), 0.1),
            foot(g, Vector3::zeros(), 1.0),
        ],
        &b,
    );
    assert_eq!(d.status, DistributionStatus::Optimal);
    assert!(d.w[0][1] <= 0.1 * s.limits.fz_max + 1e-9);
    assert!(
        (d.w[0][1] - 0.1 * s.limits.fz_max).abs() < 1e-6,
        "bound active: {}",
        d.w[0]
    );
    // No balancing foot: zero wrenches, no NaN.
    let off = foot(g, Vector3::zeros(), 0.0);
    let d = fd.solve(&[off, off], &b);
    assert_eq!(d.status, DistributionStatus::NoContact);
    assert_eq!(d.w, [Vector3::zeros(); 2]);
}

#[test]
fn bad_settings_are_typed() {
    let s = DistributionSettings {
        q_diag: Vector3::new(1.0, -1.0, 1.0),
        ..Default::default()
    };
    assert!(ForceDistribution::new(s).is_err());
}
