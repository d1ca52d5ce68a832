//! K_CoM (25) against a static finite-difference measurement: displace the
//! CoM/trunk task under the SEA springs (motors locked) with the stance sole
//! fixed, solve the nonlinear equilibrium, and read the restoring wrench.
//! Jacobians in the equilibrium come from central differences of the model's
//! positions, not from its Jacobian kernels nor from (24).
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use seawalk::control::intrinsic::{
    double_support_stiffness, stance_stiffness, task_jacobian, task_position,
};
use seawalk::model::{Foot, Mat6, Model, Vec9};
use seawalk::util::Rng;

fn fd_jac(f: &dyn Fn(&Vec9) -> Vector3<f64>, y: &Vec9) -> DMatrix<f64> {
    let h = 1e-6;
    let mut j = DMatrix::zeros(3, 9);
    for c in 0..9 {
        let (mut a, mut b) = (*y, *y);
        a[c] += h;
        b[c] -= h;
        let d = (f(&a) - f(&b)) / (2.0 * h);
        for r in 0..3 {
            j[(r, c)] = d[r];
        }
    }
    j
}

/// Restoring wrench holding the CoM task at `x0 + dx` with the given soles
/// fixed, springs relaxed at `y0`.
fn restoring_wrench(model: &Model, y0: &Vec9, soles: &[Foot], dx: &Vector3<f64>) -> Vector3<f64> {
    restoring_wrench_of(model, &|y: &Vec9| task_position(model, y), y0, soles, dx)
}

/// The same for any task position function.
fn restoring_wrench_of(
    model: &Model,
    task: &dyn Fn(&Vec9) -> Vector3<f64>,
    y0: &Vec9,
    soles: &[Foot],
    dx: &Vector3<f64>,
) -> Vector3<f64> {
    let k = model.sea().K;
    let x0 = task(y0);
    let s0: Vec<Vector3<f64>> = soles.iter().map(|&f| model.sole_pose(f, y0)).collect();
    let nc = 3 * soles.len();
    let nu = 9 + nc + 3;
    let mut y = *y0;
    let mut lam = DVector::<f64>::zeros(nc);
    let mut w = Vector3::zeros();
    for _ in 0..60 {
        let jx = fd_jac(task, &y);
        let js: Vec<DMatrix<f64>> = soles
            .iter()
            .map(|&f| fd_jac(&|v: &Vec9| model.sole_pose(f, v), &y))
            .collect();
        let mut res = DVector::<f64>::zeros(nu);
        let dq = y.fixed_rows::<6>(3) - y0.fixed_rows::<6>(3);
        let kdq = k * dq;
        for i in 0..6 {
            res[3 + i] = kdq[i];
        }
        for c in 0..9 {
            for r in 0..3 {
                res[c] -= jx[(r, c)] * w[r];
                for (s, j) in js.iter().enumerate() {
                    res[c] -= j[(r, c)] * lam[3 * s + r];
                }
            }
        }
        for (s, &f) in soles.iter().enumerate() {
            let e = model.sole_pose(f, &y) - s0[s];
            for r in 0..3 {
                res[9 + 3 * s + r] = e[r];
            }
        }
        let e = task(&y) - x0 - dx;
        for r in 0..3 {
            res[9 + nc + r] = e[r];
        }
        if res.amax() < 1e-13 {
            break;
        }
        let mut a = DMatrix::<f64>::zeros(nu, nu);
        for i in 0..6 {
            for j in 0..6 {
                a[(3 + i, 3 + j)] = k[(i, j)];
            }
        }
        for c in 0..9 {
            for r in 0..3 {
                a[(c, 9 + nc + r)] = -jx[(r, c)];
                a[(9 + nc + r, c)] = jx[(r, c)];
                for (s, j) in js.iter().enumerate() {
                    a[(c, 9 + 3 * s + r)] = -j[(r, c)];
                    a[(9 + 3 * s + r, c)] = j[(r, c)];
                }
            }
        }
        let step = a.lu().solve(&(-res)).expect("equilibrium system singular");
        for i in 0..9 {
            y[i] += step[i];
        }
        for i in 0..nc {
            lam[i] += step[9 + i];
        }
        for r in 0..3 {
            w[r] += step[9 + nc + r];
        }
    }
    w
}

/// Central-difference stiffness: column i = dW / dx_i.
fn measured_stiffness(model: &Model, y0: &Vec9, soles: &[Foot]) -> Matrix3<f64> {
    let h = 2e-5;
    let mut kfd = Matrix3::zeros();
    for i in 0..3 {
        let mut e = Vector3::zeros();
        e[i] = h;
        let d = (restoring_wrench(model, y0, soles, &e) - restoring_wrench(model, y0, soles, &-e))
            / (2.0 * h);
        kfd.set_column(i, &d);
    }
    kfd
}

fn rel(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// Nominal posture and random joint perturbations with the left sole kept
/// flat at the origin.
fn postures(model: &Model, n: usize) -> Vec<Vec9> {
    let mut rng = Rng::new(5);
    let mut out = vec![model.nominal_posture()];
    for _ in 1..n {
        let mut y = model.nominal_posture();
        for i in 3..9 {
            y[i] += rng.range(-0.15, 0.15);
        }
        // Re-seat the left sole: base from the sole pose error (Newton).
        for _ in 0..20 {
            let s = model.sole_pose(Foot::Left, &y);
            let j = model
                .sole_jacobian(Foot::Left, &y)
                .fixed_view::<3, 3>(0, 0)
                .into_owned();
            let d = j.try_inverse().unwrap() * s;
            for r in 0..3 {
                y[r] -= d[r];
            }
        }
        out.push(y);
    }
    out
}

#[test]
fn k_com_matches_static_finite_differences_in_single_support() {
    let model = Model::bundled();
    let k_inv: Mat6 = *model.k_inv();
    for (i, y) in postures(&model, 3).iter().enumerate() {
        for stance in Foot::ALL {
            let s = stance_stiffness(&model, y, stance, &k_inv).unwrap();
            let kfd = measured_stiffness(&model, y, &[stance]);
            let e = rel(&kfd, &s.k_com);
            if i == 0 && stance == Foot::Left {
                println!(
                    "K_CoM (25) nominal, left stance:{}measured:{}rel err {e:.2e}",
                    s.k_com, kfd
                );
            }
            assert!(
                e < 1e-3,
                "posture {i} {stance:?}: rel err {e}\n{}\n{}",
                s.k_com,
                kfd
            );
        }
    }
}

#[test]
fn swing_sole_stiffness_matches_static_finite_differences() {
    // (28): the swing sole displaced with the stance sole fixed.
    let model = Model::bundled();
    for (i, y) in postures(&model, 2).iter().enumerate() {
        let s = stance_stiffness(&model, y, Foot::Left, model.k_inv()).unwrap();
        let task = |v: &Vec9| model.sole_pose(Foot::Right, v);
        let h = 2e-5;
        let mut kfd = Matrix3::zeros();
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = h;
            let d = (restoring_wrench_of(&model, &task, y, &[Foot::Left], &e)
                - restoring_wrench_of(&model, &task, y, &[Foot::Left], &-e))
                / (2.0 * h);
            kfd.set_column(c, &d);
        }
        let e = rel(&kfd, &s.k_swing);
        assert!(e < 1e-3, "posture {i}: {e}\n{}\n{kfd}", s.k_swing);
    }
}

#[test]
fn double_support_closed_chain_matches_and_26_is_its_parallel_approximation() {
    let model = Model::bundled();
    let y = model.nominal_posture();
    let d = double_support_stiffness(&model, &y, &model.sea().K, model.k_inv()).unwrap();
    let kfd = measured_stiffness(&model, &y, &[Foot::Left, Foot::Right]);
    let e = rel(&kfd, &d.k_closed_chain);
    let e26 = rel(&d.k_sum, &d.k_closed_chain);
    println!(
        "DSP closed chain:{}(26) sum:{}FD rel err {e:.2e}; (26) vs exact {e26:.3}",
        d.k_closed_chain, d.k_sum
    );
    assert!(e < 1e-3, "{e}");
    // (26) is the parallel connection of the two single-support legs: the
    // sum of their stiffnesses, each measured on its own by differences.
    let parallel = measured_stiffness(&model, &y, &[Foot::Left])
        + measured_stiffness(&model, &y, &[Foot::Right]);
    let ep = rel(&parallel, &d.k_sum);
    assert!(ep < 1e-3, "(26) vs measured parallel legs: {ep}");
    // ... and only an approximation of the closed chain (about 20 % here).
    assert!(e26 > 0.05 && e26 < 0.5, "(26) vs exact: {e26}");
}

#[test]
fn cartesian_mass_is_the_minimal_kinetic_energy_metric() {
    // For any task velocity v, min 1/2 yd^T M yd over yd = T qd with
    // J_c qd = v equals 1/2 v^T M_cart v; checked by a dense KKT solve.
    let model = Model::bundled();
    let y = model.nominal_posture();
    let s = stance_stiffness(&model, &y, Foot::Right, model.k_inv()).unwrap();
    let m = model.mass_matrix(&y);
    let m_red = s.t.transpose() * m * s.t;
    let mut rng = Rng::new(9);
    for _ in 0..20 {
        let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        let mut a = DMatrix::zeros(9, 9);
        let mut b = DVector::zeros(9);
        for i in 0..6 {
            for j in 0..6 {
                a[(i, j)] = m_red[(i, j)];
            }
        }
        for r in 0..3 {
            for c in 0..6 {
                a[(6 + r, c)] = s.j_com[(r, c)];
                a[(c, 6 + r)] = s.j_com[(r, c)];
            }
            b[6 + r] = v[r];
        }
        let x = a.lu().solve(&b).unwrap();
        let qd = x.rows(0, 6).into_owned();
        let e_min =
            0.5 * (qd.transpose() * DMatrix::from_iterator(6, 6, m_red.iter().copied()) * &qd)[0];
        let e_cart = 0.5 * (v.transpose() * s.m_com * v)[0];
        assert!((e_min / e_cart - 1.0).abs() < 1e-9, "{e_min} vs {e_cart}");
    }
    // The task Jacobian's base block is [[1,0,a],[0,1,b],[0,0,1]].
    let j = task_jacobian(&model, &y);
    assert!((j[(0, 0)] - 1.0).abs() < 1e-12 && j[(0, 1)].abs() < 1e-12 && j[(2, 2)] == 1.0);
}

#[test]
fn singular_stiffness_and_bad_state_are_typed() {
    let model = Model::bundled();
    let y = model.nominal_posture();
    let mut k_inv = *model.k_inv();
    k_inv.fixed_view_mut::<3, 3>(0, 0).fill(0.0);
    assert!(stance_stiffness(&model, &y, Foot::Left, &k_inv).is_err());
    let mut bad = y;
    bad[4] = f64::NAN;
    assert!(matches!(
        stance_stiffness(&model, &bad, Foot::Left, model.k_inv()),
        Err(seawalk::control::ControlError::NonFinite {
            field: "y",
            index: 4
        })
    ));
}
