//! One SQP iteration: the QP step (normal, else elastic), the merit model
//! and penalty, the l1-merit line search with second-order correction, what
//! to do after a failed search, and the move to the accepted point.
use super::dense;
use super::error::Callback;
use super::info::{IterRecord, Kkt};
use super::line_search::{
    armijo, beyond_noise, objective_noise, penalty_needed, update_penalty, viol1, viol1_lin,
    violation_noise,
};
use super::problem::Problem;
use super::qp::QpOutcome;
use super::settings::HessianMode;
use super::solver::Solver;
use super::status::SqpStatus;
use std::time::Instant;

/// A step shorter than this relative to `1 + |x|_inf` is negligible (the
/// local-infeasibility test runs on it).
const NEGLIGIBLE_STEP: f64 = 1e-7;
/// A predicted violation reduction below this relative to `max(viol, 1)`
/// is none: the point is stationary for the violation.
const NO_REDUCTION: f64 = 1e-9;
/// Second-order corrections per rejected full step on the sparse exact
/// path (Ipopt's `max_soc`); one elsewhere.
const MAX_SOC: usize = 4;
/// A further correction only while each cuts the violation to this
/// fraction of the last one (Ipopt's `kappa_soc`).
const SOC_PROGRESS: f64 = 0.99;

/// State carried between iterations of one solve.
#[derive(Debug, Clone, Copy)]
pub struct IterState {
    /// Accepted steps so far.
    pub iter: usize,
    /// l1 penalty of the merit function.
    pub nu: f64,
    /// Consecutive iterations at the acceptable level.
    pub acc_count: usize,
    /// The next QP is the elastic one (after failed searches).
    pub force_elastic: bool,
    /// Last step length.
    pub alpha: f64,
    /// Interior-point iterations of the last QP.
    pub last_qp_iters: u32,
}

impl Default for IterState {
    fn default() -> Self {
        IterState {
            iter: 0,
            nu: 1.0,
            acc_count: 0,
            force_elastic: false,
            alpha: 0.0,
            last_qp_iters: 0,
        }
    }
}

/// How an iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// A step was accepted.
    Accepted,
    /// No step; try again from the same point (shorter step or elastic).
    Retry,
    /// The solve ends.
    Stop(SqpStatus),
}

/// The QP step's merit model.
struct Model {
    /// l1 violation at x.
    viol: f64,
    /// Directional derivative of the merit function along d.
    dd: f64,
    /// Merit function at x.
    phi0: f64,
    /// Rounding noise of the violation at x (`violation_noise`).
    noise: f64,
    /// Rounding noise of the objective at x (`objective_noise`).
    noise_f: f64,
    /// `|d|_inf`.
    dnorm: f64,
    /// The elastic QP gave the step.
    elastic: bool,
}

impl<P: Problem> Solver<P> {
    /// One iteration from the current point with KKT residuals `k`.
    pub(super) fn step(&mut self, k: Kkt, it: &mut IterState) -> Step {
        let elastic = match self.qp_step(it) {
            Ok(e) => e,
            Err(st) => return Step::Stop(st),
        };
        let md = self.merit_model(elastic, it);
        let set = &self.settings;
        if md.viol > set.acceptable_tol
            && md.dnorm <= NEGLIGIBLE_STEP * (1.0 + dense::norm_inf(&self.ws.x))
            && self.stationary_violation(md.viol)
        {
            // A negligible step at an infeasible point, stationary for the violation.
            return Step::Stop(SqpStatus::LocallyInfeasible);
        }
        it.alpha = 1.0;
        let Some((f_new, soc)) = self.line_search(&md, it) else {
            return self.after_failed_search(k, &md, it);
        };
        self.hess.clear_extra();
        if soc {
            self.result.soc_accepted += 1;
            it.alpha = 1.0;
        }
        self.record(it, &md, f_new, soc);
        match self.accept(f_new, soc, elastic) {
            Some(st) => Step::Stop(st),
            None => Step::Accepted,
        }
    }

    /// Whether the feasibility QP predicts no reduction of `viol`.
    fn stationary_violation(&mut self, viol: f64) -> bool {
        matches!(self.feasibility_reduction(viol), Some(red) if red <= NO_REDUCTION * viol.max(1.0))
    }

    /// Model Hessian, convexification and the QP (elastic if needed): the
    /// step `d` and multipliers in the workspace. Returns whether the
    /// elastic QP gave them.
    fn qp_step(&mut self, it: &mut IterState) -> Result<bool, SqpStatus> {
        let te = Instant::now();
        let h0 = self.result.timings.hessian_s;
        if let Some(st) = self.model_hessian() {
            return Err(st);
        }
        // The model's assembly (J_r^T J_r) counts as Hessian time.
        let assembly = self.result.timings.hessian_s - h0;
        self.result.timings.eval_s += te.elapsed().as_secs_f64() - assembly;
        self.active_and_q();
        let tq = Instant::now();
        let mut outcome = QpOutcome::Infeasible;
        // A semidefinite P may leave the QP unbounded (zero curvature along
        // a free direction): then once more with P positive definite.
        for strict in [false, true] {
            self.hess.strict = strict;
            self.convexified()?;
            self.fill_q(false);
            if it.force_elastic {
                break;
            }
            let ws = &mut self.ws;
            self.qp.set_low_rank(self.hess.low_rank());
            if self
                .qp
                .load(&self.hess.p, &ws.q, &ws.jac, &ws.g, &ws.x, &self.bd, 0.0)
                .is_err()
            {
                return Err(SqpStatus::QpFailure);
            }
            let (o, n_it) = self.qp.solve(&mut ws.d, &mut ws.qlam_g, &mut ws.qlam_x);
            self.result.qp_iterations += n_it as u64;
            it.last_qp_iters = n_it;
            outcome = o;
            if matches!(o, QpOutcome::Solved | QpOutcome::Inaccurate) {
                self.unaugment_multipliers(false);
            }
            // Multipliers beyond the largest penalty: the linearisation
            // is nearly inconsistent, treat it as such.
            if dense::norm_inf(&self.ws.qlam_g) > self.settings.penalty_max {
                outcome = QpOutcome::Infeasible;
            }
            if outcome != QpOutcome::Failed {
                break;
            }
        }
        self.hess.strict = false;
        let viol = viol1(&self.ws.g, &self.bd);
        it.force_elastic = false;
        let mut elastic = false;
        if matches!(outcome, QpOutcome::Infeasible | QpOutcome::Failed) {
            if !self.settings.elastic_mode {
                return Err(if outcome == QpOutcome::Infeasible {
                    SqpStatus::LocallyInfeasible
                } else {
                    SqpStatus::QpFailure
                });
            }
            elastic = true;
            let nu_e = self.elastic_step(viol, it.nu, &mut it.last_qp_iters)?;
            it.nu = it.nu.max(nu_e);
        }
        self.result.timings.qp_s += tq.elapsed().as_secs_f64();
        Ok(elastic)
    }

    /// Convexify the model Hessian (dense path, exact mode: BFGS fallback).
    fn convexified(&mut self) -> Result<(), SqpStatus> {
        let th = Instant::now();
        // On the dense path the exact mode falls back to BFGS rather
        // than shifting; the sparse path has no BFGS matrix.
        let fallback = self.settings.hessian == HessianMode::Exact && self.hess.has_bfgs();
        let (jac, wg, wx) = (&self.ws.jac, &self.ws.wg, &self.ws.wx);
        let mut pd = self.hess.convexify(jac, wg, wx, !fallback);
        if !pd && fallback {
            // Exact Hessian not definite on the predicted active set:
            // this iteration uses the damped BFGS matrix instead.
            self.result.bfgs_fallbacks += 1;
            self.hess.load_bfgs();
            pd = self.hess.convexify(jac, wg, wx, true);
        }
        self.result.timings.hessian_s += th.elapsed().as_secs_f64();
        if pd {
            Ok(())
        } else {
            Err(SqpStatus::NumericalError)
        }
    }

    /// The merit model along the step and the penalty update.
    fn merit_model(&mut self, elastic: bool, it: &mut IterState) -> Model {
        let ws = &mut self.ws;
        let viol = viol1(&ws.g, &self.bd);
        ws.jd.fill(0.0);
        self.jp.mul_add(&ws.jac, &ws.d, &mut ws.jd);
        let viol_lin = viol1_lin(&ws.g, &ws.jd, &self.bd);
        let gd = dense::dot(&ws.grad, &ws.d);
        // Curvature of the model Hessian (not of the augmentation).
        let dpd = self.hess.model_quad(&ws.d) + self.hess.delta * dense::dot(&ws.d, &ws.d);
        let noise = violation_noise(&self.jrows, &ws.jac, &ws.x, &ws.g, &ws.wg, &self.bd);
        // Within the noise x is feasible: nothing to reduce.
        let red = if viol > noise { viol - viol_lin } else { 0.0 };
        if !elastic {
            let lam_inf = dense::norm_inf(&ws.qlam_g);
            it.nu = update_penalty(
                it.nu,
                penalty_needed(lam_inf, gd, dpd, red),
                self.settings.penalty_max,
            );
        }
        Model {
            viol,
            dd: gd - it.nu * red,
            phi0: ws.f + it.nu * beyond_noise(viol, noise),
            noise,
            noise_f: objective_noise(ws.f, &ws.grad, &ws.x).max(self.settings.objective_noise),
            dnorm: dense::norm_inf(&ws.d),
            elastic,
        }
    }

    /// Armijo backtracking on the l1 merit function, with a second-order
    /// correction when the full step is rejected. Returns the objective at
    /// the accepted trial point and whether it is the corrected one.
    fn line_search(&mut self, md: &Model, it: &mut IterState) -> Option<(f64, bool)> {
        let set = &self.settings;
        let (eta, backtrack, min_step) = (set.armijo, set.backtrack, set.min_step);
        let mut soc_tried = !set.second_order_correction;
        loop {
            self.set_trial(it.alpha, false);
            if let Some((ft, vt)) = self.eval_trial() {
                if armijo(
                    ft + it.nu * beyond_noise(vt, md.noise),
                    md.phi0,
                    eta,
                    it.alpha,
                    md.dd,
                    md.noise_f,
                ) {
                    return Some((ft, false));
                }
                if !soc_tried && it.alpha == 1.0 && self.m > 0 && vt > 0.0 {
                    soc_tried = true;
                    if let Some(fs) = self.try_soc(md, it.nu, vt) {
                        return Some((fs, true));
                    }
                }
            }
            it.alpha *= backtrack;
            if it.alpha < min_step {
                return None;
            }
        }
    }

    /// No acceptable step: a verdict of local infeasibility, or a shorter
    /// (more gradient-like) step from the same point, or the elastic QP, or
    /// the end.
    fn after_failed_search(&mut self, k: Kkt, md: &Model, it: &mut IterState) -> Step {
        let set = &self.settings;
        let tol = set.acceptable_tol;
        let (elastic_mode, penalty_max) = (set.elastic_mode, set.penalty_max);
        if md.viol > tol && self.stationary_violation(md.viol) {
            return Step::Stop(SqpStatus::LocallyInfeasible);
        }
        if md.viol > tol && it.nu >= penalty_max && md.elastic {
            // Restoration with the largest penalty made no progress.
            return Step::Stop(SqpStatus::LocallyInfeasible);
        }
        // A more gradient-like step from the same point (Ipopt's schedule,
        // `HessianWork::raise_extra`), until the shift passes the largest
        // curvature; then the elastic QP takes over.
        if md.dnorm > 0.0 && self.hess.raise_extra() {
            if self.settings.verbose {
                println!(
                    "     line search failed: extra shift {:.1e}",
                    self.hess.extra
                );
            }
            return Step::Retry;
        }
        if !md.elastic && elastic_mode && md.dnorm > 0.0 {
            it.force_elastic = true;
            it.iter += 1;
            return Step::Retry;
        }
        Step::Stop(if k.scaled <= tol {
            SqpStatus::SolvedAcceptable
        } else {
            SqpStatus::LineSearchFailure
        })
    }

    fn record(&mut self, it: &IterState, md: &Model, f_new: f64, soc: bool) {
        if self.settings.record_history
            && self.result.history.len() < self.result.history.capacity()
        {
            let vt = viol1(&self.ws.g_t, &self.bd);
            self.result.history.push(IterRecord {
                iter: it.iter,
                f: self.ws.f,
                viol: md.viol,
                penalty: it.nu,
                merit_before: md.phi0,
                merit_after: f_new + it.nu * beyond_noise(vt, md.noise),
                slope: md.dd,
                alpha: it.alpha,
                elastic: md.elastic,
                soc,
                delta: self.hess.delta,
            });
        }
    }

    /// Second-order correction: re-solve the QP with the constraints
    /// linearised through `g(x + d)`, i.e. constants `g(x + d) - J d`.
    /// On the sparse exact path up to [`MAX_SOC`] corrections, each through
    /// the last corrected point, while each cuts the violation by
    /// [`SOC_PROGRESS`] (Ipopt's `max_soc`, `kappa_soc`): the exact step's
    /// curved rows are broken quadratically, and one correction left too
    /// much (docs/gait.md). `vt` is the violation at `x + d`. Returns the
    /// objective at the corrected point if it passes Armijo.
    fn try_soc(&mut self, md: &Model, nu: f64, vt: f64) -> Option<f64> {
        let exact = self.settings.hessian == HessianMode::Exact && !self.hess.has_bfgs();
        let rounds = if exact { MAX_SOC } else { 1 };
        let mut v_prev = vt;
        for k in 0..rounds {
            if k > 0 {
                // Linearise through the last corrected point: J d_soc.
                let ws = &mut self.ws;
                ws.jd.fill(0.0);
                self.jp.mul_add(&ws.jac, &ws.d_soc, &mut ws.jd);
            }
            let (fs, vs) = self.soc_round(md)?;
            let phi_s = fs + nu * beyond_noise(vs, md.noise);
            if armijo(phi_s, md.phi0, self.settings.armijo, 1.0, md.dd, md.noise_f) {
                return Some(fs);
            }
            if vs > SOC_PROGRESS * v_prev {
                return None;
            }
            v_prev = vs;
        }
        None
    }

    /// One correction: constants `g_t - jd` (`g_t` = g at the last trial
    /// point, `jd` = J times its step), the QP re-solved, and f and the
    /// violation at the corrected point.
    fn soc_round(&mut self, md: &Model) -> Option<(f64, f64)> {
        let (m, elastic) = (self.m, md.elastic);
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
        if !elastic {
            self.unaugment_multipliers(true);
        }
        self.set_trial(1.0, true);
        self.eval_trial()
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
            if self.hess.wants_secant() {
                ws.r.fill(0.0);
                self.jp.tmul_add(&ws.jac, &ws.lam_g, &mut ws.r);
                for j in 0..n {
                    ws.s[j] = ws.x_t[j] - ws.x[j];
                    ws.y[j] = ws.grad_t[j] - ws.grad[j] - ws.r[j];
                }
                self.jp.tmul_add(&ws.jac_t, &ws.lam_g, &mut ws.y);
                self.hess.secant_update(&ws.s, &ws.y);
            }
        }
        std::mem::swap(&mut ws.x, &mut ws.x_t);
        std::mem::swap(&mut ws.g, &mut ws.g_t);
        std::mem::swap(&mut ws.grad, &mut ws.grad_t);
        std::mem::swap(&mut ws.jac, &mut ws.jac_t);
        ws.f = f_new;
        None
    }
}
