//! Inertia correction of an exact Hessian whose negative curvature is
//! hidden by the semidefinite test's slack (relative to the largest
//! diagonal entry), on the sparse path where the dense active-set QP needs
//! a positive definite `P` (the gait OCP's stall, docs/gait.md).
use seawalk::sqp::{FnProblem, QpMethod, Solver, SqpSettings, SqpStatus};

/// Variables beyond the dense path (`DENSE_MAX_N` = 40), so the exact
/// Hessian is convexified without the BFGS fallback.
const N: usize = 41;
/// Curvature of x0: makes the slack `1e-9 (1 + 1e10)` = 10 exceed the
/// negative curvature -1 of x1.
const STIFF: f64 = 1e10;

/// `min 0.5 STIFF x0^2 - 0.5 x1^2 + 0.5 sum_{j>=2} (x_j - 1)^2` s.t.
/// `x2 + x3 = 1`, `-1 <= x1 <= 2`: the Hessian is indefinite on the
/// equality's null space (x1) until the bound x1 <= 2 is active. Solution
/// x0 = 0, x1 = 2, x2 = x3 = 0.5, the rest 1.
fn hidden_negative_curvature() -> FnProblem {
    let mut xl = vec![-1e20; N];
    let mut xu = vec![1e20; N];
    (xl[1], xu[1]) = (-1.0, 2.0);
    let mut x0 = vec![0.0; N];
    x0[1] = 0.5;
    FnProblem::new(N, 1)
        .name("hidden_negative_curvature")
        .objective(|x| {
            0.5 * STIFF * x[0] * x[0] - 0.5 * x[1] * x[1]
                + 0.5 * x[2..].iter().map(|v| (v - 1.0).powi(2)).sum::<f64>()
        })
        .gradient(|x, g| {
            g[0] = STIFF * x[0];
            g[1] = -x[1];
            for j in 2..N {
                g[j] = x[j] - 1.0;
            }
        })
        .constraints(|x, g| g[0] = x[2] + x[3])
        .jacobian(|_, j| {
            j.fill(0.0);
            j[2] = 1.0;
            j[3] = 1.0;
        })
        .jacobian_pattern(vec![(0, 2), (0, 3)])
        .hessian(|_, s, _, h| {
            h.fill(0.0);
            h[0] = s * STIFF;
            h[1 + N] = -s;
            for j in 2..N {
                h[j + j * N] = s;
            }
        })
        .variable_bounds(xl, xu)
        .constraint_bounds(vec![1.0], vec![1.0])
        .start(x0)
}

/// With the semidefinite test the indefinite `P = H` passed, the active
/// set refused it and clarabel answered (a fallback per QP); the inertia
/// correction gives the active set a definite `P` every iteration and the
/// SQP reaches the bound's vertex.
#[test]
fn negative_curvature_below_the_slack_is_shifted_not_passed_as_semidefinite() {
    let set = SqpSettings::default()
        .qp_method(QpMethod::DenseActiveSet)
        .record_history(true);
    let mut solver = Solver::new(hidden_negative_curvature(), set).expect("valid problem");
    let r = solver.solve().clone();
    assert_eq!(r.status, SqpStatus::Solved, "{r:?}");
    assert_eq!(r.qp.fallbacks, 0, "clarabel answered a nonconvex QP");
    assert!((r.x[1] - 2.0).abs() < 1e-8, "x1 = {}", r.x[1]);
    assert!(
        r.x[0].abs() < 1e-8 && (r.x[2] - 0.5).abs() < 1e-8,
        "{:?}",
        r.x
    );
    assert!(
        r.history.iter().any(|h| h.delta > 0.0),
        "the Hessian was never shifted: {:?}",
        r.history
    );
    assert!(r.iterations <= 30, "{} iterations", r.iterations);
}

/// The inertia correction's memory (Ipopt's next shift starts from a third
/// of the last one) is per solve: a second solve of the same problem on the
/// same solver repeats the first bit for bit, shifts included. Before the
/// reset it started its shifts from the first solve's last one.
#[test]
fn a_reused_solver_repeats_a_solve_that_needs_an_inertia_correction() {
    let set = SqpSettings::default()
        .qp_method(QpMethod::DenseActiveSet)
        .record_history(true);
    let mut solver = Solver::new(hidden_negative_curvature(), set).expect("valid problem");
    let first = solver.solve().clone();
    assert_eq!(first.status, SqpStatus::Solved, "{first:?}");
    let shifts = |r: &seawalk::sqp::SqpResult| -> Vec<u64> {
        r.history.iter().map(|h| h.delta.to_bits()).collect()
    };
    assert!(
        shifts(&first).iter().any(|&d| f64::from_bits(d) > 0.0),
        "the test needs a solve with an inertia correction"
    );
    let second = solver.solve().clone();
    assert_eq!(shifts(&second), shifts(&first), "the shifts differ");
    assert_eq!(second.iterations, first.iterations);
    let bits = |v: &[f64]| -> Vec<u64> { v.iter().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&second.x), bits(&first.x), "the solutions differ");
    assert_eq!(bits(&second.lambda_g), bits(&first.lambda_g));
}
