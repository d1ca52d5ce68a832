//! The SQP iteration: QP step (normal, else elastic), l1-merit line search
//! with second-order correction, multiplier and Hessian updates, Ipopt-like
//! termination. `Solver::new` validates everything; `solve` never errors.
use super::error::{Callback, SqpError};
use super::hessian::HessianWork;
use super::info::{Kkt, QpInfo, SqpResult};
use super::kkt::kkt;
use super::line_search::viol1;
use super::pattern::{CscPattern, RowView};
use super::problem::Problem;
use super::qp::{Bounds, Qp};
use super::qp_method::resolve;
use super::scaling::Scaling;
use super::settings::SqpSettings;
use super::status::SqpStatus;
use super::step::{IterState, Step};
use super::workspace::Workspace;
use std::time::Instant;

/// SQP solver owning its problem, settings, workspace and QP solvers.
pub struct Solver<P: Problem> {
    pub(super) problem: P,
    pub(super) settings: SqpSettings,
    pub(super) bd: Bounds,
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) nr: usize,
    pub(super) ws: Workspace,
    pub(super) hess: HessianWork,
    pub(super) qp: Qp,
    pub(super) qp_el: Option<Qp>,
    pub(super) result: SqpResult,
    pub(super) x0: Vec<f64>,
    pub(super) lam_g0: Vec<f64>,
    pub(super) lam_x0: Vec<f64>,
    pub(super) scale: Scaling,
    /// Structural nonzeros of the Jacobian (m x n).
    pub(super) jp: CscPattern,
    /// Row-wise view of `jp`.
    pub(super) jrows: RowView,
}

impl<P: Problem> std::fmt::Debug for Solver<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solver")
            .field("problem", &self.problem.name())
            .field("n", &self.n)
            .field("m", &self.m)
            .finish()
    }
}

impl<P: Problem> Solver<P> {
    pub(super) fn numerical_error(&mut self, cb: Callback, v_index: usize) -> SqpStatus {
        self.result.eval_error = Some(SqpError::NonFinite {
            problem: self.problem.name().to_string(),
            callback: cb,
            index: v_index,
        });
        SqpStatus::NumericalError
    }

    pub(super) fn compute_kkt(&mut self) -> Kkt {
        let ws = &mut self.ws;
        kkt(
            &ws.x, &ws.grad, &ws.g, &self.jp, &ws.jac, &ws.lam_g, &ws.lam_x, &self.bd, &mut ws.r,
        )
    }

    /// Evaluate `f` and `g` at `ws.x_t`; None if non-finite.
    pub(super) fn eval_trial(&mut self) -> Option<(f64, f64)> {
        let t = Instant::now();
        let ws = &mut self.ws;
        let f = self.scale.objective(&mut self.problem, &ws.x_t);
        self.scale
            .constraints(&mut self.problem, &ws.x_t, &mut ws.g_t);
        self.result.timings.eval_s += t.elapsed().as_secs_f64();
        if !f.is_finite() || ws.g_t.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some((f, viol1(&ws.g_t, &self.bd)))
    }

    pub(super) fn set_trial(&mut self, alpha: f64, soc: bool) {
        let ws = &mut self.ws;
        let d = if soc { &ws.d_soc } else { &ws.d };
        for j in 0..self.n {
            ws.x_t[j] = (ws.x[j] + alpha * d[j])
                .max(self.bd.xl[j])
                .min(self.bd.xu[j]);
        }
    }

    pub(super) fn print_header(&self) {
        println!(
            "sqp: problem {} (n = {}, m = {}), hessian {:?}",
            self.problem.name(),
            self.n,
            self.m,
            self.settings.hessian
        );
        println!("iter    objective    inf_pr   inf_du lg(rg)  alpha    penalty  qp");
    }

    /// Run the SQP from the problem's initial point or the warm start.
    /// Never fails: the outcome is `result().status`, and the result holds
    /// the last accepted iterate (feasible for the bounds) and multipliers.
    pub fn solve(&mut self) -> &SqpResult {
        let t0 = Instant::now();
        self.reset_result();
        if self.evaluate_start().is_err() {
            // Only reachable when the problem changed since `new`.
            let st = self.numerical_error(Callback::InitialPoint, 0);
            return self.finish(st, 0, 1.0, t0);
        }
        self.hess.bfgs_reset();
        self.hess.reset_shifts();
        self.qp.seed(&self.lam_g0, &self.lam_x0);
        self.initial_multipliers();
        if self.settings.verbose {
            self.print_header();
        }
        let mut it = IterState::default();
        let status = loop {
            let k = self.compute_kkt();
            self.result.kkt = k;
            if self.settings.verbose {
                self.log_iteration(&it, k);
            }
            if let Some(st) = self.termination(k, &mut it) {
                break st;
            }
            match self.step(k, &mut it) {
                Step::Accepted => it.iter += 1,
                Step::Retry => {}
                Step::Stop(st) => break st,
            }
        };
        self.finish(status, it.iter, it.nu, t0)
    }

    fn reset_result(&mut self) {
        let r = &mut self.result;
        r.timings = Default::default();
        r.qp_iterations = 0;
        r.elastic_iterations = 0;
        r.soc_accepted = 0;
        r.bfgs_fallbacks = 0;
        r.eval_error = None;
        r.history.clear();
        self.qp.stats = Default::default();
        if let Some(q) = self.qp_el.as_mut() {
            q.stats = Default::default();
        }
    }

    /// One line of the Ipopt-like log; lg(rg) is log10 of the Hessian
    /// shift, "-" when none.
    fn log_iteration(&self, it: &IterState, k: Kkt) {
        let d = self.hess.delta;
        print!(
            "{:4} {:14.7e} {:8.2e} {:8.2e} ",
            it.iter, self.ws.f, k.primal, k.dual
        );
        if d > 0.0 {
            print!("{:5.1}", d.log10());
        } else {
            print!("    -");
        }
        println!(" {:8.2e} {:8.2e} {:3}", it.alpha, it.nu, it.last_qp_iters);
    }

    /// Ipopt's termination tests on the scaled KKT error: `tol`, or
    /// `acceptable_tol` for `acceptable_iter` consecutive iterations, or the
    /// iteration limit.
    fn termination(&self, k: Kkt, it: &mut IterState) -> Option<SqpStatus> {
        let set = &self.settings;
        if k.scaled <= set.tol {
            return Some(SqpStatus::Solved);
        }
        if k.scaled <= set.acceptable_tol {
            it.acc_count += 1;
            if it.acc_count >= set.acceptable_iter {
                return Some(SqpStatus::SolvedAcceptable);
            }
        } else {
            it.acc_count = 0;
        }
        (it.iter >= set.max_iter).then_some(SqpStatus::MaxIterations)
    }

    pub(super) fn finish(
        &mut self,
        status: SqpStatus,
        iter: usize,
        nu: f64,
        t0: Instant,
    ) -> &SqpResult {
        let ws = &self.ws;
        let r = &mut self.result;
        r.status = status;
        r.x.copy_from_slice(&ws.x);
        // Back to the unscaled problem.
        let sc = &self.scale;
        for i in 0..self.m {
            r.lambda_g[i] = sc.g[i] * ws.lam_g[i] / sc.f;
            r.g[i] = ws.g[i] / sc.g[i];
        }
        for j in 0..self.n {
            r.lambda_x[j] = ws.lam_x[j] / sc.f;
        }
        r.f = ws.f / sc.f;
        r.iterations = iter;
        r.penalty = nu;
        r.timings.total_s = t0.elapsed().as_secs_f64();
        for st in std::iter::once(&self.qp.stats).chain(self.qp_el.as_ref().map(|q| &q.stats)) {
            r.timings.qp_solves += st.solves;
            r.timings.qp_max_s = r.timings.qp_max_s.max(st.max_s);
        }
        let st = &self.qp.stats;
        r.qp = QpInfo {
            method: resolve(
                self.settings.qp_method,
                self.n,
                self.jp.nnz(),
                self.hess.low_rank().is_some(),
            ),
            solves: st.solves,
            active_set_solves: st.active_set,
            fallbacks: st.fallbacks,
            warm_hits: st.warm_hits,
            mean_active: st.active_sum as f64 / st.active_set.max(1) as f64,
            active_set_iterations: st.active_set_iterations,
            time_s: st.time_s,
        };
        if self.settings.verbose {
            println!(
                "sqp: {} after {} iterations, f = {:.10e}, kkt = {:.2e} ({:.3} ms)",
                status,
                iter,
                r.f,
                r.kkt.scaled,
                1e3 * r.timings.total_s
            );
        }
        &self.result
    }
}
