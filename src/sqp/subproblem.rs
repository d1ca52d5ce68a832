//! The QP subproblem's data each iteration: the model Hessian (exact,
//! Gauss-Newton, BFGS), the predicted active set, and the linear term that
//! matches the Hessian augmentation.
use super::dense;
use super::error::Callback;
use super::problem::Problem;
use super::settings::HessianMode;
use super::solver::Solver;
use super::status::SqpStatus;

/// Relative size (to the largest multiplier) above which a multiplier marks
/// a constraint or bound as predicted active for the Hessian augmentation.
/// Interior-point QP solutions carry spurious multipliers of ~1e-5 on weakly
/// active bounds; at 1e-8 those entered the augmentation and exact-Hessian
/// SQP stalled (hs025, hs033).
const ACTIVE_LAMBDA: f64 = 1e-4;

impl<P: Problem> Solver<P> {
    /// Build the model Hessian at the current iterate. Returns a status on
    /// failure.
    pub(super) fn model_hessian(&mut self) -> Option<SqpStatus> {
        let ws = &mut self.ws;
        match self.settings.hessian {
            HessianMode::Exact => {
                self.scale.hessian(
                    &mut self.problem,
                    &ws.x,
                    &ws.lam_g,
                    &mut ws.lam_tmp,
                    &mut self.hess.raw,
                );
                if let Some(i) = self.hess.raw.iter().position(|v| !v.is_finite()) {
                    return Some(self.numerical_error(Callback::Hessian, i));
                }
                self.hess.load_exact();
            }
            HessianMode::GaussNewton => {
                self.problem.residual_jacobian(&ws.x, &mut ws.jr);
                if let Some(i) = ws.jr.iter().position(|v| !v.is_finite()) {
                    return Some(self.numerical_error(Callback::ResidualJacobian, i));
                }
                self.hess.gauss_newton(&ws.jr, self.nr);
                // f is scaled by s_f, so is J_r^T J_r.
                let sf = self.scale.f;
                self.hess.h.iter_mut().for_each(|v| *v *= sf);
            }
            HessianMode::Bfgs => self.hess.load_bfgs(),
        }
        None
    }

    /// Predicted active set from the current multipliers, and the QP linear
    /// term `q = grad - rho (J_a^T t_a + t_b)` matching the convexification.
    pub(super) fn active_and_q(&mut self) {
        let (n, m) = (self.n, self.m);
        let ws = &mut self.ws;
        let bd = &self.bd;
        let lmax = 1.0 + dense::norm_inf(&ws.lam_g).max(dense::norm_inf(&ws.lam_x));
        let thr = ACTIVE_LAMBDA * lmax;
        for i in 0..m {
            let l = ws.lam_g[i];
            ws.wg[i] = if (bd.is_eq(i) && bd.gl[i].is_finite())
                || (l > thr && bd.gu[i].is_finite())
                || (l < -thr && bd.gl[i].is_finite())
            {
                1.0
            } else {
                0.0
            };
        }
        for j in 0..n {
            let l = ws.lam_x[j];
            ws.wx[j] = if (l > thr && bd.xu[j].is_finite()) || (l < -thr && bd.xl[j].is_finite()) {
                1.0
            } else {
                0.0
            };
        }
    }

    /// `q` for linearisation constants `g(x)` (or, for the second-order
    /// correction, `g(x + d) - J d`), so the augmentation stays zero on the
    /// predicted active face of *that* QP.
    pub(super) fn fill_q(&mut self, soc: bool) {
        let (n, m) = (self.n, self.m);
        let ws = &mut self.ws;
        let bd = &self.bd;
        let rv = &self.jrows;
        let c = if soc { &ws.c_soc } else { &ws.g };
        ws.q.copy_from_slice(&ws.grad);
        let rho = self.hess.rho;
        if rho == 0.0 {
            return;
        }
        for i in 0..m {
            if ws.wg[i] == 0.0 {
                continue;
            }
            let target = if bd.is_eq(i) || ws.lam_g[i] > 0.0 {
                if bd.is_eq(i) {
                    bd.gl[i]
                } else {
                    bd.gu[i]
                }
            } else {
                bd.gl[i]
            };
            let t = target - c[i];
            for e in rv.row(i) {
                ws.q[rv.col[e]] -= rho * ws.jac[rv.pos[e]] * t;
            }
        }
        for j in 0..n {
            if ws.wx[j] != 0.0 {
                let b = if ws.lam_x[j] > 0.0 {
                    bd.xu[j]
                } else {
                    bd.xl[j]
                };
                ws.q[j] -= rho * (b - ws.x[j]);
            }
        }
    }
}
