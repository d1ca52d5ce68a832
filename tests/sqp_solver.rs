//! The SQP on hand-written problems with known solutions: every Hessian
//! mode, elastic mode, second-order correction, infeasibility, warm start,
//! merit decrease, and typed errors.
use seawalk::sqp::{Callback, FnProblem, HessianMode, Solver, SqpError, SqpSettings, SqpStatus};

const INF: f64 = f64::INFINITY;

/// Hock-Schittkowski 71 by hand (f* = 17.0140173).
fn hs071() -> FnProblem {
    FnProblem::new(4, 2)
        .name("hs071_hand")
        .objective(|x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
        .gradient(|x, g| {
            g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
            g[1] = x[0] * x[3];
            g[2] = x[0] * x[3] + 1.0;
            g[3] = x[0] * (x[0] + x[1] + x[2]);
        })
        .constraints(|x, g| {
            g[0] = x[0] * x[1] * x[2] * x[3];
            g[1] = x.iter().map(|v| v * v).sum();
        })
        .jacobian(|x, j| {
            // column-major 2 x 4
            for k in 0..4 {
                let mut p = 1.0;
                for (l, v) in x.iter().enumerate() {
                    if l != k {
                        p *= v;
                    }
                }
                j[2 * k] = p;
                j[2 * k + 1] = 2.0 * x[k];
            }
        })
        .hessian(|x, s, l, h| {
            h.fill(0.0);
            let mut set = |i: usize, j: usize, v: f64| {
                h[i + 4 * j] += v;
                if i != j {
                    h[j + 4 * i] += v;
                }
            };
            set(0, 0, s * 2.0 * x[3]);
            set(0, 1, s * x[3]);
            set(0, 2, s * x[3]);
            set(0, 3, s * (2.0 * x[0] + x[1] + x[2]));
            set(1, 3, s * x[0]);
            set(2, 3, s * x[0]);
            set(0, 1, l[0] * x[2] * x[3]);
            set(0, 2, l[0] * x[1] * x[3]);
            set(0, 3, l[0] * x[1] * x[2]);
            set(1, 2, l[0] * x[0] * x[3]);
            set(1, 3, l[0] * x[0] * x[2]);
            set(2, 3, l[0] * x[0] * x[1]);
            for i in 0..4 {
                set(i, i, 2.0 * l[1]);
            }
        })
        .variable_bounds(vec![1.0; 4], vec![5.0; 4])
        .constraint_bounds(vec![25.0, 40.0], vec![INF, 40.0])
        .start(vec![1.0, 5.0, 5.0, 1.0])
}

/// Rosenbrock, with residuals r = [10 (x1 - x0^2), 1 - x0] for Gauss-Newton.
fn rosenbrock() -> FnProblem {
    FnProblem::new(2, 0)
        .name("rosenbrock")
        .objective(|x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2))
        .gradient(|x, g| {
            g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
            g[1] = 200.0 * (x[1] - x[0] * x[0]);
        })
        .hessian(|x, s, _, h| {
            h[0] = s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0);
            h[1] = s * -400.0 * x[0];
            h[2] = h[1];
            h[3] = s * 200.0;
        })
        .residual_jacobian(2, |x, j| {
            // r0 = 10 (x1 - x0^2) * sqrt(2), r1 = (1 - x0) * sqrt(2): f = 0.5 |r|^2
            let s2 = 2f64.sqrt();
            j[0] = -20.0 * x[0] * s2;
            j[1] = -s2;
            j[2] = 10.0 * s2;
            j[3] = 0.0;
        })
        .start(vec![-1.2, 1.0])
}

fn solve(p: FnProblem, s: SqpSettings) -> seawalk::sqp::SqpResult {
    let mut solver = Solver::new(p, s).expect("valid problem");
    solver.solve().clone()
}

#[test]
fn hs071_exact_and_bfgs_reach_the_published_optimum() {
    for mode in [HessianMode::Exact, HessianMode::Bfgs] {
        let r = solve(hs071(), SqpSettings::default().hessian(mode));
        assert_eq!(r.status, SqpStatus::Solved, "{mode:?}: {r:?}");
        assert!((r.f - 17.014017).abs() < 1e-5, "{mode:?}: f = {}", r.f);
        assert!(r.kkt.scaled <= 1e-8);
        // Multiplier signs: g0 >= 25 active (lambda < 0), x0 = 1 at its lower bound.
        assert!(r.lambda_g[0] < 0.0 && r.lambda_x[0] < 0.0, "{r:?}");
    }
}

#[test]
fn rosenbrock_in_every_hessian_mode() {
    for mode in [
        HessianMode::Exact,
        HessianMode::GaussNewton,
        HessianMode::Bfgs,
    ] {
        let r = solve(
            rosenbrock(),
            SqpSettings::default().hessian(mode).max_iter(2000),
        );
        assert!(r.status.is_solved(), "{mode:?}: {:?}", r.status);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-5 && (r.x[1] - 1.0).abs() < 1e-5,
            "{mode:?}: {:?}",
            r.x
        );
    }
}

#[test]
fn accepted_steps_decrease_the_merit_function() {
    let r = solve(hs071(), SqpSettings::default().record_history(true));
    assert!(!r.history.is_empty());
    for h in &r.history {
        assert!(h.slope < 0.0 || h.slope.abs() < 1e-12, "{h:?}");
        assert!(
            h.merit_after <= h.merit_before + 1e-12 * h.merit_before.abs(),
            "{h:?}"
        );
    }
}

/// Nocedal & Wright, Example 15.4: the full SQP step increases the l1
/// merit function arbitrarily close to the solution (Maratos effect).
fn maratos() -> FnProblem {
    FnProblem::new(2, 1)
        .name("maratos")
        .objective(|x| 2.0 * (x[0] * x[0] + x[1] * x[1] - 1.0) - x[0])
        .gradient(|x, g| {
            g[0] = 4.0 * x[0] - 1.0;
            g[1] = 4.0 * x[1];
        })
        .constraints(|x, g| g[0] = x[0] * x[0] + x[1] * x[1] - 1.0)
        .jacobian(|x, j| {
            j[0] = 2.0 * x[0];
            j[1] = 2.0 * x[1];
        })
        .hessian(|_, s, l, h| {
            h[0] = 4.0 * s + 2.0 * l[0];
            h[1] = 0.0;
            h[2] = 0.0;
            h[3] = 4.0 * s + 2.0 * l[0];
        })
        .constraint_bounds(vec![0.0], vec![0.0])
        .start(vec![0.8f64.cos(), 0.8f64.sin()])
}

#[test]
fn second_order_correction_cures_the_maratos_effect() {
    let mut solver = Solver::new(maratos(), SqpSettings::default()).unwrap();
    solver
        .warm_start(&[0.3f64.cos(), 0.3f64.sin()], Some(&[-1.5]), None)
        .unwrap();
    let r = solver.solve().clone();
    assert_eq!(r.status, SqpStatus::Solved);
    assert!(
        (r.x[0] - 1.0).abs() < 1e-7 && r.x[1].abs() < 1e-7,
        "{:?}",
        r.x
    );
    assert!(r.soc_accepted >= 1, "no SOC step accepted: {r:?}");
    let r2 = solve(
        maratos(),
        SqpSettings::default().second_order_correction(false),
    );
    assert!(
        r2.iterations >= r.iterations,
        "without SOC {} < with {}",
        r2.iterations,
        r.iterations
    );
}

#[test]
fn elastic_mode_recovers_from_an_inconsistent_linearisation() {
    // At x = 0 the linearisation of x^2 = 1 reads -1 + 0 d = 0: inconsistent.
    let p = FnProblem::new(1, 1)
        .objective(|x| (x[0] - 2.0).powi(2))
        .gradient(|x, g| g[0] = 2.0 * (x[0] - 2.0))
        .constraints(|x, g| g[0] = x[0] * x[0])
        .jacobian(|x, j| j[0] = 2.0 * x[0])
        .hessian(|_, s, l, h| h[0] = 2.0 * s + 2.0 * l[0])
        .constraint_bounds(vec![1.0], vec![1.0])
        .start(vec![0.0]);
    let r = solve(p, SqpSettings::default());
    assert_eq!(r.status, SqpStatus::Solved, "{r:?}");
    assert!((r.x[0] - 1.0).abs() < 1e-8);
    assert!(r.elastic_iterations >= 1);
}

#[test]
fn infeasible_problems_end_locally_infeasible() {
    // Bounds 0 <= x <= 1 against x >= 2: every linearisation is inconsistent.
    let p = FnProblem::new(1, 1)
        .objective(|x| x[0] * x[0])
        .gradient(|x, g| g[0] = 2.0 * x[0])
        .constraints(|x, g| g[0] = x[0])
        .jacobian(|_, j| j[0] = 1.0)
        .hessian(|_, s, _, h| h[0] = 2.0 * s)
        .variable_bounds(vec![0.0], vec![1.0])
        .constraint_bounds(vec![2.0], vec![INF])
        .start(vec![0.5]);
    let r = solve(p, SqpSettings::default());
    assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{r:?}");
    assert!((r.x[0] - 1.0).abs() < 1e-6);
    // Disc x0^2 + x1^2 <= 1 against the half-plane x0 + x1 >= 3.
    for mode in [HessianMode::Exact, HessianMode::Bfgs] {
        let r = solve(
            disc_against_half_plane(),
            SqpSettings::default().hessian(mode),
        );
        assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{mode:?}: {r:?}");
        // The least-violation point is (1, 1)/sqrt(2) scaled to the circle... any
        // stationary point of the l1 violation lies on the diagonal.
        assert!((r.x[0] - r.x[1]).abs() < 1e-4, "{:?}", r.x);
    }
}

/// The disc `x0^2 + x1^2 <= 1` against the half-plane `x0 + x1 >= 3`.
fn disc_against_half_plane() -> FnProblem {
    FnProblem::new(2, 2)
        .objective(|x| x[0] + 2.0 * x[1])
        .gradient(|_, g| {
            g[0] = 1.0;
            g[1] = 2.0;
        })
        .constraints(|x, g| {
            g[0] = x[0] * x[0] + x[1] * x[1];
            g[1] = x[0] + x[1];
        })
        .jacobian(|x, j| {
            j[0] = 2.0 * x[0];
            j[1] = 1.0;
            j[2] = 2.0 * x[1];
            j[3] = 1.0;
        })
        .hessian(|_, _, l, h| {
            h[0] = 2.0 * l[0];
            h[1] = 0.0;
            h[2] = 0.0;
            h[3] = 2.0 * l[0];
        })
        .constraint_bounds(vec![-INF, 3.0], vec![1.0, INF])
        .start(vec![0.1, -0.3])
}

#[test]
fn warm_start_from_the_solution_converges_at_once() {
    let mut solver = Solver::new(hs071(), SqpSettings::default()).unwrap();
    let r = solver.solve().clone();
    let cold = r.iterations;
    solver
        .warm_start(&r.x, Some(&r.lambda_g), Some(&r.lambda_x))
        .unwrap();
    let r2 = solver.solve();
    assert_eq!(r2.status, SqpStatus::Solved);
    assert!(
        r2.iterations <= 1 && cold > 3,
        "warm {} cold {}",
        r2.iterations,
        cold
    );
}

#[test]
fn bad_input_gives_typed_errors() {
    let e = Solver::new(
        FnProblem::new(0, 0),
        SqpSettings::default().hessian(HessianMode::Bfgs),
    );
    assert!(matches!(e, Err(SqpError::EmptyProblem { .. })));
    let p = FnProblem::new(1, 1).constraint_bounds(vec![2.0], vec![1.0]);
    let e = Solver::new(p, SqpSettings::default().hessian(HessianMode::Bfgs));
    assert!(
        matches!(
            e,
            Err(SqpError::InconsistentBounds {
                kind: "g",
                index: 0,
                ..
            })
        ),
        "{e:?}"
    );
    let p = FnProblem::new(2, 0).start(vec![0.0]);
    let e = Solver::new(p, SqpSettings::default().hessian(HessianMode::Bfgs));
    assert!(matches!(
        e,
        Err(SqpError::DimensionMismatch {
            what: "x0",
            expected: 2,
            got: 1,
            ..
        })
    ));
    let p = FnProblem::new(1, 0)
        .objective(|x| x[0].ln())
        .start(vec![-1.0]);
    let e = Solver::new(p, SqpSettings::default().hessian(HessianMode::Bfgs));
    assert!(
        matches!(
            e,
            Err(SqpError::NonFinite {
                callback: Callback::Objective,
                ..
            })
        ),
        "{e:?}"
    );
    let e = Solver::new(FnProblem::new(1, 0), SqpSettings::default());
    assert!(matches!(e, Err(SqpError::HessianUnavailable { .. })));
    let e = Solver::new(FnProblem::new(1, 0), SqpSettings::default().tol(-1.0));
    assert!(matches!(
        e,
        Err(SqpError::InvalidSetting { field: "tol", .. })
    ));
    // hs071's Jacobian is dense: declaring entry (0, 0) structurally zero is caught.
    let all_but_first: Vec<(usize, usize)> = (0..2)
        .flat_map(|i| (0..4).map(move |j| (i, j)))
        .skip(1)
        .collect();
    let e = Solver::new(
        hs071().jacobian_pattern(all_but_first),
        SqpSettings::default(),
    );
    assert!(
        matches!(
            e,
            Err(SqpError::Pattern {
                matrix: "jacobian",
                row: 0,
                col: 0,
                ..
            })
        ),
        "{e:?}"
    );
    let e = Solver::new(
        hs071().jacobian_pattern(vec![(2, 0)]),
        SqpSettings::default(),
    );
    assert!(
        matches!(
            e,
            Err(SqpError::Pattern {
                matrix: "jacobian",
                row: 2,
                col: 0,
                ..
            })
        ),
        "{e:?}"
    );
    let mut s = Solver::new(hs071(), SqpSettings::default()).unwrap();
    let e = s.warm_start(&[1.0, 2.0], None, None);
    assert!(matches!(
        e,
        Err(SqpError::DimensionMismatch { what: "x", .. })
    ));
    let e = s.warm_start(&[1.0, 2.0, f64::NAN, 1.0], None, None);
    assert!(matches!(e, Err(SqpError::NonFinite { .. })));
}

#[test]
fn nan_during_the_search_is_backtracked_not_returned() {
    // f = -ln(x) + x has its minimum at x = 1; a full step from x = 0.1
    // may leave the domain (x < 0) where ln is NaN.
    let p = FnProblem::new(1, 0)
        .objective(|x| -x[0].ln() + x[0])
        .gradient(|x, g| g[0] = -1.0 / x[0] + 1.0)
        .hessian(|x, s, _, h| h[0] = s / (x[0] * x[0]))
        .start(vec![3.0]);
    let r = solve(p, SqpSettings::default());
    assert_eq!(r.status, SqpStatus::Solved, "{r:?}");
    assert!((r.x[0] - 1.0).abs() < 1e-8 && r.f.is_finite());
}

/// `min 0.5 (u - 2)^2 - 0.5 eps v^2 - v  s.t.  v + cosh u - 1 <= 1`: the
/// Lagrangian Hessian `diag(1 + lam cosh u, -eps)` is indefinite
/// everywhere, positive on the active constraint's null space at the
/// solution. The gradient closure records every point it is called at
/// (the start and each accepted iterate).
fn indefinite_on_a_curved_face(
    eps: f64,
    seen: std::rc::Rc<std::cell::RefCell<Vec<[f64; 2]>>>,
) -> FnProblem {
    FnProblem::new(2, 1)
        .name("indefinite_on_a_curved_face")
        .objective(move |x| 0.5 * (x[0] - 2.0).powi(2) - 0.5 * eps * x[1] * x[1] - x[1])
        .gradient(move |x, g| {
            seen.borrow_mut().push([x[0], x[1]]);
            g[0] = x[0] - 2.0;
            g[1] = -eps * x[1] - 1.0;
        })
        .constraints(|x, g| g[0] = x[1] + x[0].cosh() - 1.0)
        .jacobian(|x, j| {
            j[0] = x[0].sinh();
            j[1] = 1.0;
        })
        .hessian(move |x, s, l, h| {
            h[0] = s + l[0] * x[0].cosh();
            h[1] = 0.0;
            h[2] = 0.0;
            h[3] = -s * eps;
        })
        .constraint_bounds(vec![-INF], vec![1.0])
}

/// The solution of [`indefinite_on_a_curved_face`] without the SQP: on the
/// face `v = 2 - cosh u`, stationarity `u - 2 + lam sinh u = 0` with
/// `lam = 1 + eps v`, by bisection on u in [0, 2].
fn curved_face_solution(eps: f64) -> [f64; 2] {
    let r = |u: f64| u - 2.0 + (1.0 + eps * (2.0 - u.cosh())) * u.sinh();
    let (mut lo, mut hi) = (0.0f64, 2.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if r(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let u = 0.5 * (lo + hi);
    [u, 2.0 - u.cosh()]
}

/// An exact Hessian that is indefinite but positive on the active
/// constraint's null space must give Newton's local behaviour: full steps
/// and a quadratic rate, every QP answered by the method asked for. With
/// `eps = 1e-9` the negative eigenvalue lies below the semidefinite slack
/// of the convexification: before the active set's need for a definite
/// `P` was honoured, that `P` passed as semidefinite, the Goldfarb-Idnani
/// QP refused it and clarabel answered every QP (the gait's stall).
#[test]
fn indefinite_exact_hessian_gives_full_steps_and_a_quadratic_rate() {
    use seawalk::sqp::QpMethod;
    for (eps, method) in [
        (1e-9, QpMethod::DenseActiveSet),
        (1.0, QpMethod::DenseActiveSet),
        (1.0, QpMethod::Clarabel),
    ] {
        let seen = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let p = indefinite_on_a_curved_face(eps, seen.clone());
        let set = SqpSettings::default()
            .qp_method(method)
            .record_history(true)
            .tol(1e-10);
        let r = solve(p, set);
        let case = format!("eps {eps:e}, {method:?}");
        assert_eq!(r.status, SqpStatus::Solved, "{case}: {r:?}");
        assert_eq!(r.qp.fallbacks, 0, "{case}: clarabel answered instead");
        assert!(
            r.history.iter().all(|h| h.alpha == 1.0),
            "{case}: {:?}",
            r.history
        );
        let xs = curved_face_solution(eps);
        let err: Vec<f64> = seen
            .borrow()
            .iter()
            .map(|x| (x[0] - xs[0]).abs().max((x[1] - xs[1]).abs()))
            .collect();
        assert!(*err.last().unwrap() < 1e-10, "{case}: errors {err:?}");
        // Quadratic: e_{k+1} <= C e_k^2 once e_k is small (and above the
        // QPs' accuracy: clarabel's interior point gives ~1e-12).
        for w in err.windows(2) {
            if w[0] < 1e-1 && w[1] > 1e-11 {
                assert!(
                    w[1] <= 5.0 * w[0] * w[0],
                    "{case}: not quadratic, errors {err:?}"
                );
            }
        }
        println!("{case}: {} iterations, errors {err:?}", r.iterations);
        assert!(
            r.iterations <= 10,
            "{case}: {} iterations, errors {err:?}",
            r.iterations
        );
    }
}
