//! The planner's QP: (15) plus the tie-break as cost, (6) on the grid and
//! the step bounds as rows, in the free spline coefficients and footholds.
//!
//! Variables `v = [c_3 .. c_{n-1}, d_0 .. d_{K-1}(, sigma)]`: the CoM spline
//! coefficients not fixed by the measured x, xd, xdd (relative to the stance
//! sole), the K future footholds relative to the stance sole, and in the
//! fallback's first phase one slack `sigma` [m] by which every CoP row (and
//! every friction row, scaled by g/h) may be violated.
//!
//! With constant CoM height h the CoP of every loaded foot is affine in `v`:
//! `p(t) = x(t) - h xdd(t) / g - r(t)`, `r(t) = sum_i alpha_i(t) s_i` the
//! load-weighted point between the soles, so (6) gives two rows
//! `p_min(t) <= p(t) <= p_max(t)` and two friction rows `|xdd| <= mu g` per
//! grid point, shared by both feet in DSP (their wrenches are proportional).
// Index loops mirror the matrix formulas.
#![allow(clippy::needless_range_loop)]
use super::rows::SparseRows;
use super::schedule::{FootRef, Schedule};
use super::{PlannerSettings, PlannerState};
use crate::spline::BSpline;

/// Constraint rows per grid point: CoP low, CoP high, friction +, friction -.
pub const ROWS_PER_POINT: usize = 4;
/// Spline coefficients fixed by the measured x, xd, xdd.
pub const N_FIXED: usize = 3;
/// Largest spline band (degree 7).
const MAX_WIDTH: usize = 8;

/// What a build is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// The plan: rows exact.
    Plan,
    /// Fallback phase 1: minimise the slack `sigma` (cost (15) scaled by the
    /// factor given, to pick among equally violating plans).
    MinViolation(f64),
    /// Fallback phase 2: rows relaxed by this many metres of CoP.
    Relaxed(f64),
}

/// Setup-time data: the spline, its basis on the grid, the Gram matrix of xdd.
#[derive(Debug, Clone)]
pub struct Formulation {
    /// CoM spline basis on `[0, horizon]`.
    pub spline: BSpline,
    n_coeffs: usize,
    width: usize,
    grid_t: Vec<f64>,
    grid_first: Vec<usize>,
    grid_b0: Vec<f64>,
    grid_b2: Vec<f64>,
    gram: Vec<f64>,
    end_b: [Vec<f64>; 2],
    start_b: [[f64; N_FIXED]; N_FIXED],
}

/// Gauss-Legendre nodes and weights on [-1, 1], 6 points (exact to degree 11).
const GAUSS6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170),
    (-0.661_209_386_466_265, 0.360_761_573_048_139),
    (-0.238_619_186_083_197, 0.467_913_934_572_691),
    (0.238_619_186_083_197, 0.467_913_934_572_691),
    (0.661_209_386_466_265, 0.360_761_573_048_139),
    (0.932_469_514_203_152, 0.171_324_492_379_170),
];

impl Formulation {
    /// Precompute everything that does not depend on the state (allocates).
    pub fn new(s: &PlannerSettings) -> Result<Self, crate::spline::SplineError> {
        let n_coeffs = s.n_free + N_FIXED;
        let spline = BSpline::clamped_uniform(s.degree, n_coeffs, 0.0, s.horizon)?;
        let w = s.degree + 1;
        let ng = s.n_grid();
        let mut f = Formulation {
            spline,
            n_coeffs,
            width: w,
            grid_t: Vec::with_capacity(ng),
            grid_first: Vec::with_capacity(ng),
            grid_b0: vec![0.0; ng * w],
            grid_b2: vec![0.0; ng * w],
            gram: vec![0.0; n_coeffs * n_coeffs],
            end_b: [vec![0.0; n_coeffs], vec![0.0; n_coeffs]],
            start_b: [[0.0; N_FIXED]; N_FIXED],
        };
        for j in 0..ng {
            let t = (j as f64 * s.grid_dt).min(s.horizon);
            let first = f.spline.basis(t, 0, &mut f.grid_b0[j * w..(j + 1) * w]);
            f.spline.basis(t, 2, &mut f.grid_b2[j * w..(j + 1) * w]);
            f.grid_t.push(t);
            f.grid_first.push(first);
        }
        let mut b = vec![0.0; w];
        for k in 0..2 {
            let first = f.spline.basis(s.horizon, k, &mut b);
            f.end_b[k][first..first + w].copy_from_slice(&b);
        }
        for k in 0..N_FIXED {
            let first = f.spline.basis(0.0, k, &mut b);
            for j in 0..w {
                if first + j < N_FIXED {
                    f.start_b[k][first + j] = b[j];
                }
            }
        }
        // Gram matrix of xdd: exact Gauss quadrature per knot interval.
        let knots = f.spline.knots().to_vec();
        for span in knots.windows(2) {
            let (a, bnd) = (span[0], span[1]);
            if bnd <= a {
                continue;
            }
            for (xi, wi) in GAUSS6 {
                let t = 0.5 * (a + bnd) + 0.5 * (bnd - a) * xi;
                let first = f.spline.basis(t, 2, &mut b);
                let wt = 0.5 * (bnd - a) * wi;
                for i in 0..w {
                    for j in 0..w {
                        f.gram[(first + i) * n_coeffs + first + j] += wt * b[i] * b[j];
                    }
                }
            }
        }
        Ok(f)
    }

    /// Number of spline coefficients.
    pub fn n_coeffs(&self) -> usize {
        self.n_coeffs
    }
    /// Grid times [s].
    pub fn grid(&self) -> &[f64] {
        &self.grid_t
    }
    /// Band width of a row (`degree + 1`).
    pub fn row_width(&self) -> usize {
        self.width
    }
    /// Grid point `j`: first nonzero coefficient and the basis values of
    /// the curve and its second derivative there (`degree + 1` each).
    pub(super) fn grid_basis(&self, j: usize) -> (usize, &[f64], &[f64]) {
        let w = self.width;
        (
            self.grid_first[j],
            &self.grid_b0[j * w..(j + 1) * w],
            &self.grid_b2[j * w..(j + 1) * w],
        )
    }
    /// Gram matrix of the second derivative, `int B_i'' B_j'' dt`
    /// (row-major `n_coeffs x n_coeffs`).
    pub(super) fn gram(&self) -> &[f64] {
        &self.gram
    }

    /// The fixed coefficients `c_0..c_2` matching x, xd, xdd at t = 0
    /// (x relative to the stance sole).
    pub fn fixed_coeffs(&self, x: [f64; 3]) -> [f64; N_FIXED] {
        let mut c = [0.0; N_FIXED];
        for k in 0..N_FIXED {
            let s: f64 = (0..k).map(|j| self.start_b[k][j] * c[j]).sum();
            c[k] = (x[k] - s) / self.start_b[k][k];
        }
        c
    }

    /// `int_0^T xdd^2 dt` of the curve with coefficients `c`.
    pub fn accel_integral(&self, c: &[f64]) -> f64 {
        let n = self.n_coeffs;
        (0..n)
            .map(|i| c[i] * (0..n).map(|j| self.gram[i * n + j] * c[j]).sum::<f64>())
            .sum()
    }

    /// Fill `h` (row-major `n x n`), `g` and `rows` for `state` on
    /// `schedule`; returns `n`. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        s: &PlannerSettings,
        state: &PlannerState,
        schedule: &Schedule,
        mode: Mode,
        h: &mut [f64],
        g: &mut [f64],
        rows: &mut SparseRows,
    ) -> usize {
        let with_sigma = matches!(mode, Mode::MinViolation(_));
        let n = s.n_free + schedule.n_steps() + with_sigma as usize;
        let b = Build {
            nf: s.n_free,
            k_steps: schedule.n_steps(),
            n,
            sig: n - 1,
            with_sigma,
            scale: match mode {
                Mode::MinViolation(d) => d,
                _ => 1.0,
            },
            relax: match mode {
                Mode::Relaxed(r) => r,
                _ => 0.0,
            },
            cf: self.fixed_coeffs([state.com[0] - state.stance_x, state.com[1], state.com[2]]),
        };
        h[..n * n].fill(0.0);
        g[..n].fill(0.0);
        self.spline_cost(s, state, &b, h, g);
        tie_break_cost(s, state, &b, h, g);
        if with_sigma {
            h[b.sig * n + b.sig] = 2.0;
        }
        rows.clear();
        let height = state.com_z.unwrap_or(s.com_height);
        self.grid_rows(s, schedule, height, &b, rows);
        step_rows(s, &b, rows);
        n
    }

    /// Cost (15): the terminal position and velocity terms and the
    /// acceleration integral, in the free spline coefficients.
    fn spline_cost(
        &self,
        s: &PlannerSettings,
        state: &PlannerState,
        b: &Build,
        h: &mut [f64],
        g: &mut [f64],
    ) {
        let (nf, n, nc, cf, scale) = (b.nf, b.n, self.n_coeffs, &b.cf, b.scale);
        let x_hat = state.com[0] - state.stance_x + state.v_des * s.horizon;
        let targets = [x_hat, state.v_des];
        let weights = [s.w_terminal_pos, s.w_terminal_vel];
        for k in 0..2 {
            let e = &self.end_b[k];
            let kappa: f64 = (0..N_FIXED).map(|j| e[j] * cf[j]).sum::<f64>() - targets[k];
            for i in 0..nf {
                let ei = e[i + N_FIXED];
                if ei == 0.0 {
                    continue;
                }
                g[i] += 2.0 * weights[k] * ei * kappa * scale;
                for j in 0..nf {
                    h[i * n + j] += 2.0 * weights[k] * ei * e[j + N_FIXED] * scale;
                }
            }
        }
        for i in 0..nf {
            let gi = &self.gram[(i + N_FIXED) * nc..(i + N_FIXED + 1) * nc];
            for j in 0..nf {
                h[i * n + j] += 2.0 * s.w_accel * gi[j + N_FIXED] * scale;
            }
            let gx: f64 = (0..N_FIXED).map(|j| gi[j] * cf[j]).sum();
            g[i] += 2.0 * s.w_accel * gx * scale;
        }
    }

    /// Rows (6) on the grid: CoP low and high, friction + and -.
    fn grid_rows(
        &self,
        s: &PlannerSettings,
        schedule: &Schedule,
        height: f64,
        b: &Build,
        rows: &mut SparseRows,
    ) {
        let (nf, sig, cf, relax) = (b.nf, b.sig, &b.cf, b.relax);
        let w = self.width;
        let grav = s.gravity;
        let hg = height / grav;
        for (j, &t) in self.grid_t.iter().enumerate() {
            let first = self.grid_first[j];
            let (b0, b2) = (
                &self.grid_b0[j * w..(j + 1) * w],
                &self.grid_b2[j * w..(j + 1) * w],
            );
            let mut cop = [0.0; MAX_WIDTH];
            let mut acc = [0.0; MAX_WIDTH];
            let mut base_cop = 0.0;
            let mut base_acc = 0.0;
            for i in 0..w {
                cop[i] = b0[i] - hg * b2[i];
                acc[i] = b2[i];
                if first + i < N_FIXED {
                    base_cop += cop[i] * cf[first + i];
                    base_acc += acc[i] * cf[first + i];
                }
            }
            let mut extra = [(0, 0.0); 3];
            for (slot, (foot, share)) in schedule.support(t).iter().enumerate() {
                match *foot {
                    FootRef::Known(p) => base_cop -= share * p,
                    FootRef::Var(k) => extra[slot] = (nf + k, -share),
                }
            }
            let (lo, hi) = s.cop_bounds(t);
            let sig_cop = if b.with_sigma { 1.0 } else { 0.0 };
            let fr = s.contact.mu * grav;
            // Band columns in variable space: the fixed coefficients drop out.
            let skip = N_FIXED.saturating_sub(first);
            let col = first + skip - N_FIXED;
            extra[2] = (sig, sig_cop);
            rows.push(col, &cop[skip..w], 1.0, &extra, lo - base_cop - relax);
            extra[2] = (sig, -sig_cop);
            rows.push(col, &cop[skip..w], -1.0, &extra, base_cop - hi - relax);
            let acc_extra = [(sig, sig_cop / hg)];
            rows.push(
                col,
                &acc[skip..w],
                1.0,
                &acc_extra,
                -fr - base_acc - relax / hg,
            );
            let acc_extra = [(sig, -sig_cop / hg)];
            rows.push(
                col,
                &acc[skip..w],
                -1.0,
                &acc_extra,
                base_acc - fr - relax / hg,
            );
        }
    }
}

/// What one `build` shares between its steps.
struct Build {
    /// Free spline coefficients.
    nf: usize,
    /// Future footholds.
    k_steps: usize,
    /// Variables.
    n: usize,
    /// Index of the slack (meaningful only `with_sigma`).
    sig: usize,
    with_sigma: bool,
    /// Cost factor (fallback phase 1), else 1.
    scale: f64,
    /// CoP relaxation [m] (fallback phase 2), else 0.
    relax: f64,
    /// The fixed coefficients `c_0..c_2`.
    cf: [f64; N_FIXED],
}

/// Tie-break cost: steps toward `v_des` times the step period.
fn tie_break_cost(
    s: &PlannerSettings,
    state: &PlannerState,
    b: &Build,
    h: &mut [f64],
    g: &mut [f64],
) {
    let (nf, n) = (b.nf, b.n);
    let l_nom = state.v_des * s.step_period();
    let wt = 2.0 * s.w_tie_break * b.scale;
    for k in 0..b.k_steps {
        let a = nf + k;
        h[a * n + a] += wt;
        g[a] -= wt * l_nom;
        if k > 0 {
            let p = a - 1;
            h[p * n + p] += wt;
            h[a * n + p] -= wt;
            h[p * n + a] -= wt;
            g[p] += wt * l_nom;
        }
    }
}

/// Step length bounds, and `sigma >= 0` in fallback phase 1.
fn step_rows(s: &PlannerSettings, b: &Build, rows: &mut SparseRows) {
    for k in 0..b.k_steps {
        let a = b.nf + k;
        let prev = if k > 0 { (a - 1, -1.0) } else { (0, 0.0) };
        rows.push(0, &[], 1.0, &[(a, 1.0), prev], s.step_min);
        rows.push(0, &[], -1.0, &[(a, 1.0), prev], -s.step_max);
    }
    if b.with_sigma {
        rows.push(0, &[], 1.0, &[(b.sig, 1.0)], 0.0);
    }
}
