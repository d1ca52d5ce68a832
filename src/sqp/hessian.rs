//! The QP Hessian: the model (exact, Gauss-Newton or damped BFGS) and its
//! convexification, all on one fixed sparse upper-triangular pattern `P`
//! (clarabel's layout) chosen in `Solver::new`. Clarabel needs a positive
//! semidefinite `P`; an exact Lagrangian Hessian often is indefinite even
//! where the reduced Hessian on the active constraints is positive definite.
//! We therefore try, in order:
//!
//! 1. `P = H` (Newton step unchanged);
//! 2. `P = H + rho (sum_a J_a^T J_a + sum_b e_b e_b^T)` over the constraints
//!    and bounds predicted active by the last QP, with the QP objective
//!    also shifted by `-rho J_a^T t_a` so that the added term is
//!    `rho/2 |J_a d - t_a|^2`, which vanishes on the predicted active face:
//!    when the prediction is right the QP solution and its multipliers are
//!    exactly those of the indefinite QP (Debreu's lemma makes `P` positive
//!    definite for large enough `rho`);
//! 3. `P = H + delta I`, with Ipopt's rule for `delta` (start from a third
//!    of the last shift, grow by 8, first by 100). When the QP method needs
//!    a definite `P` (exact mode, dense active set) this is Ipopt's inertia
//!    correction on top of the augmentation (`H + rho A + delta I`
//!    definite), never the semidefinite test of 1-2, whose slack is
//!    relative to the largest diagonal entry and hides negative curvature
//!    of the smaller ones.
//!
//! The pattern of `P` is the union of the model's pattern, the diagonal and
//! `J_i^T J_i` of every constraint row that can be active, so every step
//! writes values only. Definiteness is tested by a sparse `L D L^T`
//! factorisation (clarabel's QDLDL, AMD ordering computed once, no
//! regularisation): positive definite iff every pivot is positive.
//!
//! ## Memory allocation
//! Everything is sized in [`HessianWork::new`]; the dense BFGS matrix
//! (n x n) exists only on the dense path ([`HessianWork::has_bfgs`]).
use super::dense;
use super::lbfgs::Lbfgs;
use super::pattern::{CscPattern, RowView};
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

/// Relative pivot floor of the definiteness test: a pivot below this
/// fraction of its diagonal entry was lost to cancellation and counts as zero.
const PIVOT_FLOOR: f64 = 1e-14;
/// `P` counts as positive semidefinite (clarabel's requirement) when
/// `P + PSD_SLACK (1 + max |h_jj|) I` is positive definite: zero curvature
/// (a variable that enters only linearly, e.g. the states of a
/// transcription) is kept rather than shifted away, which would turn the
/// Newton step into a damped gradient step.
const PSD_SLACK: f64 = 1e-9;
/// Largest diagonal shift tried before the convexification gives up.
const MAX_SHIFT: f64 = 1e20;
/// Ipopt's `delta_w` schedule (`first_hessian_perturbation`,
/// `perturb_dec_fact`, `perturb_inc_fact`, `perturb_inc_fact_first`,
/// `min_hessian_perturbation`): the inertia correction's shifts and the
/// extra shift after a failed line search both follow it.
const DELTA_FIRST: f64 = 1e-4;
const DELTA_DEC: f64 = 1.0 / 3.0;
const DELTA_INC: f64 = 8.0;
const DELTA_INC_FIRST: f64 = 100.0;
const DELTA_MIN: f64 = 1e-20;

/// For each row of a sparse matrix `A`, the products `A_ia A_ib`
/// (`col_a <= col_b`) that `A^T A` adds to the upper pattern of `P`.
///
/// Memory: one `u32` per pair (its position in `P`) plus the row view of
/// `A` (three words per nonzero); the two factors of a pair are found by
/// walking the row in the same order as when the pairs were indexed. A
/// row with k nonzeros has k (k + 1) / 2 pairs, so this is what dominates
/// the Hessian work of an OCP with long constraint rows (the gait OCP:
/// 4 878 rows of ~27 nonzeros, 1.8 M pairs).
#[derive(Debug, Clone)]
pub struct RowPairs {
    ptr: Vec<usize>,
    /// Position in `P` of each pair, row by row.
    pos: Vec<u32>,
    /// `A` by rows (positions of the factors in `A`'s values).
    rv: RowView,
}

/// One term `A_S^T A_S` of [`upper_product_pattern`]: `A`, its row view
/// and which rows `S` it keeps.
type ProductTerm<'a> = (&'a CscPattern, &'a RowView, &'a dyn Fn(usize) -> bool);

/// Upper pattern of `I + M + sum_t A_t,S^T A_t,S` (n x n) by a column-wise
/// symbolic product: column c holds c, the rows of `M`'s column c (an
/// upper pattern) and, for every kept row i of `A_t` touching column c,
/// the columns r <= c of row i. Marking each column's rows once costs the
/// distinct entries plus one visit per (row, column <= c) pair, and needs
/// no buffer of all pairs (the gait OCP has 1.8 M of them, ~99 % repeats).
fn upper_product_pattern(n: usize, m: &CscPattern, terms: &[ProductTerm<'_>]) -> CscPattern {
    let mut mark = vec![usize::MAX; n];
    let mut colptr = Vec::with_capacity(n + 1);
    colptr.push(0);
    let mut rowval = Vec::new();
    let mut col = Vec::new();
    for c in 0..n {
        col.clear();
        let mut add = |r: usize| {
            if mark[r] != c {
                mark[r] = c;
                col.push(r);
            }
        };
        add(c);
        m.col(c).for_each(|k| add(m.rowval()[k]));
        for &(a, rv, keep) in terms {
            for k in a.col(c) {
                let i = a.rowval()[k];
                if keep(i) {
                    // A row's columns are increasing: stop past the diagonal.
                    rv.row(i)
                        .map(|x| rv.col[x])
                        .take_while(|&r| r <= c)
                        .for_each(&mut add);
                }
            }
        }
        col.sort_unstable();
        rowval.extend_from_slice(&col);
        colptr.push(rowval.len());
    }
    CscPattern::new(n, n, colptr, rowval).expect("sorted upper columns form a valid pattern")
}

impl RowPairs {
    /// Index the pairs of the rows of `A` (given by its row view `rv`)
    /// into the upper pattern `pu`, which must contain them (only the rows
    /// `use_row` selects).
    fn new(rv: RowView, pu: &CscPattern, use_row: impl Fn(usize) -> bool) -> Self {
        let nrows = rv.ptr.len() - 1;
        let mut ptr = vec![0; nrows + 1];
        let n_pairs: usize = (0..nrows)
            .filter(|&i| use_row(i))
            .map(|i| {
                let k = rv.row(i).len();
                k * (k + 1) / 2
            })
            .sum();
        let mut pos = Vec::with_capacity(n_pairs);
        for i in 0..nrows {
            if use_row(i) {
                for x in rv.row(i) {
                    for y in rv.row(i) {
                        let (ca, cb) = (rv.col[x], rv.col[y]);
                        if ca <= cb {
                            let k = pu.find(ca, cb).expect("pair in the P pattern");
                            pos.push(u32::try_from(k).expect("P has fewer than 2^32 nonzeros"));
                        }
                    }
                }
            }
            ptr[i + 1] = pos.len();
        }
        RowPairs { ptr, pos, rv }
    }

    /// `out += w A_i^T A_i` for row i with values `v`.
    fn add_row(&self, i: usize, w: f64, v: &[f64], out: &mut [f64]) {
        let mut e = self.ptr[i];
        if e == self.ptr[i + 1] {
            return;
        }
        let rv = &self.rv;
        for x in rv.row(i) {
            let wa = w * v[rv.pos[x]];
            for y in rv.row(i) {
                if rv.col[x] <= rv.col[y] {
                    out[self.pos[e] as usize] += wa * v[rv.pos[y]];
                    e += 1;
                }
            }
        }
        debug_assert_eq!(e, self.ptr[i + 1]);
    }

    /// `|A_i|^2` (0 for a row that was not selected).
    fn row_norm2(&self, i: usize, v: &[f64]) -> f64 {
        if self.ptr[i] == self.ptr[i + 1] {
            return 0.0;
        }
        self.rv.row(i).map(|x| v[self.rv.pos[x]].powi(2)).sum()
    }
}

/// Which model the pattern must hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelKind {
    /// Every entry (dense BFGS, or a tiny problem).
    Dense,
    /// The problem's exact Hessian pattern.
    Exact,
    /// `J_r^T J_r`.
    GaussNewton,
    /// The diagonal only: limited-memory BFGS on the sparse path (`sigma I`
    /// on `P`, the low-rank part lifted in the QP; positive definite, so
    /// no augmentation is ever needed).
    Diagonal,
}

/// Buffers and state of the Hessian model, sized once.
pub struct HessianWork {
    n: usize,
    /// Upper-triangular pattern of the QP Hessian `P` (clarabel's layout).
    pub pu: CscPattern,
    diag: Vec<usize>,
    /// Model Hessian of this iteration on `pu`: exact, `J_r^T J_r`, or the
    /// BFGS matrix.
    pub h: Vec<f64>,
    /// Convexified QP Hessian on `pu`.
    pub p: Vec<f64>,
    /// The identity on `pu` (feasibility QP).
    pub eye: Vec<f64>,
    /// The problem's lower-triangle Hessian values.
    pub raw: Vec<f64>,
    /// Position in `pu` of each of the problem's Hessian nonzeros.
    raw_pos: Vec<usize>,
    jac_pairs: RowPairs,
    gn_pairs: Option<RowPairs>,
    /// Damped BFGS matrix (n x n column-major; empty off the dense path).
    pub b: Vec<f64>,
    bs: Vec<f64>,
    r: Vec<f64>,
    ldl: QDLDLFactorisation<f64>,
    all: Vec<usize>,
    /// Weight of the active-set augmentation used in the last
    /// [`HessianWork::convexify`] (0 when none).
    pub rho: f64,
    /// Diagonal shift used in the last convexification (0 when none).
    pub delta: f64,
    /// Require `P` positive definite rather than semidefinite (set for a
    /// retry after an unbounded QP).
    pub strict: bool,
    /// The QP method factors `P` itself and needs it positive definite
    /// (the dense active set): a definite `P` without shift (`H`, else the
    /// augmentation) is tried first, before the semidefinite one that only
    /// clarabel takes. An exact gait Hessian indefinite by less than the
    /// slack had passed as semidefinite, the active set refused it, and
    /// clarabel's inexact answers on that nearly singular `P` stalled the
    /// SQP at inf_du 2.5e-4 with ascent steps; definite through the
    /// augmentation, it converged in 10 iterations.
    pub definite: bool,
    delta_last: f64,
    bfgs_scaled: bool,
    /// Extra diagonal shift imposed after a failed line search (a
    /// trust-region-like turn of the next step toward the gradient), set by
    /// [`HessianWork::raise_extra`]; 0 normally.
    pub extra: f64,
    /// The last nonzero `extra`, where the next failed search's starts.
    extra_last: f64,
    /// Limited-memory BFGS (`HessianMode::Lbfgs`): on the dense path its
    /// matrix is written into `b`, on the sparse path `h = sigma I` and the
    /// low-rank part goes to the QP ([`HessianWork::low_rank`]).
    lbfgs: Option<Lbfgs>,
}

impl std::fmt::Debug for HessianWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HessianWork")
            .field("n", &self.n)
            .field("nnz_p", &self.pu.nnz())
            .field("bfgs", &self.has_bfgs())
            .finish()
    }
}

impl HessianWork {
    /// Buffers for the model `kind` on n variables: `hess` is the problem's
    /// lower Hessian pattern (used by `Exact`), `jac` the constraint
    /// Jacobian pattern with `can_be_active(i)` true for rows that enter the
    /// augmentation, `jr` the residual Jacobian pattern (`GaussNewton`).
    /// `bfgs` allocates the dense BFGS matrix (requires `Dense`).
    pub fn new(
        n: usize,
        kind: ModelKind,
        hess: &CscPattern,
        jac: &CscPattern,
        can_be_active: impl Fn(usize) -> bool + Copy,
        jr: &CscPattern,
        bfgs: bool,
    ) -> Result<Self, String> {
        let model = match kind {
            ModelKind::Dense => CscPattern::dense_lower(n).transpose().0,
            ModelKind::Exact => hess.transpose().0,
            ModelKind::GaussNewton | ModelKind::Diagonal => {
                CscPattern::from_entries(n, n, &[]).map_err(|e| e.to_string())?
            }
        };
        let diagonal = kind == ModelKind::Diagonal;
        let can_be_active = move |i| !diagonal && can_be_active(i);
        let (jac_rows, jr_rows) = (RowView::new(jac), RowView::new(jr));
        let all_rows = |_: usize| true;
        let mut terms: Vec<ProductTerm<'_>> = Vec::new();
        if kind == ModelKind::GaussNewton {
            terms.push((jr, &jr_rows, &all_rows));
        }
        if kind != ModelKind::Dense {
            terms.push((jac, &jac_rows, &can_be_active));
        }
        let pu = upper_product_pattern(n, &model, &terms);
        drop((model, terms));
        let diag: Vec<usize> = (0..n).map(|j| pu.find(j, j).expect("diagonal")).collect();
        let raw_pos = if kind == ModelKind::Exact || kind == ModelKind::Dense {
            hess.entries()
                .map(|(i, j, _)| pu.find(j, i).expect("Hessian entry in P"))
                .collect()
        } else {
            Vec::new()
        };
        let jac_pairs = RowPairs::new(jac_rows, &pu, can_be_active);
        // `P` holds `J_r^T J_r` only for the models that use it (an exact
        // model of a problem that also has residuals does not).
        let gn_pairs = (matches!(kind, ModelKind::Dense | ModelKind::GaussNewton)
            && jr.nrows() > 0)
            .then(|| RowPairs::new(jr_rows, &pu, |_| true));
        let nnz = pu.nnz();
        let mut eye = vec![0.0; nnz];
        for &k in &diag {
            eye[k] = 1.0;
        }
        let m = CscMatrix::new(
            n,
            n,
            pu.colptr().to_vec(),
            pu.rowval().to_vec(),
            eye.clone(),
        );
        let opts = QDLDLSettings {
            regularize_enable: false,
            logical: true,
            ..QDLDLSettings::default()
        };
        let ldl = QDLDLFactorisation::new(&m, Some(opts)).map_err(|e| e.to_string())?;
        let mut w = HessianWork {
            n,
            diag,
            h: vec![0.0; nnz],
            p: vec![0.0; nnz],
            eye,
            raw: vec![0.0; hess.nnz()],
            raw_pos,
            jac_pairs,
            gn_pairs,
            b: if bfgs { vec![0.0; n * n] } else { Vec::new() },
            bs: vec![0.0; if bfgs { n } else { 0 }],
            r: vec![0.0; if bfgs { n } else { 0 }],
            ldl,
            all: (0..nnz).collect(),
            pu,
            rho: 0.0,
            delta: 0.0,
            strict: false,
            definite: false,
            delta_last: 0.0,
            bfgs_scaled: false,
            extra: 0.0,
            extra_last: 0.0,
            lbfgs: None,
        };
        w.bfgs_reset();
        Ok(w)
    }

    /// Use limited-memory BFGS with `mem` pairs (see `lbfgs`).
    pub fn with_lbfgs(mut self, mem: usize) -> Self {
        self.lbfgs = Some(Lbfgs::new(self.n, mem));
        self
    }

    /// Whether the dense BFGS matrix is kept (the dense path).
    pub fn has_bfgs(&self) -> bool {
        !self.b.is_empty()
    }

    /// Whether a quasi-Newton model wants the secant pair of each step.
    pub fn wants_secant(&self) -> bool {
        self.lbfgs.is_some() || self.has_bfgs()
    }

    /// The secant update of the quasi-Newton model in use.
    pub fn secant_update(&mut self, s: &[f64], y: &[f64]) -> bool {
        match self.lbfgs.as_mut() {
            Some(l) => l.update(s, y),
            None => self.bfgs_update(s, y),
        }
    }

    /// Signs of the low-rank slots the QP must hold (sparse L-BFGS path;
    /// empty otherwise).
    pub fn low_rank_signs(&self) -> Vec<f64> {
        match &self.lbfgs {
            Some(l) if !self.has_bfgs() => {
                let mut s = vec![1.0; 2 * l.memory()];
                s[l.memory()..].fill(-1.0);
                s
            }
            _ => Vec::new(),
        }
    }

    /// `h` from the limited-memory BFGS state: the dense matrix on the
    /// dense path, else `sigma I` with the low-rank columns refreshed for
    /// [`HessianWork::low_rank`].
    pub fn load_lbfgs(&mut self) {
        let Some(l) = self.lbfgs.as_mut() else {
            return;
        };
        if !self.b.is_empty() {
            l.dense(&mut self.b);
            self.load_bfgs();
            return;
        }
        self.h.fill(0.0);
        for &k in &self.diag {
            self.h[k] = l.sigma();
        }
        l.lift_cols();
    }

    /// The low-rank columns of the sparse L-BFGS model (n per slot, signs
    /// [`HessianWork::low_rank_signs`]), as of the last `load_lbfgs`.
    pub fn low_rank(&self) -> Option<&[f64]> {
        match &self.lbfgs {
            Some(l) if self.b.is_empty() => Some(l.lifted()),
            _ => None,
        }
    }

    /// Reset the BFGS matrix to the identity.
    pub fn bfgs_reset(&mut self) {
        let n = self.n;
        if let Some(l) = self.lbfgs.as_mut() {
            l.reset();
        }
        if !self.has_bfgs() {
            return;
        }
        self.b.fill(0.0);
        for i in 0..n {
            self.b[i + i * n] = 1.0;
        }
        self.bfgs_scaled = false;
    }

    /// `h` from the problem's lower-triangle values in `raw`.
    pub fn load_exact(&mut self) {
        self.h.fill(0.0);
        for (k, &pos) in self.raw_pos.iter().enumerate() {
            self.h[pos] += self.raw[k];
        }
    }

    /// `h` from the dense BFGS matrix.
    pub fn load_bfgs(&mut self) {
        let n = self.n;
        for (i, j, k) in self.pu.entries() {
            self.h[k] = self.b[i + j * n];
        }
    }

    /// `h = J_r^T J_r` from the residual Jacobian values `jr`.
    pub fn gauss_newton(&mut self, jr: &[f64], nr: usize) {
        self.h.fill(0.0);
        if let Some(g) = &self.gn_pairs {
            for i in 0..nr {
                g.add_row(i, 1.0, jr, &mut self.h);
            }
        }
    }

    /// `d^T h d` (the model's curvature along d; with sparse L-BFGS
    /// `d^T B d`, low-rank part included).
    pub fn model_quad(&self, d: &[f64]) -> f64 {
        match &self.lbfgs {
            Some(l) if self.b.is_empty() => l.quad(d),
            _ => self.pu.sym_quad(&self.h, d),
        }
    }

    /// Powell-damped BFGS update of `b` with step `s` and Lagrangian
    /// gradient change `y`. Damping replaces `y` by
    /// `r = theta y + (1 - theta) B s` so that `s^T r >= 0.2 s^T B s`, which
    /// keeps `B` positive definite. Returns false (no update) when `s` is
    /// negligible or there is no BFGS matrix.
    pub fn bfgs_update(&mut self, s: &[f64], y: &[f64]) -> bool {
        let n = self.n;
        if !self.has_bfgs() {
            return false;
        }
        let ss = dense::dot(s, s);
        if !(ss > 1e-30) || !ss.is_finite() {
            return false;
        }
        let sy = dense::dot(s, y);
        if !self.bfgs_scaled {
            if let Some(gamma) = initial_bfgs_scale(ss, sy, y) {
                for i in 0..n {
                    self.b[i + i * n] = gamma;
                }
            }
        }
        self.bfgs_scaled = true;
        dense::symv(&self.b, n, s, &mut self.bs);
        let sbs = dense::dot(s, &self.bs);
        if !(sbs > 0.0) || !sbs.is_finite() {
            return false;
        }
        let theta = powell_theta(sy, sbs);
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr = dense::dot(s, &self.r);
        if !(sr > 0.0) || !sr.is_finite() {
            return false;
        }
        for j in 0..n {
            for i in 0..n {
                self.b[i + j * n] += self.r[i] * self.r[j] / sr - self.bs[i] * self.bs[j] / sbs;
            }
        }
        dense::symmetrize(&mut self.b, n);
        true
    }

    /// Whether `p` is numerically positive semidefinite (see `PSD_SLACK`),
    /// or with `strict` positive definite.
    fn try_factor(&mut self, strict: bool) -> bool {
        let eps = if strict {
            0.0
        } else {
            PSD_SLACK * (1.0 + self.max_diag())
        };
        for &k in &self.diag {
            self.p[k] += eps;
        }
        self.ldl.update_values(&self.all, &self.p);
        for &k in &self.diag {
            self.p[k] -= eps;
        }
        if self.ldl.refactor().is_err() || self.ldl.positive_inertia() < self.n {
            return false;
        }
        // D[k] is the pivot of the permuted column perm[k].
        self.ldl.D.iter().zip(&self.ldl.perm).all(|(&d, &c)| {
            d.is_finite() && d > PIVOT_FLOOR * self.p[self.diag[c]].abs().max(1e-300)
        })
    }

    fn max_diag(&self) -> f64 {
        self.diag
            .iter()
            .fold(0.0f64, |a, &k| a.max(self.h[k].abs()))
    }

    fn fill_p(&mut self, rho: f64, delta: f64, jac: &[f64], wg: &[f64], wx: &[f64]) {
        self.p.copy_from_slice(&self.h);
        if rho > 0.0 {
            for (i, &w) in wg.iter().enumerate() {
                if w != 0.0 {
                    self.jac_pairs.add_row(i, rho * w, jac, &mut self.p);
                }
            }
            for (j, &w) in wx.iter().enumerate() {
                self.p[self.diag[j]] += rho * w;
            }
        }
        let shift = delta + self.extra;
        if shift != 0.0 {
            for &k in &self.diag {
                self.p[k] += shift;
            }
        }
    }

    /// The first augmentation weight `scale / jn`: the Hessian's scale over
    /// the largest `|J_a|^2` of a predicted active row (1 for a bound);
    /// `None` when nothing is predicted active. Weight `k` is `k * scale /
    /// jn`, in that order: the N = 1000 double integrator's degenerate QPs
    /// take a different active-set path (and one went to clarabel) when
    /// `rho` moved by one ulp as `k * (scale / jn)`.
    fn augmentation_scale(&self, jac: &[f64], wg: &[f64], wx: &[f64]) -> Option<(f64, f64)> {
        let mut jn = 0.0f64;
        for (i, &w) in wg.iter().enumerate() {
            if w != 0.0 {
                jn = jn.max(self.jac_pairs.row_norm2(i, jac));
            }
        }
        if wx.iter().any(|&w| w != 0.0) {
            jn = jn.max(1.0);
        }
        (jn > 0.0).then(|| (self.max_diag().max(1.0), jn))
    }

    /// Steps 1 and 2 of the module doc: `P = H`, else the augmentation on
    /// the predicted active rows. Sets `rho` and `delta` (0) and returns
    /// whether `p` passed (`strict`: positive definite, not semidefinite);
    /// on failure `rho` is the largest weight tried.
    fn unshifted(&mut self, jac: &[f64], wg: &[f64], wx: &[f64], strict: bool) -> bool {
        self.rho = 0.0;
        self.delta = 0.0;
        self.fill_p(0.0, 0.0, jac, wg, wx);
        if self.try_factor(strict) {
            return true;
        }
        if let Some((scale, jn)) = self.augmentation_scale(jac, wg, wx) {
            for k in [1.0, 1e2, 1e4] {
                self.rho = k * scale / jn;
                self.fill_p(self.rho, 0.0, jac, wg, wx);
                if self.try_factor(strict) {
                    return true;
                }
            }
        }
        false
    }

    /// Fill `p` from `h` as described in the module doc. `jac` holds the
    /// Jacobian values; `wg` (length m) and `wx` (length n) are 1 for
    /// constraints/bounds predicted active (always 1 for equalities) and 0
    /// otherwise. Sets `rho` and `delta`; returns false if no shift up to
    /// 1e20 gives a positive definite `p`. With `allow_shift` false it
    /// stops before step 3 (the caller then falls back to the BFGS matrix
    /// rather than a shifted exact Hessian).
    pub fn convexify(&mut self, jac: &[f64], wg: &[f64], wx: &[f64], allow_shift: bool) -> bool {
        if self.definite && !self.strict {
            if self.unshifted(jac, wg, wx, true) {
                return true;
            }
            self.rho = 0.0;
            if !allow_shift {
                // The caller's fallback (the BFGS matrix) is definite.
                return false;
            }
            // The reduced Hessian on the predicted active face has negative
            // curvature (no rho makes P definite). Inertia correction, not
            // the semidefinite test: its slack, relative to the largest
            // diagonal entry (1e10 on the gait), passed pivots of -4 as
            // semidefinite, the active set refused P, and clarabel's answer
            // to that nonconvex QP was an ascent step (docs/gait.md).
            let rho = self
                .augmentation_scale(jac, wg, wx)
                .map_or(0.0, |(scale, jn)| scale / jn);
            return self.shifted(rho, jac, wg, wx, true);
        }
        if self.unshifted(jac, wg, wx, self.strict) {
            return true;
        }
        let rho = self.rho;
        self.rho = 0.0;
        if !allow_shift {
            return false;
        }
        self.shifted(rho, jac, wg, wx, self.strict)
    }

    /// Step 3 of the module doc: the smallest shift `delta` of Ipopt's
    /// sequence (from a third of the last one by x8, else from 1e-4 by
    /// x100) for which `H + rho A + delta I` passes (`strict`: definite).
    fn shifted(&mut self, rho: f64, jac: &[f64], wg: &[f64], wx: &[f64], strict: bool) -> bool {
        let (mut delta, grow) = first_delta(self.delta_last);
        while delta <= MAX_SHIFT {
            self.fill_p(rho, delta, jac, wg, wx);
            if self.try_factor(strict) {
                self.rho = rho;
                self.delta = delta;
                self.delta_last = delta;
                return true;
            }
            delta *= grow;
        }
        false
    }
}

/// Ipopt's first shift after `last` (0: none yet) and its growth factor.
fn first_delta(last: f64) -> (f64, f64) {
    if last > 0.0 {
        ((DELTA_DEC * last).max(DELTA_MIN), DELTA_INC)
    } else {
        (DELTA_FIRST, DELTA_INC_FIRST)
    }
}

impl HessianWork {
    /// The next extra shift after a failed line search, by Ipopt's
    /// `delta_w` schedule: the first failure at a point starts from a third
    /// of the last shift that let a step through (else 1e-4), and at least
    /// from 8x this iteration's inertia correction `delta`; each further
    /// failure multiplies it by 8 (by 100 while no extra shift has let a
    /// step through yet). It used to start at 1e-2 of the largest diagonal
    /// entry (1.3e8 on the gait), whose step of 1e-9 changed nothing.
    /// Returns false once the shift would pass the largest diagonal entry:
    /// beyond it the direction is the (scaled) gradient's, and only its
    /// length would still change, which the line search did already.
    pub fn raise_extra(&mut self) -> bool {
        let (first, grow) = first_delta(self.extra_last);
        let next = if self.extra > 0.0 {
            grow * self.extra
        } else {
            first.max(DELTA_INC * self.delta)
        };
        if next > self.max_diag().max(1.0) {
            return false;
        }
        self.extra = next;
        true
    }

    /// Forget the shifts of earlier solves (the inertia correction's and
    /// the failed-search schedule's last values, where their next sequences
    /// start): a solve of a reused solver then depends only on its start,
    /// not on what the solver solved before.
    pub fn reset_shifts(&mut self) {
        (self.rho, self.delta, self.delta_last) = (0.0, 0.0, 0.0);
        (self.extra, self.extra_last) = (0.0, 0.0);
    }

    /// A step was accepted: the extra shift (if any) is remembered as the
    /// next failure's start and removed.
    pub fn clear_extra(&mut self) {
        if self.extra > 0.0 {
            self.extra_last = self.extra;
        }
        self.extra = 0.0;
    }
}

/// Nocedal-Wright (6.20): the initial BFGS matrix `gamma I` scaled to the
/// first pair's curvature, `gamma = y^T y / s^T y`; `None` when `s^T y` is
/// not clearly positive (`ss = s^T s`, `sy = s^T y`). Shared by the dense
/// and the limited-memory BFGS.
pub(super) fn initial_bfgs_scale(ss: f64, sy: f64, y: &[f64]) -> Option<f64> {
    let yy = dense::dot(y, y);
    (sy > 1e-12 * ss.sqrt() * yy.sqrt()).then(|| yy / sy)
}

/// Powell's damping factor: `r = theta y + (1 - theta) B s` with this
/// `theta` keeps `s^T r >= 0.2 s^T B s`, so the update stays positive
/// definite (`sy = s^T y`, `sbs = s^T B s > 0`). Shared by the dense and
/// the limited-memory BFGS.
pub(super) fn powell_theta(sy: f64, sbs: f64) -> f64 {
    if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::util::Rng;

    fn dense_work(n: usize, jac: &CscPattern) -> HessianWork {
        HessianWork::new(
            n,
            ModelKind::Dense,
            &CscPattern::dense_lower(n),
            jac,
            |_| true,
            &CscPattern::dense(0, n),
            true,
        )
        .unwrap()
    }

    #[test]
    fn damped_bfgs_stays_positive_definite_under_negative_curvature() {
        let n = 5;
        let mut w = dense_work(n, &CscPattern::dense(0, n));
        let mut rng = Rng::new(3);
        let (mut s, mut y) = (vec![0.0; n], vec![0.0; n]);
        let mut negative = 0;
        for _ in 0..40 {
            for i in 0..n {
                s[i] = rng.normal();
                y[i] = rng.normal();
            }
            if dense::dot(&s, &y) < 0.0 {
                negative += 1;
            }
            w.bfgs_update(&s, &y);
            w.load_bfgs();
            w.p.copy_from_slice(&w.h);
            assert!(w.try_factor(w.strict), "BFGS matrix lost definiteness");
        }
        assert!(negative > 10, "test must exercise s^T y < 0");
    }

    #[test]
    fn convexify_keeps_a_definite_hessian_and_fixes_an_indefinite_one() {
        let j = CscPattern::dense(1, 2);
        let mut w = dense_work(2, &j);
        // Upper dense 2 x 2 order: (0,0), (0,1), (1,1).
        w.h.copy_from_slice(&[2.0, 0.0, 1.0]);
        assert!(w.convexify(&[0.0, 1.0], &[0.0], &[0.0, 0.0], true));
        assert_eq!((w.rho, w.delta), (0.0, 0.0));
        // Indefinite H = diag(1, -1) with the equality x1 = c active:
        // the augmentation on J = [0, 1] suffices, no shift needed.
        w.h.copy_from_slice(&[1.0, 0.0, -1.0]);
        assert!(w.convexify(&[0.0, 1.0], &[1.0], &[0.0, 0.0], true));
        assert!(w.rho > 0.0 && w.delta == 0.0);
        // Nothing active: only a shift helps.
        assert!(!w.convexify(&[0.0, 1.0], &[0.0], &[0.0, 0.0], false));
        assert!(w.convexify(&[0.0, 1.0], &[0.0], &[0.0, 0.0], true));
        // H + delta I is semidefinite from delta = 1 on, which the default
        // (semidefinite P accepted) takes; strict mode needs a definite P.
        assert!(w.delta >= 1.0);
        w.strict = true;
        assert!(w.convexify(&[0.0, 1.0], &[0.0], &[0.0, 0.0], true));
        assert!(w.delta > 1.0);
    }

    /// After failed line searches the extra shift rises by Ipopt's
    /// schedule (1e-4 by x100 the first time, from a third of the last
    /// successful one by x8 later, at least 8x the inertia correction's),
    /// stops at the largest diagonal entry, and enters `P`.
    #[test]
    fn the_extra_shift_follows_ipopts_schedule() {
        let j = CscPattern::dense(1, 2);
        let mut w = dense_work(2, &j);
        w.h.copy_from_slice(&[1e7, 0.0, 1.0]);
        let mut seen = Vec::new();
        while w.raise_extra() {
            seen.push(w.extra);
        }
        let first = [1e-4, 1e-2, 1.0, 1e2, 1e4, 1e6];
        assert_eq!(seen.len(), first.len(), "{seen:?}");
        for (a, b) in seen.iter().zip(first) {
            assert!((a / b - 1.0).abs() < 1e-12, "{seen:?}");
        }
        assert!(w.convexify(&[0.0, 1.0], &[0.0], &[0.0, 0.0], true));
        assert!((w.p[2] - (1.0 + 1e6)).abs() < 1e-6, "{}", w.p[2]);
        // A step got through at 1e6: the next failure starts at a third.
        w.clear_extra();
        assert_eq!(w.extra, 0.0);
        assert!(w.raise_extra() && (w.extra - 1e6 / 3.0).abs() < 1e-6);
        // ... and grows by 8 (not 100) from there: 2.7e6, then 2.1e7 would
        // pass the largest diagonal entry (1e7), so the schedule stops and
        // keeps the last shift.
        assert!(
            w.raise_extra() && (w.extra - 8e6 / 3.0).abs() < 1e-6,
            "{}",
            w.extra
        );
        assert!(!w.raise_extra());
        assert!((w.extra - 8e6 / 3.0).abs() < 1e-6, "{}", w.extra);
        w.clear_extra();
        // An inertia correction of 1e3 in use: at least 8x that.
        w.delta = 1e3;
        w.extra_last = 0.0;
        assert!(w.raise_extra() && w.extra == 8e3);
    }

    /// The upper pattern by brute force: every pair of every kept row.
    fn brute_force_pattern(
        n: usize,
        kind: ModelKind,
        hess: &CscPattern,
        jac: &CscPattern,
        keep: &[bool],
        jr: &CscPattern,
    ) -> CscPattern {
        fn pairs(e: &mut Vec<(usize, usize)>, a: &CscPattern, keep: &dyn Fn(usize) -> bool) {
            let rv = RowView::new(a);
            for i in (0..a.nrows()).filter(|&i| keep(i)) {
                for x in rv.row(i) {
                    for y in rv.row(i) {
                        if rv.col[x] <= rv.col[y] {
                            e.push((rv.col[x], rv.col[y]));
                        }
                    }
                }
            }
        }
        let mut e: Vec<(usize, usize)> = (0..n).map(|j| (j, j)).collect();
        match kind {
            ModelKind::Dense => (0..n).for_each(|j| (0..=j).for_each(|i| e.push((i, j)))),
            ModelKind::Exact => e.extend(hess.entries().map(|(i, j, _)| (j, i))),
            ModelKind::GaussNewton => pairs(&mut e, jr, &|_| true),
            ModelKind::Diagonal => {}
        }
        if kind != ModelKind::Dense && kind != ModelKind::Diagonal {
            pairs(&mut e, jac, &|i| keep[i]);
        }
        CscPattern::from_entries(n, n, &e).unwrap()
    }

    /// A random `rows x cols` pattern (lower triangle only if `lower`).
    fn random_pattern(
        rng: &mut Rng,
        rows: usize,
        cols: usize,
        density: f64,
        lower: bool,
    ) -> CscPattern {
        let mut e = Vec::new();
        for j in 0..cols {
            for i in 0..rows {
                if (!lower || i >= j) && rng.uniform() < density {
                    e.push((i, j));
                }
            }
        }
        CscPattern::from_entries(rows, cols, &e).unwrap()
    }

    proptest::proptest! {
        #[test]
        fn column_wise_pattern_equals_the_brute_force_one(
            seed in 0u64..1_000_000,
            n in 1usize..24,
            m in 0usize..30,
            nr in 0usize..12,
            density in 0.02f64..0.5,
        ) {
            let mut rng = Rng::new(seed);
            let hess = random_pattern(&mut rng, n, n, density, true);
            let jac = random_pattern(&mut rng, m, n, density, false);
            let jr = random_pattern(&mut rng, nr, n, density, false);
            let keep: Vec<bool> = (0..m).map(|_| rng.uniform() < 0.7).collect();
            for kind in [ModelKind::Dense, ModelKind::Exact, ModelKind::GaussNewton, ModelKind::Diagonal] {
                let w = HessianWork::new(n, kind, &hess, &jac, |i| keep[i], &jr, false).unwrap();
                let want = brute_force_pattern(n, kind, &hess, &jac, &keep, &jr);
                proptest::prop_assert_eq!(&w.pu, &want, "kind {:?}", kind);
            }
        }
    }

    #[test]
    fn sparse_pattern_holds_the_model_and_the_augmentation() {
        // H lower = {(0,0), (2,1)}, J rows {0: cols 0, 2}, {1: col 1}.
        let h = CscPattern::from_entries(3, 3, &[(0, 0), (2, 1)]).unwrap();
        let j = CscPattern::from_entries(2, 3, &[(0, 0), (0, 2), (1, 1)]).unwrap();
        let w = HessianWork::new(
            3,
            ModelKind::Exact,
            &h,
            &j,
            |_| true,
            &CscPattern::dense(0, 3),
            false,
        )
        .unwrap();
        for (i, k) in [(0, 0), (1, 2), (0, 2), (1, 1), (2, 2)] {
            assert!(w.pu.find(i, k).is_some(), "({i}, {k}) missing");
        }
        assert!(w.pu.find(0, 1).is_none());
        assert!(!w.has_bfgs());
    }
}
