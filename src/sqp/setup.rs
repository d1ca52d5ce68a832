//! Setup of a [`Solver`]: validation of settings and problem data, scaling,
//! buffers and the normal QP; warm starts and the first evaluation.
use super::error::{Callback, SqpError};
use super::hessian::{HessianWork, ModelKind};
use super::info::SqpResult;
use super::pattern::{CscPattern, RowView};
use super::problem::Problem;
use super::qp::{Bounds, Qp};
use super::scaling::Scaling;
use super::settings::{HessianMode, QpMethod, SqpSettings};
use super::solver::Solver;
use super::workspace::Workspace;

/// Problems with at most this many variables take the dense path: a dense
/// QP Hessian pattern and the dense BFGS matrix, which the exact mode falls
/// back to where its Hessian is not convexifiable on the predicted active
/// set (measured best on the Hock-Schittkowski set, n <= 15). Larger
/// problems keep only the structural nonzeros (exact or Gauss-Newton).
pub const DENSE_MAX_N: usize = 40;

/// Check a pattern's size (and lower triangle for the Hessian).
fn check_pattern(
    problem: &str,
    matrix: &'static str,
    p: &CscPattern,
    nrows: usize,
    ncols: usize,
    lower: bool,
) -> Result<(), SqpError> {
    let bad = |row, col, reason| {
        Err(SqpError::Pattern {
            problem: problem.to_string(),
            matrix,
            row,
            col,
            reason,
        })
    };
    if p.nrows() != nrows || p.ncols() != ncols {
        return bad(
            p.nrows(),
            p.ncols(),
            "is the size of the pattern, which does not match the problem",
        );
    }
    if lower {
        if let Some((i, j)) = p.first_above_diagonal() {
            return bad(i, j, "lies above the diagonal: give the lower triangle");
        }
    }
    Ok(())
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

/// The Hessian `settings.hessian` needs is one the problem provides.
fn check_hessian_available<P: Problem>(
    problem: &P,
    settings: &SqpSettings,
    name: &str,
) -> Result<(), SqpError> {
    let missing = |needs| {
        Err(SqpError::HessianUnavailable {
            problem: name.to_string(),
            mode: settings.hessian,
            needs,
        })
    };
    match settings.hessian {
        HessianMode::Exact if !problem.has_hessian() => {
            missing("Problem::hessian (has_hessian() is false)")
        }
        HessianMode::GaussNewton if problem.n_residuals() == 0 => {
            missing("least-squares residuals (n_residuals() is 0)")
        }
        _ => Ok(()),
    }
}

/// The problem's bounds, checked (no NaN, lower <= upper, not infinite on
/// the wrong side), with sides beyond `settings.infinity` made infinite.
fn read_bounds<P: Problem>(
    problem: &mut P,
    settings: &SqpSettings,
    name: &str,
) -> Result<Bounds, SqpError> {
    let (n, m) = (problem.n(), problem.m());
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
                    problem: name.to_string(),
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
    Ok(bd)
}

/// The problem's Jacobian, Hessian and residual-Jacobian patterns, each
/// checked against the problem's sizes.
fn read_patterns<P: Problem>(
    problem: &P,
    name: &str,
) -> Result<(CscPattern, CscPattern, CscPattern), SqpError> {
    let (n, m, nr) = (problem.n(), problem.m(), problem.n_residuals());
    let jp = problem.jacobian_pattern();
    check_pattern(name, "jacobian", &jp, m, n, false)?;
    let hp = problem.hessian_pattern();
    if problem.has_hessian() {
        check_pattern(name, "hessian", &hp, n, n, true)?;
    }
    let jrp = problem.residual_jacobian_pattern();
    if nr > 0 {
        check_pattern(name, "residual_jacobian", &jrp, nr, n, false)?;
    }
    Ok((jp, hp, jrp))
}

/// First derivatives at the start projected into the bounds (checked
/// finite, and the problem's own check there), and the scaling from them.
fn start_scaling<P: Problem>(
    problem: &mut P,
    settings: &SqpSettings,
    name: &str,
    x0: &[f64],
    bd: &Bounds,
    jp: &CscPattern,
) -> Result<Scaling, SqpError> {
    let n = x0.len();
    let xs: Vec<f64> = (0..n).map(|j| x0[j].max(bd.xl[j]).min(bd.xu[j])).collect();
    let mut grad = vec![0.0; n];
    let mut jac = vec![0.0; jp.nnz()];
    problem.gradient(&xs, &mut grad);
    check_finite(name, Callback::Gradient, &grad)?;
    problem.jacobian(&xs, &mut jac);
    check_finite(name, Callback::Jacobian, &jac)?;
    problem.validate_at(&xs)?;
    Ok(if settings.scaling {
        Scaling::gradient_based(&grad, jp, &jac, settings.scaling_max_gradient)
    } else {
        Scaling::unit(problem.m())
    })
}

/// The Hessian work (dense path for BFGS or up to `DENSE_MAX_N`
/// variables, else the exact or Gauss-Newton pattern, or the diagonal for
/// L-BFGS with its low-rank slots in the QP) and the normal QP.
fn qp_buffers(
    n: usize,
    settings: &SqpSettings,
    bd: &Bounds,
    (jp, hp, jrp): (&CscPattern, &CscPattern, &CscPattern),
) -> Result<(HessianWork, Qp), SqpError> {
    let dense = settings.hessian == HessianMode::Bfgs || n <= DENSE_MAX_N;
    let kind = match settings.hessian {
        _ if dense => ModelKind::Dense,
        HessianMode::GaussNewton => ModelKind::GaussNewton,
        HessianMode::Lbfgs => ModelKind::Diagonal,
        _ => ModelKind::Exact,
    };
    let can_be_active = |i: usize| bd.gl[i].is_finite() || bd.gu[i].is_finite();
    let mut hess =
        HessianWork::new(n, kind, hp, jp, can_be_active, jrp, dense).map_err(SqpError::QpSetup)?;
    if settings.hessian == HessianMode::Lbfgs {
        hess = hess.with_lbfgs(settings.lbfgs_memory);
    }
    let signs = hess.low_rank_signs();
    if !signs.is_empty() && settings.qp_method == QpMethod::DenseActiveSet {
        return Err(SqpError::QpSetup(
            "qp_method DenseActiveSet cannot take the L-BFGS low-rank term on the sparse path; \
             use Auto or SparseActiveSet"
                .into(),
        ));
    }
    let qp = Qp::new(n, bd, false, settings, jp, &hess.pu, &signs).map_err(SqpError::QpSetup)?;
    // Only the exact mode: on Gauss-Newton (singular J_r^T J_r) it was
    // measured mixed (gait rigid 0.18 m 139 -> 72 iterations, SEA with
    // K_opt 0.16 m 44 -> 82), so that path keeps clarabel's answers.
    hess.definite = settings.hessian == HessianMode::Exact && qp.needs_definite_p();
    Ok((hess, qp))
}

impl<P: Problem> Solver<P> {
    /// Validate settings and problem data (sizes, bounds, callbacks finite
    /// at the starting point) and allocate everything the solve needs.
    pub fn new(mut problem: P, settings: SqpSettings) -> Result<Self, SqpError> {
        settings.validate()?;
        problem.validate()?;
        let name = problem.name().to_string();
        let (n, m, nr) = (problem.n(), problem.m(), problem.n_residuals());
        if n == 0 {
            return Err(SqpError::EmptyProblem { problem: name });
        }
        check_hessian_available(&problem, &settings, &name)?;
        let mut bd = read_bounds(&mut problem, &settings, &name)?;
        let mut x0 = vec![0.0; n];
        problem.initial_point(&mut x0);
        check_finite(&name, Callback::InitialPoint, &x0)?;
        let (jp, hp, jrp) = read_patterns(&problem, &name)?;
        let scale = start_scaling(&mut problem, &settings, &name, &x0, &bd, &jp)?;
        for i in 0..m {
            bd.gl[i] *= scale.g[i];
            bd.gu[i] *= scale.g[i];
        }
        let (hess, qp) = qp_buffers(n, &settings, &bd, (&jp, &hp, &jrp))?;
        let (record, max_iter) = (settings.record_history, settings.max_iter);
        let mut s = Solver {
            problem,
            settings,
            bd,
            n,
            m,
            nr,
            ws: Workspace::new(n, m, jp.nnz(), jrp.nnz()),
            hess,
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
            jrows: RowView::new(&jp),
            jp,
        };
        s.evaluate_start()?;
        Ok(s)
    }

    /// The problem (e.g. to read its own state after a solve).
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// The problem, to change its data (not its sizes, patterns or which
    /// bounds are finite); call [`Solver::reload`] after.
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.problem
    }

    /// After the problem's data changed ([`Solver::problem_mut`], e.g. a
    /// re-targeted parameter): re-reads its bounds and initial point and
    /// re-scales there, as `new` does, keeping the patterns and the QP, so
    /// the next solve pays no construction. Errors when the size, the
    /// Jacobian's nonzero count or the finiteness of a bound changed.
    pub fn reload(&mut self) -> Result<(), SqpError> {
        let name = self.problem.name().to_string();
        let dim = |what, expected, got| SqpError::DimensionMismatch {
            problem: name.clone(),
            what,
            expected,
            got,
        };
        let p = &mut self.problem;
        for (what, expected, got) in [
            ("n", self.n, p.n()),
            ("m", self.m, p.m()),
            ("n_residuals", self.nr, p.n_residuals()),
            (
                "jacobian nonzeros",
                self.jp.nnz(),
                p.jacobian_pattern().nnz(),
            ),
        ] {
            if expected != got {
                return Err(dim(what, expected, got));
            }
        }
        let mut bd = read_bounds(p, &self.settings, &name)?;
        // The QP's rows were laid out for these kinds of bounds.
        let kind = |b: &Bounds, i: usize| (b.gl[i].is_finite(), b.gu[i].is_finite(), b.is_eq(i));
        let xkind = |b: &Bounds, j: usize| (b.xl[j].is_finite(), b.xu[j].is_finite());
        let changed = (0..self.m)
            .find(|&i| kind(&bd, i) != kind(&self.bd, i))
            .map(|i| (i, 0));
        let changed = changed.or_else(|| {
            (0..self.n)
                .find(|&j| xkind(&bd, j) != xkind(&self.bd, j))
                .map(|j| (j, 1))
        });
        if let Some((row, col)) = changed {
            return Err(SqpError::QpSetup(format!(
                "problem `{name}`: the kind of {} bound {row} (finite sides, equality) changed since Solver::new",
                ["constraint", "variable"][col]
            )));
        }
        p.initial_point(&mut self.x0);
        check_finite(&name, Callback::InitialPoint, &self.x0)?;
        self.scale = start_scaling(p, &self.settings, &name, &self.x0, &bd, &self.jp)?;
        for i in 0..self.m {
            bd.gl[i] *= self.scale.g[i];
            bd.gu[i] *= self.scale.g[i];
        }
        self.bd = bd;
        self.lam_g0.fill(0.0);
        self.lam_x0.fill(0.0);
        self.evaluate_start()
    }

    /// The KKT error at the start of the next solve (the warm start, or the
    /// initial point), before any iteration.
    pub fn start_kkt(&mut self) -> super::info::Kkt {
        self.compute_kkt()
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
    pub(super) fn evaluate_start(&mut self) -> Result<(), SqpError> {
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
}
