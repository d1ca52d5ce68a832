//! The sparse active-set QP (`seawalk::sqp::SparseQp`) against clarabel,
//! solved independently here: random sparse strictly convex QPs with
//! equalities, two-sided inequalities and bounds (solution and
//! multipliers), subproblems of the generated scaling families, warm
//! starts, infeasible and unbounded QPs, and rejected input.
#![allow(clippy::needless_range_loop)]
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use seawalk::sqp::{
    find_generated, CscPattern, GeneratedProblem, Problem, SparseQp, SparseQpError,
    SparseQpSettings, SparseQpStatus,
};

const INF: f64 = f64::INFINITY;

/// A QP in the general form `l <= A x <= u`.
struct Qp {
    p: CscPattern,
    pv: Vec<f64>,
    q: Vec<f64>,
    a: CscPattern,
    av: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
}

/// xorshift64*: reproducible data from a seed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
    fn below(&mut self, k: usize) -> usize {
        ((self.next() * k as f64) as usize).min(k - 1)
    }
}

/// A random sparse QP, feasible by construction (every row holds at a
/// random point), strictly convex (`P = B^T B + 0.1 I`, B sparse), with
/// a linear term large enough to make many rows active.
fn random_qp(seed: u64, n: usize) -> Qp {
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    // P = B^T B + 0.1 I with B having 2 entries per row.
    let mut dense = vec![0.0; n * n];
    for _ in 0..n {
        let (i, j) = (rng.below(n), rng.below(n));
        let (bi, bj) = (rng.sym(), rng.sym());
        dense[i + n * i] += bi * bi;
        dense[j + n * j] += bj * bj;
        dense[i + n * j] += bi * bj;
        dense[j + n * i] += bi * bj;
    }
    let mut pe = Vec::new();
    let mut pv_of = Vec::new();
    for j in 0..n {
        dense[j + n * j] += 0.1;
        for i in 0..=j {
            if dense[i + n * j] != 0.0 {
                pe.push((i, j));
                pv_of.push(dense[i + n * j]);
            }
        }
    }
    let p = CscPattern::from_entries(n, n, &pe).unwrap();
    let mut pv = vec![0.0; p.nnz()];
    for (k, &(i, j)) in pe.iter().enumerate() {
        pv[p.find(i, j).unwrap()] = pv_of[k];
    }
    let xf: Vec<f64> = (0..n).map(|_| rng.sym()).collect();
    let (meq, mineq) = (n / 4, n / 2);
    let mut ae = Vec::new();
    let mut vals = Vec::new();
    let (mut l, mut u) = (Vec::new(), Vec::new());
    for r in 0..meq + mineq {
        let mut ax = 0.0;
        let mut cols: Vec<usize> = (0..3).map(|_| rng.below(n)).collect();
        cols.sort();
        cols.dedup();
        for &c in &cols {
            let v = rng.sym();
            ae.push((r, c));
            vals.push(v);
            ax += v * xf[c];
        }
        if r < meq {
            l.push(ax);
            u.push(ax);
        } else {
            match rng.below(3) {
                0 => {
                    l.push(ax - rng.next());
                    u.push(INF);
                }
                1 => {
                    l.push(-INF);
                    u.push(ax + rng.next());
                }
                _ => {
                    l.push(ax - rng.next());
                    u.push(ax + rng.next());
                }
            }
        }
    }
    // Bounds on about half of the variables, as rows.
    let mut r = meq + mineq;
    for j in 0..n {
        if rng.next() < 0.5 {
            ae.push((r, j));
            vals.push(1.0);
            l.push(xf[j] - 0.5 * rng.next());
            u.push(xf[j] + 0.5 * rng.next());
            r += 1;
        }
    }
    let a = CscPattern::from_entries(r, n, &ae).unwrap();
    let mut av = vec![0.0; a.nnz()];
    for (k, &(i, j)) in ae.iter().enumerate() {
        av[a.find(i, j).unwrap()] = vals[k];
    }
    let q = (0..n).map(|_| 5.0 * rng.sym()).collect();
    Qp {
        p,
        pv,
        q,
        a,
        av,
        l,
        u,
    }
}

/// clarabel on the same QP (cone form built here), returning `(x, y)` with
/// `P x + q + A^T y = 0`.
fn clarabel_solve(qp: &Qp) -> (SolverStatus, Vec<f64>, Vec<f64>) {
    let (n, r) = (qp.q.len(), qp.l.len());
    let mut rows: Vec<(usize, f64)> = (0..r)
        .filter(|&k| qp.l[k] == qp.u[k])
        .map(|k| (k, 1.0))
        .collect();
    let nz = rows.len();
    for k in 0..r {
        if qp.l[k] != qp.u[k] {
            if qp.u[k].is_finite() {
                rows.push((k, 1.0));
            }
            if qp.l[k].is_finite() {
                rows.push((k, -1.0));
            }
        }
    }
    let mut e = Vec::new();
    let mut v = Vec::new();
    for (c, &(k, s)) in rows.iter().enumerate() {
        for (i, j, pos) in qp.a.entries() {
            if i == k {
                e.push((c, j));
                v.push(s * qp.av[pos]);
            }
        }
    }
    let ac = CscPattern::from_entries(rows.len(), n, &e).unwrap();
    let mut acv = vec![0.0; ac.nnz()];
    for (t, &(i, j)) in e.iter().enumerate() {
        acv[ac.find(i, j).unwrap()] = v[t];
    }
    let b: Vec<f64> = rows
        .iter()
        .map(|&(k, s)| if s > 0.0 { qp.u[k] } else { -qp.l[k] })
        .collect();
    let pm = CscMatrix::new(
        n,
        n,
        qp.p.colptr().to_vec(),
        qp.p.rowval().to_vec(),
        qp.pv.clone(),
    );
    let am = CscMatrix::new(
        rows.len(),
        n,
        ac.colptr().to_vec(),
        ac.rowval().to_vec(),
        acv,
    );
    let mut cones = vec![];
    if nz > 0 {
        cones.push(SupportedConeT::ZeroConeT(nz));
    }
    if rows.len() > nz {
        cones.push(SupportedConeT::NonnegativeConeT(rows.len() - nz));
    }
    let set = DefaultSettings {
        verbose: false,
        tol_feas: 1e-11,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(&pm, &qp.q, &am, &b, &cones, set).unwrap();
    s.solve();
    let mut y = vec![0.0; r];
    for (c, &(k, sg)) in rows.iter().enumerate() {
        y[k] += sg * s.solution.z[c];
    }
    (s.solution.status, s.solution.x.clone(), y)
}

fn sparse(qp: &Qp, set: SparseQpSettings) -> SparseQp {
    let mut s = SparseQp::new(qp.p.clone(), qp.a.clone(), &qp.l, &qp.u, set).unwrap();
    s.update_p(&qp.pv);
    s.update_a(&qp.av);
    s.update_q(&qp.q);
    s
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// The active-set method alone (no fallback) on 60 random sparse QPs:
/// whenever it reports `Solved` it has clarabel's solution and
/// multipliers. General random QPs (random coupling, up to n active rows)
/// are not the M-matrix-like systems PDAS is made for: it solves about a
/// third of them cold (20/60 measured), the rest go to the fallback; with
/// the fallback (clarabel, then an active-set pass from its active set)
/// every one agrees with clarabel to 1e-6.
#[test]
fn agrees_with_clarabel_on_random_sparse_qps() {
    let (mut alone, total) = (0, 60);
    for seed in 0..total as u64 {
        let n = 4 + (seed as usize * 37) % 76;
        let qp = random_qp(seed, n);
        let (st, xc, yc) = clarabel_solve(&qp);
        assert_eq!(st, SolverStatus::Solved, "seed {seed}");
        for fallback in [false, true] {
            let mut s = sparse(&qp, SparseQpSettings::default().fallback(fallback));
            let status = s.solve();
            if !fallback && status != SparseQpStatus::Solved {
                continue;
            }
            assert_eq!(
                status,
                SparseQpStatus::Solved,
                "seed {seed}: {:?}",
                s.info()
            );
            alone += usize::from(!fallback);
            let (dx, dy) = (rel_diff(s.x(), &xc), rel_diff(s.y(), &yc));
            assert!(
                dx < 1e-6 && dy < 1e-6,
                "seed {seed} n {n} fallback {fallback}: x {dx:.1e} y {dy:.1e}"
            );
        }
    }
    eprintln!("active set alone: {alone}/{total}");
    assert!(
        alone * 4 >= total,
        "active set alone solved only {alone}/{total}"
    );
}

/// Solve the 60 random QPs with `set`: each must end solved at clarabel's
/// solution and multipliers; then `check(seed, solver)`.
fn for_random_qps(set: SparseQpSettings, mut check: impl FnMut(u64, &mut SparseQp)) {
    for seed in 0..60u64 {
        let n = 4 + (seed as usize * 37) % 76;
        let qp = random_qp(seed, n);
        let (_, xc, yc) = clarabel_solve(&qp);
        let mut s = sparse(&qp, set.clone());
        let status = s.solve();
        assert_eq!(
            status,
            SparseQpStatus::Solved,
            "seed {seed}: {:?}",
            s.info()
        );
        let (dx, dy) = (rel_diff(s.x(), &xc), rel_diff(s.y(), &yc));
        assert!(
            dx < 1e-6 && dy < 1e-6,
            "seed {seed} n {n}: x {dx:.1e} y {dy:.1e}"
        );
        check(seed, &mut s);
    }
}

/// The augmented Lagrangian repair on the same 60 random QPs, the
/// active-set iteration cut to one working set so that it fails on nearly
/// every one (no fallback): every QP ends solved, at clarabel's solution
/// and multipliers.
#[test]
fn the_repair_solves_what_the_active_set_cannot() {
    let mut repaired = 0;
    let set = SparseQpSettings::default()
        .fallback(false)
        .max_iter(1)
        .interior_after(0);
    for_random_qps(set, |_, s| repaired += usize::from(s.info().repaired));
    eprintln!("repaired: {repaired}/60");
    assert!(repaired >= 50, "only {repaired}/60 went to the repair");
}

/// The interior-point stage on the same 60 random QPs, the active-set
/// iteration cut to one working set before it: every QP ends solved at
/// clarabel's solution and multipliers, without the augmented Lagrangian
/// repair, most through the interior point (certified as it stands or
/// polished by the active set on the face it identifies).
#[test]
fn the_interior_point_stage_solves_what_the_active_set_cannot() {
    let (mut interior, mut polished) = (0, 0);
    let set = SparseQpSettings::default()
        .fallback(false)
        .max_iter(40)
        .interior_after(1);
    for_random_qps(set, |seed, s| {
        let info = *s.info();
        assert!(!info.repaired, "seed {seed}: went to the repair: {info:?}");
        interior += usize::from(info.interior);
        polished += usize::from(info.polished);
        // Solved again from its own answer: the warm start it leaves is
        // the solution's active set (one factorisation).
        assert_eq!(s.solve(), SparseQpStatus::Solved, "seed {seed}: re-solve");
        assert!(s.info().iterations <= 2, "seed {seed}: {:?}", s.info());
    });
    eprintln!("interior point: {interior}/60, polished {polished}");
    assert!(
        interior >= 50,
        "only {interior}/60 reached the interior point"
    );
}

#[test]
fn warm_start_from_the_exact_active_set_takes_one_step() {
    let qp = random_qp(7, 60);
    let mut s = sparse(&qp, SparseQpSettings::default());
    assert_eq!(s.solve(), SparseQpStatus::Solved);
    let cold = *s.info();
    assert!(cold.iterations > 1, "cold start: {cold:?}");
    let x1 = s.x().to_vec();
    // Same data: one linear solve, on the kept factorisation if the cold
    // answer came from a working set (the interior point's, unpolished,
    // leaves its own factorisation: one more), then on that one.
    assert_eq!(s.solve(), SparseQpStatus::Solved);
    let fresh = u32::from(cold.interior && !cold.polished);
    assert_eq!((s.info().iterations, s.info().factorisations), (1, fresh));
    assert!(rel_diff(s.x(), &x1) < 1e-8);
    let x1 = s.x().to_vec();
    assert_eq!(s.solve(), SparseQpStatus::Solved);
    assert_eq!((s.info().iterations, s.info().factorisations), (1, 0));
    assert!(!s.info().fallback);
    assert!(rel_diff(s.x(), &x1) < 1e-12);
    // A slightly different P and q with the same active set: one
    // iteration, one factorisation.
    let pv: Vec<f64> = qp.pv.iter().map(|v| v * (1.0 + 1e-6)).collect();
    s.update_p(&pv);
    let q: Vec<f64> = qp.q.iter().map(|v| v + 1e-7).collect();
    s.update_q(&q);
    assert_eq!(s.solve(), SparseQpStatus::Solved);
    assert_eq!((s.info().iterations, s.info().factorisations), (1, 1));
    assert_eq!(s.info().changes, 0);
    // Seeded from clarabel's multipliers: one step as well.
    let (_, _, yc) = clarabel_solve(&qp);
    let mut t = sparse(&qp, SparseQpSettings::default().fallback(false));
    t.warm_start_multipliers(&yc, 1e-7);
    assert_eq!(t.solve(), SparseQpStatus::Solved);
    assert_eq!(t.info().iterations, 1);
}

/// `x0 + x1 >= 2`, `x0 <= 0.5`, `x1 <= 0.5`: no feasible point.
fn infeasible() -> Qp {
    let p = CscPattern::from_entries(2, 2, &[(0, 0), (1, 1)]).unwrap();
    let a = CscPattern::from_entries(3, 2, &[(0, 0), (0, 1), (1, 0), (2, 1)]).unwrap();
    Qp {
        p,
        pv: vec![1.0, 1.0],
        q: vec![0.0, 0.0],
        a,
        av: vec![1.0, 1.0, 1.0, 1.0],
        l: vec![2.0, -INF, -INF],
        u: vec![INF, 0.5, 0.5],
    }
}

#[test]
fn an_infeasible_qp_returns_a_status_never_a_solution() {
    let qp = infeasible();
    let mut s = sparse(&qp, SparseQpSettings::default());
    assert_eq!(s.solve(), SparseQpStatus::PrimalInfeasible);
    assert!(s.info().fallback);
    let mut t = sparse(&qp, SparseQpSettings::default().fallback(false));
    let st = t.solve();
    assert!(
        matches!(
            st,
            SparseQpStatus::MaxIterations | SparseQpStatus::NumericalError
        ),
        "{st:?}"
    );
}

#[test]
fn an_unbounded_qp_is_dual_infeasible() {
    // min -x0 + 0.5 x1^2, x0 >= 0: unbounded along x0.
    let p = CscPattern::from_entries(2, 2, &[(1, 1)]).unwrap();
    let a = CscPattern::from_entries(1, 2, &[(0, 0)]).unwrap();
    let mut s = SparseQp::new(p, a, &[0.0], &[INF], SparseQpSettings::default()).unwrap();
    s.update_p(&[1.0]);
    s.update_a(&[1.0]);
    s.update_q(&[-1.0, 0.0]);
    assert_eq!(s.solve(), SparseQpStatus::DualInfeasible);
}

#[test]
fn bad_input_is_a_typed_error() {
    let lower = CscPattern::from_entries(2, 2, &[(0, 0), (1, 0), (1, 1)]).unwrap();
    let a = CscPattern::from_entries(1, 2, &[(0, 0)]).unwrap();
    let set = SparseQpSettings::default();
    let e = SparseQp::new(lower, a.clone(), &[0.0], &[1.0], set.clone()).unwrap_err();
    assert!(
        matches!(
            e,
            SparseQpError::Pattern {
                matrix: "P",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let p = CscPattern::from_entries(2, 2, &[(0, 0)]).unwrap();
    let e = SparseQp::new(p.clone(), a.clone(), &[1.0], &[0.0], set.clone()).unwrap_err();
    assert!(e.to_string().contains("inconsistent bounds"), "{e}");
    let e = SparseQp::new(p.clone(), a.clone(), &[0.0], &[1.0], set.clone().tol(0.0)).unwrap_err();
    assert!(
        matches!(e, SparseQpError::InvalidSetting { field: "tol", .. }),
        "{e}"
    );
    let e = SparseQp::new(p, a, &[0.0], &[1.0], set.refine_tol(1e-3)).unwrap_err();
    assert!(
        matches!(
            e,
            SparseQpError::InvalidSetting {
                field: "refine_tol",
                ..
            }
        ),
        "{e}"
    );
}

/// The QP subproblem of a generated scaling family at its starting point
/// and at a perturbed one: the problem's own Jacobian and bounds, and
/// `P = I + |H|`-diagonal-dominant from the exact Hessian's pattern (so
/// it is strictly convex with the family's coupling structure).
fn family_subproblem(name: &str, shift: f64) -> Qp {
    let d = find_generated(name).unwrap_or_else(|| panic!("{name} is generated"));
    let mut prob = GeneratedProblem::new(d);
    let (n, m) = (prob.n(), prob.m());
    let mut x = vec![0.0; n];
    prob.initial_point(&mut x);
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    prob.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    for j in 0..n {
        x[j] = (x[j] + shift * ((j * 7919 % 13) as f64 / 13.0 - 0.5)).clamp(xl[j], xu[j]);
    }
    let mut g = vec![0.0; m];
    prob.constraints(&x, &mut g);
    let mut grad = vec![0.0; n];
    prob.gradient(&x, &mut grad);
    let jp = prob.jacobian_pattern();
    let mut jv = vec![0.0; jp.nnz()];
    prob.jacobian(&x, &mut jv);
    let hp = prob.hessian_pattern();
    let mut hv = vec![0.0; hp.nnz()];
    let lam: Vec<f64> = (0..m).map(|i| 0.1 * (i % 3) as f64).collect();
    prob.hessian(&x, 1.0, &lam, &mut hv);
    // Upper triangle of H (lower given), made diagonally dominant.
    let mut ent: Vec<(usize, usize)> = (0..n).map(|j| (j, j)).collect();
    ent.extend(hp.entries().map(|(i, j, _)| (j, i)));
    let p = CscPattern::from_entries(n, n, &ent).unwrap();
    let mut pv = vec![0.0; p.nnz()];
    let mut rowsum = vec![1.0; n];
    for (i, j, k) in hp.entries() {
        if i != j {
            pv[p.find(j, i).unwrap()] += hv[k];
            rowsum[i] += hv[k].abs();
            rowsum[j] += hv[k].abs();
        }
    }
    for j in 0..n {
        pv[p.find(j, j).unwrap()] += rowsum[j];
    }
    // Rows: constraints with a finite side, then bounded variables.
    let mut ae = Vec::new();
    let mut av_of = Vec::new();
    let (mut l, mut u) = (Vec::new(), Vec::new());
    let mut row_of = vec![usize::MAX; m];
    for i in 0..m {
        if gl[i].is_finite() || gu[i].is_finite() {
            row_of[i] = l.len();
            l.push(gl[i] - g[i]);
            u.push(gu[i] - g[i]);
        }
    }
    for (i, j, k) in jp.entries() {
        if row_of[i] != usize::MAX {
            ae.push((row_of[i], j));
            av_of.push(jv[k]);
        }
    }
    for j in 0..n {
        if xl[j] > -1e19 || xu[j] < 1e19 {
            ae.push((l.len(), j));
            av_of.push(1.0);
            l.push(if xl[j] > -1e19 { xl[j] - x[j] } else { -INF });
            u.push(if xu[j] < 1e19 { xu[j] - x[j] } else { INF });
        }
    }
    let a = CscPattern::from_entries(l.len(), n, &ae).unwrap();
    let mut av = vec![0.0; a.nnz()];
    for (t, &(i, j)) in ae.iter().enumerate() {
        av[a.find(i, j).unwrap()] += av_of[t];
    }
    Qp {
        p,
        pv,
        q: grad,
        a,
        av,
        l,
        u,
    }
}

#[test]
fn scaling_family_subproblems_agree_with_clarabel() {
    for name in [
        "double_integrator_n30",
        "double_integrator_n100",
        "hanging_chain_n30",
        "hanging_chain_n100",
    ] {
        for shift in [0.0, 0.3] {
            let qp = family_subproblem(name, shift);
            let (st, xc, yc) = clarabel_solve(&qp);
            if st != SolverStatus::Solved {
                // An inconsistent linearisation: ours must say so too.
                let mut s = sparse(&qp, SparseQpSettings::default());
                assert!(
                    !s.solve().is_solved(),
                    "{name} shift {shift}: clarabel {st:?}"
                );
                continue;
            }
            let mut s = sparse(&qp, SparseQpSettings::default().fallback(false));
            assert_eq!(
                s.solve(),
                SparseQpStatus::Solved,
                "{name} {shift}: {:?}",
                s.info()
            );
            assert!(
                rel_diff(s.x(), &xc) < 1e-6,
                "{name} {shift}: x {}",
                rel_diff(s.x(), &xc)
            );
            assert!(
                rel_diff(s.y(), &yc) < 1e-6,
                "{name} {shift}: y {}",
                rel_diff(s.y(), &yc)
            );
        }
    }
}

/// A low-rank term for `random_qp`'s `P` (smallest eigenvalue >= 0.1):
/// three positive columns and two negative ones of squared norm 0.02, so
/// `P - sum_neg l l^T` stays positive definite (the lifting's condition).
fn low_rank_term(seed: u64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) | 1);
    let sign = [1.0, 1.0, 1.0, -1.0, -1.0];
    let mut cols = vec![0.0; n * sign.len()];
    for (c, &sg) in sign.iter().enumerate() {
        let l = &mut cols[c * n..(c + 1) * n];
        l.iter_mut().for_each(|v| *v = rng.sym());
        if sg < 0.0 {
            let norm2: f64 = l.iter().map(|v| v * v).sum();
            let f = (0.02 / norm2).sqrt();
            l.iter_mut().for_each(|v| *v *= f);
        }
    }
    (cols, sign.to_vec())
}

/// The same QP with `P + sum_i sign_i l_i l_i^T` as one dense upper `P`.
fn with_dense_low_rank(qp: &Qp, cols: &[f64], sign: &[f64]) -> Qp {
    let n = qp.q.len();
    let mut dense = vec![0.0; n * n];
    for (i, j, k) in qp.p.entries() {
        dense[i + n * j] += qp.pv[k];
    }
    for (c, &sg) in sign.iter().enumerate() {
        let l = &cols[c * n..(c + 1) * n];
        for j in 0..n {
            for i in 0..=j {
                dense[i + n * j] += sg * l[i] * l[j];
            }
        }
    }
    let e: Vec<(usize, usize)> = (0..n).flat_map(|j| (0..=j).map(move |i| (i, j))).collect();
    let p = CscPattern::from_entries(n, n, &e).unwrap();
    let pv = p.entries().map(|(i, j, _)| dense[i + n * j]).collect();
    Qp {
        p,
        pv,
        q: qp.q.clone(),
        a: qp.a.clone(),
        av: qp.av.clone(),
        l: qp.l.clone(),
        u: qp.u.clone(),
    }
}

/// The L-BFGS lifting: `P` sparse plus a low-rank term with positive and
/// negative columns, held as extra KKT slots, gives clarabel's solution
/// of the same QP with the dense `P + sum sign l l^T` (1e-6), whenever the
/// active set (alone, no fallback: it cannot take the term) reports
/// solved; and the low-rank term changes the solution (it is not ignored).
#[test]
fn low_rank_slots_solve_the_qp_with_the_dense_hessian() {
    let (mut solved, total) = (0, 30);
    for seed in 0..total as u64 {
        let n = 6 + (seed as usize * 29) % 50;
        let qp = random_qp(seed, n);
        let (cols, sign) = low_rank_term(seed, n);
        let dq = with_dense_low_rank(&qp, &cols, &sign);
        let (st, xc, yc) = clarabel_solve(&dq);
        assert_eq!(st, SolverStatus::Solved, "seed {seed}");
        let set = SparseQpSettings::default().fallback(false);
        let mut s =
            SparseQp::with_low_rank(qp.p.clone(), qp.a.clone(), &qp.l, &qp.u, &sign, set).unwrap();
        s.update_p(&qp.pv);
        s.update_a(&qp.av);
        s.update_q(&qp.q);
        s.update_low_rank(&cols);
        if s.solve() != SparseQpStatus::Solved {
            continue;
        }
        solved += 1;
        let (dx, dy) = (rel_diff(s.x(), &xc), rel_diff(s.y(), &yc));
        assert!(
            dx < 1e-6 && dy < 1e-6,
            "seed {seed} n {n}: x {dx:.1e} y {dy:.1e}"
        );
        let (_, x0, _) = clarabel_solve(&qp);
        assert!(
            rel_diff(&x0, &xc) > 1e-4,
            "seed {seed}: term without effect"
        );
    }
    eprintln!("lifted active set solved {solved}/{total}");
    assert!(solved * 4 >= total, "solved only {solved}/{total}");
}

#[test]
fn a_low_rank_term_with_the_clarabel_fallback_is_rejected() {
    let qp = random_qp(1, 8);
    let (_, sign) = low_rank_term(1, 8);
    let e = SparseQp::with_low_rank(
        qp.p.clone(),
        qp.a.clone(),
        &qp.l,
        &qp.u,
        &sign,
        SparseQpSettings::default(),
    );
    assert!(matches!(e, Err(SparseQpError::Setup(_))));
}
