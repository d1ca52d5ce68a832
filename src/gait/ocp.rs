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
use super::{Actuation, GaitError, GaitSettings};
use crate::model::Model;
use crate::sqp::{CscPattern, Problem};

/// One grid point's input map and Jacobian workspace.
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
    /// Offset of this point's `N_OUT x local.len()` block in `dout`.
    dout_off: usize,
}

/// A row (constraint or residual) with its fixed Jacobian pattern.
#[derive(Debug, Clone)]
struct Row {
    point: usize,
    terms: std::ops::Range<usize>,
    /// Entries `(global column, local column)` in `pat`.
    pat: std::ops::Range<usize>,
    group: Option<Group>,
    lo: f64,
    hi: f64,
}

/// The step-primitive NLP (module doc).
#[derive(Debug, Clone)]
pub struct GaitOcp {
    settings: GaitSettings,
    curves: Curves,
    points: Vec<GridPoint>,
    rows: Vec<Row>,
    res: Vec<Row>,
    terms: Vec<(usize, f64)>,
    pat: Vec<(usize, usize)>,
    z0: Vec<f64>,
    // workspace
    out: Vec<[f64; N_OUT]>,
    dout: Vec<f64>,
    kjac: [f64; JAC_NNZ],
    kpat: Vec<(usize, usize)>,
    /// Inputs each output structurally depends on.
    out_inputs: Vec<Vec<usize>>,
    x_val: Vec<f64>,
    x_jac: Vec<f64>,
    have_val: bool,
    have_jac: bool,
    rvals: Vec<f64>,
    resid: Vec<f64>,
    /// CSC patterns of the constraint and residual Jacobians.
    jac_pat: CscPattern,
    res_pat: CscPattern,
    /// Position in the CSC value array of each `pat` entry (constraint rows
    /// first, then residual rows, each into its own matrix).
    csc_pos: Vec<usize>,
}

impl GaitOcp {
    /// Builds the NLP for these settings and this robot, starting from the
    /// default initial guess (or `z0` when given).
    pub fn new(
        model: &Model,
        settings: GaitSettings,
        z0: Option<Vec<f64>>,
    ) -> Result<Self, GaitError> {
        settings.validate()?;
        let curves = Curves::new(&settings)?;
        let nz = curves.n_free();
        let z0 = match z0 {
            Some(z) if z.len() != nz => {
                return Err(GaitError::InvalidSetting {
                    field: "initial guess",
                    value: z.len() as f64,
                    reason: format!(
                        "has {} free coefficients, these settings need {nz}",
                        z.len()
                    ),
                })
            }
            Some(z) => z,
            None => super::initial::initial_guess(&curves, &settings),
        };
        let limits = Limits::new(model, &settings);
        let kpat: Vec<(usize, usize)> = point::jac_pattern().collect();
        let mut out_inputs = vec![Vec::new(); N_OUT];
        for &(o, i) in &kpat {
            out_inputs[o].push(i);
        }
        let n = settings.n_grid();
        let n_ssp = settings.n_ssp();
        let dt = settings.grid_dt;
        let mut points = Vec::with_capacity(n);
        let mut dout_len = 0;
        for j in 0..n {
            let t = j as f64 * dt;
            let (mut ptr, mut cols, mut vals, mut h) =
                (Vec::new(), Vec::new(), Vec::new(), [0.0; N_U]);
            curves.input_map(t, &mut ptr, &mut cols, &mut vals, &mut h);
            let mut local = cols.clone();
            local.sort_unstable();
            local.dedup();
            let lcol = cols
                .iter()
                .map(|c| local.binary_search(c).expect("own column"))
                .collect();
            points.push(GridPoint {
                t,
                ptr,
                cols,
                lcol,
                vals,
                h,
                local,
                dout_off: dout_len,
            });
            dout_len += N_OUT * points[j].local.len();
        }
        let mut ocp = GaitOcp {
            curves,
            points,
            rows: Vec::new(),
            res: Vec::new(),
            terms: Vec::new(),
            pat: Vec::new(),
            z0,
            out: vec![[0.0; N_OUT]; n],
            dout: vec![0.0; dout_len],
            kjac: [0.0; JAC_NNZ],
            kpat,
            out_inputs,
            x_val: vec![f64::NAN; nz],
            x_jac: vec![f64::NAN; nz],
            have_val: false,
            have_jac: false,
            rvals: Vec::new(),
            resid: Vec::new(),
            jac_pat: CscPattern::dense(0, 0),
            res_pat: CscPattern::dense(0, 0),
            csc_pos: Vec::new(),
            settings,
        };
        let scale = (2.0 * dt).sqrt();
        for j in 0..n {
            let t = j as f64 * dt;
            let swing = j > 0 && j < n_ssp;
            for spec in limits.rows(
                model,
                ocp.settings.actuation,
                t,
                swing,
                ocp.settings.margin,
                dt,
            ) {
                let row = ocp.make_row(j, &spec.terms, Some(spec.group), spec.lo, spec.hi);
                ocp.rows.push(row);
            }
            for i in 0..6 {
                let terms: Vec<(usize, f64)> = match ocp.settings.actuation {
                    Actuation::Sea => motor_torque_terms(model, i),
                    Actuation::Rigid => vec![(TAU + i, 1.0)],
                };
                let terms: Vec<_> = terms.into_iter().map(|(o, c)| (o, c * scale)).collect();
                let row = ocp.make_row(j, &terms, None, f64::NEG_INFINITY, f64::INFINITY);
                ocp.res.push(row);
            }
        }
        ocp.rvals = vec![0.0; ocp.pat.len()];
        ocp.jac_pat = ocp.pattern_of(&ocp.rows);
        ocp.res_pat = ocp.pattern_of(&ocp.res);
        ocp.csc_pos = vec![0; ocp.pat.len()];
        for (rows, cp) in [(&ocp.rows, &ocp.jac_pat), (&ocp.res, &ocp.res_pat)] {
            for (i, row) in rows.iter().enumerate() {
                for k in row.pat.clone() {
                    let c = ocp.pat[k].0;
                    let (a, b) = (cp.colptr()[c], cp.colptr()[c + 1]);
                    let off = cp.rowval()[a..b]
                        .binary_search(&i)
                        .expect("entry in its own pattern");
                    ocp.csc_pos[k] = a + off;
                }
            }
        }
        ocp.resid = vec![0.0; ocp.res.len()];
        // The initial guess must be evaluable (an unreachable step shows here).
        let z0 = ocp.z0.clone();
        ocp.ensure_values(&z0);
        for (j, o) in ocp.out.iter().enumerate() {
            if let Some(i) = o.iter().position(|v| !v.is_finite()) {
                return Err(GaitError::Unreachable {
                    t: ocp.points[j].t,
                    reason: format!(
                        "output {i} is not finite: the legs cannot reach the soles (step length {} m)",
                        ocp.settings.step_length
                    ),
                });
            }
        }
        Ok(ocp)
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
            for &ki in &self.out_inputs[o] {
                for e in p.ptr[ki]..p.ptr[ki + 1] {
                    mark[p.lcol[e]] = true;
                }
            }
        }
        let t0 = self.terms.len();
        self.terms.extend_from_slice(terms);
        let p0 = self.pat.len();
        self.pat.extend(
            mark.iter()
                .enumerate()
                .filter(|(_, m)| **m)
                .map(|(l, _)| (p.local[l], l)),
        );
        Row {
            point: j,
            terms: t0..self.terms.len(),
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
        self.rows.iter().map(|r| r.pat.len()).sum()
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
        for j in 0..self.points.len() {
            let u = self.input(j, z);
            self.out[j] = point::eval(&u);
        }
        for (r, row) in self.resid.iter_mut().zip(&self.res) {
            *r = self.terms[row.terms.clone()]
                .iter()
                .map(|(o, c)| c * self.out[row.point][*o])
                .sum();
        }
        self.x_val.copy_from_slice(z);
        self.have_val = true;
    }

    fn ensure_jac(&mut self, z: &[f64]) {
        if self.have_jac && self.x_jac == z {
            return;
        }
        for j in 0..self.points.len() {
            let u = self.input(j, z);
            point::eval_jac(&u, &mut self.kjac);
            let p = &self.points[j];
            let nl = p.local.len();
            let blk = &mut self.dout[p.dout_off..p.dout_off + N_OUT * nl];
            blk.fill(0.0);
            for (&(o, i), &v) in self.kpat.iter().zip(self.kjac.iter()) {
                for e in p.ptr[i]..p.ptr[i + 1] {
                    blk[o * nl + p.lcol[e]] += v * p.vals[e];
                }
            }
        }
        for row in self.rows.iter().chain(&self.res) {
            let p = &self.points[row.point];
            let nl = p.local.len();
            let blk = &self.dout[p.dout_off..p.dout_off + N_OUT * nl];
            for k in row.pat.clone() {
                let l = self.pat[k].1;
                self.rvals[k] = self.terms[row.terms.clone()]
                    .iter()
                    .map(|(o, c)| c * blk[o * nl + l])
                    .sum();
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

    fn scatter(&self, rows: &[Row], vals: &mut [f64]) {
        for row in rows {
            for k in row.pat.clone() {
                vals[self.csc_pos[k]] = self.rvals[k];
            }
        }
    }

    /// Kernel outputs at every grid point for z (y..ydd, tau..taudd, W, foot heights).
    pub fn outputs(&mut self, z: &[f64]) -> &[[f64; N_OUT]] {
        self.ensure_values(z);
        &self.out
    }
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
        for (row, r) in self.res.iter().zip(&self.resid) {
            for k in row.pat.clone() {
                grad[self.pat[k].0] += self.rvals[k] * r;
            }
        }
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        self.ensure_values(x);
        for (gi, row) in g.iter_mut().zip(&self.rows) {
            *gi = self.terms[row.terms.clone()]
                .iter()
                .map(|(o, c)| c * self.out[row.point][*o])
                .sum();
        }
    }
    fn jacobian_pattern(&self) -> CscPattern {
        self.jac_pat.clone()
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) {
        self.ensure_jac(x);
        self.scatter(&self.rows, jac);
    }
    fn n_residuals(&self) -> usize {
        self.res.len()
    }
    fn residual_jacobian_pattern(&self) -> CscPattern {
        self.res_pat.clone()
    }
    fn residual_jacobian(&mut self, x: &[f64], jr: &mut [f64]) {
        self.ensure_jac(x);
        self.scatter(&self.res, jr);
    }
    fn name(&self) -> &str {
        "gait_primitive"
    }
}
