//! Force distribution (20)-(21) under (6): equality to 1e-9, contact rows,
//! uniqueness in single support, dense-KKT optimum in double support, soft
//! fallback when infeasible.
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use seawalk::control::contact::{violation, ContactLimits};
use seawalk::control::distribution::{
    DistributionSettings, DistributionStatus, FootInput, ForceDistribution, TorqueRows,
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
        torque: TorqueRows::none(),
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

/// `G` of a sole at horizontal offset `rx` (and 0.9 m below the base).
fn g_at(rx: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, -0.9, 0.0, 1.0, -rx, 0.0, 0.0, 1.0).transpose()
}

#[test]
fn soft_fallback_buys_no_internal_force_with_a_micrometre_lever() {
    // Issue 15: two feet whose lever arms differ by 10 um, a moment the
    // CoP bounds cannot give. A quadratic penalty rho |r|^2 would shift the
    // load between the feet to win the last micro-newton-metre; the L1
    // penalty keeps the split symmetric.
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let w_des = Vector3::new(0.0, 300.0, 0.0);
    let feet = [foot(g_at(0.0), w_des, 1.0), foot(g_at(1e-5), w_des, 1.0)];
    let (pmin, pmax) = s.limits.cop_bounds(HEEL, TOE);
    let mut last: Option<[Vector3<f64>; 2]> = None;
    let mut soft = 0;
    // Sweep the requested moment from inside to well beyond the toe bound:
    // no jump at the feasibility boundary, no load shift beyond it.
    for k in 0..=400 {
        let p = pmin + (pmax - pmin) * (0.5 + 1.5 * k as f64 / 400.0);
        let b = Vector3::new(0.0, 600.0, -p * 600.0);
        let d = fd.solve(&feet, &b);
        let [wl, wr] = d.w;
        for w in [wl, wr] {
            assert!(violation(&s.limits, HEEL, TOE, 1.0, &[w[0], w[1], w[2]]) < 1e-9);
        }
        assert!(
            (wl[1] - wr[1]).abs() < 1.0,
            "load shift {} N at p = {p}",
            wl[1] - wr[1]
        );
        if let Some([l0, r0]) = last {
            // Step in p is 0.9 mm: 0.54 Nm of request per step.
            assert!((wl - l0).norm() + (wr - r0).norm() < 2.0, "jump at p = {p}");
        }
        soft += usize::from(matches!(d.status, DistributionStatus::Soft { .. }));
        last = Some(d.w);
    }
    assert!(soft > 100 && soft < 400, "{soft} soft solves");
    // The check can fail: with an extreme rho the residual is worth the
    // load shift (rho / 2Q N per metre of lever difference).
    let hard = DistributionSettings {
        slack_weight: 1e11,
        ..s
    };
    let mut fd = ForceDistribution::new(hard).unwrap();
    let d = fd.solve(&feet, &Vector3::new(0.0, 600.0, -pmax * 1.5 * 600.0));
    assert!((d.w[0][1] - d.w[1][1]).abs() > 10.0, "{:?}", d.w);
}

#[test]
fn torque_rows_bound_the_leg_torque_and_win_over_21() {
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let g = Matrix3::identity();
    // Leg torque tau = tau0 + a W with a = -I: the ankle row is tau_y.
    let torque = TorqueRows {
        a: -Matrix3::identity(),
        tau0: Vector3::zeros(),
        lo: Vector3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, 5.0),
        hi: Vector3::new(f64::INFINITY, f64::INFINITY, 10.0),
    };
    let mut f = foot(g, Vector3::zeros(), 1.0);
    f.torque = torque;
    let off = foot(g, Vector3::zeros(), 0.0);
    // Inside the bounds: (21) holds; beyond them: tau stays at the bound.
    for (ty, expect) in [(-7.0, -7.0), (-2.0, -5.0), (-20.0, -10.0)] {
        let b = Vector3::new(0.0, 600.0, ty);
        let d = fd.solve(&[f, off], &b);
        assert!((d.w[0][2] - expect).abs() < 1e-6, "{ty}: {:?}", d);
        assert_eq!(d.torque_limited, ty != -7.0);
        if ty == -7.0 {
            assert_eq!(d.status, DistributionStatus::Optimal);
        } else {
            assert!(matches!(d.status, DistributionStatus::Soft { .. }));
        }
    }
}
