//! The sparse path: a problem given by sparse patterns (Jacobian, lower
//! Hessian, residual Jacobian) takes the same steps as the same problem
//! given densely, and malformed patterns are typed errors.
use seawalk::sqp::{CscPattern, FnProblem, HessianMode, Solver, SqpError, SqpSettings, SqpStatus};

/// How the matrices are given.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    Sparse,
    Dense,
    /// Dense closures with the Jacobian's structural nonzeros declared.
    DensePattern,
}

/// Chained Rosenbrock (n = 2k) with coupling equalities
/// `x_{2i} + x_{2i+1}^2 = 2`; `x = 1` is feasible with f = 0, the global
/// minimum (the chained Rosenbrock also has other local minima).
fn chained(n: usize, form: Form) -> FnProblem {
    let m = n / 2;
    let p = FnProblem::new(n, m)
        .objective(move |x| {
            (0..n - 1)
                .map(|i| 100.0 * (x[i + 1] - x[i] * x[i]).powi(2) + (1.0 - x[i]).powi(2))
                .sum()
        })
        .gradient(move |x, g| {
            g.fill(0.0);
            for i in 0..n - 1 {
                let t = x[i + 1] - x[i] * x[i];
                g[i] += -400.0 * x[i] * t - 2.0 * (1.0 - x[i]);
                g[i + 1] += 200.0 * t;
            }
        })
        .constraints(move |x, g| {
            for k in 0..m {
                g[k] = x[2 * k] + x[2 * k + 1] * x[2 * k + 1];
            }
        })
        .constraint_bounds(vec![2.0; m], vec![2.0; m])
        .variable_bounds(vec![-5.0; n], vec![5.0; n])
        .start(vec![0.5; n]);
    let hdiag = move |x: &[f64], s: f64, l: &[f64], i: usize| {
        let mut v = 0.0;
        if i < n - 1 {
            v += s * (-400.0 * (x[i + 1] - x[i] * x[i]) + 800.0 * x[i] * x[i] + 2.0);
        }
        if i > 0 {
            v += s * 200.0;
        }
        if i % 2 == 1 {
            v += 2.0 * l[i / 2];
        }
        v
    };
    if form == Form::Sparse {
        // Jacobian column 2k -> row k (1), column 2k+1 -> row k (2 x).
        let jp = CscPattern::from_entries(m, n, &(0..n).map(|j| (j / 2, j)).collect::<Vec<_>>())
            .unwrap();
        // Lower Hessian: diagonal and the first subdiagonal.
        let mut e: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        e.extend((0..n - 1).map(|i| (i + 1, i)));
        let hp = CscPattern::from_entries(n, n, &e).unwrap();
        p.sparse_jacobian(jp, move |x, v| {
            for j in 0..n {
                v[j] = if j % 2 == 0 { 1.0 } else { 2.0 * x[j] };
            }
        })
        .sparse_hessian(hp, move |x, s, l, v| {
            // Column i holds (i, i) then (i + 1, i).
            let mut k = 0;
            for i in 0..n {
                v[k] = hdiag(x, s, l, i);
                k += 1;
                if i + 1 < n {
                    v[k] = s * -400.0 * x[i];
                    k += 1;
                }
            }
        })
    } else {
        let p = if form == Form::DensePattern {
            p.jacobian_pattern((0..n).map(|j| (j / 2, j)).collect())
        } else {
            p
        };
        p.jacobian(move |x, j| {
            j.fill(0.0);
            for k in 0..m {
                j[k + 2 * k * m] = 1.0;
                j[k + (2 * k + 1) * m] = 2.0 * x[2 * k + 1];
            }
        })
        .hessian(move |x, s, l, h| {
            h.fill(0.0);
            for i in 0..n {
                h[i + i * n] = hdiag(x, s, l, i);
                if i + 1 < n {
                    h[i + (i + 1) * n] = s * -400.0 * x[i];
                    h[(i + 1) + i * n] = s * -400.0 * x[i];
                }
            }
        })
    }
}

#[test]
fn sparse_and_dense_problems_take_the_same_steps() {
    for n in [10, 120] {
        let set = SqpSettings::default().hessian(HessianMode::Exact);
        let rs = Solver::new(chained(n, Form::Sparse), set.clone())
            .unwrap()
            .solve()
            .clone();
        assert_eq!(rs.status, SqpStatus::Solved, "n = {n}");
        for form in [Form::Dense, Form::DensePattern] {
            let rd = Solver::new(chained(n, form), set.clone())
                .unwrap()
                .solve()
                .clone();
            assert_eq!(rs.iterations, rd.iterations, "n = {n}");
            assert!((rs.f - rd.f).abs() <= 1e-12 * (1.0 + rd.f.abs()), "n = {n}");
            for (a, b) in rs.x.iter().zip(&rd.x) {
                assert!((a - b).abs() <= 1e-9, "n = {n}: {a} vs {b}");
            }
        }
        if n == 120 {
            let ok = rs.f.abs() < 1e-10 && rs.x.iter().all(|v| (v - 1.0).abs() < 1e-5);
            assert!(ok, "n = {n}: f = {}", rs.f);
        }
    }
    // Damped BFGS (dense) only has to end at a KKT point.
    let set = SqpSettings::default()
        .hessian(HessianMode::Bfgs)
        .max_iter(2000);
    let rb = Solver::new(chained(120, Form::Sparse), set)
        .unwrap()
        .solve()
        .clone();
    assert!(rb.status.is_solved(), "bfgs: {:?}", rb.status);
    assert!(rb.f >= -1e-12 && rb.kkt.primal <= 1e-8);
}

#[test]
fn malformed_patterns_are_typed_errors() {
    let upper = CscPattern::from_entries(2, 2, &[(0, 1), (0, 0), (1, 1)]).unwrap();
    let p = FnProblem::new(2, 0)
        .objective(|x| x[0] * x[0] + x[1] * x[1])
        .sparse_hessian(upper, |_, _, _, _| {});
    let e = Solver::new(p, SqpSettings::default());
    assert!(
        matches!(
            e,
            Err(SqpError::Pattern {
                matrix: "hessian",
                row: 0,
                col: 1,
                ..
            })
        ),
        "{e:?}"
    );
    let wrong = CscPattern::dense(2, 3);
    let p = FnProblem::new(2, 1).sparse_jacobian(wrong, |_, _| {});
    let e = Solver::new(p, SqpSettings::default().hessian(HessianMode::Bfgs));
    assert!(
        matches!(
            e,
            Err(SqpError::Pattern {
                matrix: "jacobian",
                ..
            })
        ),
        "{e:?}"
    );
}

/// The example of docs/sqp.md: `min |x|^2  s.t.  x0 x1 = 1, x1 + x2 = 2`.
#[test]
fn the_documented_sparse_example_solves() {
    let jp = CscPattern::from_entries(2, 3, &[(0, 0), (0, 1), (1, 1), (1, 2)]).unwrap();
    let hp = CscPattern::from_entries(3, 3, &[(0, 0), (1, 0), (1, 1), (2, 2)]).unwrap();
    let p = FnProblem::new(3, 2)
        .objective(|x| x.iter().map(|v| v * v).sum())
        .gradient(|x, g| {
            for i in 0..3 {
                g[i] = 2.0 * x[i]
            }
        })
        .constraints(|x, g| {
            g[0] = x[0] * x[1];
            g[1] = x[1] + x[2];
        })
        .sparse_jacobian(jp, |x, v| {
            v[0] = x[1];
            v[1] = x[0];
            v[2] = 1.0;
            v[3] = 1.0;
        })
        .sparse_hessian(hp, |_, s, l, v| {
            v[0] = 2.0 * s;
            v[1] = l[0];
            v[2] = 2.0 * s;
            v[3] = 2.0 * s;
        })
        .constraint_bounds(vec![1.0, 2.0], vec![1.0, 2.0])
        .start(vec![1.0, 1.0, 1.0]);
    let r = Solver::new(p, SqpSettings::default())
        .unwrap()
        .solve()
        .clone();
    assert_eq!(r.status, SqpStatus::Solved, "{r:?}");
    assert!((r.x[0] * r.x[1] - 1.0).abs() < 1e-8 && (r.x[1] + r.x[2] - 2.0).abs() < 1e-8);
}
