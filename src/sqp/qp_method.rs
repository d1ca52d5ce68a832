//! How a QP method other than clarabel plugs into the SQP's normal QP.
//!
//! The QP in its natural form, in the step `d` (no slacks, no cones):
//!
//! ```text
//! min 0.5 d^T P d + q^T d
//! s.t. lo_i <= J_i d <= hi_i   (lo_i = hi_i: equality; +-inf: no side)
//!      dl_j <= d_j <= du_j
//! ```
//!
//! with `P` on its upper-triangular CSC pattern and `J` on the problem's
//! Jacobian pattern plus a row view. A method implements [`ActiveSetQp`];
//! [`make_backend`] builds it for a resolved [`QpMethod`]. Whatever a
//! method returns is checked by [`certify`] on the QP's own KKT
//! conditions before the SQP uses it; a QP that fails the check (or that
//! the method could not solve) goes to clarabel and is counted.
//!
//! Adding a method: a variant of [`QpMethod`], a file implementing
//! [`ActiveSetQp`], and one arm in [`make_backend`] (and in [`resolve`] if
//! `Auto` should pick it).
use super::dense_active_set::DenseActiveSet;
use super::pattern::{CscPattern, RowView};
use super::qp::Bounds;
use super::settings::QpMethod;
use super::setup::DENSE_MAX_N;
use super::sparse_qp::SparseActiveSet;

/// `Auto` picks the dense active set only above `DENSE_MAX_N` variables
/// (on the dense SQP path clarabel's QPs are cheap, and its interior
/// solutions nudge iterates off degenerate bounds: hs033), up to this many
/// (dense factorisations: O(n^2) memory, O(n^3) per QP, O(n^2) per
/// working-set change), and when the Jacobian has at least
/// `AUTO_DENSE_MIN_FILL * n^2` nonzeros: many dense rows against few
/// variables (the gait: 130 560 nonzeros, n = 165), where clarabel's KKT
/// factorisation fills in and the active set only passes over the rows.
/// Sparse transcriptions with many equalities (double integrator, hanging
/// chain: a few nonzeros per row, working sets of m) go to the sparse
/// active set above `DENSE_MAX_N` (fixed-pattern KKT; measured 1.8-7x
/// faster than clarabel on the scaling families at n = 598-3003, and on the
/// double integrator at n = 93 1.25 against 23 ms).
/// Measured in `docs/sqp.md`.
pub const AUTO_DENSE_MAX_N: usize = 400;
/// See [`AUTO_DENSE_MAX_N`].
pub const AUTO_DENSE_MIN_FILL: f64 = 0.5;

/// The natural-form QP, borrowed from the SQP's buffers for one solve.
#[derive(Debug, Clone, Copy)]
pub struct QpData<'a> {
    /// Upper-triangular pattern of `P` (n x n).
    pub pu: &'a CscPattern,
    /// Values of `P` on `pu`.
    pub p: &'a [f64],
    /// Linear term (length n).
    pub q: &'a [f64],
    /// Row view of the Jacobian pattern (m rows).
    pub rows: &'a RowView,
    /// Jacobian values on the problem's CSC pattern.
    pub jac: &'a [f64],
    /// Row lower sides (`-inf` where absent), length m.
    pub lo: &'a [f64],
    /// Row upper sides (`+inf` where absent), length m.
    pub hi: &'a [f64],
    /// Lower bounds of `d` (length n).
    pub dl: &'a [f64],
    /// Upper bounds of `d` (length n).
    pub du: &'a [f64],
    /// `P` changed since the previous solve (else its factorisation may be
    /// reused, as for the second-order correction).
    pub p_changed: bool,
    /// A low-rank term of the QP Hessian besides `P` (limited-memory
    /// BFGS): the Hessian is `P + sum_i sign_i l_i l_i^T`.
    pub low_rank: Option<LowRank<'a>>,
}

/// The low-rank term `sum_i sign_i l_i l_i^T` of a QP Hessian.
#[derive(Debug, Clone, Copy)]
pub struct LowRank<'a> {
    /// Columns `l_i`, n each, slot by slot (zero where unused).
    pub cols: &'a [f64],
    /// `sign_i` (+1 or -1) of each slot.
    pub sign: &'a [f64],
}

impl LowRank<'_> {
    /// `out += sum_i sign_i l_i (l_i^T d)`; returns the largest term's size.
    pub fn add_mul(&self, d: &[f64], out: &mut [f64]) -> f64 {
        let mut size = 0.0f64;
        for (l, &sg) in self.cols.chunks_exact(d.len()).zip(self.sign) {
            let t = sg * super::dense::dot(l, d);
            for (o, v) in out.iter_mut().zip(l) {
                *o += t * v;
                size = size.max((t * v).abs());
            }
        }
        size
    }
}

impl QpData<'_> {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }
    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.lo.len()
    }
    /// `J_i d`.
    pub fn row_dot(&self, i: usize, d: &[f64]) -> f64 {
        let rv = self.rows;
        rv.row(i).map(|e| self.jac[rv.pos[e]] * d[rv.col[e]]).sum()
    }
}

/// How an active-set solve ended: the status of the crate's one
/// Goldfarb-Idnani core (`util::active_set`), which the dense method is a
/// front-end of; the sparse method reports in the same terms.
pub use crate::util::active_set::Status as ActiveSetStatus;

/// What one active-set solve reports besides the solution.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActiveSetReport {
    /// How it ended.
    pub status: ActiveSetStatus,
    /// Constraint additions and removals after the warm start.
    pub iterations: u32,
    /// Constraints (rows and bounds, equalities included) active at the end.
    pub active: usize,
    /// Constraints of the warm start that entered the working set.
    pub warm_added: usize,
    /// The warm-start set was the final one: nothing added or removed.
    pub warm_hit: bool,
}

/// A QP method for the SQP's normal QP, with its own workspace (sized at
/// construction, no allocation per solve) and warm start.
pub trait ActiveSetQp: std::fmt::Debug + Send {
    /// Solve `data`, warm-started from the active set of the previous solve
    /// (or the seed); write `d` (n), `lam_g` (m) and `lam_x` (n) in the SQP's
    /// convention `P d + q + J^T lam_g + lam_x = 0`, `lam > 0` at an upper side.
    fn solve(
        &mut self,
        data: &QpData<'_>,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> ActiveSetReport;

    /// Replace the warm start by the sides that multipliers in the SQP
    /// convention mark active (nonzero `lam`, sign giving the side); all zero
    /// is a cold start.
    fn seed(&mut self, lam_g: &[f64], lam_x: &[f64]);

    /// clarabel answered this QP instead (usable outcome, multipliers in the
    /// SQP convention): a method may take its active set as the next warm
    /// start. Default: nothing.
    fn fallback_solution(&mut self, _lam_g: &[f64], _lam_x: &[f64]) {}

    /// Whether the method needs `P` positive definite (it factors `P` on
    /// its own); the SQP's convexification then accepts no semidefinite
    /// `P`. Default: no.
    fn needs_definite_p(&self) -> bool {
        false
    }
}

/// The method `Auto` stands for at n variables and `nnz_j` Jacobian
/// nonzeros; with a low-rank Hessian term (`low_rank`, the sparse L-BFGS
/// path) the sparse active set, the one method that takes it exactly.
pub fn resolve(method: QpMethod, n: usize, nnz_j: usize, low_rank: bool) -> QpMethod {
    let dense_rows = nnz_j as f64 >= AUTO_DENSE_MIN_FILL * (n * n) as f64;
    match method {
        QpMethod::Auto if low_rank => QpMethod::SparseActiveSet,
        QpMethod::Auto if n > DENSE_MAX_N && n <= AUTO_DENSE_MAX_N && dense_rows => {
            QpMethod::DenseActiveSet
        }
        QpMethod::Auto if n > DENSE_MAX_N && !dense_rows => QpMethod::SparseActiveSet,
        QpMethod::Auto => QpMethod::Clarabel,
        m => m,
    }
}

/// The backend of a resolved method (None for clarabel).
/// `pu` is the QP Hessian's upper pattern, `bd` the (scaled) bounds and
/// `slot_sign` the signs of the low-rank slots (empty: none); a backend
/// whose setup fails leaves the QP to clarabel. The dense active set does
/// not take a low-rank term (`Solver::new` refuses that combination).
pub fn make_backend(
    method: QpMethod,
    n: usize,
    jac: &CscPattern,
    pu: &CscPattern,
    bd: &Bounds,
    max_iter: u32,
    slot_sign: &[f64],
) -> Option<Box<dyn ActiveSetQp>> {
    match resolve(method, n, jac.nnz(), !slot_sign.is_empty()) {
        QpMethod::DenseActiveSet if slot_sign.is_empty() => {
            Some(Box::new(DenseActiveSet::new(n, jac.nrows(), max_iter)))
        }
        QpMethod::DenseActiveSet => None,
        QpMethod::SparseActiveSet => SparseActiveSet::new(n, bd, jac, pu, max_iter, slot_sign)
            .ok()
            .map(|b| Box::new(b) as Box<dyn ActiveSetQp>),
        QpMethod::Clarabel | QpMethod::Auto => None,
    }
}

/// Relative tolerance of [`certify`].
pub const CERTIFY_TOL: f64 = 1e-7;

/// Check the QP's KKT conditions at `(d, lam_g, lam_x)`: stationarity
/// `P d + q + J^T lam_g + lam_x = 0`, primal feasibility, multiplier signs
/// (positive only at a finite upper side, negative only at a finite lower
/// one) and complementarity. `r` is scratch of length n. Each residual is
/// compared with `CERTIFY_TOL` times the size of the terms it balances.
pub fn certify(data: &QpData<'_>, d: &[f64], lam_g: &[f64], lam_x: &[f64], r: &mut [f64]) -> bool {
    let (n, m) = (data.n(), data.m());
    if !d.iter().chain(lam_g).chain(lam_x).all(|v| v.is_finite()) {
        return false;
    }
    // Stationarity against the size of its terms (a backward error:
    // rounding in P d scales with |P| |d|, not with the cancelled sum).
    r.copy_from_slice(data.q);
    let mut scale = super::dense::norm_inf(data.q);
    for (i, j, k) in data.pu.entries() {
        let v = data.p[k];
        r[i] += v * d[j];
        scale = scale.max((v * d[j]).abs());
        if i != j {
            r[j] += v * d[i];
            scale = scale.max((v * d[i]).abs());
        }
    }
    if let Some(lr) = data.low_rank {
        scale = scale.max(lr.add_mul(d, r));
    }
    let rv = data.rows;
    for i in 0..m {
        let l = lam_g[i];
        if l != 0.0 {
            for e in rv.row(i) {
                let t = data.jac[rv.pos[e]] * l;
                r[rv.col[e]] += t;
                scale = scale.max(t.abs());
            }
        }
    }
    for j in 0..n {
        r[j] += lam_x[j];
        scale = scale.max(lam_x[j].abs());
    }
    if super::dense::norm_inf(r) > CERTIFY_TOL * (1.0 + scale) {
        return false;
    }
    let lmax = 1.0 + super::dense::norm_inf(lam_g).max(super::dense::norm_inf(lam_x));
    // One side: value v within [lo, hi], multiplier l of the right sign and
    // complementary.
    let side_ok = |v: f64, lo: f64, hi: f64, l: f64, size: f64| {
        let tol = CERTIFY_TOL * (1.0 + size);
        if v < lo - tol || v > hi + tol {
            return false;
        }
        if l > 0.0 {
            hi.is_finite() && l * (hi - v).abs() <= tol * lmax
        } else if l < 0.0 {
            lo.is_finite() && -l * (v - lo).abs() <= tol * lmax
        } else {
            true
        }
    };
    let dn = super::dense::norm_inf(d);
    for i in 0..m {
        let (lo, hi) = (data.lo[i], data.hi[i]);
        if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
            if lam_g[i] != 0.0 {
                return false;
            }
            continue;
        }
        let v = data.row_dot(i, d);
        let size = v.abs().max(dn * row_norm_inf(data, i));
        if !side_ok(v, lo, hi, lam_g[i], size) {
            return false;
        }
    }
    (0..n).all(|j| side_ok(d[j], data.dl[j], data.du[j], lam_x[j], d[j].abs()))
}

fn row_norm_inf(data: &QpData<'_>, i: usize) -> f64 {
    let rv = data.rows;
    rv.row(i).fold(0.0, |a, e| a.max(data.jac[rv.pos[e]].abs()))
}
