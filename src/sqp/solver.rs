//! The SQP iteration: QP step (normal, else elastic), l1-merit line search
//! with second-order correction, multiplier and Hessian updates, Ipopt-like
//! termination. `Solver::new` validates everything; `solve` never errors.
use super::dense;
use super::error::{Callback, SqpError};
use super::hessian::HessianWork;
use super::info::{IterRecord, Kkt, SqpResult};
use super::kkt::kkt;
use super::line_search::{armijo, penalty_needed, update_penalty, viol1, viol1_lin};
use super::problem::Problem;
use super::qp::{Bounds, Qp, QpOutcome};
use super::scaling::Scaling;
use super::settings::{HessianMode, SqpSettings};
use super::status::SqpStatus;
use super::workspace::Workspace;
use std::time::Instant;

/// Relative size (to the largest multiplier) above which a multiplier marks
/// a constraint or bound as predicted active for the Hessian augmentation.
/// Interior-point QP solutions carry spurious multipliers of ~1e-5 on weakly
/// active bounds; at 1e-8 those entered the augmentation and exact-Hessian
/// SQP stalled (hs025, hs033).
const ACTIVE_LAMBDA: f64 = 1e-4;

/// SQP solver owning its problem, settings, workspace and QP solvers.
pub struct Solver<P: Problem> {
    problem: P,
    settings: SqpSettings,
    bd: Bounds,
    n: usize,
    m: usize,
    nr: usize,
    ws: Workspace,
    hess: HessianWork,
    qp: Qp,
    qp_el: Option<Qp>,
    result: SqpResult,
    x0: Vec<f64>,
    lam_g0: Vec<f64>,
    lam_x0: Vec<f64>,
    scale: Scaling,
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

fn check_finite(problem: &str, cb: Callback, v: &[f64]) -> Result<(), SqpError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(SqpError::NonFinite {
            problem: problem.to_string(),
            callback: cb,
            index,
        }),
    }
}

impl<P: Problem> Solver<P> {
    /// Validate settings and problem data (sizes, bounds, callbacks finite
    /// at the starting point) and allocate everything the solve needs.
    pub fn new(mut problem: P, settings: SqpSettings) -> Result<Self, SqpError> {
        settings.validate()?;
        problem.validate()?;
        let name = problem.name().to_string();
        let (n, m) = (problem.n(), problem.m());
        if n == 0 {
            return Err(SqpError::EmptyProblem { problem: name });
        }
        let nr = problem.n_residuals();
        match settings.hessian {
            HessianMode::Exact if !problem.has_hessian() => {
                return Err(SqpError::HessianUnavailable {
                    problem: name,
                    mode: settings.hessian,
                    needs: "Problem::hessian (has_hessian() is false)",
                })
            }
            HessianMode::GaussNewton if nr == 0 => {
                return Err(SqpError::HessianUnavailable {
                    problem: name,
                    mode: settings.hessian,
                    needs: "least-squares residuals (n_residuals() is 0)",
                })
            }
            _ => {}
        }
        let mut bd = Bounds {
            xl: vec![0.0; n],
            xu: vec![0.0; n],
            gl: vec![0.0; m],
            gu: vec![0.0; m],
        };
        problem.bounds(&mut bd.xl, &mut bd.xu, &mut bd.gl, &mut bd.gu);
        let inf = settings.infinity;
        for (kind, lo, hi) in [("x", &mut bd.xl, &mut bd.xu), ("g", &mut bd.gl, &mut bd.gu)] {
            for i in 0..lo.len() {
                let (l, u) = (lo[i], hi[i]);
                if l.is_nan() || u.is_nan() || l > u || l >= inf || u <= -inf {
                    return Err(SqpError::InconsistentBounds {
                        problem: name,
                        kind,
                        index: i,
                        lower: l,
                        upper: u,
                    });
                }
                if l <= -inf {
                    lo[i] = f64::NEG_INFINITY;
                }
                if u >= inf {
                    hi[i] = f64::INFINITY;
                }
            }
        }
        let mut x0 = vec![0.0; n];
        problem.initial_point(&mut x0);
        check_finite(&name, Callback::InitialPoint, &x0)?;
        let scale = if settings.scaling {
            let mut xs = x0.clone();
            for j in 0..n {
                xs[j] = xs[j].max(bd.xl[j]).min(bd.xu[j]);
            }
            let mut grad = vec![0.0; n];
            let mut jac = vec![0.0; m * n];
            problem.gradient(&xs, &mut grad);
            check_finite(&name, Callback::Gradient, &grad)?;
            problem.jacobian(&xs, &mut jac);
            check_finite(&name, Callback::Jacobian, &jac)?;
            Scaling::gradient_based(&grad, &jac, m, settings.scaling_max_gradient)
        } else {
            Scaling::unit(m)
        };
        for i in 0..m {
            bd.gl[i] *= scale.g[i];
            bd.gu[i] *= scale.g[i];
        }
        let qp = Qp::new(n, &bd, false, &settings).map_err(SqpError::QpSetup)?;
        let (record, max_iter) = (settings.record_history, settings.max_iter);
        let mut s = Solver {
            problem,
            settings,
            bd,
            n,
            m,
            nr,
            ws: Workspace::new(n, m, nr),
            hess: HessianWork::new(n),
            qp,
            qp_el: None,
            result: SqpResult {
                x: vec![0.0; n],
                lambda_g: vec![0.0; m],
                lambda_x: vec![0.0; n],
                g: vec![0.0; m],
                history: Vec::with_capacity(if record { max_iter + 1 } else { 0 }),
                ..SqpResult::default()
            },
            x0,
            lam_g0: vec![0.0; m],
            lam_x0: vec![0.0; n],
            scale,
        };
        s.evaluate_start()?;
        Ok(s)
    }

    /// The problem (e.g. to read its own state after a solve).
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// The settings in use.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// The result of the last solve.
    pub fn result(&self) -> &SqpResult {
        &self.result
    }

    /// Start the next solve from `x` and, optionally, multipliers (the
    /// problem's initial point and zero multipliers otherwise).
    pub fn warm_start(
        &mut self,
        x: &[f64],
        lambda_g: Option<&[f64]>,
        lambda_x: Option<&[f64]>,
    ) -> Result<(), SqpError> {
        let name = || self.problem.name().to_string();
        let dim = |what, expected, got| SqpError::DimensionMismatch {
            problem: name(),
            what,
            expected,
            got,
        };
        if x.len() != self.n {
            return Err(dim("x", self.n, x.len()));
        }
        check_finite(&name(), Callback::InitialPoint, x)?;
        if let Some(l) = lambda_g {
            if l.len() != self.m {
                return Err(dim("lambda_g", self.m, l.len()));
            }
            check_finite(&name(), Callback::InitialPoint, l)?;
        }
        if let Some(l) = lambda_x {
            if l.len() != self.n {
                return Err(dim("lambda_x", self.n, l.len()));
            }
            check_finite(&name(), Callback::InitialPoint, l)?;
        }
        self.x0.copy_from_slice(x);
        // Multipliers of the scaled problem: s_f lambda / s_i.
        let sf = self.scale.f;
        match lambda_g {
            Some(l) => {
                for i in 0..self.m {
                    self.lam_g0[i] = sf * l[i] / self.scale.g[i];
                }
            }
            None => self.lam_g0.fill(0.0),
        }
        match lambda_x {
            Some(l) => {
                for j in 0..self.n {
                    self.lam_x0[j] = sf * l[j];
                }
            }
            None => self.lam_x0.fill(0.0),
        }
        self.evaluate_start()
    }

    /// Project the start into the bounds and evaluate all first-order data.
    fn evaluate_start(&mut self) -> Result<(), SqpError> {
        let ws = &mut self.ws;
        for j in 0..self.n {
            ws.x[j] = self.x0[j].max(self.bd.xl[j]).min(self.bd.xu[j]);
        }
        ws.lam_g.copy_from_slice(&self.lam_g0);
        ws.lam_x.copy_from_slice(&self.lam_x0);
        let sc = &self.scale;
        // The problem name is only copied when an error is returned, so a
        // solve allocates nothing.
        let first_bad =
            |cb: Callback, v: &[f64]| v.iter().position(|x| !x.is_finite()).map(|i| (cb, i));
        ws.f = sc.objective(&mut self.problem, &ws.x);
        let mut bad = first_bad(Callback::Objective, &[ws.f]);
        if bad.is_none() {
            sc.constraints(&mut self.problem, &ws.x, &mut ws.g);
            bad = first_bad(Callback::Constraints, &ws.g);
        }
        if bad.is_none() {
            sc.gradient(&mut self.problem, &ws.x, &mut ws.grad);
            bad = first_bad(Callback::Gradient, &ws.grad);
        }
        if bad.is_none() {
            sc.jacobian(&mut self.problem, &ws.x, &mut ws.jac);
            bad = first_bad(Callback::Jacobian, &ws.jac);
        }
        if let Some((callback, index)) = bad {
            return Err(SqpError::NonFinite {
                problem: self.problem.name().to_string(),
                callback,
                index,
            });
        }
        Ok(())
    }

    fn numerical_error(&mut self, cb: Callback, v_index: usize) -> SqpStatus {
        self.result.eval_error = Some(SqpError::NonFinite {
            problem: self.problem.name().to_string(),
            callback: cb,
            index: v_index,
        });
        SqpStatus::NumericalError
    }

    /// Build the model Hessian at the current iterate. Returns a status on
    /// failure.
    fn model_hessian(&mut self) -> Option<SqpStatus> {
        let ws = &mut self.ws;
        match self.settings.hessian {
            HessianMode::Exact => {
                self.scale.hessian(
                    &mut self.problem,
                    &ws.x,
                    &ws.lam_g,
                    &mut ws.lam_tmp,
                    &mut self.hess.h,
                );
                if let Some(i) = self.hess.h.iter().position(|v| !v.is_finite()) {
                    return Some(self.numerical_error(Callback::Hessian, i));
                }
                dense::symmetrize(&mut self.hess.h, self.n);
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
            HessianMode::Bfgs => self.hess.h.copy_from_slice(&self.hess.b),
        }
        None
    }

    /// Predicted active set from the current multipliers, and the QP linear
    /// term `q = grad - rho (J_a^T t_a + t_b)` matching the convexification.
    fn active_and_q(&mut self) {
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
    fn fill_q(&mut self, soc: bool) {
        let (n, m) = (self.n, self.m);
        let ws = &mut self.ws;
        let bd = &self.bd;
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
            for j in 0..n {
                ws.q[j] -= rho * ws.jac[i + j * m] * t;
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

    /// Build the elastic QP on first use; false if clarabel refuses it.
    fn ensure_elastic(&mut self) -> bool {
        if self.qp_el.is_none() {
            match Qp::new(self.n, &self.bd, true, &self.settings) {
                Ok(q) => self.qp_el = Some(q),
                Err(_) => return false,
            }
        }
        true
    }

    /// Solve the feasibility QP `min 0.5 |d|^2 + sum viol(g + J d)` and
    /// return the predicted violation reduction (None on QP failure).
    fn feasibility_reduction(&mut self, viol: f64) -> Option<f64> {
        let n = self.n;
        if !self.ensure_elastic() {
            return None;
        }
        let qp = self.qp_el.as_mut()?;
        let ws = &mut self.ws;
        qp.load(&ws.eye, &ws.zero, &ws.jac, &ws.g, &ws.x, &self.bd, 1.0)
            .ok()?;
        let (o, it) = qp.solve(&mut ws.d_soc, &mut ws.slam_g, &mut ws.slam_x);
        self.result.qp_iterations += it as u64;
        if matches!(o, QpOutcome::Failed | QpOutcome::Infeasible) {
            return None;
        }
        let m = self.m;
        for i in 0..m {
            ws.c_soc[i] = (0..n).map(|j| ws.jac[i + j * m] * ws.d_soc[j]).sum();
        }
        Some(viol - viol1_lin(&ws.g, &ws.c_soc, &self.bd))
    }

    fn compute_kkt(&mut self) -> Kkt {
        let ws = &mut self.ws;
        kkt(
            &ws.x, &ws.grad, &ws.g, &ws.jac, &ws.lam_g, &ws.lam_x, &self.bd, &mut ws.r,
        )
    }

    /// Evaluate `f` and `g` at `ws.x_t`; None if non-finite.
    fn eval_trial(&mut self) -> Option<(f64, f64)> {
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

    fn set_trial(&mut self, alpha: f64, soc: bool) {
        let ws = &mut self.ws;
        let d = if soc { &ws.d_soc } else { &ws.d };
        for j in 0..self.n {
            ws.x_t[j] = (ws.x[j] + alpha * d[j])
                .max(self.bd.xl[j])
                .min(self.bd.xu[j]);
        }
    }

    fn print_header(&self) {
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
    /// the best iterate reached.
    pub fn solve(&mut self) -> &SqpResult {
        let t0 = Instant::now();
        let (n, m) = (self.n, self.m);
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
                let lg = if self.hess.delta > 0.0 {
                    format!("{:5.1}", self.hess.delta.log10())
                } else {
                    "    -".to_string()
                };
                println!(
                    "{:4} {:14.7e} {:8.2e} {:8.2e} {} {:8.2e} {:8.2e} {:3}",
                    iter, self.ws.f, k.primal, k.dual, lg, alpha, nu, last_qp_iters
                );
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
            let mut pd = self.hess.convexify(
                &self.ws.jac,
                m,
                &self.ws.wg,
                &self.ws.wx,
                self.settings.hessian != HessianMode::Exact,
            );
            if !pd {
                // Exact Hessian not definite on the predicted active set:
                // this iteration uses the damped BFGS matrix instead.
                self.result.bfgs_fallbacks += 1;
                self.hess.h.copy_from_slice(&self.hess.b);
                pd = self
                    .hess
                    .convexify(&self.ws.jac, m, &self.ws.wg, &self.ws.wx, true);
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
                    if qp
                        .load(&self.hess.p, &ws.q, &ws.jac, &ws.g, &ws.x, &self.bd, nu_e)
                        .is_err()
                    {
                        break;
                    }
                    let (o, it) = qp.solve(&mut ws.d, &mut ws.qlam_g, &mut ws.qlam_x);
                    self.result.qp_iterations += it as u64;
                    last_qp_iters = it;
                    if matches!(o, QpOutcome::Failed | QpOutcome::Infeasible) {
                        break;
                    }
                    ok = true;
                    for i in 0..m {
                        ws.jd[i] = (0..n).map(|j| ws.jac[i + j * m] * ws.d[j]).sum();
                    }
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
                        None => break SqpStatus::QpFailure,
                        Some(red) if red <= 1e-9 * viol.max(1.0) => {
                            break if viol > set.acceptable_tol {
                                SqpStatus::LocallyInfeasible
                            } else {
                                SqpStatus::QpFailure
                            };
                        }
                        Some(_) => {
                            let ws = &mut self.ws;
                            ws.d.copy_from_slice(&ws.d_soc);
                            ws.qlam_g.copy_from_slice(&ws.lam_g);
                            ws.qlam_x.copy_from_slice(&ws.lam_x);
                        }
                    }
                }
                nu = nu.max(nu_e);
            }
            self.result.timings.qp_s += tq.elapsed().as_secs_f64();
            force_elastic = false;
            // Merit model and penalty.
            let ws = &mut self.ws;
            for i in 0..m {
                ws.jd[i] = (0..n).map(|j| ws.jac[i + j * m] * ws.d[j]).sum();
            }
            let viol_lin = viol1_lin(&ws.g, &ws.jd, &self.bd);
            let gd = dense::dot(&ws.grad, &ws.d);
            // Curvature of the model Hessian (not of the augmentation).
            let dpd =
                dense::quad(&self.hess.h, n, &ws.d) + self.hess.delta * dense::dot(&ws.d, &ws.d);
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
    fn try_soc(&mut self, elastic: bool, nu: f64, phi0: f64, dd: f64) -> Option<f64> {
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
    fn accept(&mut self, f_new: f64, soc: bool, elastic: bool) -> Option<SqpStatus> {
        let (n, m) = (self.n, self.m);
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
            for j in 0..n {
                ws.s[j] = ws.x_t[j] - ws.x[j];
                let cn = &ws.jac_t[j * m..(j + 1) * m];
                let co = &ws.jac[j * m..(j + 1) * m];
                ws.y[j] = ws.grad_t[j] - ws.grad[j] + dense::dot(cn, &ws.lam_g)
                    - dense::dot(co, &ws.lam_g);
            }
            self.hess.bfgs_update(&ws.s, &ws.y);
        }
        std::mem::swap(&mut ws.x, &mut ws.x_t);
        std::mem::swap(&mut ws.g, &mut ws.g_t);
        std::mem::swap(&mut ws.grad, &mut ws.grad_t);
        std::mem::swap(&mut ws.jac, &mut ws.jac_t);
        ws.f = f_new;
        None
    }

    fn finish(&mut self, status: SqpStatus, iter: usize, nu: f64, t0: Instant) -> &SqpResult {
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
