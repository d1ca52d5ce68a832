//! The interior-point stage of [`SparseQp`]: Mehrotra's predictor-corrector
//! method on the same fixed KKT pattern, for QPs whose active set is far
//! from the warm start.
//!
//! The primal-dual active-set iteration changes the working set only where
//! the last solution shows a wrong-signed multiplier or a violated row. On
//! a state-constrained transcription that is one stage per end of each
//! constrained arc per iteration (the double integrator's speed limit: two
//! rows per factorisation at N = 1000, 58-96 factorisations for the QPs
//! whose arcs move), so the count grows with N. An interior-point method's
//! count does not: each iteration is one numeric factorisation of
//!
//! ```text
//! [ P    A^T ]      D_k = 1 / (z_l/s_l + z_u/s_u)   (inequality row)
//! [ A    -D  ]      D_k = 0                         (equality row)
//! ```
//!
//! on the pattern the active set uses (rows scaled to unit norm), and two
//! solves with it (predictor and corrector). Slacks `s_l = A x - l`,
//! `s_u = u - A x` and multipliers `z_l, z_u >= 0` per finite side, the row
//! multiplier `y = z_u - z_l`. The iterate is certified on the QP's own
//! KKT conditions after each step, with the multipliers of rows whose
//! slack exceeds their multiplier set to zero (an interior point's
//! residue of order `mu / s`); a certified answer marks the next solve's
//! warm start with the rows whose multiplier exceeds their slack.
use super::{Side, SparseQp, SparseQpStatus};

/// Interior-point iterations before giving up (the repair follows).
const MAX_IPM: u32 = 60;
/// Fraction of the step to the boundary.
const STEP_FRAC: f64 = 0.99;
/// Bounds of the rows' weight `z/s` (so of `D`): keeps the KKT matrix's
/// diagonal within what the factorisation resolves.
const SIGMA_MIN: f64 = 1e-12;
const SIGMA_MAX: f64 = 1e14;
/// Mean complementarity (scaled rows) at which the first active-set polish
/// is tried, and the factor to the next try.
const POLISH_MU: f64 = 1e-9;
const POLISH_SHRINK: f64 = 1e-3;
/// Active-set iterations of one polish.
const POLISH_ITER: u32 = 3;
/// Below this mean complementarity, or with a step below `MIN_STEP`, the
/// iteration has stalled in rounding.
const MU_FLOOR: f64 = 1e-17;
const MIN_STEP: f64 = 1e-6;
/// Refinement steps per Newton solve: a direction needs no more (the
/// next iteration corrects it).
const REFINE: u32 = 0;

/// The workspace of the interior-point stage (per row unless noted; an
/// absent side keeps zeros).
#[derive(Debug, Clone)]
pub(super) struct IpmWork {
    sl: Vec<f64>,
    su: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    dsl: Vec<f64>,
    dsu: Vec<f64>,
    dzl: Vec<f64>,
    dzu: Vec<f64>,
    /// Primal residuals `A x - s_l - l` and `A x + s_u - u` (or `A x - l`
    /// for an equality, in `rl`).
    rl: Vec<f64>,
    ru: Vec<f64>,
    /// The KKT matrix's row diagonal `D` (infinite: row switched off).
    d: Vec<f64>,
    /// Scaled bounds and multipliers (equalities: their own, free).
    ls: Vec<f64>,
    us: Vec<f64>,
    yh: Vec<f64>,
    /// `A x` and `A dx` (scaled rows).
    w: Vec<f64>,
    dw: Vec<f64>,
    /// Dual residual `P x + q + A^T y` (n).
    rd: Vec<f64>,
    /// The iterate saved over a polish (n).
    x: Vec<f64>,
}

impl IpmWork {
    pub(super) fn new(n: usize, r: usize) -> Self {
        let v = || vec![0.0; r];
        IpmWork {
            sl: v(),
            su: v(),
            zl: v(),
            zu: v(),
            dsl: v(),
            dsu: v(),
            dzl: v(),
            dzu: v(),
            rl: v(),
            ru: v(),
            d: v(),
            ls: v(),
            us: v(),
            yh: v(),
            w: v(),
            dw: v(),
            rd: vec![0.0; n],
            x: vec![0.0; n],
        }
    }
}

/// Which sides of a row take part: `(lower, upper)`; an equality has
/// neither (it is solved exactly, `D = 0`).
fn sides(s: Side, l: f64, u: f64) -> (bool, bool) {
    if s == Side::Equal {
        (false, false)
    } else {
        (l.is_finite(), u.is_finite())
    }
}

impl SparseQp {
    /// The interior-point stage, started from the kept `(x, y)`.
    pub(super) fn ipm(&mut self) -> SparseQpStatus {
        let mut w = std::mem::replace(&mut self.ipm_work, IpmWork::new(0, 0));
        let status = self.ipm_run(&mut w);
        if status == SparseQpStatus::Solved && !self.info.polished {
            // Next warm start: the rows the interior point marks active.
            self.mark_active(&w);
        }
        self.ipm_work = w;
        // A polished answer leaves the factorisation of its working set.
        self.factored &= self.info.polished;
        status
    }

    fn ipm_run(&mut self, w: &mut IpmWork) -> SparseQpStatus {
        self.ipm_start(w);
        let mut polish_at = POLISH_MU;
        for _ in 0..MAX_IPM {
            let mu = self.ipm_residuals(w);
            if self.ipm_certify(w) {
                return SparseQpStatus::Solved;
            }
            if !mu.is_finite() {
                return SparseQpStatus::NumericalError;
            }
            if mu <= polish_at {
                polish_at *= POLISH_SHRINK;
                if self.ipm_polish(w) {
                    return SparseQpStatus::Solved;
                }
            }
            if mu < MU_FLOOR {
                return SparseQpStatus::MaxIterations;
            }
            for k in 0..self.r {
                w.d[k] = match sides(self.side[k], w.ls[k], w.us[k]) {
                    _ if self.side[k] == Side::Equal => 0.0,
                    (false, false) => f64::INFINITY,
                    (lo, hi) => {
                        let mut sg = 0.0;
                        if lo {
                            sg += w.zl[k] / w.sl[k];
                        }
                        if hi {
                            sg += w.zu[k] / w.su[k];
                        }
                        1.0 / sg.clamp(SIGMA_MIN, SIGMA_MAX)
                    }
                };
            }
            self.kkt.assemble_diag(&self.p, &self.a_s, &self.lr, &w.d);
            if self
                .kkt
                .factor_regularised(self.settings.static_reg, self.settings.dual_reg)
                .is_err()
            {
                return SparseQpStatus::NumericalError;
            }
            self.info.factorisations += 1;
            self.info.iterations += 1;
            self.info.interior_iterations += 1;
            // Predictor (affine scaling), then Mehrotra's corrector.
            if !self.ipm_direction(w, 0.0, false) {
                return SparseQpStatus::NumericalError;
            }
            let a_aff = max_step(w);
            let mu_aff = complementarity(w, a_aff);
            let sigma = if mu > 0.0 {
                (mu_aff / mu).clamp(0.0, 1.0).powi(3)
            } else {
                0.0
            };
            if !self.ipm_direction(w, sigma * mu, true) {
                return SparseQpStatus::NumericalError;
            }
            let a = (STEP_FRAC * max_step(w)).min(1.0);
            if !(a > MIN_STEP) {
                return SparseQpStatus::MaxIterations;
            }
            self.ipm_update(w, a);
        }
        SparseQpStatus::MaxIterations
    }

    /// The active-set iteration from the rows the iterate marks active
    /// (multiplier above slack): an exact answer on the identified face, in
    /// a few factorisations when the interior point has found it. The
    /// iterate is restored if that fails.
    fn ipm_polish(&mut self, w: &mut IpmWork) -> bool {
        self.mark_active(w);
        w.x.copy_from_slice(&self.x);
        self.factored = false;
        if self.active_set(POLISH_ITER, false) == SparseQpStatus::Solved {
            self.info.polished = true;
            return true;
        }
        self.x.copy_from_slice(&w.x);
        false
    }

    /// The working set of the rows the iterate marks active.
    fn mark_active(&mut self, w: &IpmWork) {
        for k in 0..self.r {
            if self.side[k] != Side::Equal {
                self.side[k] = if w.zu[k] > w.su[k] && w.zu[k] > 0.0 {
                    Side::Upper
                } else if w.zl[k] > w.sl[k] && w.zl[k] > 0.0 {
                    Side::Lower
                } else {
                    Side::Off
                };
            }
        }
    }

    /// Scaled bounds and multipliers, and a start whose slacks and
    /// multipliers are positive (Mehrotra's shift of the kept iterate).
    fn ipm_start(&mut self, w: &mut IpmWork) {
        if !self.fresh || !self.x.iter().chain(&self.y).all(|v| v.is_finite()) {
            // No consistent working set in this solve: its kept iterate
            // belongs to another QP (its multipliers left a dual residual
            // of 1.6e3 on the double integrator at N = 1000).
            self.x.fill(0.0);
            self.y.fill(0.0);
        }
        w.w.fill(0.0);
        self.a_pat.mul_add(&self.a_s, &self.x, &mut w.w);
        let (mut smin, mut zmin) = (f64::INFINITY, f64::INFINITY);
        for k in 0..self.r {
            w.ls[k] = self.rs[k] * self.l[k];
            w.us[k] = self.rs[k] * self.u[k];
            w.yh[k] = self.y[k] / self.rs[k];
            let (lo, hi) = sides(self.side[k], w.ls[k], w.us[k]);
            let y = w.yh[k];
            (w.sl[k], w.zl[k]) = if lo {
                (w.w[k] - w.ls[k], (-y).max(0.0))
            } else {
                (0.0, 0.0)
            };
            (w.su[k], w.zu[k]) = if hi {
                (w.us[k] - w.w[k], y.max(0.0))
            } else {
                (0.0, 0.0)
            };
            if lo {
                smin = smin.min(w.sl[k]);
                zmin = zmin.min(w.zl[k]);
            }
            if hi {
                smin = smin.min(w.su[k]);
                zmin = zmin.min(w.zu[k]);
            }
        }
        if !smin.is_finite() {
            return; // no inequality side
        }
        let ds = (-1.5 * smin).max(0.0);
        let dz = (-1.5 * zmin).max(0.0);
        let (mut sz, mut ssum, mut zsum) = (0.0, 0.0, 0.0);
        self.each_side(w, |s, z| {
            *s += ds;
            *z += dz;
            sz += *s * *z;
            ssum += *s;
            zsum += *z;
        });
        if !(sz > 0.0 && ssum > 0.0 && zsum > 0.0) {
            // No multiplier or no slack yet: unit multipliers, unit slacks.
            (sz, ssum, zsum) = (0.0, 0.0, 0.0);
            self.each_side(w, |s, z| {
                *s = s.max(1.0);
                *z = 1.0;
                sz += *s * *z;
                ssum += *s;
                zsum += *z;
            });
        }
        let (es, ez) = (0.5 * sz / zsum, 0.5 * sz / ssum);
        self.each_side(w, |s, z| {
            *s = (*s + es).max(1e-8);
            *z = (*z + ez).max(1e-8);
        });
    }

    /// `f(s, z)` on every finite inequality side.
    fn each_side(&self, w: &mut IpmWork, mut f: impl FnMut(&mut f64, &mut f64)) {
        for k in 0..self.r {
            let (lo, hi) = sides(self.side[k], w.ls[k], w.us[k]);
            if lo {
                f(&mut w.sl[k], &mut w.zl[k]);
            }
            if hi {
                f(&mut w.su[k], &mut w.zu[k]);
            }
        }
    }

    /// Residuals at the iterate; returns the mean complementarity `mu`.
    fn ipm_residuals(&mut self, w: &mut IpmWork) -> f64 {
        w.w.fill(0.0);
        self.a_pat.mul_add(&self.a_s, &self.x, &mut w.w);
        for k in 0..self.r {
            match sides(self.side[k], w.ls[k], w.us[k]) {
                _ if self.side[k] == Side::Equal => w.rl[k] = w.w[k] - w.ls[k],
                (lo, hi) => {
                    w.yh[k] = w.zu[k] - w.zl[k];
                    w.rl[k] = if lo { w.w[k] - w.sl[k] - w.ls[k] } else { 0.0 };
                    w.ru[k] = if hi { w.w[k] + w.su[k] - w.us[k] } else { 0.0 };
                }
            }
        }
        let mut rd = std::mem::take(&mut w.rd);
        self.hess_mul(&self.x, &mut rd);
        rd.iter_mut().zip(&self.q).for_each(|(g, q)| *g += q);
        self.a_pat.tmul_add(&self.a_s, &w.yh, &mut rd);
        w.rd = rd;
        let (mut sum, mut cnt) = (0.0, 0usize);
        self.each_side(w, |s, z| {
            sum += *s * *z;
            cnt += 1;
        });
        if cnt == 0 {
            0.0
        } else {
            sum / cnt as f64
        }
    }

    /// The iterate as the QP's answer (multipliers of rows whose slack
    /// exceeds their multiplier set to zero), certified.
    fn ipm_certify(&mut self, w: &IpmWork) -> bool {
        for k in 0..self.r {
            let keep = self.side[k] == Side::Equal || w.zu[k] > w.su[k] || w.zl[k] > w.sl[k];
            self.y[k] = if keep { self.rs[k] * w.yh[k] } else { 0.0 };
        }
        self.certify()
    }

    /// Solve the Newton system for the target complementarity `target`
    /// (`corrector`: with Mehrotra's second-order term from the predictor
    /// in the direction buffers); the direction replaces them.
    fn ipm_direction(&mut self, w: &mut IpmWork, target: f64, corrector: bool) -> bool {
        let n = self.n;
        for j in 0..n {
            self.rhs[j] = -w.rd[j];
        }
        // The complementarity targets c = target - s z (- ds dz), kept in
        // the slack-direction buffers until the solve.
        for k in 0..self.r {
            let (lo, hi) = sides(self.side[k], w.ls[k], w.us[k]);
            let second = |ds: f64, dz: f64| if corrector { ds * dz } else { 0.0 };
            let cl = if lo {
                target - w.sl[k] * w.zl[k] - second(w.dsl[k], w.dzl[k])
            } else {
                0.0
            };
            let cu = if hi {
                target - w.su[k] * w.zu[k] - second(w.dsu[k], w.dzu[k])
            } else {
                0.0
            };
            (w.dsl[k], w.dsu[k]) = (cl, cu);
            self.rhs[n + k] = if self.side[k] == Side::Equal {
                -w.rl[k]
            } else if w.d[k].is_finite() {
                let mut g = 0.0;
                if hi {
                    g += (cu + w.zu[k] * w.ru[k]) / w.su[k];
                }
                if lo {
                    g -= (cl - w.zl[k] * w.rl[k]) / w.sl[k];
                }
                -w.d[k] * g
            } else {
                0.0
            };
        }
        self.rhs[n + self.r..].fill(0.0);
        let res = self
            .kkt
            .solve(&self.rhs, &mut self.sol, REFINE, self.settings.refine_tol);
        if !res.is_finite() {
            return false;
        }
        w.dw.fill(0.0);
        self.a_pat.mul_add(&self.a_s, &self.sol[..n], &mut w.dw);
        for k in 0..self.r {
            let (lo, hi) = sides(self.side[k], w.ls[k], w.us[k]);
            let dw = w.dw[k];
            if lo {
                let cl = w.dsl[k];
                w.dzl[k] = (cl - w.zl[k] * w.rl[k]) / w.sl[k] - w.zl[k] / w.sl[k] * dw;
                w.dsl[k] = dw + w.rl[k];
            }
            if hi {
                let cu = w.dsu[k];
                w.dzu[k] = (cu + w.zu[k] * w.ru[k]) / w.su[k] + w.zu[k] / w.su[k] * dw;
                w.dsu[k] = -w.ru[k] - dw;
            }
        }
        self.sol[..n].iter().all(|v| v.is_finite())
    }

    /// Take the step `a` along the direction in the buffers.
    fn ipm_update(&mut self, w: &mut IpmWork, a: f64) {
        let n = self.n;
        for j in 0..n {
            self.x[j] += a * self.sol[j];
        }
        for k in 0..self.r {
            if self.side[k] == Side::Equal {
                w.yh[k] += a * self.sol[n + k];
            }
            w.sl[k] += a * w.dsl[k];
            w.su[k] += a * w.dsu[k];
            w.zl[k] += a * w.dzl[k];
            w.zu[k] += a * w.dzu[k];
        }
    }
}

/// The largest step in (0, 1/STEP_FRAC] keeping every slack and
/// multiplier nonnegative (absent sides have zero directions).
fn max_step(w: &IpmWork) -> f64 {
    let mut a = 1.0 / STEP_FRAC;
    let pairs = [
        (&w.sl, &w.dsl),
        (&w.su, &w.dsu),
        (&w.zl, &w.dzl),
        (&w.zu, &w.dzu),
    ];
    for (v, dv) in pairs {
        for (&x, &dx) in v.iter().zip(dv) {
            if dx < 0.0 && x > 0.0 {
                a = a.min(-x / dx);
            }
        }
    }
    a
}

/// Mean complementarity after a step `a` (absent sides contribute zero
/// and are not counted).
fn complementarity(w: &IpmWork, a: f64) -> f64 {
    let (mut s, mut c) = (0.0, 0usize);
    for (v, dv, z, dz) in [
        (&w.sl, &w.dsl, &w.zl, &w.dzl),
        (&w.su, &w.dsu, &w.zu, &w.dzu),
    ] {
        for k in 0..v.len() {
            if v[k] > 0.0 {
                s += (v[k] + a * dv[k]) * (z[k] + a * dz[k]);
                c += 1;
            }
        }
    }
    if c == 0 {
        0.0
    } else {
        s / c as f64
    }
}
