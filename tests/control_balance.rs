//! Balancing controller (18)-(22): the torque mapping reproduces the
//! requested generalized force in all 9 rows, contact constraints hold,
//! single support is unique, double support is the dense-KKT minimiser,
//! ramps are smooth, no input gives NaN, bad input gives typed errors.
//! Closed-loop runs are in `control_closed_loop.rs`.
#![allow(clippy::needless_range_loop)]
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use seawalk::control::balance::{
    BalanceController, BalanceSettings, ControlOutput, DesiredSample, SensedState, TaskStiffness,
};
use seawalk::control::contact::violation;
use seawalk::control::distribution::DistributionStatus;
use seawalk::control::intrinsic::{stance_stiffness, task_jacobian};
use seawalk::control::ControlError;
use seawalk::model::{Foot, Model, Vec9};
use seawalk::util::Rng;

mod control_common;
use control_common::standing;

/// The generalized force the controller should realise, recomputed here.
fn requested_force(model: &Model, s: &SensedState, d: &DesiredSample, o: &ControlOutput) -> Vec9 {
    let m = model.mass_matrix(&s.y);
    let h = model.bias(&s.y, &s.yd);
    let jc = model.com_jacobian(&s.y);
    let mut jx = DMatrix::<f64>::zeros(3, 9);
    for c in 0..9 {
        jx[(0, c)] = jc[(0, c)];
        jx[(1, c)] = jc[(1, c)];
    }
    jx[(2, 2)] = 1.0;
    // PD+ feedforward: M ydd_d + C(y, yd) yd_d + g = M ydd_d + h + C (yd_d - yd).
    let c = model.coriolis_matrix(&s.y, &s.yd);
    let mut f = m * d.ydd + h + c * (d.yd - s.yd);
    for c in 0..9 {
        for r in 0..3 {
            f[c] += jx[(r, c)] * o.w_x[r];
        }
    }
    for (i, foot) in Foot::ALL.into_iter().enumerate() {
        f += model.sole_jacobian(foot, &s.y).transpose() * o.w_int[i];
    }
    f
}

/// `[0; tau] + sum J_i^T W_bal,i` from the outputs.
fn realised_force(model: &Model, s: &SensedState, o: &ControlOutput) -> Vec9 {
    let mut f = Vec9::zeros();
    for i in 0..6 {
        f[3 + i] = o.tau_d[i];
    }
    for (i, foot) in Foot::ALL.into_iter().enumerate() {
        f += model.sole_jacobian(foot, &s.y).transpose() * o.w_bal[i];
    }
    f
}

fn perturbed(model: &Model, rng: &mut Rng, amp: f64) -> (SensedState, DesiredSample) {
    let (mut s, mut d) = standing(model);
    for i in 0..9 {
        s.y[i] += amp * rng.normal() * if i < 3 { 0.2 } else { 1.0 };
        s.yd[i] = amp * 5.0 * rng.normal();
        d.yd[i] = amp * 5.0 * rng.normal();
        d.ydd[i] = amp * 20.0 * rng.normal();
    }
    s.theta = s.y.fixed_rows::<6>(3).into_owned();
    (s, d)
}

#[test]
fn torque_mapping_realises_the_requested_force_and_contacts_hold() {
    let model = Model::bundled();
    let lim = BalanceSettings::default().distribution.limits;
    let fg = model.foot();
    let mut rng = Rng::new(1);
    let mut optimal = 0;
    for case in 0..400 {
        let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
        let (s, mut d) = perturbed(&model, &mut rng, 0.02);
        d.contact = [[true, true], [true, false], [false, true]][case % 3];
        let o = c.tick(&s, &d).unwrap();
        let f_req = requested_force(&model, &s, &d, &o);
        let f_real = realised_force(&model, &s, &o);
        for i in 0..2 {
            let v = violation(
                &lim,
                fg.heel,
                fg.toe,
                o.contact_weight[i],
                &o.w_bal[i].into(),
            );
            assert!(v < 1e-9, "case {case}: contact violation {v}");
        }
        if o.distribution == DistributionStatus::Optimal && !o.flags.torque_clamped {
            let scale = 1.0 + f_req.amax();
            assert!(
                (f_req - f_real).amax() < 1e-9 * scale,
                "case {case}: {}",
                f_req - f_real
            );
            assert!(o.residual_21.amax() < 1e-9 * scale);
            optimal += 1;
        }
    }
    assert!(optimal > 300, "only {optimal} optimal");
}

#[test]
fn single_support_solution_is_unique() {
    let model = Model::bundled();
    let mut rng = Rng::new(2);
    for _ in 0..50 {
        let (s, mut d) = perturbed(&model, &mut rng, 0.01);
        d.contact = [true, false];
        let mut a = BalanceController::new(&model, BalanceSettings::default()).unwrap();
        let mut b = a.clone();
        let oa = a.tick(&s, &d).unwrap();
        d.wrench = [Vector3::new(30.0, 100.0, -5.0), Vector3::new(1.0, 2.0, 3.0)];
        let ob = b.tick(&s, &d).unwrap();
        assert_eq!(oa.distribution, DistributionStatus::Optimal);
        assert!((oa.w_bal[0] - ob.w_bal[0]).amax() < 1e-9 * oa.w_bal[0].amax());
        assert_eq!(oa.w_bal[1], Vector3::zeros());
        assert!((oa.tau_d - ob.tau_d).amax() < 1e-8);
    }
}

#[test]
fn double_support_wrenches_minimise_20_like_a_dense_kkt_solve() {
    // Same constraint written in the model's base rows instead of the
    // controller's CoM coordinates: sum J_i,b^T W_i = F_b.
    let model = Model::bundled();
    let q = BalanceSettings::default().distribution.q_diag;
    let mut rng = Rng::new(3);
    for _ in 0..50 {
        let (s, mut d) = perturbed(&model, &mut rng, 0.005);
        let mg = model.total_mass() * model.gravity_accel();
        d.wrench = [
            Vector3::new(
                rng.range(-20.0, 20.0),
                0.5 * mg + rng.range(-50.0, 50.0),
                0.0,
            ),
            Vector3::new(
                rng.range(-20.0, 20.0),
                0.5 * mg + rng.range(-50.0, 50.0),
                0.0,
            ),
        ];
        let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
        let o = c.tick(&s, &d).unwrap();
        let f = requested_force(&model, &s, &d, &o);
        let mut kkt = DMatrix::<f64>::zeros(9, 9);
        let mut rhs = DVector::<f64>::zeros(9);
        for i in 0..6 {
            kkt[(i, i)] = 2.0 * q[i % 3];
            rhs[i] = 2.0 * q[i % 3] * d.wrench[i / 3][i % 3];
        }
        for (k, foot) in Foot::ALL.into_iter().enumerate() {
            let j = model.sole_jacobian(foot, &s.y);
            for r in 0..3 {
                for cc in 0..3 {
                    // row r of sum J_b^T W: J[(cc, r)] * W_cc
                    kkt[(6 + r, 3 * k + cc)] = j[(cc, r)];
                    kkt[(3 * k + cc, 6 + r)] = j[(cc, r)];
                }
            }
        }
        for r in 0..3 {
            rhs[6 + r] = f[r];
        }
        let x = kkt.lu().solve(&rhs).unwrap();
        let lim = BalanceSettings::default().distribution.limits;
        let fg = model.foot();
        let inside = (0..2).all(|k| {
            let w = [x[3 * k], x[3 * k + 1], x[3 * k + 2]];
            let (pmin, pmax) = lim.cop_bounds(fg.heel, fg.toe);
            let p = -w[2] / w[1];
            w[0].abs() < lim.mu * w[1] - 1.0 && p > pmin + 1e-3 && p < pmax - 1e-3 && w[1] > 10.0
        });
        assert!(inside, "test case should leave all inequalities inactive");
        for k in 0..2 {
            for r in 0..3 {
                assert!(
                    (o.w_bal[k][r] - x[3 * k + r]).abs() < 1e-8 * mg,
                    "{} vs {}",
                    o.w_bal[k],
                    x
                );
            }
        }
    }
}

#[test]
fn uses_intrinsic_stiffness_with_requested_damping_ratio() {
    let model = Model::bundled();
    let (s, mut d) = standing(&model);
    d.contact = [true, false];
    let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
    let o = c.tick(&s, &d).unwrap();
    let st = stance_stiffness(&model, &s.y, Foot::Left, model.k_inv()).unwrap();
    assert!((o.k_com - st.k_com).norm() < 1e-9 * st.k_com.norm());
    // Each mode of (M_cart, D, K) has ratio 0.3: Phi^T D Phi = 2 xi Omega.
    let md = seawalk::control::damping::modes(&o.k_com, &st.m_com).unwrap();
    let pd = md.phi.transpose() * o.d_com * md.phi;
    for i in 0..3 {
        assert!((pd[(i, i)] / (2.0 * md.omega[i]) - 0.3).abs() < 1e-9);
    }
    // Equilibrium: sensed = desired gives W_x = 0.
    assert!(o.w_x.amax() < 1e-9);
    // DSP: weighted sum (26).
    d.contact = [true, true];
    let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
    let o = c.tick(&s, &d).unwrap();
    let sr = stance_stiffness(&model, &s.y, Foot::Right, model.k_inv()).unwrap();
    assert!((o.k_com - st.k_com - sr.k_com).norm() < 1e-9 * o.k_com.norm());
    let _ = task_jacobian(&model, &s.y);
}

#[test]
fn contact_mode_ramps_smoothly_over_the_configured_time() {
    let model = Model::bundled();
    let max_jump = |ramp_time: f64| -> (f64, usize) {
        let set = BalanceSettings {
            ramp_time,
            ..Default::default()
        };
        let mut c = BalanceController::new(&model, set).unwrap();
        let (s, mut d) = standing(&model);
        let mut prev = c.tick(&s, &d).unwrap();
        let mut jump: f64 = 0.0;
        let mut ticks_to_zero = 0;
        // Lift-off flag for the right foot; the plan keeps its wrenches (worst
        // case: the ramp alone must unload the foot).
        d.contact = [true, false];
        for k in 1..200 {
            let o = c.tick(&s, &d).unwrap();
            assert!(o.tau_d.iter().all(|v| v.is_finite()));
            jump = jump.max((o.tau_d - prev.tau_d).amax());
            if o.contact_weight[1] == 0.0 && ticks_to_zero == 0 {
                ticks_to_zero = k;
            }
            prev = o;
        }
        (jump, ticks_to_zero)
    };
    let (smooth, n) = max_jump(0.08);
    let (instant, n0) = max_jump(0.0);
    println!("max |d tau_d| per tick: ramp 80 ms {smooth:.3} Nm, instant {instant:.3} Nm");
    assert_eq!(n, 80);
    assert_eq!(n0, 1);
    assert!(smooth < 0.2 * instant, "{smooth} vs {instant}");
}

#[test]
fn never_nan_on_wild_states() {
    let model = Model::bundled();
    let mut rng = Rng::new(4);
    let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
    let mut soft = 0;
    for case in 0..500 {
        let (mut s, mut d) = perturbed(&model, &mut rng, 0.3);
        if case % 7 == 0 {
            // Straight knees: singular leg Jacobians.
            s.y[4] = 0.0;
            s.y[7] = 0.0;
        }
        if case % 11 == 0 {
            s.yd *= 100.0;
        }
        d.contact = [rng.uniform() < 0.6, rng.uniform() < 0.6];
        d.wrench[0] = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 500.0;
        let o = c.tick(&s, &d).unwrap();
        let all = o.tau_d.iter().chain(o.tau_m.iter()).chain(o.theta_d.iter());
        let all = all
            .chain(o.w_bal.iter().flat_map(|w| w.iter()))
            .chain(o.w_x.iter());
        assert!(all.copied().all(f64::is_finite), "case {case}: {o:?}");
        assert!(o.tau_d.amax() <= model.sea().tau_max + 1e-9);
        assert!(o.tau_m.amax() <= model.sea().tau_m_max + 1e-9);
        soft += usize::from(matches!(o.distribution, DistributionStatus::Soft { .. }));
    }
    assert!(
        soft > 10,
        "the soft fallback should be exercised ({soft} times)"
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let model = Model::bundled();
    let (mut s, d) = standing(&model);
    let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
    s.yd[2] = f64::NAN;
    assert_eq!(
        c.tick(&s, &d),
        Err(ControlError::NonFinite {
            field: "sensed yd",
            index: 2
        })
    );
    assert!(matches!(
        SensedState::from_slices(&[0.0; 8], &[0.0; 9], &[0.0; 6], &[0.0; 6]),
        Err(ControlError::WrongSize {
            field: "y",
            expected: 9,
            got: 8
        })
    ));
    let mut k = Matrix3::identity();
    k[(1, 1)] = 0.0;
    let set = BalanceSettings {
        com_stiffness: TaskStiffness::Fixed(k),
        ..Default::default()
    };
    assert!(matches!(
        BalanceController::new(&model, set),
        Err(ControlError::Singular { .. })
    ));
    let mut sea = model.sea().clone();
    sea.K[(0, 0)] = -451.0;
    let bad = Model::with_sea(sea).unwrap();
    assert!(matches!(
        BalanceController::new(&bad, BalanceSettings::default()),
        Err(ControlError::NotPositiveDefinite { .. })
    ));
}

#[test]
fn torque_rate_stays_within_what_the_motor_speed_allows() {
    let model = Model::bundled();
    let (s, d0) = standing(&model);
    let mut d1 = d0;
    d1.y[0] += 0.03; // the desired CoM jumps 3 cm forward
    let k = model.sea().K;
    let vmax = model.sea().thetad_max;
    let jump = |fraction: f64| {
        let settings = BalanceSettings {
            torque_rate_speed_fraction: fraction,
            ..BalanceSettings::default()
        };
        let mut c = BalanceController::new(&model, settings).unwrap();
        let o0 = c.tick(&s, &d0).unwrap();
        let o1 = c.tick(&s, &d1).unwrap();
        let worst = (0..6)
            .map(|j| {
                (o1.tau_d[j] - o0.tau_d[j]).abs() / (settings.dt * k[(j, j)] * fraction * vmax)
            })
            .fold(0.0, f64::max);
        (worst, o1.flags.torque_limited)
    };
    // At rest the commanded motor speed K^-1 taud stays within 80 % of the limit.
    let (ratio, limited) = jump(0.8);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    assert!(limited);
    // Without the rate rows the same jump asks for more: the check can fail.
    let (ratio_free, _) = jump(0.0);
    assert!(ratio_free > 1.5, "{ratio_free}");
}
