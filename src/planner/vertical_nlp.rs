//! The planner's NLP with the optional second spline, the CoM height z(t):
//! the contact rows (6) become bilinear, so it is a nonlinear program for
//! the SQP ([`crate::sqp`]) instead of the constant-height QP.
//!
//! Variables `u = [c_x (n_free), d (K), c_z (n_free)]`: the free
//! coefficients of x (relative to the stance sole), the K footholds (as in
//! the QP, which is the first `n_free + K` entries), the free coefficients
//! of z (relative to the stance sole). With the wrench `F = m (xdd, g +
//! zdd)` moved to the load-weighted point `(r, e) = sum_i alpha_i (s_i,
//! e_i)` of the soles (heights `e_i`), every loaded foot has the CoP offset
//! `p = x - r - (z - e) xdd / (g + zdd)`, and (6) multiplied by
//! `(g + zdd) / g > 0` gives, per 10 ms grid point,
//!
//! ```text
//! ((x - r - p_min)(g + zdd) - (z - e) xdd) / g >= 0      CoP, heel side
//! ((p_max - x + r)(g + zdd) + (z - e) xdd) / g >= 0      CoP, toe side
//! (mu (g + zdd) -+ xdd) / g >= 0                         friction (two rows)
//! ```
//!
//! (the sum of the friction rows is `f_z >= 0`), bilinear in (c_x, d) and
//! c_z, plus the step bounds `step_min <= d_k - d_{k-1} <= step_max`. Cost:
//! (15) and the tie-break exactly as in the QP, plus `w_zdd int zdd^2 dt`
//! (exact, the spline's Gram matrix) and `w_track int (z - e - h)^2 dt`
//! (trapezoid on the grid), which keeps the CoM at the height `h` above
//! the soles it stands on. Exact first and second derivatives.
// Index loops mirror the formulas.
#![allow(clippy::needless_range_loop)]
use super::formulation::{Formulation, N_FIXED, ROWS_PER_POINT};
use super::schedule::{FootRef, Schedule};
use super::PlannerSettings;
use crate::sqp::{CscPattern, Problem};

/// Largest spline band (degree 7).
const MAX_WIDTH: usize = 8;

/// One grid point of the NLP.
#[derive(Debug, Clone, Copy)]
struct Point {
    first: usize,
    b0: [f64; MAX_WIDTH],
    b2: [f64; MAX_WIDTH],
    /// Known part of the load-weighted sole x, relative to the stance sole.
    r_known: f64,
    /// Foothold variables in r: (column, share); share 0 = unused.
    r_vars: [(usize, f64); 2],
    /// Load-weighted sole height e [m].
    e: f64,
    lo: f64,
    hi: f64,
}

/// Everything [`VerticalNlp::new`] needs besides the formulation.
#[derive(Clone, Copy)]
pub(super) struct VerticalData<'a> {
    pub(super) settings: &'a PlannerSettings,
    pub(super) schedule: &'a Schedule,
    /// Fixed x coefficients (measured x, xd, xdd relative to the stance sole).
    pub(super) cfx: [f64; N_FIXED],
    /// Fixed z coefficients (measured z, zd, zdd relative to the stance sole).
    pub(super) cfz: [f64; N_FIXED],
    /// Hessian (row-major) and gradient of the QP's cost in `[c_x, d]`.
    pub(super) hx: &'a [f64],
    pub(super) gx: &'a [f64],
    /// Height of a sole relative to the stance sole [m].
    pub(super) foot_z: &'a dyn Fn(FootRef) -> f64,
    /// CoM height above the soles to keep [m].
    pub(super) h_ref: f64,
    pub(super) w_track: f64,
    pub(super) w_zdd: f64,
    /// Keep z at its start value (bounds on c_z): a cross-check.
    pub(super) pinned: Option<f64>,
}

/// The height-spline NLP of one planning call ([`Problem`] for the SQP).
#[derive(Debug, Clone)]
pub struct VerticalNlp {
    nf: usize,
    k: usize,
    w: usize,
    g: f64,
    mu: f64,
    step: (f64, f64),
    points: Vec<Point>,
    cfx: [f64; N_FIXED],
    cfz: [f64; N_FIXED],
    hx: Vec<f64>,
    gx: Vec<f64>,
    hz: Vec<f64>,
    gz: Vec<f64>,
    x0: Vec<f64>,
    pinned: Option<f64>,
    jp: CscPattern,
    /// Per row: (column, position in the Jacobian values).
    jpos: Vec<Vec<(usize, usize)>>,
    grad: Vec<f64>,
    hd: Vec<f64>,
}

impl VerticalNlp {
    /// Build the NLP (allocates).
    pub(super) fn new(form: &Formulation, d: VerticalData<'_>) -> Self {
        let s = d.settings;
        let (nf, k) = (s.n_free, d.schedule.n_steps());
        let w = form.row_width();
        let nc = form.n_coeffs();
        let n1 = nf + k;
        let n = n1 + nf;
        let grid = form.grid();
        let mut points = Vec::with_capacity(grid.len());
        for (j, &t) in grid.iter().enumerate() {
            let (first, b0s, b2s) = form.grid_basis(j);
            let mut p = Point {
                first,
                b0: [0.0; MAX_WIDTH],
                b2: [0.0; MAX_WIDTH],
                r_known: 0.0,
                r_vars: [(0, 0.0); 2],
                e: 0.0,
                lo: 0.0,
                hi: 0.0,
            };
            p.b0[..w].copy_from_slice(b0s);
            p.b2[..w].copy_from_slice(b2s);
            for (slot, (foot, share)) in d.schedule.support(t).iter().enumerate() {
                match *foot {
                    FootRef::Known(x) => p.r_known += share * x,
                    FootRef::Var(v) => p.r_vars[slot] = (nf + v, *share),
                }
                p.e += share * (d.foot_z)(*foot);
            }
            (p.lo, p.hi) = s.cop_bounds(t);
            points.push(p);
        }
        // Height cost: w_zdd int zdd^2 (Gram) + w_track sum_j dt_j (z_j - zref_j)^2.
        let gram = form.gram();
        let mut hz = vec![0.0; nf * nf];
        let mut gz = vec![0.0; nf];
        for i in 0..nf {
            let gi = &gram[(i + N_FIXED) * nc..(i + N_FIXED + 1) * nc];
            for j in 0..nf {
                hz[i * nf + j] += 2.0 * d.w_zdd * gi[j + N_FIXED];
            }
            gz[i] += 2.0 * d.w_zdd * (0..N_FIXED).map(|j| gi[j] * d.cfz[j]).sum::<f64>();
        }
        let ng = points.len();
        for (j, p) in points.iter().enumerate() {
            let wt = s.grid_dt * if j == 0 || j + 1 == ng { 0.5 } else { 1.0 };
            let mut zfix = -(d.h_ref + p.e);
            let mut cols = [(usize::MAX, 0.0); MAX_WIDTH];
            for i in 0..w {
                let c = p.first + i;
                if c < N_FIXED {
                    zfix += p.b0[i] * d.cfz[c];
                } else {
                    cols[i] = (c - N_FIXED, p.b0[i]);
                }
            }
            for &(a, va) in cols.iter().filter(|c| c.0 != usize::MAX) {
                gz[a] += 2.0 * d.w_track * wt * va * zfix;
                for &(b, vb) in cols.iter().filter(|c| c.0 != usize::MAX) {
                    hz[a * nf + b] += 2.0 * d.w_track * wt * va * vb;
                }
            }
        }
        let mut nlp = VerticalNlp {
            nf,
            k,
            w,
            g: s.gravity,
            mu: s.contact.mu,
            step: (s.step_min, s.step_max),
            points,
            cfx: d.cfx,
            cfz: d.cfz,
            hx: (0..n1)
                .flat_map(|i| d.hx[i * n1..(i + 1) * n1].iter().copied())
                .collect(),
            gx: d.gx[..n1].to_vec(),
            hz,
            gz,
            x0: vec![0.0; n],
            pinned: d.pinned,
            jp: CscPattern::dense(0, 0),
            jpos: Vec::new(),
            grad: vec![0.0; n],
            hd: vec![0.0; n * n],
        };
        nlp.build_pattern();
        nlp
    }

    fn n_vars(&self) -> usize {
        2 * self.nf + self.k
    }
    fn n_rows(&self) -> usize {
        ROWS_PER_POINT * self.points.len() + self.k
    }
    /// Column of z coefficient `c` (free ones only).
    fn zcol(&self, c: usize) -> usize {
        self.nf + self.k + c - N_FIXED
    }

    /// Columns each row can touch, and their positions in the values.
    fn build_pattern(&mut self) {
        let mut rows: Vec<Vec<usize>> = Vec::with_capacity(self.n_rows());
        for p in &self.points {
            let mut xc = Vec::new();
            let mut zc = Vec::new();
            for i in 0..self.w {
                let c = p.first + i;
                if c >= N_FIXED {
                    xc.push(c - N_FIXED);
                    zc.push(self.zcol(c));
                }
            }
            let vars = p.r_vars.iter().filter(|v| v.1 != 0.0).map(|v| v.0);
            let cop: Vec<usize> = xc.iter().copied().chain(vars).chain(zc.clone()).collect();
            let fr: Vec<usize> = xc.iter().copied().chain(zc).collect();
            rows.push(cop.clone());
            rows.push(cop);
            rows.push(fr.clone());
            rows.push(fr);
        }
        for k in 0..self.k {
            let a = self.nf + k;
            rows.push(if k > 0 { vec![a - 1, a] } else { vec![a] });
        }
        let entries: Vec<(usize, usize)> = rows
            .iter()
            .enumerate()
            .flat_map(|(i, cols)| cols.iter().map(move |&c| (i, c)))
            .collect();
        self.jp = CscPattern::from_entries(self.n_rows(), self.n_vars(), &entries)
            .expect("rows and columns inside the matrix");
        self.jpos = rows
            .iter()
            .enumerate()
            .map(|(i, cols)| {
                let mut v: Vec<(usize, usize)> = cols
                    .iter()
                    .map(|&c| (c, self.jp.find(i, c).expect("entry in the pattern")))
                    .collect();
                v.dedup();
                v
            })
            .collect();
    }

    /// Set the initial point (length `n`).
    pub(super) fn set_start(&mut self, u: &[f64]) {
        self.x0.copy_from_slice(u);
    }

    /// The height cost's unconstrained minimiser in `c_z` (the start).
    pub(super) fn z_start(&self, out: &mut [f64]) {
        let nf = self.nf;
        let mut l = self.hz.clone();
        out[..nf]
            .iter_mut()
            .zip(&self.gz)
            .for_each(|(o, g)| *o = -g);
        if crate::util::dense::cholesky_in_place(&mut l, nf, nf).is_ok() {
            crate::util::dense::cholesky_solve(&l, nf, nf, &mut out[..nf]);
        } else {
            out[..nf].fill(self.cfz[0]);
        }
    }

    /// (x, xdd, z, zdd) at grid point `p`.
    fn curves(&self, p: &Point, u: &[f64]) -> [f64; 4] {
        let mut v = [0.0; 4];
        for i in 0..self.w {
            let c = p.first + i;
            let (cx, cz) = if c < N_FIXED {
                (self.cfx[c], self.cfz[c])
            } else {
                (u[c - N_FIXED], u[self.zcol(c)])
            };
            v[0] += p.b0[i] * cx;
            v[1] += p.b2[i] * cx;
            v[2] += p.b0[i] * cz;
            v[3] += p.b2[i] * cz;
        }
        v
    }

    fn r(&self, p: &Point, u: &[f64]) -> f64 {
        p.r_known
            + p.r_vars
                .iter()
                .filter(|v| v.1 != 0.0)
                .map(|&(c, a)| a * u[c])
                .sum::<f64>()
    }

    /// Largest violation at `u`: CoP rows in metres of CoP, friction rows
    /// in m/s^2 (as the QP's self-check), step bounds in metres.
    pub fn max_violation(&self, u: &[f64]) -> f64 {
        let mut g = vec![0.0; self.n_rows()];
        let mut me = self.clone();
        me.constraints(u, &mut g);
        let mut worst: f64 = 0.0;
        for (j, p) in self.points.iter().enumerate() {
            let [_, _, _, zdd] = self.curves(p, u);
            let a = ((self.g + zdd) / self.g).max(1e-9);
            for r in 0..ROWS_PER_POINT {
                let v = -g[ROWS_PER_POINT * j + r];
                if v > 0.0 {
                    let scale = if r < 2 { 1.0 / a } else { self.g };
                    worst = worst.max(v * scale);
                }
            }
        }
        let off = ROWS_PER_POINT * self.points.len();
        for k in 0..self.k {
            let l = g[off + k];
            worst = worst.max(self.step.0 - l).max(l - self.step.1);
        }
        worst
    }
}

impl Problem for VerticalNlp {
    fn n(&self) -> usize {
        self.n_vars()
    }
    fn m(&self) -> usize {
        self.n_rows()
    }
    fn name(&self) -> &str {
        "planner-height-spline"
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(f64::NEG_INFINITY);
        xu.fill(f64::INFINITY);
        if let Some(z) = self.pinned {
            let z0 = self.nf + self.k;
            xl[z0..].fill(z);
            xu[z0..].fill(z);
        }
        let off = ROWS_PER_POINT * self.points.len();
        gl[..off].fill(0.0);
        gu[..off].fill(f64::INFINITY);
        gl[off..].fill(self.step.0);
        gu[off..].fill(self.step.1);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
    fn objective(&mut self, u: &[f64]) -> f64 {
        let n1 = self.nf + self.k;
        let nf = self.nf;
        let (ux, uz) = u.split_at(n1);
        let mut f = 0.0;
        for i in 0..n1 {
            let hi: f64 = (0..n1).map(|j| self.hx[i * n1 + j] * ux[j]).sum();
            f += ux[i] * (0.5 * hi + self.gx[i]);
        }
        for i in 0..nf {
            let hi: f64 = (0..nf).map(|j| self.hz[i * nf + j] * uz[j]).sum();
            f += uz[i] * (0.5 * hi + self.gz[i]);
        }
        f
    }
    fn gradient(&mut self, u: &[f64], grad: &mut [f64]) {
        let n1 = self.nf + self.k;
        let nf = self.nf;
        for i in 0..n1 {
            grad[i] = self.gx[i] + (0..n1).map(|j| self.hx[i * n1 + j] * u[j]).sum::<f64>();
        }
        for i in 0..nf {
            grad[n1 + i] = self.gz[i]
                + (0..nf)
                    .map(|j| self.hz[i * nf + j] * u[n1 + j])
                    .sum::<f64>();
        }
    }
    fn constraints(&mut self, u: &[f64], g: &mut [f64]) {
        for (j, p) in self.points.iter().enumerate() {
            let [x, xdd, z, zdd] = self.curves(p, u);
            let r = self.r(p, u);
            let (a, q) = (self.g + zdd, z - p.e);
            let o = ROWS_PER_POINT * j;
            g[o] = ((x - r - p.lo) * a - q * xdd) / self.g;
            g[o + 1] = ((p.hi - x + r) * a + q * xdd) / self.g;
            g[o + 2] = (self.mu * a - xdd) / self.g;
            g[o + 3] = (self.mu * a + xdd) / self.g;
        }
        let off = ROWS_PER_POINT * self.points.len();
        for k in 0..self.k {
            let a = self.nf + k;
            g[off + k] = u[a] - if k > 0 { u[a - 1] } else { 0.0 };
        }
    }
    fn jacobian_pattern(&self) -> CscPattern {
        self.jp.clone()
    }
    fn jacobian(&mut self, u: &[f64], jac: &mut [f64]) {
        let ig = 1.0 / self.g;
        let mut grad = std::mem::take(&mut self.grad);
        for (j, p) in self.points.iter().enumerate() {
            let [x, xdd, z, zdd] = self.curves(p, u);
            let r = self.r(p, u);
            let (a, q) = (self.g + zdd, z - p.e);
            let (plo, phi) = (x - r - p.lo, p.hi - x + r);
            for row in 0..ROWS_PER_POINT {
                let i = ROWS_PER_POINT * j + row;
                for &(c, _) in &self.jpos[i] {
                    grad[c] = 0.0;
                }
                for b in 0..self.w {
                    let c = p.first + b;
                    if c < N_FIXED {
                        continue;
                    }
                    let (cx, cz) = (c - N_FIXED, self.zcol(c));
                    let (b0, b2) = (p.b0[b], p.b2[b]);
                    let (dx, dz) = match row {
                        0 => (b0 * a - q * b2, plo * b2 - xdd * b0),
                        1 => (-b0 * a + q * b2, phi * b2 + xdd * b0),
                        2 => (-b2, self.mu * b2),
                        _ => (b2, self.mu * b2),
                    };
                    grad[cx] += dx * ig;
                    grad[cz] += dz * ig;
                }
                if row < 2 {
                    let sign = if row == 0 { -1.0 } else { 1.0 };
                    for &(c, share) in p.r_vars.iter().filter(|v| v.1 != 0.0) {
                        grad[c] += sign * share * a * ig;
                    }
                }
                for &(c, pos) in &self.jpos[i] {
                    jac[pos] = grad[c];
                }
            }
        }
        let off = ROWS_PER_POINT * self.points.len();
        for k in 0..self.k {
            let a = self.nf + k;
            for &(c, pos) in &self.jpos[off + k] {
                jac[pos] = if c == a { 1.0 } else { -1.0 };
            }
        }
        self.grad = grad;
    }
    fn has_hessian(&self) -> bool {
        true
    }
    fn hessian(&mut self, _u: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        let n = self.n_vars();
        let (nf, n1) = (self.nf, self.nf + self.k);
        let hd = &mut self.hd;
        hd.fill(0.0);
        for i in 0..n1 {
            for j in 0..n1 {
                hd[i * n + j] = sigma * self.hx[i * n1 + j];
            }
        }
        for i in 0..nf {
            for j in 0..nf {
                hd[(n1 + i) * n + n1 + j] = sigma * self.hz[i * nf + j];
            }
        }
        // CoP rows: d2/dcx_a dcz_b = +-(b0_a b2_b - b2_a b0_b) / g,
        // d2/dd dcz_b = -+share b2_b / g (heel row sign first).
        let ig = 1.0 / self.g;
        for (j, p) in self.points.iter().enumerate() {
            let o = ROWS_PER_POINT * j;
            let l = (lambda[o] - lambda[o + 1]) * ig;
            if l == 0.0 {
                continue;
            }
            for a in 0..self.w {
                let ca = p.first + a;
                if ca < N_FIXED {
                    continue;
                }
                for b in 0..self.w {
                    let cb = p.first + b;
                    if cb < N_FIXED {
                        continue;
                    }
                    let v = l * (p.b0[a] * p.b2[b] - p.b2[a] * p.b0[b]);
                    let (zc, xc) = (n1 + cb - N_FIXED, ca - N_FIXED);
                    hd[zc * n + xc] += v;
                    hd[xc * n + zc] += v;
                }
            }
            for &(c, share) in p.r_vars.iter().filter(|v| v.1 != 0.0) {
                for b in 0..self.w {
                    let cb = p.first + b;
                    if cb < N_FIXED {
                        continue;
                    }
                    let v = -l * share * p.b2[b];
                    let zc = n1 + cb - N_FIXED;
                    hd[zc * n + c] += v;
                    hd[c * n + zc] += v;
                }
            }
        }
        // Lower triangle, column by column (the dense_lower pattern).
        let mut k = 0;
        for j in 0..n {
            for i in j..n {
                h[k] = hd[i * n + j];
                k += 1;
            }
        }
    }
}
