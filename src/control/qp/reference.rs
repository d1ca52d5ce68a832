//! The same QP solved by clarabel (interior point, sparse): the reference
//! our active-set solver is checked and benchmarked against. Allocates on
//! every call; not for the control tick.
use super::QpProblem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT::NonnegativeConeT,
    SupportedConeT::ZeroConeT,
};

/// Outcome of a reference solve.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSolution {
    /// clarabel's status.
    pub status: SolverStatus,
    /// Primal point (length `n`).
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
}

/// Solve `p` with clarabel at tight tolerances.
pub fn solve_clarabel<const N: usize, const M: usize>(p: &QpProblem<N, M>) -> ReferenceSolution {
    let n = p.n();
    let hrows: Vec<Vec<f64>> = (0..n).map(|i| p.h[i][..n].to_vec()).collect();
    let hp = CscMatrix::from(hrows.iter().map(|r| r.as_slice())).to_triu();
    let c: Vec<f64> = p.c[..n].to_vec();
    // Clarabel form: A x + s = b, s in cone. a x >= b  <=>  -a x + s = -b, s >= 0.
    let mut rows = Vec::with_capacity(p.m());
    let mut rhs = Vec::with_capacity(p.m());
    for i in 0..p.m() {
        let s = if i < p.n_eq() { 1.0 } else { -1.0 };
        rows.push(p.a[i][..n].iter().map(|v| s * v).collect::<Vec<f64>>());
        rhs.push(s * p.b[i]);
    }
    let a = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(rows.iter().map(|r| r.as_slice()))
    };
    let mut cones = Vec::new();
    if p.n_eq() > 0 {
        cones.push(ZeroConeT(p.n_eq()));
    }
    if p.n_ineq() > 0 {
        cones.push(NonnegativeConeT(p.n_ineq()));
    }
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        ..Default::default()
    };
    match DefaultSolver::new(&hp, &c, &a, &rhs, &cones, settings) {
        Ok(mut s) => {
            s.solve();
            let x = s.solution.x.clone();
            ReferenceSolution {
                status: s.solution.status,
                objective: p.objective(&x),
                x,
            }
        }
        Err(_) => ReferenceSolution {
            status: SolverStatus::NumericalError,
            x: vec![f64::NAN; n],
            objective: f64::NAN,
        },
    }
}
