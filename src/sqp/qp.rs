//! The QP subproblem, solved by clarabel:
//!
//! ```text
//! min 0.5 d^T P d + q^T d
//! s.t. gl <= c + J d <= gu   (rows only for finite sides; zero cone if gl = gu)
//!      xl <= x + d <= xu     (nonnegative cone)
//! ```
//!
//! and its elastic form, with slacks `p, n >= 0` per constraint and
//! `gl <= c + J d + p - n <= gu`, objective `+ nu sum(p + n)`: always
//! feasible, it minimises the l1 merit function's model.
//!
//! The sparsity pattern (the Jacobian's structural nonzeros, the Hessian
//! model's upper-triangular pattern) is fixed at setup; each iteration only
//! overwrites the values through clarabel's `update_P/q/A/b`, so one
//! clarabel solver lives across all SQP iterations (presolve and
//! zero-dropping are off to keep updates legal).
//!
//! With limited-memory BFGS on the sparse path the Hessian is
//! `P + sum_i sign_i l_i l_i^T` ([`Qp::set_low_rank`]). The sparse active
//! set takes it exactly (lifted KKT slots). clarabel needs one positive
//! semidefinite sparse `P`: it gets the convex majorant
//! `P + max_i |l_i|^2 I` over the positive slots (the negative terms
//! dropped), which bounds the true Hessian from above, so its step is a
//! shorter, still descending step of the same merit function (used only
//! when the active set is not certified, and for the elastic QP).
//!
//! The normal QP may instead go to an active-set method
//! ([`super::qp_method`]): `load` keeps the data in its natural form as
//! well, `solve` tries the method first, certifies its answer on the QP's
//! KKT conditions, and hands clarabel the data (only then) when the answer
//! is not certified.
use super::clarabel_qp::{self, ClarabelOutcome, ConeRows};
use super::pattern::{CscPattern, RowView};
use super::qp_method::{certify, make_backend, ActiveSetQp, ActiveSetStatus, LowRank, QpData};
use super::settings::SqpSettings;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};

/// Source of one nonzero of `A`: an entry of `J` times a sign, or a constant.
#[derive(Debug, Clone, Copy)]
enum ASrc {
    Jac(usize, f64),
    Const(f64),
}

/// clarabel's `A` values from the Jacobian's.
fn fill_a(a_nz: &mut [f64], a_src: &[ASrc], jac: &[f64]) {
    for (v, s) in a_nz.iter_mut().zip(a_src) {
        *v = match *s {
            ASrc::Jac(idx, sg) => sg * jac[idx],
            ASrc::Const(v) => v,
        };
    }
}

/// How clarabel's answer is usable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpOutcome {
    /// Solved (or almost) to tolerance.
    Solved,
    /// Stopped early (iterations, lack of progress) with a finite iterate.
    Inaccurate,
    /// Primal infeasible: the linearisation is inconsistent.
    Infeasible,
    /// Dual infeasible (unbounded), numerical error or non-finite output.
    Failed,
}

/// Problem bounds with infinite sides removed, shared by the QP forms.
#[derive(Debug, Clone)]
pub struct Bounds {
    /// Variable lower bounds (`-inf` where absent).
    pub xl: Vec<f64>,
    /// Variable upper bounds (`+inf` where absent).
    pub xu: Vec<f64>,
    /// Constraint lower bounds (`-inf` where absent).
    pub gl: Vec<f64>,
    /// Constraint upper bounds (`+inf` where absent).
    pub gu: Vec<f64>,
}

impl Bounds {
    /// Whether constraint i is an equality.
    pub fn is_eq(&self, i: usize) -> bool {
        self.gl[i] == self.gu[i]
    }
    /// l1 violation of constraint i at value `c`.
    pub fn viol(&self, i: usize, c: f64) -> f64 {
        (self.gl[i] - c).max(c - self.gu[i]).max(0.0)
    }
}

/// Count and wall-clock time of a QP form's solves since the last reset.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QpStats {
    /// Number of solves.
    pub solves: u64,
    /// Total time inside clarabel's `solve` [s].
    pub time_s: f64,
    /// Slowest single solve [s].
    pub max_s: f64,
    /// Solves the active-set method answered (certified).
    pub active_set: u64,
    /// Solves where the active-set method failed or was not certified and
    /// clarabel answered instead.
    pub fallbacks: u64,
    /// Active-set solves whose warm-start working set was the final one.
    pub warm_hits: u64,
    /// Sum over active-set solves of the final working-set size.
    pub active_sum: u64,
    /// Working-set changes (after the warm start) over all active-set solves.
    pub active_set_iterations: u64,
}

/// The normal QP's data in natural form, for an active-set method.
struct Natural {
    backend: Box<dyn ActiveSetQp>,
    rows: RowView,
    pu: CscPattern,
    jac: Vec<f64>,
    r: Vec<f64>,
    p_changed: bool,
}

/// The matrices (pattern; values are set at build time), cones and
/// settings of a clarabel solver not yet built.
struct ClarabelSetup {
    pm: CscMatrix<f64>,
    am: CscMatrix<f64>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
}

/// One QP form (normal or elastic) with its live clarabel solver.
pub struct Qp {
    /// Solve statistics (reset by the SQP at the start of each solve).
    pub stats: QpStats,
    n: usize,
    m: usize,
    /// clarabel's rows over the two-sided rows (constraints, then variable
    /// bounds); the elastic slack rows follow them.
    cr: ConeRows,
    /// Sides of the two-sided rows in the step `d` (`g - c`, `x_bound - x`).
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Multipliers of the two-sided rows (clarabel's answer).
    y: Vec<f64>,
    a_src: Vec<ASrc>,
    a_nz: Vec<f64>,
    p_nz: Vec<f64>,
    /// Low-rank Hessian columns (n per slot), their signs, whether the
    /// term is on, clarabel's majorant `P` and the diagonal of `P`.
    lr: Vec<f64>,
    lr_sign: Vec<f64>,
    lr_on: bool,
    p_cl: Vec<f64>,
    p_diag: Vec<usize>,
    q: Vec<f64>,
    b: Vec<f64>,
    elastic: bool,
    /// clarabel, built on first use (an active-set method may answer every
    /// QP: its setup, a KKT pattern with AMD and symbolic factorisation,
    /// would then be wasted; it cost ~40 % of the chain's N = 300 solve).
    solver: Option<DefaultSolver<f64>>,
    /// What building clarabel needs, until it is built.
    setup: Option<Box<ClarabelSetup>>,
    natural: Option<Natural>,
    /// clarabel has not been given the data of the last `load`/`reload_rhs`.
    stale_p: bool,
    stale_a: bool,
    stale_rhs: bool,
}

impl std::fmt::Debug for Qp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Qp")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("rows", &self.cr.rows.len())
            .field("elastic", &self.elastic)
            .field("active_set", &self.natural.as_ref().map(|n| &n.backend))
            .finish()
    }
}

/// The rows of the QP in clarabel order over the two-sided rows `k < m`
/// (constraints) and `m + j` (variable bounds), the number of elastic slack
/// pairs, and each constraint's slack index.
fn qp_rows(n: usize, bd: &Bounds, elastic: bool) -> (ConeRows, usize, Vec<usize>) {
    let m = bd.gl.len();
    let mut slack_of = vec![usize::MAX; m];
    let mut nc = 0;
    for (i, s) in slack_of.iter_mut().enumerate() {
        if bd.gl[i].is_finite() || bd.gu[i].is_finite() {
            if elastic {
                *s = nc;
            }
            nc += 1;
        }
    }
    let nslack = if elastic { nc } else { 0 };
    let cr = ConeRows::new(
        m + n,
        |k| k < m && bd.is_eq(k) && bd.gl[k].is_finite(),
        |k| if k < m { bd.gl[k] } else { bd.xl[k - m] }.is_finite(),
        |k| if k < m { bd.gu[k] } else { bd.xu[k - m] }.is_finite(),
    );
    (cr, nslack, slack_of)
}

/// `A` in CSC: for each QP variable (d, then the slacks p and n), its rows
/// and where each value comes from. The slack rows (`p, n >= 0`) follow
/// the rows of `cr`.
fn a_matrix(
    n: usize,
    cr: &ConeRows,
    nslack: usize,
    slack_of: &[usize],
    jac: &CscPattern,
) -> (Vec<usize>, Vec<usize>, Vec<ASrc>) {
    let m = slack_of.len();
    let nv = n + 2 * nslack;
    let base = cr.rows.len();
    // QP rows of each constraint and bound.
    let (mut g_rows, mut x_rows) = (vec![Vec::new(); m], vec![Vec::new(); n]);
    for (r, &(k, sg)) in cr.rows.iter().enumerate() {
        if k < m {
            g_rows[k].push((r, sg));
        } else {
            x_rows[k - m].push((r, sg));
        }
    }
    let mut colptr = vec![0usize; nv + 1];
    let mut rowval = Vec::new();
    let mut a_src = Vec::new();
    let mut col: Vec<(usize, ASrc)> = Vec::new();
    for c in 0..nv {
        col.clear();
        if c < n {
            for k in jac.col(c) {
                for &(r, sg) in &g_rows[jac.rowval()[k]] {
                    col.push((r, ASrc::Jac(k, sg)));
                }
            }
            for &(r, sg) in &x_rows[c] {
                col.push((r, ASrc::Const(sg)));
            }
        } else {
            // Slack variable k: p_c = c, n_c = nslack + c.
            let k = c - n;
            let sc = k % nslack.max(1);
            let sign_p = if k < nslack { 1.0 } else { -1.0 };
            for (r, &(idx, sg)) in cr.rows.iter().enumerate() {
                if idx < m && slack_of[idx] == sc {
                    col.push((r, ASrc::Const(sg * sign_p)));
                }
            }
            col.push((base + k, ASrc::Const(-1.0)));
        }
        col.sort_by_key(|e| e.0);
        for &(r, s) in &col {
            rowval.push(r);
            a_src.push(s);
        }
        colptr[c + 1] = rowval.len();
    }
    (colptr, rowval, a_src)
}

impl Qp {
    /// Build the pattern and a clarabel solver for n variables and the
    /// bounds `bd`; `elastic` adds the slack pairs. `jac` is the Jacobian's
    /// pattern (m x n) and `pu` the upper-triangular pattern of the QP
    /// Hessian (n x n); one low-rank Hessian slot per entry of
    /// `slot_sign` (empty: none).
    pub fn new(
        n: usize,
        bd: &Bounds,
        elastic: bool,
        set: &SqpSettings,
        jac: &CscPattern,
        pu: &CscPattern,
        slot_sign: &[f64],
    ) -> Result<Self, String> {
        let m = bd.gl.len();
        let (cr, nslack, slack_of) = qp_rows(n, bd, elastic);
        let (colptr, rowval, a_src) = a_matrix(n, &cr, nslack, &slack_of, jac);
        let nv = colptr.len() - 1;
        let nr = cr.rows.len() + 2 * nslack;
        let a_nz: Vec<f64> = a_src
            .iter()
            .map(|s| match *s {
                ASrc::Jac(_, sg) => sg,
                ASrc::Const(v) => v,
            })
            .collect();
        // P: the given upper pattern on the d block, identity values for setup.
        let mut pcol = pu.colptr().to_vec();
        pcol.resize(nv + 1, pu.nnz());
        let p_nz: Vec<f64> = pu
            .entries()
            .map(|(i, j, _)| if i == j { 1.0 } else { 0.0 })
            .collect();
        let pm = CscMatrix::new(nv, nv, pcol, pu.rowval().to_vec(), p_nz.clone());
        let am = CscMatrix::new(nr, nv, colptr, rowval, a_nz.clone());
        let q = vec![0.0; nv];
        let b = vec![0.0; nr];
        let cones = cr.cones(2 * nslack);
        let cs = clarabel_qp::settings(set.qp_max_iter, set.qp_tol);
        let setup = Some(Box::new(ClarabelSetup {
            pm,
            am,
            cones,
            settings: cs,
        }));
        let natural = if elastic {
            None
        } else {
            make_backend(set.qp_method, n, jac, pu, bd, 0, slot_sign).map(|backend| Natural {
                backend,
                rows: RowView::new(jac),
                pu: pu.clone(),
                jac: vec![0.0; jac.nnz()],
                r: vec![0.0; n],
                p_changed: true,
            })
        };
        Ok(Qp {
            stats: QpStats::default(),
            n,
            m,
            cr,
            lo: vec![0.0; m + n],
            hi: vec![0.0; m + n],
            y: vec![0.0; m + n],
            a_src,
            a_nz,
            p_cl: p_nz.clone(),
            p_nz,
            lr: vec![0.0; n * slot_sign.len()],
            lr_sign: slot_sign.to_vec(),
            lr_on: false,
            p_diag: (0..n)
                .map(|j| pu.find(j, j).unwrap_or(usize::MAX))
                .collect(),
            q,
            b,
            elastic,
            solver: None,
            setup,
            natural,
            stale_p: false,
            stale_a: false,
            stale_rhs: false,
        })
    }

    /// Whether the active-set method (if any) needs `P` positive definite.
    pub fn needs_definite_p(&self) -> bool {
        self.natural
            .as_ref()
            .is_some_and(|n| n.backend.needs_definite_p())
    }

    /// Warm start of the active-set method from multipliers (SQP
    /// convention; all zero for a cold start).
    pub fn seed(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        if let Some(nat) = self.natural.as_mut() {
            nat.backend.seed(lam_g, lam_x);
        }
    }

    /// Load the data: `p` (values on the Hessian pattern given to `new`), `q_d`
    /// (length n), the Jacobian, the linearisation constants `c` (length m,
    /// usually `g(x)`), the current `x`, and the elastic weight `nu`.
    #[allow(clippy::too_many_arguments)]
    pub fn load(
        &mut self,
        p: &[f64],
        q_d: &[f64],
        jac: &[f64],
        c: &[f64],
        x: &[f64],
        bd: &Bounds,
        nu: f64,
    ) -> Result<(), String> {
        let n = self.n;
        self.p_nz.copy_from_slice(p);
        match self.natural.as_mut() {
            // clarabel's A only if the active-set answer is not used.
            Some(nat) => nat.jac.copy_from_slice(jac),
            None => fill_a(&mut self.a_nz, &self.a_src, jac),
        }
        self.q[..n].copy_from_slice(q_d);
        for v in &mut self.q[n..] {
            *v = nu;
        }
        self.fill_sides(c, x, bd);
        if let Some(nat) = self.natural.as_mut() {
            nat.p_changed = true;
        }
        self.stale_p = true;
        self.stale_a = true;
        self.stale_rhs = true;
        Ok(())
    }

    /// The low-rank Hessian term of the next `load` (`cols`: n per slot of
    /// `new`'s `slot_sign`), or none.
    pub fn set_low_rank(&mut self, cols: Option<&[f64]>) {
        if self.lr.is_empty() {
            return;
        }
        self.lr_on = cols.is_some();
        match cols {
            Some(c) => self.lr.copy_from_slice(c),
            None => self.lr.fill(0.0),
        }
    }

    /// clarabel's `P`: `P`, plus the majorant of the low-rank term (module
    /// doc) when it is on.
    fn clarabel_p(&mut self) -> &Vec<f64> {
        if !self.lr_on {
            return &self.p_nz;
        }
        let n = self.n;
        let shift = self
            .lr
            .chunks_exact(n)
            .zip(&self.lr_sign)
            .filter(|(_, &sg)| sg > 0.0)
            .fold(0.0f64, |m, (l, _)| m.max(super::dense::dot(l, l)));
        self.p_cl.copy_from_slice(&self.p_nz);
        for &k in &self.p_diag {
            if k != usize::MAX {
                self.p_cl[k] += shift;
            }
        }
        &self.p_cl
    }

    /// Give clarabel whatever changed since it last solved (building it
    /// with the current data on first use).
    fn push_to_clarabel(&mut self) -> Result<(), String> {
        if self.stale_a {
            if let Some(nat) = &self.natural {
                fill_a(&mut self.a_nz, &self.a_src, &nat.jac);
            }
        }
        if let Some(mut st) = self.setup.take() {
            st.pm.nzval.copy_from_slice(self.clarabel_p());
            st.am.nzval.copy_from_slice(&self.a_nz);
            let s = DefaultSolver::new(&st.pm, &self.q, &st.am, &self.b, &st.cones, st.settings)
                .map_err(|e| e.to_string())?;
            self.solver = Some(s);
            self.stale_p = false;
            self.stale_a = false;
            self.stale_rhs = false;
            return Ok(());
        }
        if self.solver.is_none() {
            return Err("clarabel solver missing".into());
        }
        if self.stale_p {
            self.clarabel_p();
            let p = if self.lr_on { &self.p_cl } else { &self.p_nz };
            if let Some(s) = self.solver.as_mut() {
                s.update_P(p).map_err(|e| e.to_string())?;
            }
            self.stale_p = false;
        }
        let Some(s) = self.solver.as_mut() else {
            return Err("clarabel solver missing".into());
        };
        if self.stale_a {
            s.update_A(&self.a_nz).map_err(|e| e.to_string())?;
            self.stale_a = false;
        }
        if self.stale_rhs {
            s.update_q(&self.q).map_err(|e| e.to_string())?;
            s.update_b(&self.b).map_err(|e| e.to_string())?;
            self.stale_rhs = false;
        }
        Ok(())
    }

    /// Replace only the linearisation constants and `q_d` (second-order
    /// correction).
    pub fn reload_rhs(
        &mut self,
        q_d: &[f64],
        c: &[f64],
        x: &[f64],
        bd: &Bounds,
    ) -> Result<(), String> {
        self.q[..self.n].copy_from_slice(q_d);
        self.fill_sides(c, x, bd);
        self.stale_rhs = true;
        Ok(())
    }

    /// The sides of the two-sided rows in the step `d` and clarabel's
    /// right-hand sides from them (the slack rows' stay zero).
    fn fill_sides(&mut self, c: &[f64], x: &[f64], bd: &Bounds) {
        let m = self.m;
        for i in 0..m {
            self.lo[i] = bd.gl[i] - c[i];
            self.hi[i] = bd.gu[i] - c[i];
        }
        for j in 0..self.n {
            self.lo[m + j] = bd.xl[j] - x[j];
            self.hi[m + j] = bd.xu[j] - x[j];
        }
        self.cr.rhs(&self.lo, &self.hi, &mut self.b);
    }

    /// Solve; on a usable outcome write the step `d` (length n) and the
    /// multipliers `lam_g` (length m) and `lam_x` (length n) in the
    /// convention `grad f + J^T lam_g + lam_x + P d = 0`. Returns the
    /// outcome and clarabel's iteration count.
    pub fn solve(
        &mut self,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> (QpOutcome, u32) {
        let t = std::time::Instant::now();
        let r = self.solve_timed(d, lam_g, lam_x);
        let dt = t.elapsed().as_secs_f64();
        self.stats.solves += 1;
        self.stats.time_s += dt;
        self.stats.max_s = self.stats.max_s.max(dt);
        r
    }

    /// The active-set method if any and certified, else clarabel.
    fn solve_timed(
        &mut self,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> (QpOutcome, u32) {
        if let Some(nat) = self.natural.as_mut() {
            let data = QpData {
                pu: &nat.pu,
                p: &self.p_nz,
                q: &self.q[..self.n],
                rows: &nat.rows,
                jac: &nat.jac,
                lo: &self.lo[..self.m],
                hi: &self.hi[..self.m],
                dl: &self.lo[self.m..],
                du: &self.hi[self.m..],
                p_changed: nat.p_changed,
                low_rank: self.lr_on.then_some(LowRank {
                    cols: &self.lr,
                    sign: &self.lr_sign,
                }),
            };
            let rep = nat.backend.solve(&data, d, lam_g, lam_x);
            nat.p_changed = false;
            if rep.status == ActiveSetStatus::Solved && certify(&data, d, lam_g, lam_x, &mut nat.r)
            {
                let st = &mut self.stats;
                st.active_set += 1;
                st.warm_hits += u64::from(rep.warm_hit);
                st.active_sum += rep.active as u64;
                st.active_set_iterations += u64::from(rep.iterations);
                return (QpOutcome::Solved, rep.iterations);
            }
            self.stats.fallbacks += 1;
        }
        if self.push_to_clarabel().is_err() {
            return (QpOutcome::Failed, 0);
        }
        let Some(solver) = self.solver.as_mut() else {
            return (QpOutcome::Failed, 0);
        };
        solver.solve();
        let sol = &solver.solution;
        let outcome = match clarabel_qp::outcome(sol) {
            ClarabelOutcome::Solved => QpOutcome::Solved,
            ClarabelOutcome::Inaccurate => QpOutcome::Inaccurate,
            ClarabelOutcome::PrimalInfeasible => return (QpOutcome::Infeasible, sol.iterations),
            ClarabelOutcome::DualInfeasible | ClarabelOutcome::Failed => {
                return (QpOutcome::Failed, sol.iterations)
            }
        };
        d.copy_from_slice(&sol.x[..self.n]);
        self.cr.multipliers(&sol.z, &mut self.y);
        lam_g.copy_from_slice(&self.y[..self.m]);
        lam_x.copy_from_slice(&self.y[self.m..]);
        if let Some(nat) = self.natural.as_mut() {
            nat.backend.fallback_solution(lam_g, lam_x);
        }
        (outcome, sol.iterations)
    }
}
