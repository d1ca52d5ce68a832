//! The repair stage of [`SparseQp`]: a proximal augmented Lagrangian
//! method with a semismooth Newton inner solver and an exact line search,
//! for QPs on which the primal-dual active-set iteration fails.
//!
//! The active-set iteration has no globalisation: on a QP whose Hessian has
//! no curvature along directions that the working set leaves free (an
//! optimal-control transcription whose Lagrangian Hessian vanishes on the
//! states: the solution is a vertex) it cycles between working sets, or
//! reaches sets with more dependent rows than the vertex needs and judges
//! them inconsistent. Here each outer step minimises, over `x`,
//!
//! ```text
//! phi(x) = 0.5 x^T P x + q^T x + eps/2 |x - xbar|^2
//!        + 1/(2 delta) sum_k dist(A_k x + delta ybar_k, [l_k, u_k])^2
//! ```
//!
//! (rows scaled to unit norm), strongly convex and piecewise quadratic, by
//! Newton steps on the rows currently outside their interval (the KKT
//! matrix with `+eps` on the variables and `-delta` on those rows: always
//! nonsingular, dependent rows included) and an exact line search along
//! each step over the breakpoints of the piecewise quadratic, so `phi`
//! decreases monotonically and the inner loop ends when a full step keeps
//! its row set. The outer step then moves the proximal centre `xbar` to
//! `x` and the multipliers to `ybar = (z - proj z) / delta`, and shrinks
//! both weights (`eps = delta`, from `DELTA0` by `SHRINK` to `DELTA_MIN`);
//! a fixed point is a KKT point of the QP, certified on the QP's own
//! conditions. This
//! converges for any convex QP with a solution (a proximal point method
//! on the primal-dual pair), degenerate and vertex solutions included.
use super::{inf_norm, Side, SparseQp, SparseQpStatus};

/// Inverse penalty of the rows (the dual proximal weight, rows of unit
/// norm) at the first outer step; the primal proximal weight equals it.
/// Large enough that the first Newton steps cross many breakpoints (at
/// 1e-8 the line search stopped after ~1e-9 of each step and 200 steps did
/// not converge on the double integrator).
const DELTA0: f64 = 1e-2;
/// Factor on the weights per outer step, and their floor: the outer
/// iteration's error shrinks with the weights.
const SHRINK: f64 = 0.1;
const DELTA_MIN: f64 = 1e-9;
/// Outer (multiplier) updates before giving up.
const MAX_OUTER: u32 = 60;
/// Newton steps per solve before giving up.
const MAX_NEWTON: u32 = 200;

/// The workspace of the augmented Lagrangian method.
#[derive(Debug, Clone)]
pub(super) struct AlmWork {
    /// `A_s x + delta ybar` (scaled rows).
    z: Vec<f64>,
    /// `A_s dx`.
    e: Vec<f64>,
    /// Scaled multiplier estimate and the rows' interval, scaled.
    ybar: Vec<f64>,
    ls: Vec<f64>,
    us: Vec<f64>,
    /// Proximal centre.
    xbar: Vec<f64>,
    /// Gradient of the smooth part, and `P dx`.
    gs: Vec<f64>,
    pd: Vec<f64>,
    /// Rows outside their interval (the Newton matrix's active rows).
    out: Vec<bool>,
    /// Breakpoints of the line search: step, slope change.
    bp: Vec<(f64, f64)>,
    /// Inverse penalty of this outer step.
    delta: f64,
}

impl AlmWork {
    pub(super) fn new(n: usize, r: usize) -> Self {
        AlmWork {
            z: vec![0.0; r],
            e: vec![0.0; r],
            ybar: vec![0.0; r],
            ls: vec![0.0; r],
            us: vec![0.0; r],
            xbar: vec![0.0; n],
            gs: vec![0.0; n],
            pd: vec![0.0; n],
            out: vec![false; r],
            bp: Vec::with_capacity(2 * r),
            delta: 0.0,
        }
    }
}

impl SparseQp {
    /// The augmented Lagrangian repair, started from the kept `(x, y)`.
    pub(super) fn alm(&mut self) -> SparseQpStatus {
        let mut w = std::mem::replace(&mut self.alm, AlmWork::new(0, 0));
        let status = self.alm_run(&mut w);
        self.alm = w;
        self.factored = false;
        if status == SparseQpStatus::Solved {
            // The next solve's warm start: the final multipliers' sides.
            let y = std::mem::take(&mut self.y);
            self.warm_start_multipliers(&y, 0.0);
            self.y = y;
        }
        status
    }

    fn alm_run(&mut self, w: &mut AlmWork) -> SparseQpStatus {
        for k in 0..self.r {
            w.ybar[k] = self.y[k] / self.rs[k];
            w.ls[k] = self.rs[k] * self.l[k];
            w.us[k] = self.rs[k] * self.u[k];
        }
        w.xbar.copy_from_slice(&self.x);
        w.delta = DELTA0;
        let mut newton = 0;
        for _ in 0..MAX_OUTER {
            loop {
                if newton >= MAX_NEWTON {
                    return SparseQpStatus::MaxIterations;
                }
                newton += 1;
                match self.newton_step(w) {
                    Err(()) => return SparseQpStatus::NumericalError,
                    Ok(true) => break,
                    Ok(false) => {}
                }
            }
            // Multipliers and centre at the inner minimiser.
            self.rows_at_x(w);
            for k in 0..self.r {
                let zk = w.z[k];
                w.ybar[k] = (zk - zk.max(w.ls[k]).min(w.us[k])) / w.delta;
                self.y[k] = self.rs[k] * w.ybar[k];
            }
            w.xbar.copy_from_slice(&self.x);
            w.delta = (w.delta * SHRINK).max(DELTA_MIN);
            if self.certify() {
                return SparseQpStatus::Solved;
            }
        }
        SparseQpStatus::MaxIterations
    }

    /// `z = A_s x + delta ybar` and which rows lie outside their interval.
    fn rows_at_x(&mut self, w: &mut AlmWork) {
        w.z.fill(0.0);
        self.a_pat.mul_add(&self.a_s, &self.x, &mut w.z);
        for k in 0..self.r {
            w.z[k] += w.delta * w.ybar[k];
            w.out[k] = self.side[k] == Side::Equal || w.z[k] < w.ls[k] || w.z[k] > w.us[k];
        }
    }

    /// `out = (P + low-rank) v` (P symmetric from its upper triangle).
    pub(super) fn hess_mul(&self, v: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        // Column by column, in the order `entries()` gives (the same sums
        // bit for bit), without the flattened iterator.
        let (rows, p) = (self.p_pat.rowval(), &self.p);
        for j in 0..self.n {
            let vj = v[j];
            let mut s = 0.0;
            for k in self.p_pat.col(j) {
                let i = rows[k];
                out[i] += p[k] * vj;
                if i != j {
                    s += p[k] * v[i];
                }
            }
            out[j] += s;
        }
        for (l, &sg) in self.lr.chunks_exact(self.n).zip(&self.lr_sign) {
            let t = sg * l.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
            out.iter_mut().zip(l).for_each(|(o, c)| *o += t * c);
        }
    }

    /// One Newton step with exact line search; `Ok(true)` when `x` was
    /// already the inner minimiser (a full step that keeps the row set,
    /// or a negligible step).
    fn newton_step(&mut self, w: &mut AlmWork) -> Result<bool, ()> {
        let n = self.n;
        self.rows_at_x(w);
        // Smooth gradient gs = P x + q + eps (x - xbar).
        let mut gs = std::mem::take(&mut w.gs);
        self.hess_mul(&self.x, &mut gs);
        for j in 0..n {
            gs[j] += self.q[j] + w.delta * (self.x[j] - w.xbar[j]);
        }
        w.gs = gs;
        // Newton system on the outside rows.
        let out = &w.out;
        self.kkt.assemble(&self.p, &self.a_s, &self.lr, |k| out[k]);
        self.kkt
            .factor_regularised(w.delta, w.delta)
            .map_err(|_| ())?;
        self.info.factorisations += 1;
        self.info.iterations += 1;
        for j in 0..n {
            self.rhs[j] = -w.gs[j];
        }
        for k in 0..self.r {
            self.rhs[n + k] = if w.out[k] {
                let zk = w.z[k];
                -(zk - zk.max(w.ls[k]).min(w.us[k]))
            } else {
                0.0
            };
        }
        self.rhs[n + self.r..].fill(0.0);
        let res = self.kkt.solve(
            &self.rhs,
            &mut self.sol,
            self.settings.refine_steps,
            self.settings.refine_tol,
        );
        if !res.is_finite() || self.sol[..n].iter().any(|v| !v.is_finite()) {
            return Err(());
        }
        let dn = inf_norm(&self.sol[..n]);
        if dn <= 1e-15 * (1.0 + inf_norm(&self.x)) {
            return Ok(true);
        }
        let t = self.exact_step(w);
        for j in 0..n {
            self.x[j] += t * self.sol[j];
        }
        // A full step whose rows stay on the same side of their intervals
        // lands on the minimiser of that quadratic piece.
        Ok((t - 1.0).abs() <= 1e-12 && self.same_rows(w))
    }

    /// The rows outside their interval at the new `x` are those of the
    /// Newton matrix.
    fn same_rows(&mut self, w: &mut AlmWork) -> bool {
        let before: usize = w.out.iter().filter(|&&o| o).count();
        let mut same = true;
        w.z.fill(0.0);
        self.a_pat.mul_add(&self.a_s, &self.x, &mut w.z);
        for k in 0..self.r {
            let zk = w.z[k] + w.delta * w.ybar[k];
            let o = self.side[k] == Side::Equal || zk < w.ls[k] || zk > w.us[k];
            same &= o == w.out[k];
        }
        same && before == w.out.iter().filter(|&&o| o).count()
    }

    /// The minimiser over `t >= 0` of `phi(x + t dx)`, `dx` in `sol`: the
    /// root of its derivative, monotone and piecewise linear in `t`, found
    /// by walking the sorted breakpoints where a row enters or leaves its
    /// interval.
    fn exact_step(&mut self, w: &mut AlmWork) -> f64 {
        let n = self.n;
        let mut pd = std::mem::take(&mut w.pd);
        self.hess_mul(&self.sol[..n], &mut pd);
        let dx = &self.sol[..n];
        let mut slope = 0.0;
        let mut d0 = 0.0;
        for j in 0..n {
            slope += dx[j] * (pd[j] + w.delta * dx[j]);
            d0 += w.gs[j] * dx[j];
        }
        w.pd = pd;
        w.e.fill(0.0);
        self.a_pat.mul_add(&self.a_s, dx, &mut w.e);
        w.bp.clear();
        for k in 0..self.r {
            let (zk, ek, lo, hi) = (w.z[k], w.e[k], w.ls[k], w.us[k]);
            let c = ek * ek / w.delta;
            if self.side[k] == Side::Equal {
                d0 += ek * (zk - lo) / w.delta;
                slope += c;
                continue;
            }
            if ek == 0.0 {
                continue;
            }
            // Outside at t = 0+: contributes to d0 and the slope.
            let below = zk < lo || (zk == lo && ek < 0.0);
            let above = zk > hi || (zk == hi && ek > 0.0);
            if below {
                d0 += ek * (zk - lo) / w.delta;
                slope += c;
            } else if above {
                d0 += ek * (zk - hi) / w.delta;
                slope += c;
            }
            let (tl, th) = ((lo - zk) / ek, (hi - zk) / ek);
            // Entering the interval (-c) or leaving it (+c) at t > 0.
            let (t_in, t_out) = if ek > 0.0 { (tl, th) } else { (th, tl) };
            if t_in > 0.0 && t_in.is_finite() {
                w.bp.push((t_in, -c));
            }
            if t_out > 0.0 && t_out.is_finite() {
                w.bp.push((t_out, c));
            }
        }
        w.bp.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let (mut t, mut d) = (0.0, d0);
        for &(tb, dc) in &w.bp {
            let db = d + slope * (tb - t);
            if db >= 0.0 {
                break;
            }
            (t, d) = (tb, db);
            slope += dc;
        }
        if slope > 0.0 && d < 0.0 {
            t - d / slope
        } else {
            t
        }
    }
}
