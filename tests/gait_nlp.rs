//! The assembled gait NLP: constraint Jacobian and gradient against central
//! differences, every nonzero, and the pattern holds every nonzero.
use seawalk::gait::{Actuation, GaitOcp, GaitSettings};
use seawalk::model::Model;
use seawalk::sqp::Problem;

mod gait_common;

fn check(actuation: Actuation) {
    let model = Model::bundled();
    let s = GaitSettings {
        actuation,
        ..GaitSettings::default()
    };
    let mut ocp = GaitOcp::new(&model, s, None).unwrap();
    let (n, m) = (ocp.n(), ocp.m());
    let z = gait_common::perturbed_guess(&ocp);
    // Expand the CSC Jacobian to dense, remembering the pattern.
    let pat = ocp.jacobian_pattern();
    let mut vals = vec![0.0; pat.nnz()];
    ocp.jacobian(&z, &mut vals);
    let (mut jac, mut pattern) = (vec![0.0; m * n], vec![false; m * n]);
    for j in 0..n {
        let (a, b) = (pat.colptr()[j], pat.colptr()[j + 1]);
        for (&i, &v) in pat.rowval()[a..b].iter().zip(&vals[a..b]) {
            jac[i + j * m] = v;
            pattern[i + j * m] = true;
        }
    }
    let mut grad = vec![0.0; n];
    ocp.gradient(&z, &mut grad);
    // Errors are measured against each row's (and the gradient's) largest entry:
    // FD round-off scales with the function, not with the entry.
    let mut row_max = vec![1.0f64; m];
    for j in 0..n {
        for i in 0..m {
            row_max[i] = row_max[i].max(jac[i + j * m].abs());
        }
    }
    let grad_max = grad.iter().fold(1.0f64, |a, g| a.max(g.abs()));
    let mut g = [vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]];
    let mut f = [0.0; 4];
    let mut worst = (0.0f64, 0, 0);
    let mut checked = 0;
    // Fourth-order central differences: (-g(2h) + 8 g(h) - 8 g(-h) + g(-2h)) / 12h.
    let (h, steps) = (1e-6, [2.0, 1.0, -1.0, -2.0]);
    for j in 0..n {
        for (k, s) in steps.iter().enumerate() {
            let mut zs = z.clone();
            zs[j] += s * h;
            ocp.constraints(&zs, &mut g[k]);
            f[k] = ocp.objective(&zs);
        }
        let d = |a: [f64; 4]| (-a[0] + 8.0 * a[1] - 8.0 * a[2] + a[3]) / (12.0 * h);
        for i in 0..m {
            let fd = d([g[0][i], g[1][i], g[2][i], g[3][i]]);
            let ex = jac[i + j * m];
            let scale = row_max[i];
            if !pattern[i + j * m] {
                assert_eq!(ex, 0.0);
                assert!(
                    fd.abs() < 1e-7 * row_max[i],
                    "row {i} col {j}: fd {fd} outside the pattern"
                );
            } else {
                let e = (fd - ex).abs() / scale;
                if e > worst.0 {
                    worst = (e, i, j);
                }
                checked += 1;
            }
        }
        let fd = d(f);
        assert!(
            (fd - grad[j]).abs() < 1e-7 * grad_max,
            "gradient {j}: fd {fd} exact {}",
            grad[j]
        );
    }
    assert_eq!(checked, ocp.jacobian_nnz());
    assert_eq!(pat.nnz(), ocp.jacobian_nnz());
    assert!(
        worst.0 < 1e-7,
        "worst relative Jacobian error {worst:?} (value, row, column)"
    );
}

#[test]
fn sea_jacobian_and_gradient_match_central_differences() {
    check(Actuation::Sea);
}

#[test]
fn rigid_jacobian_and_gradient_match_central_differences() {
    check(Actuation::Rigid);
}
