//! The SQP's normal QP on [`SparseQp`], as an [`ActiveSetQp`] backend of
//! the QP dispatch: one row per constraint with a finite side
//! (`lo_i <= J_i d <= hi_i`) and one per variable with a finite bound
//! (`dl_j <= d_j <= du_j`), on the Jacobian's fixed pattern and the QP
//! Hessian's upper pattern. The wrapper certifies every answer and falls
//! back to its clarabel solver; the fallback's multipliers then seed the
//! next solve's active set ([`ActiveSetQp::fallback_solution`]).
use super::settings::SparseQpSettings;
use super::solver::SparseQp;
use super::status::SparseQpStatus;
use crate::sqp::qp::Bounds;
use crate::sqp::qp_method::{ActiveSetQp, ActiveSetReport, ActiveSetStatus, QpData};
use crate::sqp::CscPattern;

/// Where a nonzero of the QP's `A` comes from.
#[derive(Debug, Clone, Copy)]
enum Src {
    /// Entry `k` of the Jacobian's values.
    Jac(usize),
    /// A bound row's 1.
    One,
}

/// The sparse primal-dual active-set backend.
#[derive(Debug)]
pub struct SparseActiveSet {
    /// QP row of each constraint (`usize::MAX`: both sides infinite).
    g_row: Vec<usize>,
    /// QP row of each variable's bounds (`usize::MAX`: free).
    x_row: Vec<usize>,
    a_src: Vec<Src>,
    /// Multipliers in row order (seeding).
    y: Vec<f64>,
    qp: SparseQp,
}

impl SparseActiveSet {
    /// Build for n variables, the (scaled) bounds `bd` (which sides are
    /// finite, which rows are equalities), the Jacobian's pattern `jac`
    /// (m x n) and the QP Hessian's upper pattern `pu`; `max_iter` active-set
    /// iterations per solve (0: the default); one low-rank slot of `P` per
    /// entry of `slot_sign` (limited-memory BFGS, see `QpData::low_rank`).
    pub fn new(
        n: usize,
        bd: &Bounds,
        jac: &CscPattern,
        pu: &CscPattern,
        max_iter: u32,
        slot_sign: &[f64],
    ) -> Result<Self, String> {
        let m = bd.gl.len();
        let mut g_row = vec![usize::MAX; m];
        let (mut l, mut u) = (Vec::new(), Vec::new());
        for i in 0..m {
            if bd.gl[i].is_finite() || bd.gu[i].is_finite() {
                g_row[i] = l.len();
                l.push(bd.gl[i]);
                u.push(bd.gu[i]);
            }
        }
        let mut x_row = vec![usize::MAX; n];
        for j in 0..n {
            if bd.xl[j].is_finite() || bd.xu[j].is_finite() {
                x_row[j] = l.len();
                l.push(bd.xl[j]);
                u.push(bd.xu[j]);
            }
        }
        // Column j: the Jacobian's rows (increasing, mapped monotonically),
        // then the bound row, which comes after all of them.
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
        let rows = l.len();
        let a = CscPattern::new(rows, n, colptr, rowval).map_err(|e| e.to_string())?;
        // SQP rows are mostly independent (an OCP's dynamics and bounds);
        // a small dual regularisation keeps refinement fast on the
        // ill-conditioned KKT systems of long chains (hanging chain N = 300:
        // 1e-7 left a KKT residual of 1e-4 after 10 refinement steps);
        // refinement to 1e-12, see `SparseQpSettings::refine_tol`.
        let mut settings = SparseQpSettings::default()
            .fallback(false)
            .dual_reg(1e-10)
            .refine_steps(20)
            .refine_tol(1e-12);
        if max_iter > 0 {
            settings.max_iter = max_iter;
        }
        let qp = SparseQp::with_low_rank(pu.clone(), a, &l, &u, slot_sign, settings)
            .map_err(|e| e.to_string())?;
        Ok(SparseActiveSet {
            g_row,
            x_row,
            a_src,
            y: vec![0.0; rows],
            qp,
        })
    }

    /// Multipliers in the SQP convention to row order.
    fn rows_from(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        for (&r, &l) in self.g_row.iter().zip(lam_g) {
            if r != usize::MAX {
                self.y[r] = l;
            }
        }
        for (&r, &l) in self.x_row.iter().zip(lam_x) {
            if r != usize::MAX {
                self.y[r] = l;
            }
        }
    }
}

impl ActiveSetQp for SparseActiveSet {
    fn solve(
        &mut self,
        data: &QpData<'_>,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> ActiveSetReport {
        if data.p_changed {
            self.qp.update_p(data.p);
            if let Some(lr) = data.low_rank {
                self.qp.update_low_rank(lr.cols);
            }
            for (v, s) in self.qp.a_mut().iter_mut().zip(&self.a_src) {
                *v = match *s {
                    Src::Jac(k) => data.jac[k],
                    Src::One => 1.0,
                };
            }
        }
        self.qp.q_mut().copy_from_slice(data.q);
        let (l, u) = self.qp.bounds_mut();
        for (i, &r) in self.g_row.iter().enumerate() {
            if r != usize::MAX {
                l[r] = data.lo[i];
                u[r] = data.hi[i];
            }
        }
        for (j, &r) in self.x_row.iter().enumerate() {
            if r != usize::MAX {
                l[r] = data.dl[j];
                u[r] = data.du[j];
            }
        }
        let status = self.qp.solve();
        let info = *self.qp.info();
        let status = match status {
            SparseQpStatus::Solved => ActiveSetStatus::Solved,
            SparseQpStatus::PrimalInfeasible => ActiveSetStatus::Infeasible,
            SparseQpStatus::DualInfeasible => ActiveSetStatus::NotConvex,
            SparseQpStatus::MaxIterations => ActiveSetStatus::MaxIterations,
            _ => ActiveSetStatus::NumericalError,
        };
        if status == ActiveSetStatus::Solved {
            d.copy_from_slice(self.qp.x());
            let y = self.qp.y();
            for (lg, &r) in lam_g.iter_mut().zip(&self.g_row) {
                *lg = if r == usize::MAX { 0.0 } else { y[r] };
            }
            for (lx, &r) in lam_x.iter_mut().zip(&self.x_row) {
                *lx = if r == usize::MAX { 0.0 } else { y[r] };
            }
        }
        ActiveSetReport {
            status,
            iterations: info.iterations,
            active: info.active,
            warm_added: info.active.saturating_sub(info.changes),
            warm_hit: info.changes == 0,
        }
    }

    fn seed(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        self.rows_from(lam_g, lam_x);
        let y = std::mem::take(&mut self.y);
        self.qp.warm_start_multipliers(&y, 0.0);
        self.y = y;
    }

    fn fallback_solution(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        // An interior-point solution: multipliers above its complementarity
        // level mark the active rows.
        self.rows_from(lam_g, lam_x);
        let thr = 1e-7 * (1.0 + self.y.iter().fold(0.0f64, |m, v| m.max(v.abs())));
        let y = std::mem::take(&mut self.y);
        self.qp.warm_start_multipliers(&y, thr);
        self.y = y;
    }
}
