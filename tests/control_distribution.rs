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

/// The feet and `b` of one tick of a walk (the 12 N s backward DSP push
/// with adaptation, 0.695 s: the left foot lifting off at weight 0.0045),
/// captured from the hard QP (torque rows with `tau0 = 0`, bounds shifted).
fn captured_lift_off() -> ([FootInput; 2], Vector3<f64>) {
    let m = |r: [[f64; 3]; 3]| Matrix3::from_row_slice(&r.concat());
    let v = |r: [f64; 3]| Vector3::new(r[0], r[1], r[2]);
    let foot = |w, g, w_des, a, lo, hi| FootInput {
        weight: w,
        g: m(g),
        w_des: v(w_des),
        heel: -0.09,
        toe: 0.17,
        fz_cap: 727.0488155872165,
        torque: TorqueRows {
            a: m(a),
            tau0: Vector3::zeros(),
            lo: v(lo),
            hi: v(hi),
        },
    };
    let left = foot(
        0.004525260799999901,
        [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-0.9587811628282898, 0.1109217686216332, 1.0],
        ],
        [
            -0.002576884656012057,
            0.09590260046068771,
            -0.002175679042065622,
        ],
        [
            [0.9432141625752526, -0.09014045296529534, -1.0],
            [0.504075361305953, -0.1176561433938957, -1.0],
            [0.07999920967774318, -0.0003555994045022408, -1.0],
        ],
        [-6.73004947771148, -5.800491494608041, -1.1584770420479482],
        [-2.977729477711481, -1.1412914946080406, 2.3608829579520516],
    );
    let right = foot(
        1.0,
        [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-0.9646489487592081, -0.007251768819509549, 1.0],
        ],
        [-17.125359867798785, 637.2652717107857, -14.458590411810382],
        [
            [0.9490819485061709, 0.028033084475847403, -1.0],
            [0.5167597319693958, -0.053805177289232606, -1.0],
            [0.07999831964069606, -0.0005185119719178077, -1.0],
        ],
        [18.506804881218613, -14.710486319042882, 31.29383680115477],
        [22.259124881218614, -10.051286319042882, 34.813196801154774],
    );
    let b = Vector3::new(-38.69630947848262, 581.6390524697732, -2.5769953551993847);
    ([left, right], b)
}

/// At a lift-off the penalised problem with the torque rows is really
/// infeasible (clarabel agrees): the lifting leg's rate-bounded torque
/// excludes every wrench its 3.3 N normal-force bound admits. The torque
/// rows are dropped and the penalised problem without them solves with
/// (21) met. Before, the status stayed `Failed(PrimalInfeasible)` from the
/// first attempt although the wrenches were that solution (which read as
/// the solver failing at zero residual).
#[test]
fn a_lifting_legs_conflicting_torque_rows_give_a_soft_status_not_a_failure() {
    use seawalk::control::contact::CONTACT_ROWS;
    use seawalk::control::qp::solve_clarabel;
    let s = DistributionSettings::default();
    let mut fd = ForceDistribution::new(s).unwrap();
    let (feet, b) = captured_lift_off();
    let d = fd.solve(&feet, &b);
    assert!(matches!(d.status, DistributionStatus::Soft { .. }), "{d:?}");
    assert!(d.torque_rows_dropped);
    assert!(d.residual.norm() < 1e-8, "{}", d.residual);
    for (f, w) in feet.iter().zip(&d.w) {
        assert!(violation(&s.limits, f.heel, f.toe, f.weight, &[w[0], w[1], w[2]]) < 1e-9);
    }
    assert!(
        d.w[1][1] > 500.0,
        "the stance foot carries the load: {:?}",
        d.w
    );
    // The wrenches are clarabel's optimum of the problem solved last (the
    // penalised one without torque rows).
    let p = fd.last_soft_problem();
    assert_eq!(
        p.n_ineq(),
        2 * CONTACT_ROWS + 6,
        "contact and residual rows"
    );
    let r = solve_clarabel(p);
    for k in 0..6 {
        let (ours, theirs) = (d.w[k / 3][k % 3], r.x[k]);
        assert!(
            (ours - theirs).abs() < 1e-6 * (1.0 + theirs.abs()),
            "{k}: {ours} {theirs}"
        );
    }
    // Each foot's contact rows with its leg's torque rows: the lifting
    // foot's exclude each other, the stance foot's do not.
    use clarabel::solver::SolverStatus;
    let alone = |f: &FootInput| solve_clarabel(&foot_and_torque_rows(&s, f)).status;
    assert_eq!(alone(&feet[0]), SolverStatus::PrimalInfeasible);
    assert_eq!(alone(&feet[1]), SolverStatus::Solved);
}

/// Foot `f`'s contact rows (6) and its leg's torque rows, on its wrench.
fn foot_and_torque_rows(
    s: &DistributionSettings,
    f: &FootInput,
) -> seawalk::control::qp::QpProblem<3, 12> {
    use seawalk::control::contact::{foot_rows_capped, CONTACT_ROWS};
    let mut q = seawalk::control::qp::QpProblem::<3, 12>::new(3, 0, 12).unwrap();
    let (g, h) = foot_rows_capped(&s.limits, f.heel, f.toe, f.weight, f.fz_cap);
    q.a[..CONTACT_ROWS].copy_from_slice(&g);
    q.b[..CONTACT_ROWS].copy_from_slice(&h);
    let t = &f.torque;
    for k in 0..3 {
        q.h[k][k] = 1.0;
        let row = t.a.row(k).transpose();
        let r = CONTACT_ROWS + 2 * k;
        (q.a[r], q.b[r]) = (row.into(), t.lo[k] - t.tau0[k]);
        (q.a[r + 1], q.b[r + 1]) = ((-row).into(), t.tau0[k] - t.hi[k]);
    }
    q
}

/// `slack_scale` decides which row of (21) gives way when it cannot be
/// met: a CoP asked 0.5 m beyond the toe is cheapest (uniform weights) by
/// giving up the moment row; with the moment row weighted 10 times, by
/// giving up the normal force instead (more load, the CoP at the toe).
#[test]
fn the_slack_scale_chooses_which_row_of_21_gives_way() {
    let g = Matrix3::identity();
    let b = Vector3::new(0.0, 600.0, -300.0);
    let mut rows = Vec::new();
    for scale in [1.0, 10.0] {
        let mut s = DistributionSettings::default();
        s.slack_scale[2] = scale;
        let mut fd = ForceDistribution::new(s).unwrap();
        let d = fd.solve(
            &[
                foot(g, Vector3::zeros(), 1.0),
                foot(g, Vector3::zeros(), 0.0),
            ],
            &b,
        );
        assert!(
            matches!(d.status, DistributionStatus::Soft { .. }),
            "{:?}",
            d.status
        );
        let w = d.w[0];
        assert!(violation(&s.limits, HEEL, TOE, 1.0, &[w[0], w[1], w[2]]) < 1e-9);
        rows.push(d.residual);
    }
    let (uniform, trunk) = (rows[0], rows[1]);
    assert!(uniform[2].abs() > 10.0 * uniform[1].abs(), "{uniform}");
    assert!(trunk[1].abs() > 10.0 * trunk[2].abs(), "{trunk}");
    let mut bad = DistributionSettings::default();
    bad.slack_scale[0] = 0.0;
    assert!(ForceDistribution::new(bad).is_err());
}
