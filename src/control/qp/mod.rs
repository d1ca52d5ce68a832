//! Small dense strictly convex QP solver for the force distribution (20)-(21).
//!
//! Problem, with `n <= N` variables and `n_eq + n_ineq <= M` constraint rows:
//!
//! ```text
//! min  1/2 x^T H x + c^T x
//! s.t. a_i^T x  = b_i   (i < n_eq)
//!      a_i^T x >= b_i   (n_eq <= i < n_eq + n_ineq)
//! ```
//!
//! `H` must be symmetric positive definite. The method is the dual active-set
//! method of Goldfarb and Idnani, the crate's one implementation
//! (`util::active_set`, shared with the planner's and the SQP's QPs): it
//! starts at the unconstrained minimiser and adds violated constraints one
//! at a time, so it needs no feasible start and it proves infeasibility
//! when a violated constraint cannot be added.
//!
//! ## Memory allocation
//! The problem is a fixed-size array ([`QpProblem`], sizes as const
//! generics chosen by the caller); [`DenseQp::new`] allocates the solver's
//! workspace once, and [`DenseQp::solve`] allocates nothing (the control
//! tick's allocation test counts it).
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
mod reference;
mod solver;

pub use reference::{solve_clarabel, ReferenceSolution};
pub use solver::DenseQp;

use thiserror::Error;

/// Misuse of the QP API (caught when the problem or solver is set up).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QpError {
    /// A dimension exceeds the compile-time capacity.
    #[error("qp: {field} = {got} exceeds the capacity {capacity}")]
    TooLarge {
        /// Which dimension.
        field: &'static str,
        /// Requested size.
        got: usize,
        /// Compile-time capacity.
        capacity: usize,
    },
    /// An equality count larger than the number of variables.
    #[error("qp: {n_eq} equality rows for {n} variables")]
    TooManyEqualities {
        /// Requested equality rows.
        n_eq: usize,
        /// Variables.
        n: usize,
    },
    /// A setting out of its admissible range.
    #[error("qp settings: {field} = {value} ({reason})")]
    BadSetting {
        /// Setting name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
}

/// How a solve ended. Only [`QpStatus::Solved`] leaves a valid optimum in
/// the solver; every other status leaves the last iterate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal to the tolerances: every constraint satisfied, multipliers of
    /// the inequalities non-negative.
    Solved,
    /// No point satisfies all constraints (a violated constraint is linearly
    /// dependent on active ones with no multiplier that can be released).
    PrimalInfeasible,
    /// The iteration limit was hit.
    MaxIterations,
    /// `H` is not positive definite, or data are not finite.
    NonConvex,
}

impl From<crate::util::active_set::Status> for QpStatus {
    /// The core's status in the small QPs' terms (non-finite data count as
    /// not convex: no usable optimum, not infeasibility).
    fn from(s: crate::util::active_set::Status) -> Self {
        use crate::util::active_set::Status;
        match s {
            Status::Solved => QpStatus::Solved,
            Status::Infeasible => QpStatus::PrimalInfeasible,
            Status::MaxIterations => QpStatus::MaxIterations,
            Status::NotConvex | Status::NumericalError => QpStatus::NonConvex,
        }
    }
}

impl QpStatus {
    /// True when the problem has no feasible point.
    pub fn is_infeasible(&self) -> bool {
        matches!(self, QpStatus::PrimalInfeasible)
    }
    /// True when the solve ended without a usable optimum for another
    /// reason than infeasibility.
    pub fn is_errored(&self) -> bool {
        matches!(self, QpStatus::MaxIterations | QpStatus::NonConvex)
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSettings {
    /// Feasibility tolerance on a constraint, relative to the row norm
    /// (default 1e-11). Tighter than 1e-13 may cycle on round-off.
    pub feas_tol: f64,
    /// Linear-dependence test on a new constraint direction, relative
    /// (default 1e-10).
    pub dep_tol: f64,
    /// Maximum active-set changes (default 100). Each change costs O(N^2).
    pub max_iter: usize,
    /// Refinement passes on the final active set (default 2).
    pub refine: usize,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            feas_tol: 1e-11,
            dep_tol: 1e-10,
            max_iter: 100,
            refine: 2,
        }
    }
}

impl QpSettings {
    /// Check every field; called by [`DenseQp::new`].
    pub fn validate(&self) -> Result<(), QpError> {
        let pos = |field, value: f64| {
            if value.is_finite() && value > 0.0 && value < 1e-2 {
                Ok(())
            } else {
                Err(QpError::BadSetting {
                    field,
                    value,
                    reason: "must be finite, in (0, 1e-2)",
                })
            }
        };
        pos("feas_tol", self.feas_tol)?;
        pos("dep_tol", self.dep_tol)?;
        if self.max_iter == 0 {
            return Err(QpError::BadSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be positive",
            });
        }
        Ok(())
    }
}

/// QP data with fixed capacity: `N` variables, `M` constraint rows.
#[derive(Debug, Clone)]
pub struct QpProblem<const N: usize, const M: usize> {
    n: usize,
    n_eq: usize,
    n_ineq: usize,
    /// Hessian (row-major; only the leading `n x n` block is read).
    pub h: [[f64; N]; N],
    /// Linear term.
    pub c: [f64; N],
    /// Constraint rows: equalities first, then inequalities `>=`.
    pub a: [[f64; N]; M],
    /// Constraint right-hand sides.
    pub b: [f64; M],
}

impl<const N: usize, const M: usize> QpProblem<N, M> {
    /// A zeroed problem of the given size.
    pub fn new(n: usize, n_eq: usize, n_ineq: usize) -> Result<Self, QpError> {
        let mut p = QpProblem {
            n: 0,
            n_eq: 0,
            n_ineq: 0,
            h: [[0.0; N]; N],
            c: [0.0; N],
            a: [[0.0; N]; M],
            b: [0.0; M],
        };
        p.resize(n, n_eq, n_ineq)?;
        Ok(p)
    }

    /// Change the size in place and zero all data (no allocation).
    pub fn resize(&mut self, n: usize, n_eq: usize, n_ineq: usize) -> Result<(), QpError> {
        if n > N {
            return Err(QpError::TooLarge {
                field: "n",
                got: n,
                capacity: N,
            });
        }
        if n_eq + n_ineq > M {
            return Err(QpError::TooLarge {
                field: "n_eq + n_ineq",
                got: n_eq + n_ineq,
                capacity: M,
            });
        }
        if n_eq > n {
            return Err(QpError::TooManyEqualities { n_eq, n });
        }
        self.n = n;
        self.n_eq = n_eq;
        self.n_ineq = n_ineq;
        self.h = [[0.0; N]; N];
        self.c = [0.0; N];
        self.a = [[0.0; N]; M];
        self.b = [0.0; M];
        Ok(())
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of equality rows.
    pub fn n_eq(&self) -> usize {
        self.n_eq
    }
    /// Number of inequality rows.
    pub fn n_ineq(&self) -> usize {
        self.n_ineq
    }
    /// Total constraint rows.
    pub fn m(&self) -> usize {
        self.n_eq + self.n_ineq
    }

    /// Objective `1/2 x^T H x + c^T x` at `x` (length `n`).
    pub fn objective(&self, x: &[f64]) -> f64 {
        let mut f = 0.0;
        for i in 0..self.n {
            let mut hx = 0.0;
            for j in 0..self.n {
                hx += self.h[i][j] * x[j];
            }
            f += x[i] * (0.5 * hx + self.c[i]);
        }
        f
    }

    /// Largest constraint violation at `x`: `|a x - b|` over equalities and
    /// `max(b - a x, 0)` over inequalities (absolute units of `b`).
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        let mut v: f64 = 0.0;
        for i in 0..self.m() {
            let s: f64 = (0..self.n).map(|j| self.a[i][j] * x[j]).sum::<f64>() - self.b[i];
            v = v.max(if i < self.n_eq {
                s.abs()
            } else {
                (-s).max(0.0)
            });
        }
        v
    }
}
