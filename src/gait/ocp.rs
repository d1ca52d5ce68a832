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
use std::ops::Range;

mod export;
mod hessian;
mod sensitivity;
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
    /// `d h / d L`: the constants are affine in the step length L (the
    /// swing-sole ends and the trunk's cyclic shift), `h = h0 + L dh`.
    dh: [f64; N_U],
    h0: [f64; N_U],
    /// Sorted global columns the point depends on.
    local: Vec<usize>,
    /// Input i's entries cover the local columns `runs[i]..` in order
    /// (`NO_RUN`: they do not, or it has none).
    runs: [usize; N_U],
    /// This point's rows: constraint rows `rows.0`, residual rows `rows.1`.
    rows: (usize, usize),
    /// One past this point's last constraint and residual row.
    row_end: (usize, usize),
    /// This point's entries in the point-major constraint and residual
    /// values (`GaitOcp::jac_pm`, `res_pm`).
    ent: (Range<usize>, Range<usize>),
}

/// `GridPoint::runs` of an input whose local columns are not one run.
const NO_RUN: usize = usize::MAX;

/// A row (constraint or residual) with its fixed Jacobian pattern: at most
/// two terms over the extended outputs (kernel outputs, then the derived
/// combinations such as tau_m and thetad).
#[derive(Debug, Clone)]
struct Row {
    point: usize,
    terms: [(usize, f64); 2],
    n_terms: usize,
    /// Entries `(global column, local column)` in `pat` during construction;
    /// after it, the row's entries in the point-major values.
    pat: Range<usize>,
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
/// the point's few columns, row-major) is the kernel Jacobian times the basis
/// map, then every row's nonzeros are written point-major (each point's one
/// contiguous range), and a fixed permutation gathers them in CSC order.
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
    /// Kernel inputs of every point (`N_U` each) at `x_val`, which the
    /// Jacobian sweep reuses.
    us: Vec<f64>,
    /// One point's `d ext / d z_local`, row-major (`point_jacobian`): one
    /// buffer per part of a parallel sweep.
    dext: Vec<Vec<f64>>,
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
    /// Jacobian values point-major: row after row, each row's entries by
    /// local column, so each point's are one contiguous range.
    jac_pm: Vec<f64>,
    res_pm: Vec<f64>,
    /// Local column of each point-major entry.
    jac_l: Vec<u16>,
    res_l: Vec<u16>,
    /// CSC position k holds point-major entry `perm[k]`.
    jac_perm: Vec<u32>,
    res_perm: Vec<u32>,
    /// The residual Jacobian in `res_pat` (the gradient reads it).
    res_vals: Vec<f64>,
    /// The Lagrangian Hessian's model (`hessian` module); `None` only while
    /// it is being updated.
    curv: Option<hessian::Curvature>,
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
        Limits::new(model, &settings).check(&settings)?;
        let curves = Curves::new(&settings)?;
        let nz = curves.n_free();
        let defaulted = z0.is_none();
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
            us: vec![0.0; n * N_U],
            dext: vec![vec![0.0; blk_len]; max_parts()],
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
            jac_pm: Vec::new(),
            res_pm: Vec::new(),
            jac_l: Vec::new(),
            res_l: Vec::new(),
            jac_perm: Vec::new(),
            res_perm: Vec::new(),
            res_vals: Vec::new(),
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
        ocp.build_maps();
        ocp.pat = Vec::new();
        ocp.resid = vec![0.0; ocp.res.len()];
        ocp.curv = Some(hessian::Curvature::new(&ocp.points, nz));
        ocp.settle_initial_guess(defaulted)?;
        Ok(ocp)
    }

    /// Each point's rows and entries, the point-major value arrays, their
    /// local columns and the permutation to CSC order.
    fn build_maps(&mut self) {
        let nj = self.rows.iter().map(|r| r.pat.len()).sum::<usize>();
        let (jl, jperm) = entry_maps(&self.rows, &self.jac_pat, &self.pat, 0);
        let (rl, rperm) = entry_maps(&self.res, &self.res_pat, &self.pat, nj);
        for r in &mut self.res {
            r.pat = r.pat.start - nj..r.pat.end - nj;
        }
        for (j, p) in self.points.iter_mut().enumerate() {
            let (a, b) = (point_range(&self.rows, j), point_range(&self.res, j));
            // An empty range sits where the point's entries would be.
            let ent = |rows: &[Row], r: &Range<usize>, total: usize| match r.is_empty() {
                true => {
                    let q = rows.get(r.start).map_or(total, |x| x.pat.start);
                    q..q
                }
                false => rows[r.start].pat.start..rows[r.end - 1].pat.end,
            };
            p.ent = (ent(&self.rows, &a, jl.len()), ent(&self.res, &b, rl.len()));
            p.rows = (a.start, b.start);
            p.row_end = (a.end, b.end);
        }
        self.jac_pm = vec![0.0; jl.len()];
        self.res_pm = vec![0.0; rl.len()];
        (self.jac_l, self.jac_perm, self.res_l, self.res_perm) = (jl, jperm, rl, rperm);
        self.res_vals = vec![0.0; self.res_pat.nnz()];
    }

    /// Checks the initial guess; a default guess out of the legs' reach (a
    /// long step) is replaced by the lowered one, looked for only now that
    /// it is needed (`gait::initial_guess` gives the same guess).
    fn settle_initial_guess(&mut self, defaulted: bool) -> Result<(), GaitError> {
        let Err(e) = self.check_initial_guess() else {
            return Ok(());
        };
        if !defaulted {
            return Err(e);
        }
        self.z0 = super::initial::lowered_guess(&self.curves, &self.settings).ok_or(e)?;
        self.check_initial_guess()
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
        self.points[j].input(z)
    }

    fn ensure_values(&mut self, z: &[f64]) {
        if self.have_val && self.x_val == z {
            return;
        }
        let ne = self.n_ext();
        let parts = sweep_parts(self.dext.len());
        let out = (&mut self.ext[..], &mut self.us[..]);
        values_sweep(&self.points, &self.derived, z, out, parts);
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
        // The kernel inputs at z (the SQP asks for the Jacobian where it
        // has the values already: then this is free).
        self.ensure_values(z);
        let cx = JacCx {
            points: &self.points,
            rows: &self.rows,
            res: &self.res,
            derived: &self.derived,
            kcol: &self.kcol,
            krow: &self.krow,
            jac_l: &self.jac_l,
            res_l: &self.res_l,
        };
        let parts = sweep_parts(self.dext.len());
        let out = (
            &mut self.kjac[..],
            &mut self.jac_pm[..],
            &mut self.res_pm[..],
        );
        cx.sweep(0..self.points.len(), &self.us, out, &mut self.dext[..parts]);
        for (v, &q) in self.res_vals.iter_mut().zip(&self.res_perm) {
            *v = self.res_pm[q as usize];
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

    /// Sweeps of the compiled curvature kernels since the last
    /// [`GaitOcp::reset_curvature`].
    pub fn curvature_sweeps(&self) -> usize {
        self.curv.as_ref().map_or(0, |c| c.sweeps)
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
        // Lowered by the caller only if the OCP finds it unreachable.
        None => Ok(super::initial::nominal_guess(curves, settings)),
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
    let step = curves.step_length();
    let plus_one = curves.with_step_length(step + 1.0);
    let (mut p1, mut c1, mut v1) = (Vec::new(), Vec::new(), Vec::new());
    for &PointAt { t, .. } in at {
        let (mut ptr, mut cols, mut vals, mut h) = (Vec::new(), Vec::new(), Vec::new(), [0.0; N_U]);
        curves.input_map(t, &mut ptr, &mut cols, &mut vals, &mut h);
        let mut h1 = [0.0; N_U];
        p1.clear();
        c1.clear();
        v1.clear();
        plus_one.input_map(t, &mut p1, &mut c1, &mut v1, &mut h1);
        let dh: [f64; N_U] = std::array::from_fn(|i| h1[i] - h[i]);
        let h0 = std::array::from_fn(|i| h[i] - step * dh[i]);
        let mut local = cols.clone();
        local.sort_unstable();
        local.dedup();
        let lcol: Vec<usize> = cols
            .iter()
            .map(|c| local.binary_search(c).expect("own column"))
            .collect();
        blk_len = blk_len.max(n_ext * local.len());
        let runs = std::array::from_fn(|i| run_start(&lcol[ptr[i]..ptr[i + 1]]));
        points.push(GridPoint {
            t,
            ptr,
            cols,
            lcol,
            vals,
            h,
            dh,
            h0,
            local,
            runs,
            rows: (0, 0),
            row_end: (0, 0),
            ent: (0..0, 0..0),
        });
    }
    (points, blk_len)
}

/// A sweep over fewer grid points than this per part runs on one thread:
/// below it, waking the other thread costs about what it saves.
const PAR_MIN_POINTS: usize = 16;

/// Most parts a sweep is split into: the threads of the rayon pool the OCP
/// is built on (at most 8).
fn max_parts() -> usize {
    rayon::current_num_threads().clamp(1, 8)
}

/// Parts for a sweep now: on a rayon worker thread (`optimize` runs the SQP
/// on rayon's pool) the pool's threads, at most `max`; elsewhere 1, so that
/// a caller outside any pool never hands work to one (which would allocate).
fn sweep_parts(max: usize) -> usize {
    match rayon::current_thread_index() {
        Some(_) => rayon::current_num_threads().clamp(1, max),
        None => 1,
    }
}

/// Kernel inputs (into `us`, `N_U` per point), values and derived outputs
/// (into `ext`, `n_ext` per point) of `points`, split over `parts` threads
/// with `rayon::join`: each part owns its points' slices, so the split
/// needs no synchronisation and allocates nothing.
fn values_sweep(
    points: &[GridPoint],
    derived: &[Vec<(usize, f64)>],
    z: &[f64],
    (ext, us): (&mut [f64], &mut [f64]),
    parts: usize,
) {
    let (n, ne) = (points.len(), N_OUT + derived.len());
    if parts > 1 && n >= 2 * PAR_MIN_POINTS {
        let (h, mid) = (parts / 2, n * (parts / 2) / parts);
        let (ea, eb) = ext.split_at_mut(mid * ne);
        let (ua, ub) = us.split_at_mut(mid * N_U);
        rayon::join(
            || values_sweep(&points[..mid], derived, z, (ea, ua), h),
            || values_sweep(&points[mid..], derived, z, (eb, ub), parts - h),
        );
        return;
    }
    for ((p, e), u) in points
        .iter()
        .zip(ext.chunks_exact_mut(ne))
        .zip(us.chunks_exact_mut(N_U))
    {
        let u: &mut [f64; N_U] = u.try_into().expect("N_U inputs");
        *u = p.input(z);
        let (base, der) = e.split_at_mut(N_OUT);
        point::eval_into(u, base.try_into().expect("N_OUT outputs"));
        for (d, terms) in der.iter_mut().zip(derived) {
            *d = terms.iter().map(|(o, c)| c * base[*o]).sum();
        }
    }
}

/// The first local column if `lcol` is one increasing run, else `NO_RUN`.
fn run_start(lcol: &[usize]) -> usize {
    match lcol.first() {
        Some(&l0) if lcol.iter().enumerate().all(|(q, &l)| l == l0 + q) => l0,
        _ => NO_RUN,
    }
}

/// The rows of grid point j (they are consecutive); an empty range at the
/// end when it has none (a refinement point's residuals).
fn point_range(rows: &[Row], j: usize) -> Range<usize> {
    let a = rows.partition_point(|r| r.point < j);
    a..rows.partition_point(|r| r.point <= j)
}

/// The local column of each of these rows' entries (in `pat` from
/// `offset`, the rows' order), and the permutation from the rows' CSC
/// pattern `cp` to those entries.
fn entry_maps(
    rows: &[Row],
    cp: &CscPattern,
    pat: &[(usize, usize)],
    offset: usize,
) -> (Vec<u16>, Vec<u32>) {
    let nnz = cp.nnz();
    let (mut ls, mut perm) = (Vec::with_capacity(nnz), vec![u32::MAX; nnz]);
    for (i, r) in rows.iter().enumerate() {
        for q in r.pat.clone() {
            let (c, l) = pat[q];
            let k = cp.find(i, c).expect("entry in its own pattern");
            perm[k] = u32::try_from(q - offset).expect("fewer than 2^32 Jacobian nonzeros");
            ls.push(u16::try_from(l).expect("fewer than 2^16 columns per point"));
        }
    }
    debug_assert!(perm.iter().all(|&q| q != u32::MAX));
    (ls, perm)
}

/// What one point's Jacobian needs, borrowed from the OCP so that the
/// value arrays can be borrowed mutably beside it.
struct JacCx<'a> {
    points: &'a [GridPoint],
    rows: &'a [Row],
    res: &'a [Row],
    derived: &'a [Vec<(usize, f64)>],
    kcol: &'a [usize; N_U + 1],
    krow: &'a [usize; JAC_NNZ],
    jac_l: &'a [u16],
    res_l: &'a [u16],
}

impl JacCx<'_> {
    /// Kernel Jacobians at the inputs `us` (every point's) and entries of
    /// the points `js` (`point_jacobian`) into their parts of `kjac`,
    /// `jac_pm` and `res_pm`, split over `scratch.len()` threads
    /// (`values_sweep`).
    fn sweep(
        &self,
        js: Range<usize>,
        us: &[f64],
        (kjac, jpm, rpm): (&mut [f64], &mut [f64], &mut [f64]),
        scratch: &mut [Vec<f64>],
    ) {
        let parts = scratch.len();
        if parts > 1 && js.len() >= 2 * PAR_MIN_POINTS {
            let mid = js.start + js.len() * (parts / 2) / parts;
            let (p0, pm) = (&self.points[js.start], &self.points[mid]);
            let (ka, kb) = kjac.split_at_mut((mid - js.start) * JAC_NNZ);
            let (ja, jb) = jpm.split_at_mut(pm.ent.0.start - p0.ent.0.start);
            let (ra, rb) = rpm.split_at_mut(pm.ent.1.start - p0.ent.1.start);
            let (sa, sb) = scratch.split_at_mut(parts / 2);
            rayon::join(
                || self.sweep(js.start..mid, us, (ka, ja, ra), sa),
                || self.sweep(mid..js.end, us, (kb, jb, rb), sb),
            );
            return;
        }
        let (q0, q1) = (
            self.points[js.start].ent.0.start,
            self.points[js.start].ent.1.start,
        );
        for (j, kj) in js.zip(kjac.chunks_exact_mut(JAC_NNZ)) {
            let p = &self.points[j];
            let u = us[j * N_U..(j + 1) * N_U].try_into().expect("N_U inputs");
            point::eval_jac(u, kj.try_into().expect("JAC_NNZ entries"));
            let out = (
                &mut jpm[p.ent.0.start - q0..p.ent.0.end - q0],
                &mut rpm[p.ent.1.start - q1..p.ent.1.end - q1],
            );
            self.point_jacobian(j, kj, &mut scratch[0], out);
        }
    }

    /// Point j's rows and residuals differentiated w.r.t. z: the kernel
    /// Jacobian `kj` times the input map into `blk` (row-major: extended
    /// output o's derivatives over the point's local columns at `o * nl`,
    /// so an input's basis run is one short axpy and a derived output a
    /// sum of whole rows), then every entry of the point's rows into
    /// `out` (its ranges of the point-major constraint and residual values).
    fn point_jacobian(&self, j: usize, kj: &[f64], blk: &mut [f64], out: (&mut [f64], &mut [f64])) {
        let p = &self.points[j];
        let nl = p.local.len();
        let blk = &mut blk[..(N_OUT + self.derived.len()) * nl];
        blk.fill(0.0);
        for i in 0..N_U {
            let (es, kr) = (p.ptr[i]..p.ptr[i + 1], self.kcol[i]..self.kcol[i + 1]);
            let g = &p.vals[es.clone()];
            if g.is_empty() {
                continue;
            }
            for (&o, &v) in self.krow[kr.clone()].iter().zip(&kj[kr.clone()]) {
                let row = &mut blk[o * nl..(o + 1) * nl];
                if p.runs[i] != NO_RUN {
                    let dst = &mut row[p.runs[i]..p.runs[i] + g.len()];
                    for (d, &gv) in dst.iter_mut().zip(g) {
                        *d += v * gv;
                    }
                } else {
                    for (&l, &gv) in p.lcol[es.clone()].iter().zip(g) {
                        row[l] += v * gv;
                    }
                }
            }
        }
        let (base, der) = blk.split_at_mut(N_OUT * nl);
        for (d, terms) in der.chunks_exact_mut(nl).zip(self.derived) {
            for &(o, c) in terms {
                for (x, &b) in d.iter_mut().zip(&base[o * nl..(o + 1) * nl]) {
                    *x += c * b;
                }
            }
        }
        let blk = &*blk;
        let (a, b) = (p.rows.0..p.row_end.0, p.rows.1..p.row_end.1);
        write_entries(&self.rows[a], (self.jac_l, p.ent.0.start), blk, nl, out.0);
        write_entries(&self.res[b], (self.res_l, p.ent.1.start), blk, nl, out.1);
    }
}

/// The entries of `rows` (one point's) from its block `blk` (row-major,
/// `nl` local columns) into `dst`, which starts at point-major entry `q0`;
/// `ls` holds each entry's local column.
fn write_entries(rows: &[Row], (ls, q0): (&[u16], usize), blk: &[f64], nl: usize, dst: &mut [f64]) {
    for row in rows {
        let [(o0, c0), (o1, c1)] = row.terms;
        let (b0, b1) = (&blk[o0 * nl..(o0 + 1) * nl], &blk[o1 * nl..(o1 + 1) * nl]);
        for q in row.pat.clone() {
            let l = ls[q] as usize;
            dst[q - q0] = c0 * b0[l] + c1 * b1[l];
        }
    }
}

impl GridPoint {
    /// The kernel input `u = G z + h` at this point.
    fn input(&self, z: &[f64]) -> [f64; N_U] {
        let mut u = self.h;
        for (i, ui) in u.iter_mut().enumerate() {
            for e in self.ptr[i]..self.ptr[i + 1] {
                *ui += self.vals[e] * z[self.cols[e]];
            }
        }
        u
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
        for (v, &q) in jac.iter_mut().zip(&self.jac_perm) {
            *v = self.jac_pm[q as usize];
        }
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
