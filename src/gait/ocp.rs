//! The NLP of one step primitive, as an [`sqp::Problem`](crate::sqp::Problem).
//!
//! Variables: the free spline coefficients z ([`Curves`]). Grid points
//! `t_j = j dt`, `j = 0..N-1` (t_f is the mirror image of t = 0 by
//! cyclicity, so it adds nothing). At each point the kernel input is affine
//! in z, `u_j = G_j z + h_j` (basis rows times the projector), the kernel
//! gives the outputs and their Jacobian `dout/du`, and every constraint row
//! and cost residual is a fixed linear combination of outputs. Hence the
//! NLP Jacobian is `R (dout/du) G_j` per point, with a pattern fixed at
//! construction: only structural nonzeros are computed.
//!
//! Cost: `f = 0.5 |r|^2` with residuals `r = sqrt(2 dt) tau_m(t_j)` (or
//! `tau` for the rigid variant), i.e. the rectangle rule of (5) on the
//! periodic integrand, which equals the trapezoid rule there.
//!
//! ## Memory allocation
//! Everything is sized in [`GaitOcp::new`]; the callbacks allocate nothing.
use super::constraints::{Group, Limits};
use super::curves::{Curves, N_U};
use super::point::{self, motor_torque_terms, JAC_NNZ, N_OUT, TAU};
use super::{Actuation, GaitError, GaitSettings, HessianModel};
use crate::model::Model;
use crate::sqp::{CscPattern, Problem};

mod export;
mod hessian;
pub use export::{CheckPoint, NlpExport, PointMap, RowExport};

/// One grid point's input map.
#[derive(Debug, Clone)]
struct GridPoint {
    t: f64,
    /// `ptr[i]..ptr[i+1]`: entries of input i in `cols`/`lcol`/`vals`.
    ptr: Vec<usize>,
    cols: Vec<usize>,
    /// Index of each entry's column in `local`.
    lcol: Vec<usize>,
    vals: Vec<f64>,
    h: [f64; N_U],
    /// Sorted global columns the point depends on.
    local: Vec<usize>,
    /// This point's rows: constraint rows `rows.0`, residual rows `rows.1`.
    rows: (usize, usize),
    /// This point's segments in `jac_segs` and `res_segs`.
    segs: (std::ops::Range<usize>, std::ops::Range<usize>),
}

/// A row (constraint or residual) with its fixed Jacobian pattern: at most
/// two terms over the extended outputs (kernel outputs, then the derived
/// combinations such as tau_m and thetad).
#[derive(Debug, Clone)]
struct Row {
    point: usize,
    terms: [(usize, f64); 2],
    n_terms: usize,
    /// Entries `(global column, local column)` in `pat`.
    pat: std::ops::Range<usize>,
    group: Option<Group>,
    lo: f64,
    hi: f64,
}

impl Row {
    fn terms(&self) -> &[(usize, f64)] {
        &self.terms[..self.n_terms]
    }
}

/// The step-primitive NLP (module doc).
///
/// Evaluation: per grid point the kernel gives the 50 outputs, the derived
/// outputs (rows with more than two terms: tau_m (3)-(4), thetad) are formed
/// once from them, and every row reads one or two of these extended outputs.
/// The Jacobian likewise: per point the block `d ext / d z_local` (dense over
/// the point's few columns) is the kernel Jacobian times the basis map, then
/// every row's nonzeros are written straight into the CSC value arrays.
/// Values and Jacobian are cached by x, so constraints, cost, gradient and
/// both Jacobians at one iterate share one kernel sweep.
#[derive(Debug, Clone)]
pub struct GaitOcp {
    settings: GaitSettings,
    curves: Curves,
    points: Vec<GridPoint>,
    rows: Vec<Row>,
    res: Vec<Row>,
    /// Derived outputs `N_OUT + d = sum coef * out[o]`.
    derived: Vec<Vec<(usize, f64)>>,
    pat: Vec<(usize, usize)>,
    z0: Vec<f64>,
    // workspace
    /// Extended outputs of every point, `n_ext` each.
    ext: Vec<f64>,
    dext: Vec<f64>,
    /// Kernel Jacobian nonzeros of every point (`JAC_NNZ` each), kept for
    /// the curvature's secant pairs.
    kjac: Vec<f64>,
    /// Kernel Jacobian in CSC: `kcol[i]..kcol[i+1]` are input i's nonzeros, rows in `krow`.
    kcol: [usize; N_U + 1],
    krow: [usize; JAC_NNZ],
    /// Inputs each extended output structurally depends on.
    ext_inputs: Vec<Vec<usize>>,
    x_val: Vec<f64>,
    x_jac: Vec<f64>,
    have_val: bool,
    have_jac: bool,
    resid: Vec<f64>,
    /// CSC patterns of the constraint and residual Jacobians.
    jac_pat: CscPattern,
    res_pat: CscPattern,
    /// Value arrays in those patterns.
    jac_vals: Vec<f64>,
    res_vals: Vec<f64>,
    /// Where the CSC entries of the constraint and residual Jacobians come from.
    jac_segs: Vec<Segment>,
    res_segs: Vec<Segment>,
    seg_rows: Vec<u8>,
    /// The Lagrangian Hessian's model (`hessian` module); `None` only while
    /// it is being updated.
    curv: Option<hessian::Curvature>,
}

/// The entries of one grid point's rows in one Jacobian column: CSC
/// positions `k0..k0 + rows.len()` (a point's rows are consecutive, so they
/// are too), from local column `l` of the point's block; `rows` indexes
/// `seg_rows`, which holds each entry's row relative to the point's first.
#[derive(Debug, Clone)]
struct Segment {
    k0: usize,
    l: usize,
    rows: std::ops::Range<usize>,
}

impl GaitOcp {
    /// Builds the NLP for these settings and this robot, starting from the
    /// default initial guess (or `z0` when given).
    pub fn new(
        model: &Model,
        settings: GaitSettings,
        z0: Option<Vec<f64>>,
    ) -> Result<Self, GaitError> {
        Self::with_extra_points(model, settings, z0, &[])
    }

    /// The NLP of [`GaitOcp::new`] plus the constraint rows (no cost) at the
    /// times `extra` between grid points: the refinement that makes a
    /// primitive hold on the fine grid where it dipped between grid points
    /// ([`crate::gait::optimize`]). Their rows follow the grid's, so a
    /// solution's multipliers extend by appending zeros.
    pub fn with_extra_points(
        model: &Model,
        settings: GaitSettings,
        z0: Option<Vec<f64>>,
        extra: &[f64],
    ) -> Result<Self, GaitError> {
        settings.validate()?;
        let curves = Curves::new(&settings)?;
        let nz = curves.n_free();
        let z0 = checked_guess(&curves, &settings, z0)?;
        let (kpat, kcol, krow) = kernel_csc();
        let at = constraint_points(&settings, extra)?;
        let n = at.len();
        // Row specs first: they decide the derived outputs.
        let specs = RowSpecs::new(model, &settings, &at);
        let n_ext = N_OUT + specs.derived.len();
        let ext_inputs = ext_inputs_of(&kpat, &specs.derived);
        let (points, blk_len) = grid_points(&curves, &at, n_ext);
        let mut ocp = GaitOcp {
            curves,
            points,
            rows: Vec::new(),
            res: Vec::new(),
            derived: specs.derived,
            pat: Vec::new(),
            z0,
            ext: vec![0.0; n * n_ext],
            dext: vec![0.0; blk_len],
            kjac: vec![0.0; n * JAC_NNZ],
            kcol,
            krow,
            ext_inputs,
            x_val: vec![f64::NAN; nz],
            x_jac: vec![f64::NAN; nz],
            have_val: false,
            have_jac: false,
            resid: Vec::new(),
            jac_pat: CscPattern::dense(0, 0),
            res_pat: CscPattern::dense(0, 0),
            jac_vals: Vec::new(),
            res_vals: Vec::new(),
            jac_segs: Vec::new(),
            res_segs: Vec::new(),
            seg_rows: Vec::new(),
            curv: None,
            settings,
        };
        for (j, terms, group, lo, hi) in specs.rows {
            let row = ocp.make_row(j, &terms, group, lo, hi);
            ocp.rows.push(row);
        }
        for (j, terms, group, lo, hi) in specs.res {
            let row = ocp.make_row(j, &terms, group, lo, hi);
            ocp.res.push(row);
        }
        ocp.jac_pat = ocp.pattern_of(&ocp.rows);
        ocp.res_pat = ocp.pattern_of(&ocp.res);
        ocp.jac_vals = vec![0.0; ocp.jac_pat.nnz()];
        ocp.res_vals = vec![0.0; ocp.res_pat.nnz()];
        ocp.build_segments();
        ocp.pat = Vec::new();
        ocp.resid = vec![0.0; ocp.res.len()];
        ocp.curv = Some(hessian::Curvature::new(&ocp.points, nz));
        ocp.check_initial_guess()?;
        Ok(ocp)
    }

    /// Segments grouped by grid point (doc of [`Segment`]), and each
    /// point's first constraint and residual row.
    fn build_segments(&mut self) {
        let n = self.points.len();
        let (mut first, mut first_res) = (vec![usize::MAX; n + 1], vec![usize::MAX; n + 1]);
        for (i, r) in self.rows.iter().enumerate().rev() {
            first[r.point] = i;
        }
        for (i, r) in self.res.iter().enumerate().rev() {
            first_res[r.point] = i;
        }
        let mut seg_rows = Vec::new();
        for j in 0..n {
            let p = &mut self.points[j];
            // An extra point has no residual rows: an empty range at the end.
            let (r0, r0_res) = (first[j], first_res[j].min(self.res.len()));
            p.rows = (r0, r0_res);
            let jac = (&self.rows, &self.jac_pat, &mut self.jac_segs, &mut p.segs.0);
            let res = (&self.res, &self.res_pat, &mut self.res_segs, &mut p.segs.1);
            for (r0, (rows, cp, out, segs)) in [(r0, jac), (r0_res, res)] {
                let s0 = out.len();
                push_segments(j, r0, (rows, cp, &self.pat), out, &mut seg_rows);
                *segs = s0..out.len();
            }
        }
        self.seg_rows = seg_rows;
    }

    /// The initial guess must be evaluable (an unreachable step shows here).
    fn check_initial_guess(&mut self) -> Result<(), GaitError> {
        let z0 = self.z0.clone();
        self.ensure_values(&z0);
        for j in 0..self.points.len() {
            let o = self.ext_of(j);
            if let Some(i) = o[..N_OUT].iter().position(|v| !v.is_finite()) {
                return Err(GaitError::Unreachable {
                    t: self.points[j].t,
                    reason: format!(
                        "output {i} is not finite: the legs cannot reach the soles (step length {} m)",
                        self.settings.step_length
                    ),
                });
            }
        }
        Ok(())
    }

    fn n_ext(&self) -> usize {
        N_OUT + self.derived.len()
    }

    fn ext_of(&self, j: usize) -> &[f64] {
        let ne = self.n_ext();
        &self.ext[j * ne..(j + 1) * ne]
    }

    fn make_row(
        &mut self,
        j: usize,
        terms: &[(usize, f64)],
        group: Option<Group>,
        lo: f64,
        hi: f64,
    ) -> Row {
        let p = &self.points[j];
        let mut mark = vec![false; p.local.len()];
        for &(o, _) in terms {
            for &ki in &self.ext_inputs[o] {
                for e in p.ptr[ki]..p.ptr[ki + 1] {
                    mark[p.lcol[e]] = true;
                }
            }
        }
        let p0 = self.pat.len();
        self.pat.extend(
            mark.iter()
                .enumerate()
                .filter(|(_, m)| **m)
                .map(|(l, _)| (p.local[l], l)),
        );
        // A one-term row reads its output twice, the second time with weight 0.
        let mut t = [(terms[0].0, 0.0); 2];
        t[..terms.len()].copy_from_slice(terms);
        Row {
            point: j,
            terms: t,
            n_terms: terms.len(),
            pat: p0..self.pat.len(),
            group,
            lo,
            hi,
        }
    }

    /// Settings the NLP was built with.
    pub fn settings(&self) -> &GaitSettings {
        &self.settings
    }
    /// The curves (splines and projector).
    pub fn curves(&self) -> &Curves {
        &self.curves
    }
    /// Number of structural Jacobian nonzeros (constraints).
    pub fn jacobian_nnz(&self) -> usize {
        self.jac_pat.nnz()
    }
    /// Group of each constraint row.
    pub fn row_groups(&self) -> Vec<Group> {
        self.rows
            .iter()
            .map(|r| r.group.expect("constraint rows have a group"))
            .collect()
    }
    /// Cost (5) on the optimiser's grid [Nm^2 s]: `sum dt |tau_m|^2`.
    pub fn grid_cost(&mut self, z: &[f64]) -> f64 {
        self.objective(z)
    }

    fn input(&self, j: usize, z: &[f64]) -> [f64; N_U] {
        let p = &self.points[j];
        let mut u = p.h;
        for (i, ui) in u.iter_mut().enumerate() {
            for e in p.ptr[i]..p.ptr[i + 1] {
                *ui += p.vals[e] * z[p.cols[e]];
            }
        }
        u
    }

    fn ensure_values(&mut self, z: &[f64]) {
        if self.have_val && self.x_val == z {
            return;
        }
        let ne = self.n_ext();
        for j in 0..self.points.len() {
            let u = self.input(j, z);
            let e = &mut self.ext[j * ne..(j + 1) * ne];
            let (base, der) = e.split_at_mut(N_OUT);
            point::eval_into(&u, base.try_into().expect("N_OUT outputs"));
            for (d, terms) in der.iter_mut().zip(&self.derived) {
                *d = terms.iter().map(|(o, c)| c * base[*o]).sum();
            }
        }
        for (r, row) in self.resid.iter_mut().zip(&self.res) {
            let e = &self.ext[row.point * ne..(row.point + 1) * ne];
            *r = row.terms().iter().map(|(o, c)| c * e[*o]).sum();
        }
        self.x_val.copy_from_slice(z);
        self.have_val = true;
    }

    fn ensure_jac(&mut self, z: &[f64]) {
        if self.have_jac && self.x_jac == z {
            return;
        }
        let ne = self.n_ext();
        for j in 0..self.points.len() {
            let u = self.input(j, z);
            let kj = &mut self.kjac[j * JAC_NNZ..(j + 1) * JAC_NNZ];
            point::eval_jac(&u, kj.try_into().expect("JAC_NNZ entries"));
            let kj = &self.kjac[j * JAC_NNZ..(j + 1) * JAC_NNZ];
            let p = &self.points[j];
            let nl = p.local.len();
            let blk = &mut self.dext[..ne * nl];
            blk.fill(0.0);
            // d out / d z_local = (d out / d u) G_j over the kernel's nonzeros;
            // the block is column-major (one column of ne entries per local z).
            for i in 0..N_U {
                let kr = self.kcol[i]..self.kcol[i + 1];
                for e in p.ptr[i]..p.ptr[i + 1] {
                    let (g, col) = (p.vals[e], p.lcol[e] * ne);
                    let col = &mut blk[col..col + N_OUT];
                    for (&o, &v) in self.krow[kr.clone()].iter().zip(&kj[kr.clone()]) {
                        col[o] += v * g;
                    }
                }
            }
            // Derived outputs: fixed combinations of the kernel's rows.
            for col in blk.chunks_exact_mut(ne) {
                let (base, der) = col.split_at_mut(N_OUT);
                for (d, terms) in der.iter_mut().zip(&self.derived) {
                    *d = terms.iter().map(|(o, c)| c * base[*o]).sum();
                }
            }
            // This point's CSC entries, column by column.
            for (vals, segs, rows, r0) in [
                (
                    &mut self.jac_vals,
                    &self.jac_segs[p.segs.0.clone()],
                    &self.rows,
                    p.rows.0,
                ),
                (
                    &mut self.res_vals,
                    &self.res_segs[p.segs.1.clone()],
                    &self.res,
                    p.rows.1,
                ),
            ] {
                for sg in segs {
                    let col = &blk[sg.l * ne..(sg.l + 1) * ne];
                    let dst = &mut vals[sg.k0..sg.k0 + sg.rows.len()];
                    for (v, &r) in dst.iter_mut().zip(&self.seg_rows[sg.rows.clone()]) {
                        let t = &rows[r0 + r as usize].terms;
                        *v = t[0].1 * col[t[0].0] + t[1].1 * col[t[1].0];
                    }
                }
            }
        }
        self.x_jac.copy_from_slice(z);
        self.have_jac = true;
    }

    fn pattern_of(&self, rows: &[Row]) -> CscPattern {
        let mut e = Vec::with_capacity(rows.iter().map(|r| r.pat.len()).sum());
        for (i, r) in rows.iter().enumerate() {
            e.extend(self.pat[r.pat.clone()].iter().map(|&(c, _)| (i, c)));
        }
        CscPattern::from_entries(rows.len(), self.curves.n_free(), &e)
            .expect("entries inside the matrix")
    }

    /// Least-squares residuals `r` at z (`f = 0.5 |r|^2`).
    pub fn residuals(&mut self, z: &[f64]) -> &[f64] {
        self.ensure_values(z);
        &self.resid
    }

    /// SR1 updates of the curvature blocks made and skipped so far.
    pub fn curvature_updates(&self) -> (usize, usize) {
        let c = self.curv.as_ref().expect("curvature present");
        (c.updates, c.skipped)
    }

    /// Kernel outputs at every grid point for z (y..ydd, tau..taudd, W, foot heights).
    pub fn outputs(&mut self, z: &[f64]) -> Vec<[f64; N_OUT]> {
        self.ensure_values(z);
        (0..self.points.len())
            .map(|j| self.ext_of(j)[..N_OUT].try_into().expect("N_OUT outputs"))
            .collect()
    }
}

/// A row before its pattern is known: (point, terms, group, lo, hi).
/// `z0` when its length fits these settings, else the default guess.
fn checked_guess(
    curves: &Curves,
    settings: &GaitSettings,
    z0: Option<Vec<f64>>,
) -> Result<Vec<f64>, GaitError> {
    let nz = curves.n_free();
    match z0 {
        Some(z) if z.len() != nz => Err(GaitError::InvalidSetting {
            field: "initial guess",
            value: z.len() as f64,
            reason: format!(
                "has {} free coefficients, these settings need {nz}",
                z.len()
            ),
        }),
        Some(z) => Ok(z),
        None => Ok(super::initial::initial_guess(curves, settings)),
    }
}

/// The kernel Jacobian's pattern `(output, input)` and its CSC form:
/// `kcol[i]..kcol[i+1]` are input i's nonzeros, their outputs in `krow`.
type KernelCsc = (Vec<(usize, usize)>, [usize; N_U + 1], [usize; JAC_NNZ]);

fn kernel_csc() -> KernelCsc {
    let kpat: Vec<(usize, usize)> = point::jac_pattern().collect();
    let (mut kcol, mut krow) = ([0; N_U + 1], [0; JAC_NNZ]);
    for (k, &(o, i)) in kpat.iter().enumerate() {
        debug_assert!(
            k == 0 || kpat[k - 1].1 <= i,
            "kernel Jacobian column-compressed"
        );
        krow[k] = o;
        kcol[i + 1] = k + 1;
    }
    for i in 0..N_U {
        kcol[i + 1] = kcol[i + 1].max(kcol[i]);
    }
    (kpat, kcol, krow)
}

/// Every constraint and residual row of the grid, before patterns, and the
/// derived outputs they share.
struct RowSpecs {
    derived: Vec<Vec<(usize, f64)>>,
    rows: Vec<RowSpecAt>,
    res: Vec<RowSpecAt>,
}

/// A constraint point: the grid's (with the cost's residuals and the
/// clearance window padded by the grid step) or a refinement point (rows
/// only, the exact window, as the fine-grid check has it).
#[derive(Debug, Clone, Copy)]
struct PointAt {
    t: f64,
    swing: bool,
    pad: f64,
    cost: bool,
}

/// The grid points, then the refinement points `extra` (each inside the step).
fn constraint_points(settings: &GaitSettings, extra: &[f64]) -> Result<Vec<PointAt>, GaitError> {
    let tf = settings.duration();
    if let Some(&t) = extra
        .iter()
        .find(|t| !(t.is_finite() && **t >= 0.0 && **t <= tf))
    {
        return Err(GaitError::InvalidSetting {
            field: "refinement point",
            value: t,
            reason: format!("must lie in the step [0, {tf}] s"),
        });
    }
    let (n_ssp, dt) = (settings.n_ssp(), settings.grid_dt);
    let grid = (0..settings.n_grid()).map(|j| PointAt {
        t: j as f64 * dt,
        swing: j > 0 && j < n_ssp,
        pad: dt,
        cost: true,
    });
    let refined = extra.iter().map(|&t| PointAt {
        t,
        swing: t > 0.0 && t < settings.t_ssp,
        pad: 0.0,
        cost: false,
    });
    Ok(grid.chain(refined).collect())
}

impl RowSpecs {
    fn new(model: &Model, settings: &GaitSettings, at: &[PointAt]) -> Self {
        let limits = Limits::new(model, settings);
        let scale = (2.0 * settings.grid_dt).sqrt();
        let mut derived: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut specs: Vec<RowSpecAt> = Vec::new();
        let mut res_specs = Vec::new();
        for (j, p) in at.iter().enumerate() {
            let (a, m) = (settings.actuation, settings.margin);
            for spec in limits.rows(model, a, p.t, p.swing, m, p.pad) {
                let terms = compress(&mut derived, spec.terms);
                specs.push((j, terms, Some(spec.group), spec.lo, spec.hi));
            }
            if !p.cost {
                continue;
            }
            for i in 0..6 {
                let terms: Vec<(usize, f64)> = match settings.actuation {
                    Actuation::Sea => motor_torque_terms(model, i),
                    Actuation::Rigid => vec![(TAU + i, 1.0)],
                };
                let terms = compress(&mut derived, terms);
                let terms: Vec<(usize, f64)> =
                    terms.into_iter().map(|(o, c)| (o, c * scale)).collect();
                res_specs.push((j, terms, None, f64::NEG_INFINITY, f64::INFINITY));
            }
        }
        RowSpecs {
            derived,
            rows: specs,
            res: res_specs,
        }
    }
}

/// Inputs each extended output (kernel outputs, then derived) structurally
/// depends on.
fn ext_inputs_of(kpat: &[(usize, usize)], derived: &[Vec<(usize, f64)>]) -> Vec<Vec<usize>> {
    let mut ext_inputs = vec![Vec::new(); N_OUT + derived.len()];
    for &(o, i) in kpat {
        ext_inputs[o].push(i);
    }
    for (d, terms) in derived.iter().enumerate() {
        let mut v: Vec<usize> = terms
            .iter()
            .flat_map(|(o, _)| ext_inputs[*o].iter().copied())
            .collect();
        v.sort_unstable();
        v.dedup();
        ext_inputs[N_OUT + d] = v;
    }
    ext_inputs
}

/// The input map of every constraint point, and the largest Jacobian block.
fn grid_points(curves: &Curves, at: &[PointAt], n_ext: usize) -> (Vec<GridPoint>, usize) {
    let mut points = Vec::with_capacity(at.len());
    let mut blk_len = 0;
    for &PointAt { t, .. } in at {
        let (mut ptr, mut cols, mut vals, mut h) = (Vec::new(), Vec::new(), Vec::new(), [0.0; N_U]);
        curves.input_map(t, &mut ptr, &mut cols, &mut vals, &mut h);
        let mut local = cols.clone();
        local.sort_unstable();
        local.dedup();
        let lcol = cols
            .iter()
            .map(|c| local.binary_search(c).expect("own column"))
            .collect();
        blk_len = blk_len.max(n_ext * local.len());
        points.push(GridPoint {
            t,
            ptr,
            cols,
            lcol,
            vals,
            h,
            local,
            rows: (0, 0),
            segs: (0..0, 0..0),
        });
    }
    (points, blk_len)
}

/// Appends to `out` the segments of grid point `j`'s rows (from `r0`) of
/// one Jacobian (`rows`, its CSC pattern, the rows' entries `pat`), and their
/// relative rows to `seg_rows`.
fn push_segments(
    j: usize,
    r0: usize,
    (rows, cp, pat): (&[Row], &CscPattern, &[(usize, usize)]),
    out: &mut Vec<Segment>,
    seg_rows: &mut Vec<u8>,
) {
    let r1 = rows[r0..]
        .iter()
        .position(|r| r.point != j)
        .map_or(rows.len(), |e| r0 + e);
    // (column, local column, row) of every entry of these rows, in CSC order.
    let mut e: Vec<(usize, usize, usize)> = (r0..r1)
        .flat_map(|i| {
            pat[rows[i].pat.clone()]
                .iter()
                .map(move |&(c, l)| (c, l, i))
        })
        .collect();
    e.sort_unstable();
    for grp in e.chunk_by(|a, b| a.0 == b.0) {
        let (c, l, i) = grp[0];
        let k0 = cp.find(i, c).expect("entry in its own pattern");
        let a = seg_rows.len();
        for (q, &(_, _, i)) in grp.iter().enumerate() {
            debug_assert_eq!(cp.find(i, c), Some(k0 + q));
            seg_rows.push(u8::try_from(i - r0).expect("fewer than 256 rows per point"));
        }
        out.push(Segment {
            k0,
            l,
            rows: a..seg_rows.len(),
        });
    }
}

type RowSpecAt = (usize, Vec<(usize, f64)>, Option<Group>, f64, f64);

/// Rows with more than two terms read one derived output instead (shared
/// between all rows and points that use the same combination).
fn compress(derived: &mut Vec<Vec<(usize, f64)>>, terms: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    if terms.len() <= 2 {
        return terms;
    }
    let d = match derived.iter().position(|t| *t == terms) {
        Some(d) => d,
        None => {
            derived.push(terms);
            derived.len() - 1
        }
    };
    vec![(N_OUT + d, 1.0)]
}

impl Problem for GaitOcp {
    fn n(&self) -> usize {
        self.curves.n_free()
    }
    fn m(&self) -> usize {
        self.rows.len()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(f64::NEG_INFINITY);
        xu.fill(f64::INFINITY);
        for (i, r) in self.rows.iter().enumerate() {
            gl[i] = r.lo;
            gu[i] = r.hi;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.z0);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        self.ensure_values(x);
        0.5 * self.resid.iter().map(|r| r * r).sum::<f64>()
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.ensure_values(x);
        self.ensure_jac(x);
        grad.fill(0.0);
        self.res_pat.tmul_add(&self.res_vals, &self.resid, grad);
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        self.ensure_values(x);
        let ne = self.n_ext();
        for (gi, row) in g.iter_mut().zip(&self.rows) {
            let e = &self.ext[row.point * ne..(row.point + 1) * ne];
            *gi = row.terms().iter().map(|(o, c)| c * e[*o]).sum();
        }
    }
    fn jacobian_pattern(&self) -> CscPattern {
        self.jac_pat.clone()
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        self.ensure_jac(x);
        jac.copy_from_slice(&self.jac_vals);
    }
    fn n_residuals(&self) -> usize {
        self.res.len()
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        self.res_pat.clone()
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        self.ensure_jac(x);
        jr.copy_from_slice(&self.res_vals);
    }
    /// Gauss-Newton plus the partitioned SR1 correction (`hessian` module):
    /// used by [`HessianModel::PartitionedSr1`](super::HessianModel).
    fn has_hessian(&self) -> bool {
        true
    }
    fn hessian_pattern(&self) -> CscPattern {
        self.curv
            .as_ref()
            .expect("curvature present")
            .pattern
            .clone()
    }
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], h: &mut [f64]) {
        self.lagrangian_hessian(x, sigma, lambda, h);
    }
    /// The first Hessian is Gauss-Newton, whatever the multipliers.
    fn hessian_needs_initial_multipliers(&self) -> bool {
        false
    }
    fn name(&self) -> &str {
        "gait_primitive"
    }
}
