//! The dense active-set QP against clarabel on thousands of random instances,
//! plus KKT checks that do not rely on any other solver.
#![allow(clippy::needless_range_loop)]
use clarabel::solver::SolverStatus;
use seawalk::control::qp::{solve_clarabel, DenseQp, QpProblem, QpSettings, QpStatus};
use seawalk::util::Rng;

const N: usize = 6;
const M: usize = 16;

/// A random problem; `infeasible` plants a contradictory pair of rows.
fn random_problem(rng: &mut Rng, infeasible: bool) -> QpProblem<N, M> {
    let n = 1 + (rng.next_u64() % N as u64) as usize;
    let n_eq = (rng.next_u64() % (n.min(3) as u64 + 1)) as usize;
    let n_ineq = (rng.next_u64() % 11) as usize + usize::from(infeasible) * 2;
    let mut p = QpProblem::<N, M>::new(n, n_eq, n_ineq).unwrap();
    // H = L L^T + 0.1 I with a random spread of scales.
    let mut l = [[0.0; N]; N];
    for (i, row) in l.iter_mut().enumerate().take(n) {
        for v in row.iter_mut().take(i + 1) {
            *v = rng.normal();
        }
    }
    let scale = 10f64.powf(rng.range(-2.0, 3.0));
    for i in 0..n {
        for j in 0..n {
            p.h[i][j] = scale * (0..n).map(|k| l[i][k] * l[j][k]).sum::<f64>();
        }
        p.h[i][i] += 0.1 * scale;
        p.c[i] = scale * rng.normal() * 3.0;
    }
    // A feasible point; inequalities hold there with random slack (some zero).
    let xf: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
    for i in 0..p.m() {
        for j in 0..n {
            p.a[i][j] = rng.normal();
        }
        let ax: f64 = (0..n).map(|j| p.a[i][j] * xf[j]).sum();
        let slack = if i < n_eq || rng.uniform() < 0.3 {
            0.0
        } else {
            rng.range(0.0, 2.0)
        };
        p.b[i] = ax - slack;
    }
    if infeasible {
        // Rows m-2, m-1: a x >= b and a x <= b - 1.
        let (i, k) = (p.m() - 2, p.m() - 1);
        for j in 0..n {
            p.a[k][j] = -p.a[i][j];
        }
        p.b[k] = -p.b[i] + 1.0;
    }
    p
}

/// KKT residuals of our solution: stationarity, feasibility, sign and
/// complementarity, each relative to the data scale.
fn kkt_ok(p: &QpProblem<N, M>, s: &DenseQp<N, M>) -> Result<(), String> {
    let n = p.n();
    let x = s.x();
    let lam = s.lambda();
    let hscale = (0..n).map(|i| p.h[i][i]).fold(0.0, f64::max);
    for i in 0..n {
        let hx: f64 = (0..n).map(|j| p.h[i][j] * x[j]).sum();
        let at: f64 = (0..p.m()).map(|k| lam[k] * p.a[k][i]).sum();
        let r = hx + p.c[i] - at;
        if r.abs() > 1e-8 * hscale.max(1.0) * (1.0 + x.iter().map(|v| v.abs()).sum::<f64>()) {
            return Err(format!("stationarity row {i}: {r}"));
        }
    }
    let viol = p.max_violation(&x[..n]);
    if viol > 1e-9 {
        return Err(format!("violation {viol}"));
    }
    for k in p.n_eq()..p.m() {
        let sl: f64 = (0..n).map(|j| p.a[k][j] * x[j]).sum::<f64>() - p.b[k];
        if lam[k] < -1e-10 * hscale.max(1.0) {
            return Err(format!("negative multiplier {k}: {}", lam[k]));
        }
        if (lam[k] * sl).abs() > 1e-8 * hscale.max(1.0) {
            return Err(format!("complementarity {k}: {} * {sl}", lam[k]));
        }
    }
    Ok(())
}

#[test]
fn matches_clarabel_on_random_instances() {
    let mut rng = Rng::new(20261214);
    let mut solver = DenseQp::<N, M>::new(QpSettings::default()).unwrap();
    let (mut solved, mut infeasible) = (0, 0);
    for case in 0..3000 {
        let planted = case % 5 == 4;
        let p = random_problem(&mut rng, planted);
        let st = solver.solve(&p);
        let reference = solve_clarabel(&p);
        match reference.status {
            SolverStatus::Solved => {
                assert_eq!(
                    st,
                    QpStatus::Solved,
                    "case {case}: clarabel solved, we {st:?}"
                );
                kkt_ok(&p, &solver).unwrap_or_else(|e| panic!("case {case}: {e}"));
                let n = p.n();
                let dx = (0..n)
                    .map(|i| (solver.x()[i] - reference.x[i]).abs())
                    .fold(0.0, f64::max);
                let xs = 1.0 + reference.x.iter().map(|v| v.abs()).fold(0.0, f64::max);
                assert!(dx < 1e-6 * xs, "case {case}: |dx| = {dx}");
                let f = p.objective(&solver.x()[..n]);
                assert!(
                    f <= reference.objective + 1e-8 * (1.0 + reference.objective.abs()),
                    "case {case}: ours {f} > clarabel {}",
                    reference.objective
                );
                solved += 1;
            }
            SolverStatus::PrimalInfeasible => {
                assert_eq!(st, QpStatus::PrimalInfeasible, "case {case}");
                infeasible += 1;
            }
            other => panic!("case {case}: clarabel ended {other:?}"),
        }
        if planted {
            assert!(
                st.is_infeasible(),
                "case {case}: planted infeasibility missed"
            );
        }
    }
    assert!(
        solved > 2000 && infeasible >= 600,
        "{solved} solved, {infeasible} infeasible"
    );
}

#[test]
fn known_small_problem() {
    // min (x0-1)^2 + (x1-2)^2 s.t. x0 + x1 = 1, x0 >= 0.5: optimum (0.5, 0.5)
    let mut p = QpProblem::<2, 2>::new(2, 1, 1).unwrap();
    p.h = [[2.0, 0.0], [0.0, 2.0]];
    p.c = [-2.0, -4.0];
    p.a = [[1.0, 1.0], [1.0, 0.0]];
    p.b = [1.0, 0.5];
    let mut s = DenseQp::<2, 2>::new(QpSettings::default()).unwrap();
    assert_eq!(s.solve(&p), QpStatus::Solved);
    assert!((s.x()[0] - 0.5).abs() < 1e-14 && (s.x()[1] - 0.5).abs() < 1e-14);
    // Multipliers: 2(x-1) = l_eq + l_in, 2(x1-2) = l_eq -> l_eq = -3, l_in = 2.
    assert!((s.lambda()[0] + 3.0).abs() < 1e-12 && (s.lambda()[1] - 2.0).abs() < 1e-12);
}

/// Linearly dependent equalities (the shared core adds equalities
/// directly): consistent ones are solved, inconsistent ones are infeasible.
#[test]
fn dependent_equalities_are_solved_or_infeasible() {
    // min |x - (1, 2)|^2 s.t. x0 + x1 = 1 twice (once scaled), x0 >= 0.5.
    let mut p = QpProblem::<2, 3>::new(2, 2, 1).unwrap();
    p.h = [[2.0, 0.0], [0.0, 2.0]];
    p.c = [-2.0, -4.0];
    p.a = [[1.0, 1.0], [2.0, 2.0], [1.0, 0.0]];
    p.b = [1.0, 2.0, 0.5];
    let mut s = DenseQp::<2, 3>::new(QpSettings::default()).unwrap();
    assert_eq!(s.solve(&p), QpStatus::Solved);
    assert!((s.x()[0] - 0.5).abs() < 1e-14 && (s.x()[1] - 0.5).abs() < 1e-14);
    p.b[1] = 2.1;
    assert_eq!(s.solve(&p), QpStatus::PrimalInfeasible);
}

#[test]
fn bad_input_is_typed_or_status() {
    assert!(QpProblem::<2, 2>::new(3, 0, 0).is_err());
    assert!(QpProblem::<2, 2>::new(2, 1, 2).is_err());
    assert!(QpProblem::<2, 2>::new(1, 2, 0).is_err());
    let bad = QpSettings {
        feas_tol: f64::NAN,
        ..Default::default()
    };
    assert!(DenseQp::<2, 2>::new(bad).is_err());
    let mut p = QpProblem::<2, 2>::new(2, 0, 1).unwrap();
    p.h = [[1.0, 0.0], [0.0, -1.0]];
    let mut s = DenseQp::<2, 2>::new(QpSettings::default()).unwrap();
    assert_eq!(s.solve(&p), QpStatus::NonConvex);
    p.h = [[1.0, 0.0], [0.0, 1.0]];
    p.c = [f64::NAN, 0.0];
    assert_eq!(s.solve(&p), QpStatus::NonConvex);
}
