//! The clarabel fallback: the same QP `l <= A x <= u` in clarabel's cone
//! form (an equality row in the zero cone, each finite side of an
//! inequality row in the nonnegative cone), one solver built at setup and
//! updated in place (presolve and zero dropping off, so updates stay legal).
use crate::sqp::clarabel_qp::{self, ClarabelOutcome, ConeRows};
use crate::sqp::CscPattern;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver};

/// How the fallback ended.
pub(super) type FallbackOutcome = ClarabelOutcome;

/// clarabel on the general-form QP.
pub(super) struct Fallback {
    /// clarabel's rows.
    rows: ConeRows,
    /// For each nonzero of clarabel's `A`: the nonzero of the QP's `A` and
    /// its sign.
    a_src: Vec<(usize, f64)>,
    a_nz: Vec<f64>,
    b: Vec<f64>,
    solver: DefaultSolver<f64>,
}

impl std::fmt::Debug for Fallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fallback")
            .field("rows", &self.rows.rows.len())
            .finish()
    }
}

impl Fallback {
    /// Build for `P` (upper, n x n), `A` (r x n) and which sides are finite
    /// (`eq[k]`: an equality row; `lo[k]`, `hi[k]`: finite sides).
    pub fn new(
        p: &CscPattern,
        a: &CscPattern,
        eq: &[bool],
        lo: &[bool],
        hi: &[bool],
        max_iter: u32,
        tol: f64,
    ) -> Result<Self, String> {
        let (n, r) = (p.ncols(), a.nrows());
        let cr = ConeRows::new(r, |k| eq[k], |k| lo[k], |k| hi[k]);
        let mut of_row: Vec<Vec<usize>> = vec![Vec::new(); r];
        for (c, &(k, _)) in cr.rows.iter().enumerate() {
            of_row[k].push(c);
        }
        let mut colptr = vec![0usize; n + 1];
        let (mut rowval, mut a_src) = (Vec::new(), Vec::new());
        let mut col: Vec<(usize, usize, f64)> = Vec::new();
        for j in 0..n {
            col.clear();
            for e in a.col(j) {
                for &c in &of_row[a.rowval()[e]] {
                    col.push((c, e, cr.rows[c].1));
                }
            }
            col.sort_by_key(|t| t.0);
            for &(c, e, s) in &col {
                rowval.push(c);
                a_src.push((e, s));
            }
            colptr[j + 1] = rowval.len();
        }
        let a_nz: Vec<f64> = a_src.iter().map(|&(_, s)| s).collect();
        let p_nz: Vec<f64> = p
            .entries()
            .map(|(i, j, _)| if i == j { 1.0 } else { 0.0 })
            .collect();
        let pm = CscMatrix::new(n, n, p.colptr().to_vec(), p.rowval().to_vec(), p_nz);
        let am = CscMatrix::new(cr.rows.len(), n, colptr, rowval, a_nz.clone());
        let cones = cr.cones(0);
        let b = vec![0.0; cr.rows.len()];
        let cs = clarabel_qp::settings(max_iter, tol);
        let q = vec![0.0; n];
        let solver = DefaultSolver::new(&pm, &q, &am, &b, &cones, cs).map_err(|e| e.to_string())?;
        Ok(Fallback {
            rows: cr,
            a_src,
            a_nz,
            b,
            solver,
        })
    }

    /// Solve with the current data; on a usable outcome write the primal
    /// `x` and the row multipliers `y` (`P x + q + A^T y = 0`). Returns the
    /// outcome and the interior-point iterations.
    // clarabel's update methods take a sized container, hence `&Vec`.
    #[allow(clippy::too_many_arguments, clippy::ptr_arg)]
    pub fn solve(
        &mut self,
        p: &Vec<f64>,
        q: &Vec<f64>,
        a: &[f64],
        l: &[f64],
        u: &[f64],
        x: &mut [f64],
        y: &mut [f64],
    ) -> (FallbackOutcome, u32) {
        for (v, &(e, s)) in self.a_nz.iter_mut().zip(&self.a_src) {
            *v = s * a[e];
        }
        self.rows.rhs(l, u, &mut self.b);
        let sv = &mut self.solver;
        let ok = sv.update_P(p).is_ok()
            && sv.update_A(&self.a_nz).is_ok()
            && sv.update_q(q).is_ok()
            && sv.update_b(&self.b).is_ok();
        if !ok {
            return (FallbackOutcome::Failed, 0);
        }
        sv.solve();
        let sol = &sv.solution;
        let out = clarabel_qp::outcome(sol);
        if !matches!(out, ClarabelOutcome::Solved | ClarabelOutcome::Inaccurate) {
            return (out, sol.iterations);
        }
        x.copy_from_slice(&sol.x);
        self.rows.multipliers(&sol.z, y);
        (out, sol.iterations)
    }
}
