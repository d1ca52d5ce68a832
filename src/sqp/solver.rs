//! The SQP iteration: QP step (normal, else elastic), l1-merit line search
//! with second-order correction, multiplier and Hessian updates, Ipopt-like
//! termination. `Solver::new` validates everything; `solve` never errors.
use super::dense;
use super::error::{Callback, SqpError};
use super::hessian::HessianWork;
use super::info::{IterRecord, Kkt, SqpResult};
use super::kkt::kkt;
use super::line_search::{armijo, penalty_needed, update_penalty, viol1, viol1_lin};
use super::pattern::{CscPattern, RowView};
use super::problem::Problem;
use super::qp::{Bounds, Qp, QpOutcome};
use super::scaling::Scaling;
use super::settings::{HessianMode, SqpSettings};
use super::status::SqpStatus;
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
        let m = self.m;
        self.result.timings = Default::default();
        self.result.qp_iterations = 0;
        self.result.elastic_iterations = 0;
        self.result.soc_accepted = 0;
        self.result.bfgs_fallbacks = 0;
        self.result.eval_error = None;
        self.result.history.clear();
        if self.evaluate_start().is_err() {
            // Only reachable when the problem changed since `new`.
            let st = self.numerical_error(Callback::InitialPoint, 0);
            return self.finish(st, 0, 1.0, t0);
        }
        self.hess.bfgs_reset();
        self.hess.extra = 0.0;
        let set = self.settings.clone();
        if set.verbose {
            self.print_header();
        }
        let mut nu = 1.0f64;
        let mut acc_count = 0usize;
        let mut force_elastic = false;
        let mut alpha = 0.0;
        let mut last_qp_iters = 0u32;
        let mut iter = 0usize;
        let status = loop {
            let k = self.compute_kkt();
            self.result.kkt = k;
            if set.verbose {
                // lg(rg): log10 of the Hessian shift, "-" when none (Ipopt's column).
                let d = self.hess.delta;
                print!(
                    "{:4} {:14.7e} {:8.2e} {:8.2e} ",
                    iter, self.ws.f, k.primal, k.dual
                );
                if d > 0.0 {
                    print!("{:5.1}", d.log10());
                } else {
                    print!("    -");
                }
                println!(" {:8.2e} {:8.2e} {:3}", alpha, nu, last_qp_iters);
            }
            if k.scaled <= set.tol {
                break SqpStatus::Solved;
            }
            if k.scaled <= set.acceptable_tol {
                acc_count += 1;
                if acc_count >= set.acceptable_iter {
                    break SqpStatus::SolvedAcceptable;
                }
            } else {
                acc_count = 0;
            }
            if iter >= set.max_iter {
                break SqpStatus::MaxIterations;
            }
            // Hessian and QP.
            let te = Instant::now();
            if let Some(st) = self.model_hessian() {
                break st;
            }
            self.result.timings.eval_s += te.elapsed().as_secs_f64();
            self.active_and_q();
            // On the dense path the exact mode falls back to BFGS rather
            // than shifting; the sparse path has no BFGS matrix.
            let fallback = self.settings.hessian == HessianMode::Exact && self.hess.has_bfgs();
            let mut pd = self
                .hess
                .convexify(&self.ws.jac, &self.ws.wg, &self.ws.wx, !fallback);
            if !pd && fallback {
                // Exact Hessian not definite on the predicted active set:
                // this iteration uses the damped BFGS matrix instead.
                self.result.bfgs_fallbacks += 1;
                self.hess.load_bfgs();
                pd = self
                    .hess
                    .convexify(&self.ws.jac, &self.ws.wg, &self.ws.wx, true);
            }
            if !pd {
                break SqpStatus::NumericalError;
            }
            self.fill_q(false);
            let viol = viol1(&self.ws.g, &self.bd);
            let tq = Instant::now();
            let mut outcome = QpOutcome::Infeasible;
            if !force_elastic {
                let ws = &mut self.ws;
                if self
                    .qp
                    .load(&self.hess.p, &ws.q, &ws.jac, &ws.g, &ws.x, &self.bd, 0.0)
                    .is_err()
                {
                    break SqpStatus::QpFailure;
                }
                let (o, it) = self.qp.solve(&mut ws.d, &mut ws.qlam_g, &mut ws.qlam_x);
                self.result.qp_iterations += it as u64;
                last_qp_iters = it;
                outcome = o;
                // Multipliers beyond the largest penalty: the linearisation
                // is nearly inconsistent, treat it as such.
                if dense::norm_inf(&ws.qlam_g) > set.penalty_max {
                    outcome = QpOutcome::Infeasible;
                }
            }
            let mut elastic = false;
            if matches!(outcome, QpOutcome::Infeasible | QpOutcome::Failed) {
                if !set.elastic_mode {
                    break if outcome == QpOutcome::Infeasible {
                        SqpStatus::LocallyInfeasible
                    } else {
                        SqpStatus::QpFailure
                    };
                }
                elastic = true;
                match self.elastic_step(viol, nu, &mut last_qp_iters) {
                    Ok(nu_e) => nu = nu.max(nu_e),
                    Err(st) => break st,
                }
            }
            self.result.timings.qp_s += tq.elapsed().as_secs_f64();
            force_elastic = false;
            // Merit model and penalty.
            let ws = &mut self.ws;
            ws.jd.fill(0.0);
            self.jp.mul_add(&ws.jac, &ws.d, &mut ws.jd);
            let viol_lin = viol1_lin(&ws.g, &ws.jd, &self.bd);
            let gd = dense::dot(&ws.grad, &ws.d);
            // Curvature of the model Hessian (not of the augmentation).
            let dpd = self.hess.model_quad(&ws.d) + self.hess.delta * dense::dot(&ws.d, &ws.d);
            if !elastic {
                let lam_inf = dense::norm_inf(&ws.qlam_g);
                nu = update_penalty(
                    nu,
                    penalty_needed(lam_inf, gd, dpd, viol - viol_lin),
                    set.penalty_max,
                );
            }
            let dnorm = dense::norm_inf(&self.ws.d);
            let xnorm = dense::norm_inf(&self.ws.x);
            if viol > set.acceptable_tol && dnorm <= 1e-7 * (1.0 + xnorm) {
                // A negligible step at an infeasible point: is it stationary
                // for the violation?
                if let Some(red) = self.feasibility_reduction(viol) {
                    if red <= 1e-9 * viol.max(1.0) {
                        break SqpStatus::LocallyInfeasible;
                    }
                }
            }
            let dd = gd - nu * (viol - viol_lin);
            let phi0 = self.ws.f + nu * viol;
            // Line search with second-order correction.
            alpha = 1.0;
            let mut accepted: Option<(f64, bool)> = None;
            let mut soc_tried = !set.second_order_correction;
            loop {
                self.set_trial(alpha, false);
                if let Some((ft, vt)) = self.eval_trial() {
                    if armijo(ft + nu * vt, phi0, set.armijo, alpha, dd) {
                        accepted = Some((ft, false));
                        break;
                    }
                    if !soc_tried && alpha == 1.0 && m > 0 && vt > 0.0 {
                        soc_tried = true;
                        if let Some(fs) = self.try_soc(elastic, nu, phi0, dd) {
                            accepted = Some((fs, true));
                            break;
                        }
                    }
                }
                alpha *= set.backtrack;
                if alpha < set.min_step {
                    break;
                }
            }
            let Some((f_new, soc)) = accepted else {
                // No acceptable step: feasibility restoration next, or a verdict.
                if viol > set.acceptable_tol {
                    if let Some(red) = self.feasibility_reduction(viol) {
                        if red <= 1e-9 * viol.max(1.0) {
                            break SqpStatus::LocallyInfeasible;
                        }
                    }
                }
                if viol > set.acceptable_tol && nu >= set.penalty_max && elastic {
                    // Restoration with the largest penalty made no progress.
                    break SqpStatus::LocallyInfeasible;
                }
                if self.hess.extra < 1e6 && dnorm > 0.0 {
                    // Shorter, more gradient-like step from the same point.
                    self.hess.extra = if self.hess.extra == 0.0 {
                        1e-2
                    } else {
                        10.0 * self.hess.extra
                    };
                    continue;
                }
                if !elastic && set.elastic_mode && dnorm > 0.0 {
                    force_elastic = true;
                    iter += 1;
                    continue;
                }
                break if k.scaled <= set.acceptable_tol {
                    SqpStatus::SolvedAcceptable
                } else {
                    SqpStatus::LineSearchFailure
                };
            };
            self.hess.extra = 0.0;
            if soc {
                self.result.soc_accepted += 1;
                alpha = 1.0;
            }
            if set.record_history && self.result.history.len() < self.result.history.capacity() {
                let vt = viol1(&self.ws.g_t, &self.bd);
                self.result.history.push(IterRecord {
                    iter,
                    f: self.ws.f,
                    viol,
                    penalty: nu,
                    merit_before: phi0,
                    merit_after: f_new + nu * vt,
                    slope: dd,
                    alpha,
                    elastic,
                    soc,
                    delta: self.hess.delta,
                });
            }
            if let Some(st) = self.accept(f_new, soc, elastic) {
                break st;
            }
            iter += 1;
        };
        self.finish(status, iter, nu, t0)
    }

    /// Second-order correction: re-solve the QP with the constraints
    /// linearised through `g(x + d)`, i.e. constants `g(x + d) - J d`.
    /// Returns the objective at the corrected point if it passes Armijo.
    pub(super) fn try_soc(&mut self, elastic: bool, nu: f64, phi0: f64, dd: f64) -> Option<f64> {
        let m = self.m;
        {
            let ws = &mut self.ws;
            for i in 0..m {
                ws.c_soc[i] = ws.g_t[i] - ws.jd[i];
            }
        }
        self.fill_q(true);
        let tq = Instant::now();
        let qp = if elastic {
            self.qp_el.as_mut()?
        } else {
            &mut self.qp
        };
        let ws = &mut self.ws;
        qp.reload_rhs(&ws.q, &ws.c_soc, &ws.x, &self.bd).ok()?;
        let (o, it) = qp.solve(&mut ws.d_soc, &mut ws.slam_g, &mut ws.slam_x);
        self.result.qp_iterations += it as u64;
        self.result.timings.qp_s += tq.elapsed().as_secs_f64();
        if matches!(o, QpOutcome::Failed | QpOutcome::Infeasible) {
            return None;
        }
        self.set_trial(1.0, true);
        let (fs, vs) = self.eval_trial()?;
        if armijo(fs + nu * vs, phi0, self.settings.armijo, 1.0, dd) {
            Some(fs)
        } else {
            None
        }
    }

    /// Move to the trial point, update multipliers, derivatives and BFGS.
    pub(super) fn accept(&mut self, f_new: f64, soc: bool, elastic: bool) -> Option<SqpStatus> {
        let n = self.n;
        let te = Instant::now();
        {
            let ws = &mut self.ws;
            self.scale
                .gradient(&mut self.problem, &ws.x_t, &mut ws.grad_t);
            self.scale
                .jacobian(&mut self.problem, &ws.x_t, &mut ws.jac_t);
        }
        self.result.timings.eval_s += te.elapsed().as_secs_f64();
        if let Some(i) = self.ws.grad_t.iter().position(|v| !v.is_finite()) {
            return Some(self.numerical_error(Callback::Gradient, i));
        }
        if let Some(i) = self.ws.jac_t.iter().position(|v| !v.is_finite()) {
            return Some(self.numerical_error(Callback::Jacobian, i));
        }
        let ws = &mut self.ws;
        let (lg, lx) = if soc {
            (&ws.slam_g, &ws.slam_x)
        } else {
            (&ws.qlam_g, &ws.qlam_x)
        };
        // Full-step multipliers (they enter the next QP only through the
        // Hessian); elastic multipliers are capped by the penalty and say
        // nothing about the true ones, so an elastic step keeps the old.
        if !elastic {
            ws.lam_g.copy_from_slice(lg);
            ws.lam_x.copy_from_slice(lx);
        }
        {
            // y = grad L(x+, lam+) - grad L(x, lam+), bounds drop out.
            if self.hess.has_bfgs() {
                ws.r.fill(0.0);
                self.jp.tmul_add(&ws.jac, &ws.lam_g, &mut ws.r);
                for j in 0..n {
                    ws.s[j] = ws.x_t[j] - ws.x[j];
                    ws.y[j] = ws.grad_t[j] - ws.grad[j] - ws.r[j];
                }
                self.jp.tmul_add(&ws.jac_t, &ws.lam_g, &mut ws.y);
                self.hess.bfgs_update(&ws.s, &ws.y);
            }
        }
        std::mem::swap(&mut ws.x, &mut ws.x_t);
        std::mem::swap(&mut ws.g, &mut ws.g_t);
        std::mem::swap(&mut ws.grad, &mut ws.grad_t);
        std::mem::swap(&mut ws.jac, &mut ws.jac_t);
        ws.f = f_new;
        None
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
