//! The KKT matrix of one active set on a FIXED sparsity pattern,
//!
//! ```text
//! K = [ P      A^T ]     row k active:   A_k as given, K_kk = 0
//!     [ A      -D  ]     row k inactive: A_k = 0,      K_kk = -1
//! ```
//!
//! stored as its upper triangle. Every row of `A` is always present, so the
//! AMD ordering and the symbolic factorisation (clarabel's QDLDL) are done
//! once in `new`; a new active set only changes values and costs one numeric
//! refactorisation. An inactive row reads `-y_k = 0`, so its multiplier is
//! exactly zero. The factorised matrix carries a small static regularisation
//! (`+reg` on the `P` block, `-reg` on active rows) and QDLDL's dynamic one
//! (pivot signs fixed: `+` for variables, `-` for rows); iterative
//! refinement against the unregularised `K` removes both.
//!
//! An optional low-rank term of `P`, `sum_i sign_i l_i l_i^T` (limited-
//! memory BFGS), is lifted as one extra unknown `t_i` per column:
//! `P d + sum_i l_i t_i + ... = rhs`, `l_i^T d - sign_i t_i = 0`, i.e. the
//! slot's diagonal is `-sign_i` and its pivot sign too. With `P` positive
//! definite on the variables plus the negative slots (the caller's
//! guarantee), the matrix stays quasi-definite and QDLDL's fixed signs
//! hold for any ordering. An unused slot has `l_i = 0`, so `t_i = 0`.
use crate::sqp::CscPattern;
use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

/// Threshold below which QDLDL replaces a pivot of the expected sign.
const DYN_EPS: f64 = 1e-13;
/// The replacement pivot magnitude.
const DYN_DELTA: f64 = 1e-8;

/// KKT pattern, values, factorisation and refinement buffers.
pub(super) struct Kkt {
    n: usize,
    pattern: CscPattern,
    /// Position in `K` of each nonzero of `P` (its upper triangle).
    p_pos: Vec<usize>,
    /// Position in `K` of each nonzero of `A` (CSC order of `A`).
    a_pos: Vec<usize>,
    /// Row of `A` of each nonzero of `A`.
    a_row: Vec<usize>,
    /// Position in `K` of each diagonal entry.
    diag: Vec<usize>,
    /// Rows of `A` (the low-rank slots come after them).
    r: usize,
    /// Sign of each low-rank slot.
    slot_sign: Vec<f64>,
    /// Position in `K` of entry (j, slot i), at `i * n + j`.
    slot_pos: Vec<usize>,
    /// The unregularised values (refinement's reference).
    vals: Vec<f64>,
    /// The factorised values.
    fvals: Vec<f64>,
    /// Refinement solves the factorised (regularised) system.
    ref_regularised: bool,
    all: Vec<usize>,
    ldl: QDLDLFactorisation<f64>,
    res: Vec<f64>,
    dx: Vec<f64>,
    /// Triangular solves since the counter was last taken (refinement's
    /// included).
    solves: u32,
}

impl std::fmt::Debug for Kkt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Kkt")
            .field("dim", &self.diag.len())
            .field("nnz", &self.pattern.nnz())
            .field("nnz_l", &self.ldl.nnzL())
            .finish()
    }
}

impl Kkt {
    /// Pattern and symbolic factorisation for `P` (upper triangle, n x n),
    /// `A` (r x n) and one low-rank slot per entry of `slot_sign`.
    pub fn new(p: &CscPattern, a: &CscPattern, slot_sign: &[f64]) -> Result<Self, String> {
        let (n, r) = (p.ncols(), a.nrows());
        let nk = n + r + slot_sign.len();
        let mut e: Vec<(usize, usize)> = (0..nk).map(|k| (k, k)).collect();
        e.extend(p.entries().map(|(i, j, _)| (i, j)));
        e.extend(a.entries().map(|(k, j, _)| (j, n + k)));
        for i in 0..slot_sign.len() {
            e.extend((0..n).map(|j| (j, n + r + i)));
        }
        let pattern = CscPattern::from_entries(nk, nk, &e).map_err(|e| e.to_string())?;
        let pos = |i, j| pattern.find(i, j).expect("entry of the KKT pattern");
        let p_pos = p.entries().map(|(i, j, _)| pos(i, j)).collect();
        let a_pos = a.entries().map(|(k, j, _)| pos(j, n + k)).collect();
        let a_row = a.entries().map(|(k, _, _)| k).collect();
        let diag: Vec<usize> = (0..nk).map(|k| pos(k, k)).collect();
        let slot_pos = (0..slot_sign.len())
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| pos(j, n + r + i))
            .collect();
        let nnz = pattern.nnz();
        let mut vals = vec![0.0; nnz];
        let sign_of = |k: usize| match k {
            _ if k < n => 1.0,
            _ if k < n + r => -1.0,
            _ => -slot_sign[k - n - r],
        };
        for (k, &d) in diag.iter().enumerate() {
            vals[d] = sign_of(k);
        }
        let m = CscMatrix::new(
            nk,
            nk,
            pattern.colptr().to_vec(),
            pattern.rowval().to_vec(),
            vals.clone(),
        );
        let signs: Vec<i8> = (0..nk).map(|k| sign_of(k) as i8).collect();
        let opts = QDLDLSettings {
            logical: true,
            Dsigns: Some(signs),
            regularize_enable: true,
            regularize_eps: DYN_EPS,
            regularize_delta: DYN_DELTA,
            ..QDLDLSettings::default()
        };
        let ldl = QDLDLFactorisation::new(&m, Some(opts)).map_err(|e| e.to_string())?;
        Ok(Kkt {
            n,
            p_pos,
            a_pos,
            a_row,
            diag,
            r,
            slot_sign: slot_sign.to_vec(),
            slot_pos,
            fvals: vals.clone(),
            vals,
            ref_regularised: false,
            all: (0..nnz).collect(),
            ldl,
            res: vec![0.0; nk],
            dx: vec![0.0; nk],
            solves: 0,
            pattern,
        })
    }

    /// Nonzeros of the factor `L` (fill-in included).
    pub fn nnz_l(&self) -> usize {
        self.ldl.nnzL()
    }

    /// Triangular solves since the last call (and reset the count).
    pub fn take_solves(&mut self) -> u32 {
        std::mem::take(&mut self.solves)
    }

    /// Values for `P` (`p`, on its pattern), `A` (`a`), the rows marked
    /// active in `active` and the low-rank columns `lr` (n per slot).
    pub fn assemble(&mut self, p: &[f64], a: &[f64], lr: &[f64], active: impl Fn(usize) -> bool) {
        let n = self.n;
        self.vals.fill(0.0);
        for (k, &pos) in self.p_pos.iter().enumerate() {
            self.vals[pos] += p[k];
        }
        for (e, (&pos, &row)) in self.a_pos.iter().zip(&self.a_row).enumerate() {
            if active(row) {
                self.vals[pos] = a[e];
            }
        }
        for (k, &d) in self.diag.iter().enumerate().skip(n).take(self.r) {
            if !active(k - n) {
                self.vals[d] = -1.0;
            }
        }
        for (i, &sg) in self.slot_sign.iter().enumerate() {
            self.vals[self.diag[n + self.r + i]] = -sg;
        }
        for (&pos, &v) in self.slot_pos.iter().zip(lr) {
            self.vals[pos] = v;
        }
    }

    /// Values for the interior-point Newton matrix: every row of `A`
    /// present with diagonal `-d[k]`, except rows with `d[k]` infinite
    /// (no finite side), which are switched off as an inactive row.
    pub fn assemble_diag(&mut self, p: &[f64], a: &[f64], lr: &[f64], d: &[f64]) {
        self.assemble(p, a, lr, |k| d[k].is_finite());
        let n = self.n;
        for (k, &dk) in d.iter().enumerate() {
            if dk.is_finite() {
                self.vals[self.diag[n + k]] = -dk;
            }
        }
    }

    /// Numeric factorisation of the assembled values plus the static
    /// regularisation: `+reg` on the variables, `-dual_reg` on active rows.
    pub fn factor(&mut self, reg: f64, dual_reg: f64) -> Result<(), String> {
        self.ref_regularised = false;
        self.factor_values(reg, dual_reg)
    }

    /// As [`Kkt::factor`], but the regularisation is part of the system
    /// that [`Kkt::solve`] solves (refinement removes only QDLDL's dynamic
    /// one): the Newton matrix of the augmented Lagrangian method, where
    /// `reg` is the primal proximal weight and `dual_reg` the inverse
    /// penalty.
    pub fn factor_regularised(&mut self, reg: f64, dual_reg: f64) -> Result<(), String> {
        self.ref_regularised = true;
        self.factor_values(reg, dual_reg)
    }

    fn factor_values(&mut self, reg: f64, dual_reg: f64) -> Result<(), String> {
        let n = self.n;
        self.fvals.copy_from_slice(&self.vals);
        for (k, &d) in self.diag.iter().enumerate() {
            if k < n {
                self.fvals[d] += reg;
            } else if k < n + self.r && self.vals[d] == 0.0 {
                self.fvals[d] -= dual_reg;
            }
        }
        self.ldl.update_values(&self.all, &self.fvals);
        self.ldl.refactor().map_err(|e| e.to_string())
    }

    /// `y = K x` with the refinement's reference values: unregularised,
    /// or as factorised after [`Kkt::factor_regularised`].
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        let v = if self.ref_regularised {
            &self.fvals
        } else {
            &self.vals
        };
        let (cp, rv) = (self.pattern.colptr(), self.pattern.rowval());
        for j in 0..self.diag.len() {
            let xj = x[j];
            let mut s = 0.0;
            for k in cp[j]..cp[j + 1] {
                let i = rv[k];
                y[i] += v[k] * xj;
                if i != j {
                    s += v[k] * x[i];
                }
            }
            y[j] += s;
        }
    }

    /// Solve `K sol = rhs` with iterative refinement (at most `steps`
    /// corrections, none once the residual is below `tol (1 + |rhs|)`);
    /// returns `|rhs - K sol|_inf`.
    pub fn solve(&mut self, rhs: &[f64], sol: &mut [f64], steps: u32, tol: f64) -> f64 {
        sol.copy_from_slice(rhs);
        self.ldl.solve(sol);
        self.solves += 1;
        let scale = 1.0 + rhs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut res = self.residual(rhs, sol);
        for _ in 0..steps {
            if !(res > tol * scale) {
                break;
            }
            self.dx.copy_from_slice(&self.res);
            self.ldl.solve(&mut self.dx);
            self.solves += 1;
            for (s, d) in sol.iter_mut().zip(&self.dx) {
                *s += d;
            }
            let prev = res;
            res = self.residual(rhs, sol);
            if !(res < prev) {
                // No progress: keep the better iterate.
                for (s, d) in sol.iter_mut().zip(&self.dx) {
                    *s -= d;
                }
                return prev;
            }
            if !(res < 0.5 * prev) {
                break;
            }
        }
        res
    }

    /// `res = rhs - K sol` into the buffer; returns its infinity norm.
    fn residual(&mut self, rhs: &[f64], sol: &[f64]) -> f64 {
        let mut r = std::mem::take(&mut self.res);
        self.mul(sol, &mut r);
        let mut m = 0.0f64;
        let mut finite = true;
        for (ri, b) in r.iter_mut().zip(rhs) {
            *ri = b - *ri;
            finite &= ri.is_finite();
            m = m.max(ri.abs());
        }
        self.res = r;
        // `max` skips NaN: a non-finite entry anywhere is no solution.
        if finite {
            m
        } else {
            f64::INFINITY
        }
    }
}
