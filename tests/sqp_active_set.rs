//! The Goldfarb-Idnani QP (`DenseActiveSet`): random strictly convex QPs
//! with equalities, two-sided inequalities and bounds agree with clarabel
//! (solution and multipliers); degenerate rows; infeasibility; warm start;
//! no allocation per solve; the SQP on it.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use proptest::prelude::*;
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::sqp::{
    certify, find_generated, ActiveSetQp, ActiveSetStatus, CscPattern, DenseActiveSet,
    GeneratedProblem, QpData, QpMethod, RowView, Solver, SqpSettings, SqpStatus,
};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// A QP in natural form with owned data.
#[derive(Debug, Clone)]
struct Qp {
    n: usize,
    /// Dense symmetric P, row-major.
    p: Vec<f64>,
    q: Vec<f64>,
    /// Dense rows (m x n, row-major); zeros are not structural.
    a: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    dl: Vec<f64>,
    du: Vec<f64>,
}

/// The owned patterns and values behind a `QpData`.
struct Owned {
    pu: CscPattern,
    pv: Vec<f64>,
    rows: RowView,
    jac: Vec<f64>,
}

impl Qp {
    fn m(&self) -> usize {
        self.lo.len()
    }
    fn owned(&self) -> Owned {
        let (n, m) = (self.n, self.m());
        let mut pe = Vec::new();
        for j in 0..n {
            for i in 0..=j {
                pe.push((i, j));
            }
        }
        let pu = CscPattern::from_entries(n, n, &pe).unwrap();
        let pv = pu.entries().map(|(i, j, _)| self.p[i * n + j]).collect();
        let mut je = Vec::new();
        for i in 0..m {
            for j in 0..n {
                if self.a[i * n + j] != 0.0 {
                    je.push((i, j));
                }
            }
        }
        let jp = CscPattern::from_entries(m, n, &je).unwrap();
        let jac = jp.entries().map(|(i, j, _)| self.a[i * n + j]).collect();
        Owned {
            rows: RowView::new(&jp),
            pu,
            pv,
            jac,
        }
    }
    fn data<'a>(&'a self, o: &'a Owned) -> QpData<'a> {
        QpData {
            pu: &o.pu,
            p: &o.pv,
            q: &self.q,
            rows: &o.rows,
            jac: &o.jac,
            lo: &self.lo,
            hi: &self.hi,
            dl: &self.dl,
            du: &self.du,
            p_changed: true,
            low_rank: None,
        }
    }
}

/// Deterministic random numbers for the generators below.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// Strictly convex, feasible (built around a feasible point), sparse rows,
/// some equalities, two-sided and one-sided inequalities, some bounds.
fn random_qp(seed: u64, n: usize, m: usize, n_eq: usize) -> Qp {
    let mut r = Lcg(seed.wrapping_mul(2654435761).wrapping_add(17));
    let g: Vec<f64> = (0..n * n).map(|_| r.range(-1.0, 1.0)).collect();
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum();
            p[i * n + j] = s + if i == j { 0.1 } else { 0.0 };
        }
    }
    let q = (0..n).map(|_| r.range(-5.0, 5.0)).collect();
    let x0: Vec<f64> = (0..n).map(|_| r.range(-1.0, 1.0)).collect();
    let mut a = vec![0.0; m * n];
    let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);
    for i in 0..m {
        for j in 0..n {
            if r.next() < 0.5 {
                a[i * n + j] = r.range(-2.0, 2.0);
            }
        }
        let v: f64 = (0..n).map(|j| a[i * n + j] * x0[j]).sum();
        if i < n_eq {
            lo[i] = v;
            hi[i] = v;
        } else {
            let kind = r.next();
            lo[i] = if kind < 0.3 {
                f64::NEG_INFINITY
            } else {
                v - r.range(0.0, 0.5)
            };
            hi[i] = if kind > 0.7 {
                f64::INFINITY
            } else {
                v + r.range(0.0, 0.5)
            };
        }
    }
    let mut dl = vec![f64::NEG_INFINITY; n];
    let mut du = vec![f64::INFINITY; n];
    for j in 0..n {
        if r.next() < 0.4 {
            dl[j] = x0[j] - r.range(0.0, 0.3);
        }
        if r.next() < 0.4 {
            du[j] = x0[j] + r.range(0.0, 0.3);
        }
    }
    Qp {
        n,
        p,
        q,
        a,
        lo,
        hi,
        dl,
        du,
    }
}

/// clarabel on the same QP: `(status, d, lam_g, lam_x)` in the SQP's sign
/// convention (`P d + q + A^T lam_g + lam_x = 0`, positive at an upper side).
fn clarabel(qp: &Qp) -> (SolverStatus, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (n, m) = (qp.n, qp.m());
    // Rows: (source index, sign, rhs); equalities first (zero cone).
    let mut rows: Vec<(usize, f64, f64)> = Vec::new();
    for i in 0..m {
        if qp.lo[i] == qp.hi[i] {
            rows.push((i, 1.0, qp.hi[i]));
        }
    }
    let n_eq = rows.len();
    for i in 0..m + n {
        let (lo, hi) = if i < m {
            (qp.lo[i], qp.hi[i])
        } else {
            (qp.dl[i - m], qp.du[i - m])
        };
        if i < m && lo == hi {
            continue;
        }
        if hi.is_finite() {
            rows.push((i, 1.0, hi));
        }
        if lo.is_finite() {
            rows.push((i, -1.0, -lo));
        }
    }
    let nr = rows.len();
    let mut ad = vec![0.0; nr * n];
    for (r, &(i, sg, _)) in rows.iter().enumerate() {
        for j in 0..n {
            ad[r * n + j] = sg
                * if i < m {
                    qp.a[i * n + j]
                } else if j == i - m {
                    1.0
                } else {
                    0.0
                };
        }
    }
    let (mut colptr, mut rowval, mut vals) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for r in 0..nr {
            if ad[r * n + j] != 0.0 {
                rowval.push(r);
                vals.push(ad[r * n + j]);
            }
        }
        colptr.push(rowval.len());
    }
    let am = CscMatrix::new(nr, n, colptr, rowval, vals);
    let (mut pc, mut pr, mut pv) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            pr.push(i);
            pv.push(qp.p[i * n + j]);
        }
        pc.push(pr.len());
    }
    let pm = CscMatrix::new(n, n, pc, pr, pv);
    let b: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let mut cones = Vec::new();
    if n_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(n_eq));
    }
    if nr > n_eq {
        cones.push(SupportedConeT::NonnegativeConeT(nr - n_eq));
    }
    let set = DefaultSettings::<f64> {
        verbose: false,
        tol_feas: 1e-12,
        tol_gap_abs: 1e-12,
        tol_gap_rel: 1e-12,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(&pm, &qp.q, &am, &b, &cones, set).unwrap();
    s.solve();
    let (mut lg, mut lx) = (vec![0.0; m], vec![0.0; n]);
    for (r, &(i, sg, _)) in rows.iter().enumerate() {
        let z = sg * s.solution.z[r];
        if i < m {
            lg[i] += z;
        } else {
            lx[i - m] += z;
        }
    }
    (s.solution.status, s.solution.x.clone(), lg, lx)
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

struct Out {
    status: ActiveSetStatus,
    iterations: u32,
    warm_hit: bool,
    d: Vec<f64>,
    lg: Vec<f64>,
    lx: Vec<f64>,
    certified: bool,
}

fn solve_with(s: &mut DenseActiveSet, qp: &Qp, o: &Owned) -> Out {
    let (n, m) = (qp.n, qp.m());
    let (mut d, mut lg, mut lx, mut r) = (vec![0.0; n], vec![0.0; m], vec![0.0; n], vec![0.0; n]);
    let data = qp.data(o);
    let rep = s.solve(&data, &mut d, &mut lg, &mut lx);
    let certified = certify(&data, &d, &lg, &lx, &mut r);
    Out {
        status: rep.status,
        iterations: rep.iterations,
        warm_hit: rep.warm_hit,
        d,
        lg,
        lx,
        certified,
    }
}

fn solve(qp: &Qp) -> Out {
    let mut s = DenseActiveSet::new(qp.n, qp.m(), 0);
    solve_with(&mut s, qp, &qp.owned())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn random_qps_agree_with_clarabel(seed in 0u64..1_000_000, n in 1usize..12, mf in 0usize..25, eqf in 0usize..4) {
        let m = mf.min(2 * n + 3);
        let n_eq = eqf.min(m).min(n / 2);
        let qp = random_qp(seed, n, m, n_eq);
        let (st, d, lg, lx) = clarabel(&qp);
        prop_assume!(st == SolverStatus::Solved);
        let o = solve(&qp);
        prop_assert_eq!(o.status, ActiveSetStatus::Solved);
        prop_assert!(o.certified, "not certified");
        prop_assert!(close(&o.d, &d, 1e-6), "d {:?} vs clarabel {:?}", o.d, d);
        // Multipliers are unique only where the active gradients are
        // independent (LICQ); otherwise the certificate above is the check.
        if licq_holds(&qp, &d) {
            prop_assert!(close(&o.lg, &lg, 1e-5), "lam_g {:?} vs clarabel {:?}", o.lg, lg);
            prop_assert!(close(&o.lx, &lx, 1e-5), "lam_x {:?} vs clarabel {:?}", o.lx, lx);
        }
    }
}

/// True when the gradients of the constraints active at `d` (rows at a side,
/// bounds at a side; 1e-7 absolute) are linearly independent.
fn licq_holds(qp: &Qp, d: &[f64]) -> bool {
    let (n, m) = (qp.n, qp.m());
    let at = |v: f64, lo: f64, hi: f64| (v - lo).abs() <= 1e-7 || (v - hi).abs() <= 1e-7;
    let mut grads: Vec<Vec<f64>> = Vec::new();
    for i in 0..m {
        let row = &qp.a[i * n..(i + 1) * n];
        let v: f64 = row.iter().zip(d).map(|(a, x)| a * x).sum();
        if at(v, qp.lo[i], qp.hi[i]) {
            grads.push(row.to_vec());
        }
    }
    for j in 0..n {
        if at(d[j], qp.dl[j], qp.du[j]) {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            grads.push(e);
        }
    }
    // Modified Gram-Schmidt: a gradient left with (relatively) nothing after
    // removing the others' span makes the set dependent.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for mut g in grads {
        let norm0 = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        for b in &basis {
            let dot: f64 = g.iter().zip(b).map(|(x, y)| x * y).sum();
            g.iter_mut().zip(b).for_each(|(x, y)| *x -= dot * y);
        }
        let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= 1e-6 * norm0.max(1e-300) {
            return false;
        }
        g.iter_mut().for_each(|x| *x /= norm);
        basis.push(g);
    }
    true
}

/// min 0.5 |d|^2 - 2 d0 - 2 d1 with given rows.
fn small(a: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>) -> Qp {
    Qp {
        n: 2,
        p: vec![1.0, 0.0, 0.0, 1.0],
        q: vec![-2.0, -2.0],
        a,
        lo,
        hi,
        dl: vec![f64::NEG_INFINITY; 2],
        du: vec![f64::INFINITY; 2],
    }
}

#[test]
fn duplicate_rows_share_their_multiplier() {
    let inf = f64::INFINITY;
    // d0 + d1 <= 1, twice: solution (0.5, 0.5), total multiplier 1.5.
    let qp = small(vec![1.0, 1.0, 1.0, 1.0], vec![-inf, -inf], vec![1.0, 1.0]);
    let o = solve(&qp);
    assert_eq!(o.status, ActiveSetStatus::Solved);
    assert!(o.certified);
    assert!(close(&o.d, &[0.5, 0.5], 1e-12));
    assert!((o.lg[0] + o.lg[1] - 1.5).abs() < 1e-12, "{:?}", o.lg);
    assert!(o.lg.iter().all(|&l| l >= 0.0));
}

#[test]
fn dependent_consistent_equalities_are_skipped() {
    // d0 = 1, d1 = 0, d0 + d1 = 1 (dependent, consistent).
    let qp = small(
        vec![1.0, 0.0, 0.0, 1.0, 1.0, 1.0],
        vec![1.0, 0.0, 1.0],
        vec![1.0, 0.0, 1.0],
    );
    let o = solve(&qp);
    assert_eq!(o.status, ActiveSetStatus::Solved);
    assert!(o.certified);
    assert!(close(&o.d, &[1.0, 0.0], 1e-12));
}

#[test]
fn infeasible_qps_say_so() {
    let inf = f64::INFINITY;
    // d0 >= 1 and d0 <= 0 as two rows.
    let o = solve(&small(
        vec![1.0, 0.0, 1.0, 0.0],
        vec![1.0, -inf],
        vec![inf, 0.0],
    ));
    assert_eq!(o.status, ActiveSetStatus::Infeasible);
    // Dependent, inconsistent equalities: d0 = 1, 2 d0 = 3.
    let o = solve(&small(
        vec![1.0, 0.0, 2.0, 0.0],
        vec![1.0, 3.0],
        vec![1.0, 3.0],
    ));
    assert_eq!(o.status, ActiveSetStatus::Infeasible);
    // A row against a bound: d0 + d1 >= 3 with d <= 1.
    let mut qp = small(vec![1.0, 1.0], vec![3.0], vec![inf]);
    qp.du = vec![1.0, 1.0];
    assert_eq!(solve(&qp).status, ActiveSetStatus::Infeasible);
}

#[test]
fn an_indefinite_hessian_is_refused() {
    let mut qp = small(vec![], vec![], vec![]);
    qp.p = vec![1.0, 0.0, 0.0, -1.0];
    assert_eq!(solve(&qp).status, ActiveSetStatus::NotConvex);
}

#[test]
fn warm_start_from_the_exact_active_set_adds_nothing() {
    let qp = random_qp(7, 10, 18, 2);
    let o = qp.owned();
    let mut s = DenseActiveSet::new(qp.n, qp.m(), 0);
    let cold = solve_with(&mut s, &qp, &o);
    assert_eq!(cold.status, ActiveSetStatus::Solved);
    assert!(
        cold.iterations > 2,
        "the test needs a nontrivial active set"
    );
    let warm = solve_with(&mut s, &qp, &o);
    assert_eq!(warm.iterations, 0);
    assert!(warm.warm_hit && warm.certified);
    assert!(close(&warm.d, &cold.d, 1e-12) && close(&warm.lg, &cold.lg, 1e-10));
    // A slightly moved linear term keeps the active set: still nothing added.
    let mut moved = qp.clone();
    moved.q.iter_mut().for_each(|v| *v += 1e-6);
    let w2 = solve_with(&mut s, &moved, &o);
    assert_eq!((w2.iterations, w2.warm_hit), (0, true));
    // Seeded from the multipliers (an SQP warm start) the same.
    let mut fresh = DenseActiveSet::new(qp.n, qp.m(), 0);
    fresh.seed(&cold.lg, &cold.lx);
    let seeded = solve_with(&mut fresh, &qp, &o);
    assert_eq!(seeded.iterations, 0);
    assert!(close(&seeded.d, &cold.d, 1e-12));
}

#[test]
fn a_wrong_warm_start_is_repaired() {
    let qp = random_qp(11, 8, 16, 1);
    let o = qp.owned();
    let (_, d, lg, _) = clarabel(&qp);
    let mut s = DenseActiveSet::new(qp.n, qp.m(), 0);
    // Every row and bound side claimed active: most must leave again.
    let all_g: Vec<f64> = (0..qp.m())
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    s.seed(&all_g, &vec![1.0; qp.n]);
    let out = solve_with(&mut s, &qp, &o);
    assert_eq!(out.status, ActiveSetStatus::Solved);
    assert!(out.certified && close(&out.d, &d, 1e-6) && close(&out.lg, &lg, 1e-5));
}

#[test]
fn a_solve_allocates_nothing() {
    let qp = random_qp(3, 12, 20, 2);
    let o = qp.owned();
    let mut s = DenseActiveSet::new(qp.n, qp.m(), 0);
    let (mut d, mut lg, mut lx) = (vec![0.0; qp.n], vec![0.0; qp.m()], vec![0.0; qp.n]);
    let data = qp.data(&o);
    s.solve(&data, &mut d, &mut lg, &mut lx); // warm-up
    s.seed(&[0.0; 20], &[0.0; 12]);
    let before = thread_allocations();
    for _ in 0..3 {
        s.solve(&data, &mut d, &mut lg, &mut lx);
    }
    s.seed(&lg.clone(), &lx.clone());
    let before2 = thread_allocations();
    s.solve(&data, &mut d, &mut lg, &mut lx);
    assert_eq!(thread_allocations() - before2, 0);
    assert!(before2 - before <= 2, "only the two clones above allocate");
}

/// The SQP with the active-set QP on a nonconvex NLP agrees with the
/// clarabel-only SQP and reports its QP use.
#[test]
fn the_sqp_answers_its_qps_with_the_active_set_method() {
    // HS071: min x0 x3 (x0 + x1 + x2) + x2, x0 x1 x2 x3 >= 25, |x|^2 = 40.
    let build = || GeneratedProblem::new(find_generated("hs071").unwrap());
    let mut res = Vec::new();
    for method in [QpMethod::Clarabel, QpMethod::DenseActiveSet] {
        let set = SqpSettings::default()
            .hessian(seawalk::sqp::HessianMode::Bfgs)
            .qp_method(method);
        let mut s = Solver::new(build(), set).unwrap();
        let r = s.solve().clone();
        assert_eq!(r.status, SqpStatus::Solved, "{method:?}");
        assert_eq!(r.qp.method, method);
        res.push(r);
    }
    assert!((res[0].f - 17.0140173).abs() < 1e-6 && (res[1].f - 17.0140173).abs() < 1e-6);
    assert!(close(&res[1].x, &res[0].x, 1e-6));
    assert!(close(&res[1].lambda_g, &res[0].lambda_g, 1e-4));
    let q = res[1].qp;
    assert_eq!(res[0].qp.active_set_solves, 0);
    assert!(q.active_set_solves > 0 && q.active_set_solves + q.fallbacks == q.solves);
    assert!(
        q.warm_hits > 0,
        "consecutive SQP iterations share their active set"
    );
}
