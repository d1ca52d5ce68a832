//! Warm starts across step lengths: a re-targeted NLP is the NLP built for
//! the new length, its exact `d g / d L` agrees with differences, and the
//! tangent predictor's error shrinks as O(dL^2) while the warm solve from
//! it reaches the same optimum.
use seawalk::gait::{GaitOcp, GaitSettings, StepSolver};
use seawalk::model::Model;
use seawalk::sqp::Problem;

fn at(l: f64) -> GaitSettings {
    GaitSettings {
        step_length: l,
        ..GaitSettings::default()
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, p| m.max(p.abs()))
}

/// Constraints and objective of `ocp` at z.
fn values(ocp: &mut GaitOcp, z: &[f64]) -> (Vec<f64>, f64) {
    let mut g = vec![0.0; ocp.m()];
    ocp.constraints(z, &mut g);
    (g, ocp.objective(z))
}

/// Re-targeting 0.12 -> 0.14 m gives the NLP built for 0.14 m (default
/// guess, values and Jacobian), and the exact `d g / d L`, `d r / d L`
/// agree with central differences through re-targeting.
#[test]
fn a_retargeted_nlp_is_the_nlp_of_its_step_length() {
    let model = Model::bundled();
    let mut fresh = GaitOcp::new(&model, at(0.14), None).unwrap();
    let mut ocp = GaitOcp::new(&model, at(0.12), None).unwrap();
    ocp.retarget(0.14).unwrap();
    let (mut z0, mut z1) = (vec![0.0; ocp.n()], vec![0.0; ocp.n()]);
    fresh.initial_point(&mut z0);
    ocp.initial_point(&mut z1);
    assert!(max_abs_diff(&z0, &z1) <= 1e-14, "default guess");
    let z: Vec<f64> = (z0.iter().enumerate())
        .map(|(i, v)| v + 1e-3 * (0.37 * i as f64).sin())
        .collect();
    let ((g0, f0), (g1, f1)) = (values(&mut fresh, &z), values(&mut ocp, &z));
    let scale = 1.0 + max_abs(&g0);
    assert!(max_abs_diff(&g0, &g1) <= 1e-11 * scale, "constraints");
    assert!(
        (f0 - f1).abs() <= 1e-11 * f0.abs(),
        "objective {f0} vs {f1}"
    );
    let nnz = ocp.jacobian_nnz();
    let (mut j0, mut j1) = (vec![0.0; nnz], vec![0.0; nnz]);
    fresh.jacobian(&z, &mut j0);
    ocp.jacobian(&z, &mut j1);
    assert!(
        max_abs_diff(&j0, &j1) <= 1e-11 * (1.0 + max_abs(&j0)),
        "Jacobian"
    );

    let (mut dg, mut dr) = (vec![0.0; ocp.m()], vec![0.0; ocp.n_residuals()]);
    ocp.step_derivatives(&z, &mut dg, &mut dr);
    let h = 1e-6;
    let diff = |ocp: &mut GaitOcp| {
        ocp.retarget(0.14 + h).unwrap();
        let (gp, rp) = (values(ocp, &z).0, ocp.residuals(&z).to_vec());
        ocp.retarget(0.14 - h).unwrap();
        let (gm, rm) = (values(ocp, &z).0, ocp.residuals(&z).to_vec());
        ocp.retarget(0.14).unwrap();
        let d = |p: &[f64], m: &[f64]| -> Vec<f64> {
            p.iter().zip(m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
        };
        (d(&gp, &gm), d(&rp, &rm))
    };
    let (fg, fr) = diff(&mut ocp);
    assert!(max_abs(&dg) > 1.0, "the step length moves the constraints");
    assert!(max_abs_diff(&dg, &fg) <= 1e-5 * max_abs(&dg), "d g / d L");
    assert!(max_abs_diff(&dr, &fr) <= 1e-5 * max_abs(&dr), "d r / d L");
}

/// The tangent at the 0.12 m solution predicts the 0.125 and 0.13 m
/// solutions: the KKT error at the prediction falls about 4x when dL halves
/// (O(dL^2)) and is orders below the plain warm start's, the prediction is
/// nearer the optimum, and the SQP from it reaches the same optimum.
/// (The distance in z is no clean O(dL^2) measure: the Hessian's diagonal
/// spans ~1e13, so a solution at KKT 1e-6 is itself uncertain in its
/// flattest directions.)
#[test]
fn the_tangent_predictor_is_second_order_and_reaches_the_same_optimum() {
    let model = Model::bundled();
    let mut ss = StepSolver::new(&model, &at(0.12), false).unwrap();
    let src = ss.solve(None).unwrap().result;
    assert!(src.status.is_solved(), "{:?}", src.status);
    let tan = ss.tangent(&src.x, &src.lambda_g).unwrap();
    let mut dual = Vec::new();
    for l in [0.13, 0.125] {
        ss.retarget(l).unwrap();
        let plain = ss.solve(Some((&src.x, None))).unwrap();
        assert!(
            plain.result.status.is_solved(),
            "{l}: {:?}",
            plain.result.status
        );
        let (z, lam) = tan.predict(&src.x, &src.lambda_g, l);
        let warm = ss.solve(Some((&z, Some(&lam)))).unwrap();
        let (w, p) = (&warm.result, &plain.result);
        assert!(w.status.is_solved(), "{l}: {:?}", w.status);
        let rel = (w.f - p.f).abs() / p.f;
        assert!(rel <= 1e-6, "{l}: cost {} vs {}", w.f, p.f);
        let (e_pred, e_plain) = (max_abs_diff(&z, &p.x), max_abs_diff(&src.x, &p.x));
        eprintln!(
            "L = {l}: start inf_pr {:.2e} inf_du {:.2e} (plain {:.2e}, {:.2e}), |z - z*| {e_pred:.2e} (plain {e_plain:.2e}), iterations {} (plain {})",
            warm.start.primal, warm.start.dual, plain.start.primal, plain.start.dual,
            w.iterations, p.iterations
        );
        assert!(warm.start.dual <= 1e-2 * plain.start.dual, "{l}: dual");
        assert!(
            warm.start.primal <= 1e-2 * plain.start.primal,
            "{l}: primal"
        );
        assert!(e_pred <= 0.7 * e_plain, "{l}: {e_pred} vs {e_plain}");
        dual.push(warm.start.dual);
    }
    let ratio = dual[0] / dual[1];
    eprintln!("start KKT dual ratio for dL 0.01 / 0.005: {ratio:.2}");
    assert!((3.0..=6.0).contains(&ratio), "ratio {ratio}");
}

/// `Solver::reload` (the online path's): new bound values are solved
/// without rebuilding, a changed kind of bound is a typed error.
#[test]
fn a_reloaded_solver_takes_new_bounds_and_refuses_a_new_kind() {
    use seawalk::sqp::{FnProblem, Solver, SqpError, SqpSettings};
    // min x0^2 + x1^2 s.t. x0 + x1 >= lo: x = (lo/2, lo/2).
    let problem = |lo: f64, hi: f64| {
        FnProblem::new(2, 1)
            .objective(|x| x[0] * x[0] + x[1] * x[1])
            .gradient(|x, g| {
                g[0] = 2.0 * x[0];
                g[1] = 2.0 * x[1];
            })
            .constraints(|x, g| g[0] = x[0] + x[1])
            .jacobian(|_, j| j.fill(1.0))
            .hessian(|_, sigma, _, h| {
                h.fill(0.0);
                h[0] = 2.0 * sigma;
                h[3] = 2.0 * sigma;
            })
            .constraint_bounds(vec![lo], vec![hi])
            .start(vec![3.0, -1.0])
    };
    let mut s = Solver::new(problem(1.0, f64::INFINITY), SqpSettings::default()).unwrap();
    let x = s.solve().x.clone();
    assert!(max_abs_diff(&x, &[0.5, 0.5]) <= 1e-8, "{x:?}");
    *s.problem_mut() = problem(2.0, f64::INFINITY);
    s.reload().unwrap();
    let r = s.solve();
    assert!(r.status.is_solved(), "{:?}", r.status);
    assert!(max_abs_diff(&r.x, &[1.0, 1.0]) <= 1e-8, "{:?}", r.x);
    *s.problem_mut() = problem(2.0, 3.0);
    match s.reload() {
        Err(SqpError::QpSetup(m)) => assert!(m.contains("constraint bound 0"), "{m}"),
        other => panic!("{other:?}"),
    }
}
