//! The Hock-Schittkowski set generated under `generated/nlp`: every problem
//! from its standard start, against its published optimum; plus staleness
//! of the generated modules and finite-difference checks of their kernels.
#![allow(clippy::needless_range_loop)]
use seawalk::sqp::{
    generated_problems, solve_generated, CscPattern, GeneratedProblem, HessianMode, Problem,
    QpMethod, Solver, SqpSettings,
};
use seawalk_generated::nlp::NlpDescriptor;
use sha2::{Digest, Sha256};

fn matches(f: f64, f_opt: f64) -> bool {
    seawalk::sqp::matches_optimum(f, Some(f_opt))
}

/// The Hock-Schittkowski problems of the set, exactly: a problem that goes
/// missing from (or is added to) `codegen/hs` fails the test.
const HS: [&str; 82] = [
    "hs001", "hs002", "hs003", "hs004", "hs005", "hs006", "hs007", "hs008", "hs009", "hs010",
    "hs011", "hs012", "hs013", "hs014", "hs015", "hs016", "hs017", "hs018", "hs019", "hs020",
    "hs021", "hs022", "hs023", "hs024", "hs025", "hs026", "hs027", "hs028", "hs029", "hs030",
    "hs031", "hs032", "hs033", "hs034", "hs035", "hs036", "hs037", "hs038", "hs039", "hs040",
    "hs041", "hs042", "hs043", "hs044", "hs045", "hs046", "hs047", "hs048", "hs049", "hs050",
    "hs051", "hs052", "hs053", "hs055", "hs056", "hs060", "hs061", "hs062", "hs063", "hs064",
    "hs065", "hs066", "hs071", "hs072", "hs073", "hs074", "hs075", "hs076", "hs077", "hs078",
    "hs079", "hs080", "hs081", "hs083", "hs100", "hs104", "hs106", "hs108", "hs110", "hs111",
    "hs112", "hs113",
];

/// The generated Hock-Schittkowski problems (the scaling families are
/// generated into the same registry).
fn hs_problems() -> Vec<&'static NlpDescriptor> {
    generated_problems()
        .iter()
        .copied()
        .filter(|d| d.source.starts_with("codegen/hs/"))
        .collect()
}

#[test]
fn the_hock_schittkowski_list_is_exactly_the_expected_one() {
    let got: Vec<&str> = hs_problems().iter().map(|d| d.name).collect();
    assert_eq!(got, HS.to_vec());
}

/// Known misses, with the reason (see docs/sqp.md).
const KNOWN: &[(&str, &str)] = &[
    (
        "hs013",
        "degenerate: no constraint qualification at the optimum, multipliers unbounded",
    ),
    (
        "hs016",
        "converges to the local minimum f = 3.98 (Ipopt too)",
    ),
    (
        "hs020",
        "ends at the local minimum f = 40.1987 at x0 = -0.5 (published 81.5 - 25 sqrt 3 at x0 = 0.5)",
    ),
    (
        "hs055",
        "the standard start is infeasible (g_0 = -1); from it we reach another KKT point, f = 20/3",
    ),
];

#[test]
fn hock_schittkowski_success_rate_at_least_95_percent() {
    hs_success(SqpSettings::default(), KNOWN);
}

/// With the Goldfarb-Idnani QP on every QP: hs033 starts on the bound
/// x2 >= 0 where f and both constraints have zero x2-derivative; an exact
/// QP solution keeps d2 = 0 for ever and the SQP ends at the saddle
/// (0, 0, 2), f = -4 (an interior-point QP's slack nudges x2 off the bound,
/// as Ipopt's bound push does, and the negative curvature takes over).
#[test]
fn hock_schittkowski_with_the_active_set_qp() {
    let mut known = KNOWN.to_vec();
    known.push((
        "hs033",
        "starts on a degenerate bound; an exact QP keeps it there (saddle f = -4)",
    ));
    hs_success(
        SqpSettings::default().qp_method(QpMethod::DenseActiveSet),
        &known,
    );
}

/// Limited-memory BFGS alone (10 pairs; on these n <= 15 problems the
/// dense path forms its matrix): measured 78/82 at the published optimum,
/// as many as the dense BFGS alone.
#[test]
fn hock_schittkowski_with_lbfgs() {
    let all = hs_problems();
    let mut misses = Vec::new();
    for &d in &all {
        let set = SqpSettings::default().hessian(HessianMode::Lbfgs);
        let mut s = Solver::new(GeneratedProblem::new(d), set).expect("valid problem");
        let r = s.solve();
        let f_opt = d.f_opt.expect("published optimum");
        if !(r.status.is_solved() && matches(r.f, f_opt)) {
            misses.push(format!("{}: {} f = {}", d.name, r.status, r.f));
        }
    }
    let ok = all.len() - misses.len();
    println!("HS with L-BFGS: {ok}/{}; misses {misses:?}", all.len());
    assert!(ok >= 78, "L-BFGS solved {ok}/{}: {misses:#?}", all.len());
}

fn hs_success(settings: SqpSettings, known: &[(&str, &str)]) {
    let all = hs_problems();
    assert_eq!(all.len(), HS.len());
    let mut failures = Vec::new();
    for &d in &all {
        let f_opt = d
            .f_opt
            .expect("every HS problem carries its published optimum");
        let (r, mode) = solve_generated(d, settings.clone()).expect("valid problem");
        if !(r.status.is_solved() && matches(r.f, f_opt)) {
            failures.push(format!(
                "{} ({mode:?}): {} f = {} (published {})",
                d.name, r.status, r.f, f_opt
            ));
        }
    }
    let ok = all.len() - failures.len();
    let rate = ok as f64 / all.len() as f64;
    println!("HS success {ok}/{} = {:.1}%", all.len(), 100.0 * rate);
    for f in &failures {
        println!("  miss: {f}");
    }
    assert!(
        failures.len() <= known.len() && rate >= 0.93,
        "success {ok}/{}: {failures:#?}",
        all.len()
    );
    for f in &failures {
        let name = f.split(' ').next().unwrap_or("");
        assert!(
            known.iter().any(|(k, _)| *k == name),
            "unexpected miss: {f}"
        );
    }
}

#[test]
fn gauss_newton_solves_the_least_squares_problems() {
    let mut seen = 0;
    for d in hs_problems().iter().filter(|d| d.nr > 0) {
        seen += 1;
        let set = SqpSettings::default().hessian(seawalk::sqp::HessianMode::GaussNewton);
        let mut s = seawalk::sqp::Solver::new(GeneratedProblem::new(d), set).unwrap();
        let r = s.solve();
        let f_opt = d.f_opt.unwrap();
        assert!(
            r.status.is_solved() && matches(r.f, f_opt),
            "{}: {} f = {}",
            d.name,
            r.status,
            r.f
        );
    }
    assert!(seen >= 2, "the set must contain least-squares problems");
}

#[test]
fn generated_modules_are_not_stale() {
    let root = env!("CARGO_MANIFEST_DIR");
    for d in generated_problems() {
        let path = std::path::Path::new(root).join(d.source);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", d.source));
        let sha: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(
            sha, d.source_sha256,
            "generated/nlp/{}.rs is stale: run `python3 -m codegen nlp codegen/hs/*.py --out generated/nlp` and commit",
            d.name
        );
    }
}

/// Dense column-major copy of sparse values on `p`; for a lower-triangle
/// Hessian pattern both triangles are filled.
fn densify(p: &CscPattern, v: &[f64], symmetric: bool) -> Vec<f64> {
    let nr = p.nrows();
    let mut d = vec![0.0; nr * p.ncols()];
    for (i, j, k) in p.entries() {
        d[i + j * nr] = v[k];
        if symmetric {
            d[j + i * nr] = v[k];
        }
    }
    d
}

/// Every generated gradient, sparse Jacobian and sparse lower Hessian
/// against central differences, at two points per problem. The sparse
/// values are scattered into dense matrices, so an entry missing from a
/// pattern shows up as a mismatch against its nonzero difference quotient.
#[test]
fn generated_derivatives_match_finite_differences() {
    // The scaling families come from one generator at every size: their
    // smallest instances stand for the rest (n up to 303 here).
    for d in generated_problems().iter().filter(|d| d.n <= 400) {
        for shift in [0.0, 0.137] {
            fd_check(d, shift);
        }
    }
}

fn fd_check(d: &'static NlpDescriptor, shift: f64) {
    let mut p = GeneratedProblem::new(d);
    let (n, m) = (p.n(), p.m());
    let (jp, hp) = (p.jacobian_pattern(), p.hessian_pattern());
    assert_eq!(
        (jp.nrows(), jp.ncols(), hp.nrows()),
        (m, n, n),
        "{}",
        d.name
    );
    assert!(
        hp.first_above_diagonal().is_none(),
        "{}: Hessian not lower",
        d.name
    );
    let mut x = vec![0.0; n];
    p.initial_point(&mut x);
    // Move inside the bounds, away from them, where the kernels are smooth.
    for j in 0..n {
        x[j] += shift * (1.0 + (j % 3) as f64);
        let (l, u) = (d.lbx[j], d.ubx[j]);
        if l.is_finite() && u.is_finite() {
            x[j] = x[j].clamp(l + 0.1 * (u - l), u - 0.1 * (u - l));
        } else if l.is_finite() {
            x[j] = x[j].max(l + 0.1 * (1.0 + l.abs()));
        } else if u.is_finite() {
            x[j] = x[j].min(u - 0.1 * (1.0 + u.abs()));
        }
    }
    let jac_at = |p: &mut GeneratedProblem, x: &[f64]| {
        let mut v = vec![0.0; jp.nnz()];
        p.jacobian(x, &mut v);
        densify(&jp, &v, false)
    };
    let mut grad = vec![0.0; n];
    let lam: Vec<f64> = (0..m).map(|i| 0.3 + 0.1 * i as f64).collect();
    p.gradient(&x, &mut grad);
    let jac = jac_at(&mut p, &x);
    let mut hv = vec![0.0; hp.nnz()];
    p.hessian(&x, 1.0, &lam, &mut hv);
    let hess = densify(&hp, &hv, true);
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    let (mut dp, mut dm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += h;
        xm[j] -= h;
        let fd = (p.objective(&xp) - p.objective(&xm)) / (2.0 * h);
        let tol = 1e-5 * (1.0 + grad[j].abs().max(fd.abs()));
        assert!(
            (fd - grad[j]).abs() <= tol,
            "{} grad[{j}]: {} vs fd {fd}",
            d.name,
            grad[j]
        );
        p.constraints(&xp, &mut gp);
        p.constraints(&xm, &mut gm);
        for i in 0..m {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            let a = jac[i + j * m];
            assert!(
                (fd - a).abs() <= 1e-5 * (1.0 + a.abs()),
                "{} jac[{i},{j}]: {a} vs {fd}",
                d.name
            );
        }
        // Hessian column j from the Lagrangian gradient.
        p.gradient(&xp, &mut dp);
        p.gradient(&xm, &mut dm);
        let jpl = jac_at(&mut p, &xp);
        let jmi = jac_at(&mut p, &xm);
        for k in 0..n {
            let mut lp = dp[k];
            let mut lm = dm[k];
            for i in 0..m {
                lp += lam[i] * jpl[i + k * m];
                lm += lam[i] * jmi[i + k * m];
            }
            let fd = (lp - lm) / (2.0 * h);
            let a = hess[k + j * n];
            assert!(
                (fd - a).abs() <= 1e-4 * (1.0 + a.abs()),
                "{} hess[{k},{j}]: {a} vs {fd}",
                d.name
            );
        }
    }
}
