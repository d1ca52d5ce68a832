//! The Lagrangian Hessian of the step NLP: Gauss-Newton plus a partitioned
//! quasi-Newton correction for the curvature Gauss-Newton leaves out.
//!
//! Every row and residual of grid point j is linear in the kernel outputs
//! at that point, whose input `u_j = G_j z + h_j` is affine in z. So the
//! Lagrangian `sigma f + lambda^T g` is a sum over points of functions of
//! `u_j`, and its Hessian is
//! `sum_j G_j^T (sigma K_rj^T K_rj + C_j) G_j`:
//! Gauss-Newton (K_rj: the residuals' Jacobian w.r.t. `u_j`) plus
//! `C_j = sum_o w_jo d^2 out_o / du^2`, with base-output weights `w_j`
//! gathered from `sigma r` and the multipliers of the point's rows.
//! `HessianModel::PartitionedSr1` keeps `C_j` as a dense `N_U x N_U` block per point updated
//! by SR1 (Griewank-Toint partitioned updating) from
//! `s_j = u_j(z+) - u_j(z)` and `y_j = (K_j(z+) - K_j(z))^T w_j(z+)`.
//! Each block learns the curvature of its own few inputs from every step,
//! which a single quasi-Newton matrix over all 165 parameters could not.
//! The blocks start at 0 (the first iteration is plain Gauss-Newton); SR1
//! rather than BFGS because `C_j` is indefinite (the SQP convexifies `P`).
//!
//! `HessianModel::FiniteDifference` computes `C_j` itself, by central
//! differences of the compiled kernel Jacobian along every z-dependent
//! input (about 60 Jacobian sweeps per point: slow, it measures what
//! Newton's rate would be). `HessianModel::Exact` takes the same `C_j` from
//! the compiled second-order kernels, one per phase (`gait_curv_ssp`: the 30
//! trunk and swing inputs with alpha = 1; `gait_curv_dsp`: the 15 trunk
//! inputs with the swing sole standing), generated in parts so that rustc
//! compiles them (codegen/emit_chunked.py). `curvature_after_step` keeps
//! any model at Gauss-Newton until the step is small (docs/gait.md).
//!
//! ## Memory allocation
//! Sized in [`Curvature::new`]; [`GaitOcp::lagrangian_hessian`] allocates nothing.
use super::{point, GaitOcp, GridPoint, HessianModel, Row, N_U};
use crate::gait::point::{
    CurvaturePhase, CURV_DSP_NNZ, CURV_SCRATCH, CURV_SSP_NNZ, JAC_NNZ, N_OUT,
};
use crate::sqp::CscPattern;

/// SR1 skips an update when `|v^T s| <= SR1_SKIP |v| |s|` (`v = y - C s`),
/// the usual guard against an unbounded rank-one term.
const SR1_SKIP: f64 = 1e-8;

/// The per-point blocks, their place in the Hessian pattern, and the
/// previous evaluation the secant pairs are taken against.
#[derive(Debug, Clone)]
pub(super) struct Curvature {
    /// Lower-triangle pattern of the Hessian: every point's local block.
    pub pattern: CscPattern,
    /// Position in `pattern` of point j's local lower entries
    /// `(l1, l2 <= l1)`, row by row: `pos[pos_ptr[j]..pos_ptr[j + 1]]`.
    pos: Vec<u32>,
    pos_ptr: Vec<usize>,
    /// `C_j`, column-major `N_U x N_U`, one after another.
    c: Vec<f64>,
    /// The iterate of the last Hessian evaluation.
    x_prev: Vec<f64>,
    /// Inputs and kernel Jacobians at the last Hessian evaluation.
    u_prev: Vec<f64>,
    k_prev: Vec<f64>,
    have_prev: bool,
    /// The step has fallen to `curvature_after_step` (the curvature is on).
    near: bool,
    /// Curvature evaluations since it came on (`curvature_every`).
    evals: usize,
    /// Sweeps of the compiled curvature kernels since the last reset.
    pub sweeps: usize,
    /// SR1 updates made and skipped so far.
    pub updates: usize,
    /// See `updates`.
    pub skipped: usize,
    // workspace
    a: Vec<f64>,
    ag: Vec<f64>,
    m: Vec<f64>,
    w: Vec<f64>,
    /// Kernel Jacobians at u +- h e_i (finite-difference curvature).
    kp: Vec<f64>,
    km: Vec<f64>,
    /// The compiled curvature kernel of each point (`None`: its inputs fit
    /// neither phase, the finite differences stand in).
    phase: Vec<Option<CurvaturePhase>>,
    /// Weights, nonzeros and scratch of the compiled curvature kernels,
    /// one set per part of the parallel sweep ([`GaitOcp::exact_sweep`]).
    work: Vec<KernelWork>,
}

/// What one thread of the compiled-curvature sweep writes besides its blocks.
#[derive(Debug, Clone)]
struct KernelWork {
    w: Vec<f64>,
    hc: Vec<f64>,
    scratch: Vec<f64>,
}

/// Which compiled curvature kernel covers a point: the swing sole moves
/// only in the single support (alpha = 1 there), and in the double support
/// it stands with zero derivatives.
fn curvature_phase(p: &GridPoint) -> Option<CurvaturePhase> {
    let moves = |i: usize| p.ptr[i] != p.ptr[i + 1];
    if (15..30).any(moves) {
        (p.h[30..] == [1.0, 0.0, 0.0]).then_some(CurvaturePhase::Single)
    } else {
        (p.h[18..30].iter().all(|&v| v == 0.0)).then_some(CurvaturePhase::Double)
    }
}

impl Curvature {
    /// Pattern and buffers for these grid points (`n` parameters).
    pub fn new(points: &[GridPoint], n: usize) -> Self {
        let mut e = Vec::new();
        for p in points {
            for (l1, &c1) in p.local.iter().enumerate() {
                e.extend(p.local[..=l1].iter().map(|&c2| (c1, c2)));
            }
        }
        let pattern = CscPattern::from_entries(n, n, &e).expect("local columns inside z");
        drop(e);
        let (mut pos, mut pos_ptr) = (Vec::new(), vec![0]);
        let mut nl_max = 0;
        for p in points {
            for (l1, &c1) in p.local.iter().enumerate() {
                for &c2 in &p.local[..=l1] {
                    let k = pattern.find(c1, c2).expect("entry in its own pattern");
                    pos.push(u32::try_from(k).expect("fewer than 2^32 Hessian nonzeros"));
                }
            }
            pos_ptr.push(pos.len());
            nl_max = nl_max.max(p.local.len());
        }
        let np = points.len();
        Curvature {
            pattern,
            pos,
            pos_ptr,
            c: vec![0.0; np * N_U * N_U],
            x_prev: vec![0.0; n],
            u_prev: vec![0.0; np * N_U],
            k_prev: vec![0.0; np * JAC_NNZ],
            have_prev: false,
            near: false,
            evals: 0,
            sweeps: 0,
            updates: 0,
            skipped: 0,
            a: vec![0.0; N_U * N_U],
            ag: vec![0.0; N_U * nl_max],
            m: vec![0.0; nl_max * nl_max],
            w: vec![0.0; N_OUT],
            kp: vec![0.0; JAC_NNZ],
            km: vec![0.0; JAC_NNZ],
            phase: points.iter().map(curvature_phase).collect(),
            work: (0..super::max_parts())
                .map(|_| KernelWork {
                    w: vec![0.0; N_OUT],
                    hc: vec![0.0; CURV_SSP_NNZ.max(CURV_DSP_NNZ)],
                    scratch: vec![0.0; CURV_SCRATCH],
                })
                .collect(),
        }
    }

    /// Back to the state of [`Curvature::new`] without reallocating: no
    /// secant pairs, the switch off, the blocks 0.
    pub(super) fn reset(&mut self) {
        (self.have_prev, self.near, self.evals, self.sweeps) = (false, false, 0, 0);
        (self.updates, self.skipped) = (0, 0);
        self.c.fill(0.0);
    }
}

/// `w += v * (ext output o)` expressed on the base outputs.
fn add_weight(w: &mut [f64], derived: &[Vec<(usize, f64)>], o: usize, v: f64) {
    if o < N_OUT {
        w[o] += v;
    } else {
        for &(b, c) in &derived[o - N_OUT] {
            w[b] += v * c;
        }
    }
}

/// The rows of point j (consecutive, starting at `r0`).
fn point_rows(rows: &[Row], j: usize, r0: usize) -> std::ops::Range<usize> {
    if r0 >= rows.len() {
        return 0..0;
    }
    let end = rows[r0..].iter().position(|r| r.point != j);
    r0..end.map_or(rows.len(), |e| r0 + e)
}

/// SR1 update of `c` (column-major `N_U x N_U`) with the pair (s, y).
/// Returns `None` for a zero step or when `C s = y` already holds,
/// `Some(false)` when skipped.
fn sr1(c: &mut [f64], s: &[f64; N_U], y: &[f64; N_U]) -> Option<bool> {
    let ns = s.iter().map(|v| v * v).sum::<f64>().sqrt();
    if ns == 0.0 {
        return None;
    }
    let mut v = *y;
    for (j, &sj) in s.iter().enumerate() {
        if sj != 0.0 {
            for (vi, ci) in v.iter_mut().zip(&c[j * N_U..(j + 1) * N_U]) {
                *vi -= ci * sj;
            }
        }
    }
    let vs: f64 = v.iter().zip(s).map(|(a, b)| a * b).sum();
    let nv = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if nv == 0.0 {
        // The secant equation already holds (e.g. a point whose rows carry no weight).
        return None;
    }
    if vs.is_nan() || vs.abs() <= SR1_SKIP * nv * ns || !vs.is_finite() {
        return Some(false);
    }
    for (j, &vj) in v.iter().enumerate() {
        let f = vj / vs;
        for (ci, vi) in c[j * N_U..(j + 1) * N_U].iter_mut().zip(&v) {
            *ci += vi * f;
        }
    }
    Some(true)
}

impl GaitOcp {
    /// Lower-triangle values of the Hessian of `sigma f + lambda^T g` at x
    /// in the curvature pattern (module doc), after the secant update of
    /// every point's block from the previous call.
    pub(super) fn lagrangian_hessian(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        h: &mut [f64],
    ) {
        self.ensure_values(x);
        self.ensure_jac(x);
        let mut cv = self.curv.take().expect("curvature present");
        let mut kind = self.settings.hessian;
        if let Some(limit) = self.settings.curvature_after_step {
            let ds = if cv.have_prev {
                (x.iter().zip(&cv.x_prev)).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()))
            } else {
                f64::INFINITY
            };
            cv.near |= ds <= limit;
            if !cv.near {
                kind = HessianModel::GaussNewton;
            }
        }
        // Evaluate the curvature now, or reuse the blocks of the last time.
        let fresh = cv.evals % self.settings.curvature_every == 0;
        if matches!(kind, HessianModel::Exact | HessianModel::FiniteDifference) {
            cv.evals += 1;
        }
        if fresh && kind == HessianModel::Exact {
            cv.sweeps += 1;
            // The compiled kernels are most of a Hessian: over the pool.
            let parts = super::sweep_parts(cv.work.len());
            let (c, phase) = (&mut cv.c[..], &cv.phase[..]);
            let cx = (x, sigma, lambda, phase);
            self.exact_sweep(0..self.points.len(), cx, c, &mut cv.work[..parts]);
        }
        h.fill(0.0);
        for j in 0..self.points.len() {
            let u = self.input(j, x);
            self.point_weights(j, sigma, lambda, &mut cv.w);
            match kind {
                HessianModel::GaussNewton => cv.a.fill(0.0),
                HessianModel::PartitionedSr1 => {
                    if cv.have_prev {
                        let y = self.secant_y(j, &cv);
                        let up = &cv.u_prev[j * N_U..(j + 1) * N_U];
                        let s: [f64; N_U] = std::array::from_fn(|i| u[i] - up[i]);
                        let cj = &mut cv.c[j * N_U * N_U..(j + 1) * N_U * N_U];
                        match sr1(cj, &s, &y) {
                            Some(true) => cv.updates += 1,
                            Some(false) => cv.skipped += 1,
                            None => {}
                        }
                    }
                    cv.a.copy_from_slice(&cv.c[j * N_U * N_U..(j + 1) * N_U * N_U]);
                }
                HessianModel::FiniteDifference | HessianModel::Exact => {
                    let block = j * N_U * N_U..(j + 1) * N_U * N_U;
                    let swept = kind == HessianModel::Exact && cv.phase[j].is_some();
                    if fresh && !swept {
                        self.fd_curvature(j, &u, &mut cv);
                        cv.c[block].copy_from_slice(&cv.a);
                    } else {
                        cv.a.copy_from_slice(&cv.c[block]);
                    }
                }
            }
            self.add_gauss_newton(j, sigma, &mut cv);
            self.scatter_block(j, &mut cv, h);
            cv.u_prev[j * N_U..(j + 1) * N_U].copy_from_slice(&u);
        }
        cv.k_prev.copy_from_slice(&self.kjac);
        cv.x_prev.copy_from_slice(x);
        cv.have_prev = true;
        self.curv = Some(cv);
    }

    /// The compiled curvature blocks of the points `js` that have a phase
    /// (`cx`: iterate, sigma, multipliers, phases) into `c` (their blocks,
    /// from `js.start`), split over `work.len()` threads with `rayon::join`
    /// as the Jacobian sweep is: each part owns its blocks and kernel
    /// workspace, so the split allocates nothing.
    fn exact_sweep(
        &self,
        js: std::ops::Range<usize>,
        cx: (&[f64], f64, &[f64], &[Option<CurvaturePhase>]),
        c: &mut [f64],
        work: &mut [KernelWork],
    ) {
        let parts = work.len();
        if parts > 1 && js.len() >= 2 * super::PAR_MIN_POINTS {
            let mid = js.start + js.len() * (parts / 2) / parts;
            let (ca, cb) = c.split_at_mut((mid - js.start) * N_U * N_U);
            let (wa, wb) = work.split_at_mut(parts / 2);
            rayon::join(
                || self.exact_sweep(js.start..mid, cx, ca, wa),
                || self.exact_sweep(mid..js.end, cx, cb, wb),
            );
            return;
        }
        let (x, sigma, lambda, phase) = cx;
        let k = &mut work[0];
        for (j, a) in js.zip(c.chunks_exact_mut(N_U * N_U)) {
            if let Some(ph) = phase[j] {
                self.point_weights(j, sigma, lambda, &mut k.w);
                exact_curvature(ph, &self.input(j, x), k, a);
            }
        }
    }

    /// The secant image of point j in u: `(K_j(z+) - K_j(z))^T w_j(z+)`;
    /// inputs that do not depend on z (alpha; the swing sole in the DSP)
    /// never enter `G_j^T C_j G_j`, their entries are dropped.
    fn secant_y(&self, j: usize, cv: &Curvature) -> [f64; N_U] {
        let kj = &self.kjac[j * JAC_NNZ..(j + 1) * JAC_NNZ];
        let kp = &cv.k_prev[j * JAC_NNZ..(j + 1) * JAC_NNZ];
        let p = &self.points[j];
        std::array::from_fn(|i| {
            if p.ptr[i] == p.ptr[i + 1] {
                return 0.0;
            }
            (self.kcol[i]..self.kcol[i + 1])
                .map(|e| cv.w[self.krow[e]] * (kj[e] - kp[e]))
                .sum()
        })
    }

    /// `cv.a = sum_o w_o d^2 out_o / du^2` of point j by central differences
    /// of the kernel Jacobian along every z-dependent input, symmetrised.
    fn fd_curvature(&self, j: usize, u: &[f64; N_U], cv: &mut Curvature) {
        let p = &self.points[j];
        cv.a.fill(0.0);
        for i in 0..N_U {
            if p.ptr[i] == p.ptr[i + 1] {
                continue;
            }
            let hi = 6e-6 * u[i].abs().max(1.0);
            let (mut up, mut um) = (*u, *u);
            up[i] += hi;
            um[i] -= hi;
            point::eval_jac(&up, (&mut cv.kp[..]).try_into().expect("JAC_NNZ"));
            point::eval_jac(&um, (&mut cv.km[..]).try_into().expect("JAC_NNZ"));
            for k in 0..N_U {
                cv.a[i * N_U + k] = (self.kcol[k]..self.kcol[k + 1])
                    .map(|e| cv.w[self.krow[e]] * (cv.kp[e] - cv.km[e]))
                    .sum::<f64>()
                    / (2.0 * hi);
            }
        }
        for i in 0..N_U {
            for k in 0..i {
                let v = 0.5 * (cv.a[i * N_U + k] + cv.a[k * N_U + i]);
                cv.a[i * N_U + k] = v;
                cv.a[k * N_U + i] = v;
            }
        }
    }

    /// Base-output weights of point j's Lagrangian: the multipliers of its
    /// rows and `sigma r` of its residuals.
    fn point_weights(&self, j: usize, sigma: f64, lambda: &[f64], w: &mut [f64]) {
        w.fill(0.0);
        let p = &self.points[j];
        for i in point_rows(&self.rows, j, p.rows.0) {
            for &(o, c) in self.rows[i].terms() {
                add_weight(w, &self.derived, o, lambda[i] * c);
            }
        }
        for k in point_rows(&self.res, j, p.rows.1) {
            for &(o, c) in self.res[k].terms() {
                add_weight(w, &self.derived, o, sigma * self.resid[k] * c);
            }
        }
    }

    /// `cv.a += sigma K_r^T K_r` over point j's residuals (w.r.t. u_j).
    fn add_gauss_newton(&self, j: usize, sigma: f64, cv: &mut Curvature) {
        let kj = &self.kjac[j * JAC_NNZ..(j + 1) * JAC_NNZ];
        for k in point_rows(&self.res, j, self.points[j].rows.1) {
            cv.w.fill(0.0);
            for &(o, c) in self.res[k].terms() {
                add_weight(&mut cv.w, &self.derived, o, c);
            }
            let kr: [f64; N_U] = std::array::from_fn(|i| {
                (self.kcol[i]..self.kcol[i + 1])
                    .map(|e| cv.w[self.krow[e]] * kj[e])
                    .sum()
            });
            for (b, &kb) in kr.iter().enumerate() {
                if kb != 0.0 {
                    let f = sigma * kb;
                    for (a, &ka) in cv.a[b * N_U..(b + 1) * N_U].iter_mut().zip(&kr) {
                        *a += f * ka;
                    }
                }
            }
        }
    }

    /// `h += G_j^T A G_j` on point j's local columns (A in `cv.a`).
    fn scatter_block(&self, j: usize, cv: &mut Curvature, h: &mut [f64]) {
        let p = &self.points[j];
        let nl = p.local.len();
        // AG (N_U x nl, row-major) = A G_j.
        let ag = &mut cv.ag[..N_U * nl];
        ag.fill(0.0);
        for k in 0..N_U {
            for e in p.ptr[k]..p.ptr[k + 1] {
                let (g, l) = (p.vals[e], p.lcol[e]);
                for (i, &a) in cv.a[k * N_U..(k + 1) * N_U].iter().enumerate() {
                    ag[i * nl + l] += a * g;
                }
            }
        }
        // M (nl x nl, row-major) = G_j^T AG.
        let m = &mut cv.m[..nl * nl];
        m.fill(0.0);
        for i in 0..N_U {
            for e in p.ptr[i]..p.ptr[i + 1] {
                let (g, l1) = (p.vals[e], p.lcol[e]);
                for (mv, &a) in m[l1 * nl..(l1 + 1) * nl]
                    .iter_mut()
                    .zip(&ag[i * nl..(i + 1) * nl])
                {
                    *mv += g * a;
                }
            }
        }
        let mut q = cv.pos_ptr[j];
        for l1 in 0..nl {
            for l2 in 0..=l1 {
                h[cv.pos[q] as usize] += m[l1 * nl + l2];
                q += 1;
            }
        }
    }
}

/// `a = sum_o w_o d^2 out_o / du^2` (column-major `N_U x N_U`, both
/// triangles) of one point from the compiled kernel of its phase, the
/// weights in `k.w`.
fn exact_curvature(phase: CurvaturePhase, u: &[f64; N_U], k: &mut KernelWork, a: &mut [f64]) {
    a.fill(0.0);
    let w: &[f64; N_OUT] = (&k.w[..]).try_into().expect("N_OUT weights");
    point::eval_curvature(phase, u, w, &mut k.hc, &mut k.scratch, |r, c, v| {
        a[c * N_U + r] = v;
        a[r * N_U + c] = v;
    });
}
