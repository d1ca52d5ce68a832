//! The SQP's normal QP on the crate's one Goldfarb-Idnani dual active-set
//! solver (`util::active_set`, where the method, its warm start and its
//! anti-cycling rule are described): a thin front-end that presents the
//! two-sided rows `lo <= J d <= hi` and the bounds `dl <= d <= du` as
//! one-sided constraint ids, picks the most violated one, and converts the
//! multipliers to the SQP's convention. `P` is dense positive definite
//! (factored once per QP, reused while unchanged); the rows are read
//! through the Jacobian's row view.
//!
//! ## Memory allocation
//! [`DenseActiveSet::new`] sizes every buffer (O(n^2 + m)); `solve`
//! allocates nothing.
use super::qp_method::{ActiveSetQp, ActiveSetReport, ActiveSetStatus, QpData};
use crate::util::active_set::{self, ActiveSet, Constraints};

/// Relative violation (to `1 + |bound|`) below which a constraint holds.
const FEAS_TOL: f64 = 1e-10;

/// Iterative-refinement steps after the solve.
const REFINE_STEPS: usize = 2;

/// Constraint ids: `2 k + side`, `k < m` a row, `k >= m` the bound of
/// variable `k - m`; side 0 the lower side (normal `+a`, bound `lo`), side 1
/// the upper one (normal `-a`, bound `-hi`).
const UPPER: usize = 1;

/// The QP's constraints as the core sees them, with the row products `J x`
/// and row norms of the current solve.
struct Rows<'a, 'd> {
    data: &'a QpData<'d>,
    /// `J x` for every row (refreshed before each choice).
    s: &'a mut [f64],
    /// 2-norm of each row.
    norm: &'a [f64],
}

impl Rows<'_, '_> {
    fn m(&self) -> usize {
        self.data.m()
    }
}

impl Constraints for Rows<'_, '_> {
    fn n_ids(&self) -> usize {
        2 * (self.m() + self.data.n())
    }

    fn equalities(&self, mut f: impl FnMut(usize)) {
        let d = self.data;
        for i in 0..self.m() {
            if d.lo[i] == d.hi[i] && d.lo[i].is_finite() {
                f(2 * i);
            }
        }
    }

    fn is_equality(&self, id: usize) -> bool {
        let k = id / 2;
        k < self.m() && self.data.lo[k] == self.data.hi[k]
    }

    fn bound(&self, id: usize) -> f64 {
        let (d, k) = (self.data, id / 2);
        let (lo, hi) = if k < self.m() {
            (d.lo[k], d.hi[k])
        } else {
            (d.dl[k - self.m()], d.du[k - self.m()])
        };
        if id % 2 == UPPER {
            -hi
        } else {
            lo
        }
    }

    fn for_each(&self, id: usize, mut f: impl FnMut(usize, f64)) {
        let (d, k) = (self.data, id / 2);
        let sg = if id % 2 == UPPER { -1.0 } else { 1.0 };
        if k < self.m() {
            let rv = d.rows;
            for e in rv.row(k) {
                f(rv.col[e], sg * d.jac[rv.pos[e]]);
            }
        } else {
            f(k - self.m(), sg);
        }
    }

    fn dot(&self, id: usize, v: &[f64]) -> f64 {
        let k = id / 2;
        let t = if k < self.m() {
            self.data.row_dot(k, v)
        } else {
            v[k - self.m()]
        };
        if id % 2 == UPPER {
            -t
        } else {
            t
        }
    }

    fn add_px(&self, x: &[f64], out: &mut [f64]) {
        let d = self.data;
        for (i, j, k) in d.pu.entries() {
            let v = d.p[k];
            out[i] += v * x[j];
            if i != j {
                out[j] += v * x[i];
            }
        }
    }

    /// The most violated constraint (relative to its row norm), or with
    /// `bland` the first violated one; a row with either side in the
    /// working set is skipped.
    fn most_violated(&mut self, x: &[f64], in_set: &[bool], bland: bool) -> Option<usize> {
        let (d, m) = (self.data, self.m());
        for i in 0..m {
            self.s[i] = d.row_dot(i, x);
        }
        let mut best = (0.0, usize::MAX);
        let candidates = (0..m)
            .map(|i| (i, self.s[i], d.lo[i], d.hi[i], self.norm[i]))
            .chain((0..d.n()).map(|j| (m + j, x[j], d.dl[j], d.du[j], 1.0)));
        for (k, v, lo, hi, norm) in candidates {
            if in_set[2 * k] || in_set[2 * k + UPPER] {
                continue;
            }
            let (viol, id, b) = if lo - v > 0.0 {
                (lo - v, 2 * k, lo)
            } else if v - hi > 0.0 {
                (v - hi, 2 * k + UPPER, hi)
            } else {
                continue;
            };
            if viol > FEAS_TOL * (1.0 + b.abs()) {
                if bland {
                    return Some(id);
                }
                let sc = if k < m { viol / norm.max(1e-300) } else { viol };
                if sc > best.0 {
                    best = (sc, id);
                }
            }
        }
        (best.1 != usize::MAX).then_some(best.1)
    }
}

/// Dense Goldfarb-Idnani solver and its workspace for n variables and m rows.
#[derive(Debug, Clone)]
pub struct DenseActiveSet {
    n: usize,
    m: usize,
    core: ActiveSet,
    /// `J x` for every row.
    s: Vec<f64>,
    /// 2-norm of each row.
    norm: Vec<f64>,
    /// Constraint ids to start from (capacity m + n).
    warm: Vec<usize>,
}

impl DenseActiveSet {
    /// Workspace for n variables, m rows, at most `max_iter` working-set
    /// changes per solve (0: `10 n + 100`).
    pub fn new(n: usize, m: usize, max_iter: u32) -> Self {
        let max_iter = if max_iter == 0 {
            (10 * n + 100) as u32
        } else {
            max_iter
        };
        let settings = active_set::Settings {
            max_iter,
            refine: REFINE_STEPS,
            dep_tol: active_set::DEPENDENT,
        };
        DenseActiveSet {
            n,
            m,
            core: ActiveSet::new(n, 2 * (m + n), settings),
            s: vec![0.0; m],
            norm: vec![0.0; m],
            warm: Vec::with_capacity(m + n),
        }
    }

    fn is_row(&self, id: usize) -> bool {
        id / 2 < self.m
    }

    fn write_solution(&self, d: &mut [f64], lam_g: &mut [f64], lam_x: &mut [f64]) {
        d.copy_from_slice(self.core.x());
        lam_g.fill(0.0);
        lam_x.fill(0.0);
        for (&id, &u) in self.core.active().iter().zip(self.core.multipliers()) {
            // Normal +a (lower side): P d + q = u a, so lam = -u; upper: +u.
            let l = if id % 2 == UPPER { u } else { -u };
            if self.is_row(id) {
                lam_g[id / 2] = l;
            } else {
                lam_x[id / 2 - self.m] = l;
            }
        }
    }

    fn run(&mut self, data: &QpData<'_>) -> ActiveSetReport {
        let mut rep = ActiveSetReport::default();
        let n = self.n;
        if (data.p_changed || !self.core.is_factored())
            && !self.core.factor(n, |chol| {
                for (i, j, k) in data.pu.entries() {
                    // Upper entry (i <= j) into the lower triangle.
                    chol[j * n + i] += data.p[k];
                }
            })
        {
            rep.status = ActiveSetStatus::NotConvex;
            return rep;
        }
        let rv = data.rows;
        for i in 0..self.m {
            self.norm[i] = rv
                .row(i)
                .map(|e| data.jac[rv.pos[e]].powi(2))
                .sum::<f64>()
                .sqrt();
        }
        let mut rows = Rows {
            data,
            s: &mut self.s,
            norm: &self.norm,
        };
        let r = self.core.solve(&mut rows, data.q, &self.warm);
        rep.status = r.status;
        rep.warm_added = r.warm_added;
        rep.iterations = r.iterations;
        rep.active = self.core.active().len();
        rep.warm_hit = !self.warm.is_empty() && !r.warm_dropped && r.iterations == 0;
        rep
    }
}

impl ActiveSetQp for DenseActiveSet {
    fn solve(
        &mut self,
        data: &QpData<'_>,
        d: &mut [f64],
        lam_g: &mut [f64],
        lam_x: &mut [f64],
    ) -> ActiveSetReport {
        let rep = self.run(data);
        if rep.status == ActiveSetStatus::Solved {
            self.write_solution(d, lam_g, lam_x);
            // The next solve starts from this working set (inequalities).
            self.warm.clear();
            for &id in self.core.active() {
                let k = id / 2;
                let eq = k < self.m && data.lo[k] == data.hi[k];
                if !eq {
                    self.warm.push(id);
                }
            }
        }
        rep
    }

    /// Goldfarb-Idnani starts from a Cholesky factor of `P`.
    fn needs_definite_p(&self) -> bool {
        true
    }

    fn seed(&mut self, lam_g: &[f64], lam_x: &[f64]) {
        self.warm.clear();
        for (i, &l) in lam_g.iter().enumerate() {
            if l != 0.0 {
                self.warm.push(2 * i + usize::from(l > 0.0));
            }
        }
        for (j, &l) in lam_x.iter().enumerate() {
            if l != 0.0 {
                self.warm.push(2 * (self.m + j) + usize::from(l > 0.0));
            }
        }
    }
}
