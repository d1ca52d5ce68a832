//! Closed-loop checks of the balancing controller on a standing robot with
//! both soles welded (constrained forward dynamics): with ideal link torques
//! the CoM returns with the designed damping ratio; with the SEA springs,
//! motors (4) and friction in the loop it still settles and tracks tau_d.
#![allow(clippy::needless_range_loop)]
use nalgebra::{DMatrix, DVector, Vector3};
use seawalk::control::balance::{BalanceController, BalanceSettings, SensedState};
use seawalk::control::contact::violation;
use seawalk::control::intrinsic::task_jacobian;
use seawalk::model::{Foot, Model, Vec6, Vec9};

mod control_common;
use control_common::standing;

/// Constrained forward dynamics with both soles welded (Baumgarte-stabilised)
/// and ideal link torques tau = tau_d.
fn step_welded(
    model: &Model,
    y: &mut Vec9,
    yd: &mut Vec9,
    tau: &Vec6,
    s0: &[Vector3<f64>; 2],
    dt: f64,
) -> [Vector3<f64>; 2] {
    let m = model.mass_matrix(y);
    let h = model.bias(y, yd);
    let mut a = DMatrix::<f64>::zeros(15, 15);
    let mut b = DVector::<f64>::zeros(15);
    for i in 0..9 {
        for j in 0..9 {
            a[(i, j)] = m[(i, j)];
        }
        b[i] = -h[i] + if i >= 3 { tau[i - 3] } else { 0.0 };
    }
    for (k, foot) in Foot::ALL.into_iter().enumerate() {
        let j = model.sole_jacobian(foot, y);
        let jdyd = model.sole_jd_yd(foot, y, yd);
        let e = model.sole_pose(foot, y) - s0[k];
        let ev = j * *yd;
        for r in 0..3 {
            for c in 0..9 {
                a[(9 + 3 * k + r, c)] = j[(r, c)];
                a[(c, 9 + 3 * k + r)] = -j[(r, c)];
            }
            b[9 + 3 * k + r] = -jdyd[r] - 2.0 * 40.0 * ev[r] - 1600.0 * e[r];
        }
    }
    let x = a.lu().solve(&b).unwrap();
    for i in 0..9 {
        yd[i] += dt * x[i];
    }
    *y += *yd * dt;
    [
        Vector3::new(x[9], x[10], x[11]),
        Vector3::new(x[12], x[13], x[14]),
    ]
}

#[test]
fn standing_robot_returns_to_its_posture() {
    let model = Model::bundled();
    let (s0, d) = standing(&model);
    let soles = [
        model.sole_pose(Foot::Left, &s0.y),
        model.sole_pose(Foot::Right, &s0.y),
    ];
    let mut c = BalanceController::new(&model, BalanceSettings::default()).unwrap();
    // Start with the trunk velocity of a push: 0.1 m/s forward at the CoM.
    let (mut y, mut yd) = (s0.y, Vec9::zeros());
    let jx = task_jacobian(&model, &y);
    // Base velocity consistent with fixed soles: solve J_soles yd = 0 with a push.
    let mut a = DMatrix::<f64>::zeros(7, 9);
    for (k, foot) in Foot::ALL.into_iter().enumerate() {
        let j = model.sole_jacobian(foot, &y);
        for r in 0..3 {
            for cc in 0..9 {
                a[(3 * k + r, cc)] = j[(r, cc)];
            }
        }
    }
    for cc in 0..9 {
        a[(6, cc)] = jx[(0, cc)];
    }
    let mut rhs = DVector::<f64>::zeros(7);
    rhs[6] = 0.1;
    let v = a.clone().svd(true, true).solve(&rhs, 1e-12).unwrap();
    for i in 0..9 {
        yd[i] = v[i];
    }
    let x0 = seawalk::control::intrinsic::task_position(&model, &y);
    let mut peak: f64 = 0.0;
    let dt = 1e-3;
    let mut last = Vector3::zeros();
    let mut hist = Vec::new();
    let lim = BalanceSettings::default().distribution.limits;
    let fg = model.foot();
    for k in 0..4000 {
        let s = SensedState {
            y,
            yd,
            theta: y.fixed_rows::<6>(3).into_owned(),
            thetad: Vec6::zeros(),
        };
        let o = c.tick(&s, &d).unwrap();
        let lam = step_welded(&model, &mut y, &mut yd, &o.tau_d, &soles, dt);
        let e = seawalk::control::intrinsic::task_position(&model, &y) - x0;
        peak = peak.max(e[0].abs());
        last = e;
        hist.push(e[0]);
        if k > 5 {
            // The contact forces the welded feet really see stay admissible
            // (small tolerance: the weld reacts to the Baumgarte terms too).
            for w in &lam {
                assert!(
                    violation(&lim, fg.heel, fg.toe, 1.0, &[w[0], w[1], w[2]]) < 5.0,
                    "{w}"
                );
            }
        }
    }
    println!(
        "push 0.1 m/s: peak CoM excursion {:.1} mm, after 4 s {:.4} mm",
        peak * 1e3,
        last[0].abs() * 1e3
    );
    assert!(peak > 1e-3, "the push must move the CoM");
    assert!(last.amax() < 0.01 * peak, "not settled: {last}");
    // Log decrement of successive maxima of the CoM x error.
    let maxima: Vec<f64> = (1..hist.len() - 1)
        .filter(|&k| hist[k] > hist[k - 1] && hist[k] >= hist[k + 1] && hist[k] > 0.0)
        .map(|k| hist[k])
        .collect();
    let dl = (maxima[0] / maxima[1]).ln();
    let xi = dl / (4.0 * std::f64::consts::PI.powi(2) + dl * dl).sqrt();
    println!("closed-loop damping ratio from the log decrement: {xi:.3} (designed 0.3)");
    assert!((xi - 0.3).abs() < 0.02, "{xi}");
}

/// Same push as above, but the link torque comes from the springs (3),
/// driven by the motor model (4) under the cascade (30)-(31) with friction.
/// Returns (peak, final) CoM x excursion and rms |tau - tau_d| after the push.
fn sea_loop(set: BalanceSettings, ticks: usize) -> (f64, f64, f64) {
    let model = Model::bundled();
    let sp = model.sea().clone();
    let (s0, d) = standing(&model);
    let soles = [
        model.sole_pose(Foot::Left, &s0.y),
        model.sole_pose(Foot::Right, &s0.y),
    ];
    let mut c = BalanceController::new(&model, set).unwrap();
    let (mut y, mut yd) = (s0.y, Vec9::zeros());
    let first = c.clone().tick(&s0, &d).unwrap();
    // Springs preloaded with the static torques.
    let mut theta = y.fixed_rows::<6>(3).into_owned() + model.k_inv() * first.tau_d;
    let mut thetad = Vec6::zeros();
    let x0 = seawalk::control::intrinsic::task_position(&model, &y);
    let (mut peak, mut last): (f64, f64) = (0.0, 0.0);
    let (mut e2, mut n) = (0.0, 0.0);
    let (sub, dt) = (4, 1e-3);
    for k in 0..ticks {
        if k == 200 {
            // Push: 0.1 m/s of forward CoM velocity along the welded chain.
            let jx = task_jacobian(&model, &y);
            let mut a = DMatrix::<f64>::zeros(7, 9);
            for (kk, foot) in Foot::ALL.into_iter().enumerate() {
                let j = model.sole_jacobian(foot, &y);
                for r in 0..3 {
                    for cc in 0..9 {
                        a[(3 * kk + r, cc)] = j[(r, cc)];
                    }
                }
            }
            for cc in 0..9 {
                a[(6, cc)] = jx[(0, cc)];
            }
            let mut rhs = DVector::<f64>::zeros(7);
            rhs[6] = 0.1;
            let v = a.svd(true, true).solve(&rhs, 1e-12).unwrap();
            for i in 0..9 {
                yd[i] += v[i];
            }
        }
        let s = SensedState {
            y,
            yd,
            theta,
            thetad,
        };
        let o = c.tick(&s, &d).unwrap();
        for _ in 0..sub {
            let q = y.fixed_rows::<6>(3).into_owned();
            let tau = sp.K * (theta - q);
            let h = dt / sub as f64;
            for i in 0..6 {
                let fr =
                    sp.motor_viscous * thetad[i] + sp.motor_coulomb * (thetad[i] / 0.01).tanh();
                thetad[i] += h * (o.tau_m[i] - tau[i] - fr) / sp.B[(i, i)];
                theta[i] += h * thetad[i];
            }
            step_welded(&model, &mut y, &mut yd, &tau, &soles, h);
        }
        let tau = sp.K * (theta - y.fixed_rows::<6>(3));
        if k > 200 {
            e2 += (tau - o.tau_d).norm_squared();
            n += 1.0;
        }
        let e = seawalk::control::intrinsic::task_position(&model, &y) - x0;
        peak = peak.max(e[0].abs());
        last = e[0].abs();
        assert!(o.tau_m.amax() <= sp.tau_m_max + 1e-9);
    }
    (peak, last, (e2 / n).sqrt())
}

#[test]
fn standing_with_sea_motors_in_the_loop() {
    let (peak, last, rms) = sea_loop(BalanceSettings::default(), 3000);
    let no_ff = BalanceSettings {
        torque_derivative_cutoff_hz: 0.0,
        ..Default::default()
    };
    let (_, _, rms0) = sea_loop(no_ff, 3000);
    println!(
        "SEA in the loop: peak CoM excursion {:.1} mm, after 2.8 s {:.3} mm, rms |tau - tau_d| {rms:.2} Nm (without derivative feedforward {rms0:.2} Nm)",
        peak * 1e3,
        last * 1e3
    );
    assert!(
        peak > 1e-3 && last < 0.05 * peak,
        "peak {peak}, last {last}"
    );
    assert!(rms < 5.0 && rms < rms0, "{rms} vs {rms0}");
}
