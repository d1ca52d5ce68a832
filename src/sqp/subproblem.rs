//! The QP subproblem's data each iteration: the model Hessian (exact,
//! Gauss-Newton, BFGS), the predicted active set, and the linear term that
//! matches the Hessian augmentation.
use super::dense;
use super::error::Callback;
use super::problem::Problem;
use super::qp::QpOutcome;
use super::settings::HessianMode;
use super::solver::Solver;
use super::status::SqpStatus;

/// Relative size (to the largest multiplier) above which a multiplier marks
/// a constraint or bound as predicted active for the Hessian augmentation.
/// Interior-point QP solutions carry spurious multipliers of ~1e-5 on weakly
/// active bounds; at 1e-8 those entered the augmentation and exact-Hessian
/// SQP stalled (hs025, hs033).
const ACTIVE_LAMBDA: f64 = 1e-4;
/// A predicted-active row whose linearisation misses its bound by at most
/// this much (scaled units) is on its face in the QP solution, up to the
/// interior-point method's slack; see [`Solver::unaugment_multipliers`].
const ON_FACE: f64 = 1e-6;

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
                let th = std::time::Instant::now();
                self.hess.gauss_newton(&ws.jr, self.nr);
                // f is scaled by s_f, so is J_r^T J_r.
                let sf = self.scale.f;
                self.hess.h.iter_mut().for_each(|v| *v *= sf);
                self.result.timings.hessian_s += th.elapsed().as_secs_f64();
            }
            HessianMode::Bfgs => self.hess.load_bfgs(),
            HessianMode::Lbfgs => {
                let th = std::time::Instant::now();
                self.hess.load_lbfgs();
                self.result.timings.hessian_s += th.elapsed().as_secs_f64();
            }
        }
        None
    }

    /// First multiplier estimate on the sparse exact path when no warm
    /// start gave any: those of the projected-gradient QP
    /// `min grad^T d + 0.5 |d|^2` on the linearised constraints, so the
    /// first exact Hessian already carries the constraints' curvature
    /// (with zero multipliers a hanging chain's Hessian is zero, and the
    /// first step is unbounded in every direction the constraints allow).
    pub(super) fn initial_multipliers(&mut self) {
        // Gauss-Newton's Hessian does not depend on the multipliers: no
        // estimate needed (on the gait that QP, P = I against 4 878 rows,
        // cost more than all the others together).
        let exact = self.settings.hessian == HessianMode::Exact;
        let warm = self.lam_g0.iter().chain(&self.lam_x0).any(|&v| v != 0.0);
        let needed = self.problem.hessian_needs_initial_multipliers();
        if self.m == 0 || !exact || self.hess.has_bfgs() || warm || !needed {
            return;
        }
        let ws = &mut self.ws;
        let (eye, bd) = (&self.hess.eye, &self.bd);
        if self
            .qp
            .load(eye, &ws.grad, &ws.jac, &ws.g, &ws.x, bd, 0.0)
            .is_err()
        {
            return;
        }
        let (o, it) = self.qp.solve(&mut ws.d, &mut ws.qlam_g, &mut ws.qlam_x);
        self.result.qp_iterations += it as u64;
        let usable = matches!(o, QpOutcome::Solved | QpOutcome::Inaccurate);
        if usable && dense::norm_inf(&ws.qlam_g) <= self.settings.penalty_max {
            ws.lam_g.copy_from_slice(&ws.qlam_g);
            ws.lam_x.copy_from_slice(&ws.qlam_x);
        }
    }

    /// Multipliers of the QP without the augmentation. The augmented QP's
    /// stationarity is `H d + grad + J^T lam + lam_x + rho A_a^T r_a = 0`
    /// with `r_a = A_a d - t_a` the residual of each predicted-active row;
    /// `r_a` is zero on the face but an interior-point solution keeps a
    /// slack of ~1e-9 there, and `rho` (up to 1e4 times the Hessian's
    /// scale) turned that into a constant dual error: the exact mode's
    /// dual residual sat at 9.11e-6 (8.08e-6 on the N = 300 double
    /// integrator) with the primal iterate optimal and full steps. Folding
    /// `rho r_a` into those rows' multipliers makes the identity exact; rows
    /// that are off their face (a wrong prediction) keep the QP's value.
    ///
    /// An inequality's fold must keep its multiplier's sign: a row the QP
    /// left just inside its face (an active-set answer is exact, so `r_a`
    /// of 3.4e-7 is a genuinely inactive row, not a slack) would otherwise
    /// get `rho r_a` of the wrong sign, be predicted active at the
    /// *opposite* bound next iteration and pull the step across the whole
    /// range: on the N = 300 double integrator `v_60` sat 3.4e-7 below its
    /// speed limit, got -1.7e-3, and the next QP's linear term of
    /// `rho * 1 = 5e3` gave a step of 2 with multipliers of 4.4e3 that
    /// raised the penalty to 1e8 (8 wasted iterations).
    pub(super) fn unaugment_multipliers(&mut self, soc: bool) {
        let rho = self.hess.rho;
        if rho == 0.0 {
            return;
        }
        let (n, m) = (self.n, self.m);
        let ws = &mut self.ws;
        let bd = &self.bd;
        let rv = &self.jrows;
        let (c, d, lg, lx) = if soc {
            (&ws.c_soc, &ws.d_soc, &mut ws.slam_g, &mut ws.slam_x)
        } else {
            (&ws.g, &ws.d, &mut ws.qlam_g, &mut ws.qlam_x)
        };
        for i in 0..m {
            if ws.wg[i] == 0.0 {
                continue;
            }
            let eq = bd.is_eq(i);
            let upper = eq || ws.lam_g[i] > 0.0;
            let target = face(upper, bd.gu[i], bd.gl[i]);
            let jd: f64 = rv.row(i).map(|e| ws.jac[rv.pos[e]] * d[rv.col[e]]).sum();
            let r = c[i] + jd - target;
            if r.abs() <= ON_FACE * (1.0 + target.abs()) {
                lg[i] = folded(lg[i], rho * r, eq, upper);
            }
        }
        for j in 0..n {
            if ws.wx[j] == 0.0 {
                continue;
            }
            let upper = ws.lam_x[j] > 0.0;
            let b = face(upper, bd.xu[j], bd.xl[j]);
            let r = ws.x[j] + d[j] - b;
            if r.abs() <= ON_FACE * (1.0 + b.abs()) {
                lx[j] = folded(lx[j], rho * r, false, upper);
            }
        }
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
            let target = face(bd.is_eq(i) || ws.lam_g[i] > 0.0, bd.gu[i], bd.gl[i]);
            let t = target - c[i];
            for e in rv.row(i) {
                ws.q[rv.col[e]] -= rho * ws.jac[rv.pos[e]] * t;
            }
        }
        for j in 0..n {
            if ws.wx[j] != 0.0 {
                let b = face(ws.lam_x[j] > 0.0, bd.xu[j], bd.xl[j]);
                ws.q[j] -= rho * (b - ws.x[j]);
            }
        }
    }
}

/// A multiplier with the augmentation's force `add` folded in; an
/// inequality held at its `upper` (else lower) face keeps the QP's value
/// when the fold would give it the wrong sign (the row is inactive).
fn folded(lam: f64, add: f64, eq: bool, upper: bool) -> f64 {
    let v = lam + add;
    if eq || (upper && v >= 0.0) || (!upper && v <= 0.0) {
        v
    } else {
        lam
    }
}

/// The bound a predicted-active row is held at: the upper one when its
/// multiplier pushes up (or for an equality, where both are equal).
fn face(upper: bool, hi: f64, lo: f64) -> f64 {
    if upper {
        hi
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::folded;

    #[test]
    fn a_fold_never_gives_an_inequality_the_wrong_sign() {
        // Upper face: a push towards the face is folded in, one away from
        // it (the row is inside, inactive) leaves the QP's value.
        assert_eq!(folded(0.5, 0.25, false, true), 0.75);
        assert_eq!(folded(0.0, -1.7e-3, false, true), 0.0);
        assert_eq!(folded(1e-3, -0.5e-3, false, true), 0.5e-3);
        // Lower face, mirrored.
        assert_eq!(folded(-0.5, -0.25, false, false), -0.75);
        assert_eq!(folded(0.0, 1.7e-3, false, false), 0.0);
        // An equality takes any sign.
        assert_eq!(folded(0.0, -1.7e-3, true, true), -1.7e-3);
    }
}
