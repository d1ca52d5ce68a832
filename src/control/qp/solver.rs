//! The control QP on the crate's one Goldfarb-Idnani dual active-set solver
//! (`util::active_set`): a thin front-end over the fixed-size problem.
use super::{QpError, QpProblem, QpSettings, QpStatus};
use crate::util::active_set::{most_violated_scaled, ActiveSet, Constraints, Settings};

/// Dense dual active-set QP solver with workspace for `N` variables and `M`
/// constraint rows. Create once, call [`DenseQp::solve`] every tick.
#[derive(Debug, Clone)]
pub struct DenseQp<const N: usize, const M: usize> {
    settings: QpSettings,
    core: ActiveSet,
    x: [f64; N],
    lambda: [f64; M],
    row_norm: [f64; M],
    status: QpStatus,
}

/// The rows of a [`QpProblem`] as the core sees them: equalities first.
struct Rows<'a, const N: usize, const M: usize> {
    p: &'a QpProblem<N, M>,
    norm: &'a [f64; M],
    feas_tol: f64,
}

impl<const N: usize, const M: usize> Constraints for Rows<'_, N, M> {
    fn n_ids(&self) -> usize {
        self.p.m()
    }
    fn equalities(&self, mut f: impl FnMut(usize)) {
        (0..self.p.n_eq()).for_each(&mut f);
    }
    fn is_equality(&self, id: usize) -> bool {
        id < self.p.n_eq()
    }
    fn bound(&self, id: usize) -> f64 {
        self.p.b[id]
    }
    fn for_each(&self, id: usize, mut f: impl FnMut(usize, f64)) {
        for (j, &v) in self.p.a[id][..self.p.n()].iter().enumerate() {
            f(j, v);
        }
    }
    fn dot(&self, id: usize, x: &[f64]) -> f64 {
        let n = self.p.n();
        self.p.a[id][..n].iter().zip(x).map(|(a, b)| a * b).sum()
    }
    fn add_px(&self, x: &[f64], out: &mut [f64]) {
        let n = self.p.n();
        for (o, row) in out.iter_mut().zip(&self.p.h[..n]) {
            *o += row[..n].iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        }
    }
    fn most_violated(&mut self, x: &[f64], in_set: &[bool], bland: bool) -> Option<usize> {
        most_violated_scaled(self, self.norm, self.feas_tol, x, in_set, bland)
    }
}

impl<const N: usize, const M: usize> DenseQp<N, M> {
    /// A solver with validated settings (its workspace is allocated here,
    /// once; `solve` allocates nothing).
    pub fn new(settings: QpSettings) -> Result<Self, QpError> {
        settings.validate()?;
        let core = Settings {
            max_iter: settings.max_iter.min(u32::MAX as usize) as u32,
            refine: settings.refine,
            dep_tol: settings.dep_tol,
        };
        Ok(DenseQp {
            settings,
            core: ActiveSet::new(N, M, core),
            x: [0.0; N],
            lambda: [0.0; M],
            row_norm: [0.0; M],
            status: QpStatus::NonConvex,
        })
    }

    /// Primal solution (first `n` entries are meaningful).
    pub fn x(&self) -> &[f64; N] {
        &self.x
    }
    /// Multipliers per constraint row, in the sign convention
    /// `H x + c = sum_i lambda_i a_i` (inequalities: `lambda_i >= 0`).
    pub fn lambda(&self) -> &[f64; M] {
        &self.lambda
    }
    /// Active-set changes used by the last solve.
    pub fn iterations(&self) -> usize {
        self.core.last_iterations() as usize
    }
    /// Status of the last solve.
    pub fn status(&self) -> QpStatus {
        self.status
    }
    /// Constraint rows active at the solution (equalities included).
    pub fn active_set(&self) -> &[usize] {
        self.core.active()
    }

    /// Solve `p`. Never panics, never allocates; the outcome is the status.
    pub fn solve(&mut self, p: &QpProblem<N, M>) -> QpStatus {
        self.status = self.run(p);
        self.status
    }

    fn run(&mut self, p: &QpProblem<N, M>) -> QpStatus {
        let (n, m) = (p.n(), p.m());
        self.x = [0.0; N];
        self.lambda = [0.0; M];
        let filled = self.core.factor(n, |l| {
            for (dst, row) in l.chunks_exact_mut(n.max(1)).zip(&p.h[..n]) {
                dst.copy_from_slice(&row[..n]);
            }
        });
        if !filled {
            return QpStatus::NonConvex;
        }
        for i in 0..m {
            let nr = p.a[i][..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if !nr.is_finite() || !p.b[i].is_finite() {
                return QpStatus::NonConvex;
            }
            self.row_norm[i] = nr;
        }
        let mut rows = Rows {
            p,
            norm: &self.row_norm,
            feas_tol: self.settings.feas_tol,
        };
        let rep = self.core.solve(&mut rows, &p.c[..n], &[]);
        self.x[..n].copy_from_slice(self.core.x());
        let status: QpStatus = rep.status.into();
        if status == QpStatus::Solved {
            for (&i, &u) in self.core.active().iter().zip(self.core.multipliers()) {
                self.lambda[i] = u;
            }
        }
        status
    }
}
