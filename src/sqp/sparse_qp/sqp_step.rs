//! The SQP's QP subproblem in [`SparseQp`]'s form: one row per constraint
//! with a finite side (`gl - c <= J_i d <= gu - c`) and one per variable
//! with a finite bound (`xl - x <= d_j <= xu - x`), on the Jacobian's fixed
//! pattern; the same calls as the clarabel [`Qp`](crate::sqp::qp::Qp).
use super::settings::SparseQpSettings;
use super::solver::SparseQp;
use super::status::SparseQpStatus;
use crate::sqp::qp::{Bounds, QpOutcome, QpStats};
use crate::sqp::settings::SqpSettings;
use crate::sqp::CscPattern;

/// Counters of the active-set path since the last reset.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActiveSetStats {
    /// Active-set iterations (linear solves).
    pub iterations: u64,
    /// Numeric KKT factorisations.
    pub factorisations: u64,
    /// Solves that needed the clarabel fallback.
    pub fallbacks: u64,
    /// Solves that finished in one iteration (the kept active set was right).
    pub warm_hits: u64,
    /// Sum over solves of the final active-set size.
    pub active_sum: u64,
}

/// Where a nonzero of the QP's `A` comes from.
#[derive(Debug, Clone, Copy)]
enum Src {
    /// Entry `k` of the Jacobian's values.
    Jac(usize),
    /// A bound row's 1.
    One,
}

/// The SQP's normal QP on the sparse active-set solver.
#[derive(Debug)]
pub(crate) struct SqpSparseQp {
    /// Count and time of the solves (reset by the SQP per solve).
    pub stats: QpStats,
    /// Active-set counters (reset with `stats`).
    pub as_stats: ActiveSetStats,
    n: usize,
    /// QP row of each constraint (`usize::MAX`: both sides infinite).
    g_row: Vec<usize>,
    /// QP row of each variable's bounds (`usize::MAX`: free).
    x_row: Vec<usize>,
    a_src: Vec<Src>,
    qp: SparseQp,
}

impl SqpSparseQp {
    /// Build for n variables, the (scaled) bounds `bd`, the Jacobian's
    /// pattern `jac` (m x n) and the QP Hessian's upper pattern `pu`.
    pub fn new(
        n: usize,
        bd: &Bounds,
        set: &SqpSettings,
        jac: &CscPattern,
        pu: &CscPattern,
    ) -> Result<Self, String> {
        let m = bd.gl.len();
        let mut rows = 0;
        let mut g_row = vec![usize::MAX; m];
        let (mut l, mut u) = (Vec::new(), Vec::new());
        for i in 0..m {
            if bd.gl[i].is_finite() || bd.gu[i].is_finite() {
                g_row[i] = rows;
                rows += 1;
                l.push(bd.gl[i]);
                u.push(bd.gu[i]);
            }
        }
        let mut x_row = vec![usize::MAX; n];
        for j in 0..n {
            if bd.xl[j].is_finite() || bd.xu[j].is_finite() {
                x_row[j] = rows;
                rows += 1;
                l.push(bd.xl[j]);
                u.push(bd.xu[j]);
            }
        }
        // Column j: the Jacobian's rows (in increasing order, mapped
        // monotonically), then the bound row, which comes after all of them.
        let mut colptr = vec![0usize; n + 1];
        let (mut rowval, mut a_src) = (Vec::new(), Vec::new());
        for j in 0..n {
            for k in jac.col(j) {
                let r = g_row[jac.rowval()[k]];
                if r != usize::MAX {
                    rowval.push(r);
                    a_src.push(Src::Jac(k));
                }
            }
            if x_row[j] != usize::MAX {
                rowval.push(x_row[j]);
                a_src.push(Src::One);
            }
            colptr[j + 1] = rowval.len();
        }
        let a = CscPattern::new(rows, n, colptr, rowval).map_err(|e| e.to_string())?;
        let settings = SparseQpSettings {
            tol: (10.0 * set.qp_tol).min(1e-6),
            fallback_max_iter: set.qp_max_iter.max(200),
            fallback_tol: set.qp_tol,
            ..SparseQpSettings::default()
        };
        let qp = SparseQp::new(pu.clone(), a, &l, &u, settings).map_err(|e| e.to_string())?;
        Ok(SqpSparseQp {
            stats: QpStats::default(),
            as_stats: ActiveSetStats::default(),
            n,
            g_row,
            x_row,
            a_src,
            qp,
        })
    }

    /// Load `P` (values on `pu`), `q_d`, the Jacobian's values, the
    /// linearisation constants `c` and the iterate `x` (the elastic weight
    /// of the clarabel form has no meaning here: this is the normal QP).
    #[allow(clippy::too_many_arguments)]
    pub fn load(
        &mut self,
        p: &[f64],
        q_d: &[f64],
        jac: &[f64],
        c: &[f64],
        x: &[f64],
        bd: &Bounds,
        _nu: f64,
    ) -> Result<(), String> {
        self.qp.update_p(p);
        for (v, s) in self.qp.a_mut().iter_mut().zip(&self.a_src) {
            *v = match *s {
                Src::Jac(k) => jac[k],
                Src::One => 1.0,
            };
        }
        self.reload_rhs(q_d, c, x, bd)
    }

    /// Replace only `q_d` and the linearisation constants (second-order
    /// correction: the factorisation is reused when the active set holds).
    pub fn reload_rhs(
        &mut self,
        q_d: &[f64],
        c: &[f64],
        x: &[f64],
        bd: &Bounds,
    ) -> Result<(), String> {
        self.qp.q_mut().copy_from_slice(q_d);
        let (l, u) = self.qp.bounds_mut();
        for (i, &r) in self.g_row.iter().enumerate() {
            if r != usize::MAX {
                l[r] = bd.gl[i] - c[i];
                u[r] = if bd.is_eq(i) { l[r] } else { bd.gu[i] - c[i] };
            }
        }
        for (j, &r) in self.x_row.iter().enumerate() {
            if r != usize::MAX {
                l[r] = bd.xl[j] - x[j];
                u[r] = bd.xu[j] - x[j];
            }
        }
        Ok(())
    }

    /// Solve; on a usable outcome write `d` and the multipliers in the
    /// SQP's convention (`grad f + J^T lam_g + lam_x + P d = 0`). Returns
    /// the outcome and the iterations (active-set plus fallback).
    pub fn solve(
        &mut self,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> (QpOutcome, u32) {
        let t = std::time::Instant::now();
        let status = self.qp.solve();
        let dt = t.elapsed().as_secs_f64();
        self.stats.solves += 1;
        self.stats.time_s += dt;
        self.stats.max_s = self.stats.max_s.max(dt);
        let info = *self.qp.info();
        let st = &mut self.as_stats;
        st.iterations += info.iterations as u64;
        st.factorisations += info.factorisations as u64;
        st.fallbacks += info.fallback as u64;
        st.warm_hits += (info.iterations == 1 && !info.fallback) as u64;
        st.active_sum += info.active as u64;
        let its = info.iterations + info.fallback_iterations;
        let outcome = match status {
            SparseQpStatus::Solved => QpOutcome::Solved,
            SparseQpStatus::Inaccurate => QpOutcome::Inaccurate,
            SparseQpStatus::PrimalInfeasible => return (QpOutcome::Infeasible, its),
            _ => return (QpOutcome::Failed, its),
        };
        d.copy_from_slice(&self.qp.x()[..self.n]);
        let y = self.qp.y();
        for (lg, &r) in lam_g.iter_mut().zip(&self.g_row) {
            *lg = if r == usize::MAX { 0.0 } else { y[r] };
        }
        for (lx, &r) in lam_x.iter_mut().zip(&self.x_row) {
            *lx = if r == usize::MAX { 0.0 } else { y[r] };
        }
        (outcome, its)
    }
}
