//! Elastic mode and feasibility restoration: the always-feasible l1 QP when
//! the linearisation is inconsistent, the feasibility QP
//! `min 0.5 |d|^2 + sum viol(g + J d)` as restoration step, and its
//! predicted reduction as the local-infeasibility test.
use super::dense;
use super::line_search::viol1_lin;
use super::problem::Problem;
use super::qp::{Qp, QpOutcome};
use super::solver::Solver;
use super::status::SqpStatus;

impl<P: Problem> Solver<P> {
    /// Build the elastic QP on first use; false if clarabel refuses it.
    pub(super) fn ensure_elastic(&mut self) -> bool {
        if self.qp_el.is_none() {
            match Qp::new(
                self.n,
                &self.bd,
                true,
                &self.settings,
                &self.jp,
                &self.hess.pu,
                &self.hess.low_rank_signs(),
            ) {
                Ok(q) => self.qp_el = Some(q),
                Err(_) => return false,
            }
        }
        true
    }

    /// Solve the feasibility QP `min 0.5 |d|^2 + sum viol(g + J d)` and
    /// return the predicted violation reduction (None on QP failure).
    pub(super) fn feasibility_reduction(&mut self, viol: f64) -> Option<f64> {
        if !self.ensure_elastic() {
            return None;
        }
        let qp = self.qp_el.as_mut()?;
        let ws = &mut self.ws;
        qp.set_low_rank(None);
        qp.load(
            &self.hess.eye,
            &ws.zero,
            &ws.jac,
            &ws.g,
            &ws.x,
            &self.bd,
            1.0,
        )
        .ok()?;
        let (o, it) = qp.solve(&mut ws.d_soc, &mut ws.slam_g, &mut ws.slam_x);
        self.result.qp_iterations += it as u64;
        if matches!(o, QpOutcome::Failed | QpOutcome::Infeasible) {
            return None;
        }
        ws.c_soc.fill(0.0);
        self.jp.mul_add(&ws.jac, &ws.d_soc, &mut ws.c_soc);
        Some(viol - viol1_lin(&ws.g, &ws.c_soc, &self.bd))
    }

    /// The elastic QP (`nu` raised x10 up to 4 times while the linearised
    /// violation barely drops), else the feasibility QP as restoration step.
    /// Returns the penalty the step was computed with, or a final status.
    pub(super) fn elastic_step(
        &mut self,
        viol: f64,
        nu: f64,
        last_qp_iters: &mut u32,
    ) -> Result<f64, SqpStatus> {
        let set = self.settings.clone();
        self.result.elastic_iterations += 1;
        let lam_inf = dense::norm_inf(&self.ws.lam_g);
        let mut nu_e = nu.max(10.0 * (1.0 + lam_inf)).min(set.penalty_max);
        let mut ok = false;
        for _ in 0..4 {
            if !self.ensure_elastic() {
                break;
            }
            let Some(qp) = self.qp_el.as_mut() else {
                break;
            };
            let ws = &mut self.ws;
            qp.set_low_rank(self.hess.low_rank());
            if qp
                .load(&self.hess.p, &ws.q, &ws.jac, &ws.g, &ws.x, &self.bd, nu_e)
                .is_err()
            {
                break;
            }
            let (o, it) = qp.solve(&mut ws.d, &mut ws.qlam_g, &mut ws.qlam_x);
            self.result.qp_iterations += it as u64;
            *last_qp_iters = it;
            if matches!(o, QpOutcome::Failed | QpOutcome::Infeasible) {
                break;
            }
            ok = true;
            ws.jd.fill(0.0);
            self.jp.mul_add(&ws.jac, &ws.d, &mut ws.jd);
            let red = viol - viol1_lin(&ws.g, &ws.jd, &self.bd);
            // Enough reduction of the linearised violation: done;
            // else weigh feasibility more.
            if red >= 0.1 * viol || nu_e >= set.penalty_max {
                break;
            }
            nu_e = (10.0 * nu_e).min(set.penalty_max);
        }
        if !ok {
            // Fall back to the well-scaled feasibility QP as a
            // restoration step; no reduction there is a verdict.
            match self.feasibility_reduction(viol) {
                None => return Err(SqpStatus::QpFailure),
                Some(red) if red <= 1e-9 * viol.max(1.0) => {
                    return Err(if viol > set.acceptable_tol {
                        SqpStatus::LocallyInfeasible
                    } else {
                        SqpStatus::QpFailure
                    });
                }
                Some(_) => {
                    let ws = &mut self.ws;
                    ws.d.copy_from_slice(&ws.d_soc);
                    ws.qlam_g.copy_from_slice(&ws.lam_g);
                    ws.qlam_x.copy_from_slice(&ws.lam_x);
                }
            }
        }
        Ok(nu_e)
    }
}
