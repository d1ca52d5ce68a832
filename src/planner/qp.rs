//! The planner's QP on the crate's one Goldfarb-Idnani dual active-set
//! solver (`util::active_set`: the method, its warm start from a guessed
//! working set and its anti-cycling rule are described there):
//!
//! ```text
//! min 1/2 x^T H x + g^T x   s.t.  a_i^T x >= b_i   (rows of SparseRows)
//! ```
//!
//! `H` dense positive definite (row-major), the rows read through their
//! nonzeros. This front-end only presents the rows as constraint ids and
//! picks the most violated one (scaled by the row norm).
//!
//! ## Memory allocation
//! [`ActiveSetQp::new`] allocates every buffer for `n_max` variables and
//! `m_max` rows; [`ActiveSetQp::solve`] allocates nothing.
use super::rows::SparseRows;
use crate::control::qp::QpStatus;
use crate::util::active_set::{
    most_violated_scaled, ActiveSet, Constraints, Settings, Status, DEPENDENT,
};

/// Iterative-refinement steps on the final working set.
const REFINE_STEPS: usize = 1;

/// Workspace and result of the planner's QP.
#[derive(Debug, Clone)]
pub struct ActiveSetQp {
    core: ActiveSet,
    row_norm: Vec<f64>,
    lambda: Vec<f64>,
    feas_tol: f64,
    n: usize,
}

/// The rows as the core sees them (no equalities).
struct Rows<'a> {
    rows: &'a SparseRows,
    h: &'a [f64],
    n: usize,
    norm: &'a [f64],
    feas_tol: f64,
}

impl Constraints for Rows<'_> {
    fn n_ids(&self) -> usize {
        self.rows.len()
    }
    fn equalities(&self, _f: impl FnMut(usize)) {}
    fn is_equality(&self, _id: usize) -> bool {
        false
    }
    fn bound(&self, id: usize) -> f64 {
        self.rows.rhs(id)
    }
    fn for_each(&self, id: usize, f: impl FnMut(usize, f64)) {
        self.rows.for_each(id, f);
    }
    fn dot(&self, id: usize, x: &[f64]) -> f64 {
        self.rows.dot(id, x)
    }
    fn add_px(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o += self.h[i * n..(i + 1) * n]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
    }
    fn most_violated(&mut self, x: &[f64], in_set: &[bool], bland: bool) -> Option<usize> {
        most_violated_scaled(self, self.norm, self.feas_tol, x, in_set, bland)
    }
}

impl ActiveSetQp {
    /// Workspace for up to `n_max` variables and `m_max` rows.
    pub fn new(n_max: usize, m_max: usize, max_iter: usize, feas_tol: f64) -> Self {
        let settings = Settings {
            max_iter: max_iter.min(u32::MAX as usize) as u32,
            refine: REFINE_STEPS,
            dep_tol: DEPENDENT,
        };
        ActiveSetQp {
            core: ActiveSet::new(n_max, m_max, settings),
            row_norm: vec![0.0; m_max],
            lambda: vec![0.0; m_max],
            feas_tol,
            n: 0,
        }
    }

    /// Primal solution (first `n` entries of the last solve).
    pub fn x(&self) -> &[f64] {
        self.core.x()
    }
    /// Rows active at the end of the last solve.
    pub fn active_set(&self) -> &[usize] {
        self.core.active()
    }
    /// Multiplier per row (`H x + g = sum_i lambda_i a_i`, `lambda >= 0`).
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// Active-set changes of the last solve.
    pub fn iterations(&self) -> usize {
        self.core.last_iterations() as usize
    }

    /// Solve with `h` (row-major, stride `n`), `g` and `rows`, starting from
    /// the working-set guess `warm` (row indices; empty = cold). Never
    /// panics on data; sizes beyond the capacity give `NonConvex`.
    pub fn solve(
        &mut self,
        n: usize,
        h: &[f64],
        g: &[f64],
        rows: &SparseRows,
        warm: &[usize],
    ) -> QpStatus {
        let m = rows.len();
        self.n = n;
        if n > self.core.cap_n() || m > self.row_norm.len() || h.len() < n * n || g.len() < n {
            return QpStatus::NonConvex;
        }
        if !self.core.factor(n, |l| l.copy_from_slice(&h[..n * n])) {
            return QpStatus::NonConvex;
        }
        self.lambda[..m].fill(0.0);
        for i in 0..m {
            let nr = rows.norm(i);
            if !nr.is_finite() || !rows.rhs(i).is_finite() {
                return QpStatus::NonConvex;
            }
            self.row_norm[i] = nr;
        }
        let mut c = Rows {
            rows,
            h,
            n,
            norm: &self.row_norm,
            feas_tol: self.feas_tol,
        };
        let rep = self.core.solve(&mut c, g, warm);
        if rep.status == Status::Solved {
            for (&i, &u) in self.core.active().iter().zip(self.core.multipliers()) {
                self.lambda[i] = u;
            }
        }
        rep.status.into()
    }
}
