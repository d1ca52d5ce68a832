//! The step length as a parameter of a built NLP: re-targeting it without
//! rebuilding any pattern, and the derivatives a first-order (tangent)
//! predictor of the solution needs (`crate::gait::warm`).
//!
//! L enters only the constants of the kernel inputs, `u_j = G_j z + h0_j +
//! L dh_j` (the swing-sole ends and the trunk's cyclic shift); no bound
//! depends on it. So a re-target rewrites `h_j` and the default guess,
//! and `d g / d L = R (dout/du) dh_j` per point is exact and costs one
//! product with the kernel Jacobian the SQP has already evaluated.
use super::{hessian, GaitOcp, HessianModel, N_OUT, N_U};
use crate::gait::point::JAC_NNZ;
use crate::gait::{GaitError, GaitSettings};
use crate::sqp::Problem;

impl GaitOcp {
    /// The same NLP for step length `step_length`: every pattern, row and
    /// map is kept; the input constants, the default guess and the settings
    /// change (the refinement points, if any, stay). Errors as
    /// [`GaitOcp::new`] would for that length (invalid, or the default
    /// guess not evaluable).
    pub fn retarget(&mut self, step_length: f64) -> Result<(), GaitError> {
        let mut settings = self.settings.clone();
        settings.step_length = step_length;
        settings.validate()?;
        self.settings = settings;
        self.curves = self.curves.with_step_length(step_length);
        for p in &mut self.points {
            p.h = std::array::from_fn(|i| p.h0[i] + step_length * p.dh[i]);
        }
        self.z0 = crate::gait::initial::nominal_guess(&self.curves, &self.settings);
        (self.have_val, self.have_jac) = (false, false);
        // The secant pairs of another problem are no curvature of this one.
        self.reset_curvature();
        self.settle_initial_guess(true)
    }

    /// Back to the curvature model's first state (Gauss-Newton until the
    /// switch, no secant pairs), as a freshly built NLP: a new solve must
    /// not inherit the last one's switch (measured: a plain warm 0.14 m
    /// solve after one that had switched the finite-difference curvature
    /// on used it from its first iteration and stalled, 40 iterations at
    /// f = 3393; docs/gait.md has `optimize`'s fresh NLP solving that start
    /// in 10).
    pub fn reset_curvature(&mut self) {
        if self.settings.hessian != HessianModel::GaussNewton {
            // In place: the pattern and buffers are this NLP's already.
            self.curv.as_mut().expect("curvature present").reset();
        }
    }

    /// Evaluate the curvature at every `k`-th Hessian from the next solve
    /// on (`curvature_every`), the NLP otherwise unchanged; an error for 0.
    pub fn set_curvature_every(&mut self, k: usize) -> Result<(), GaitError> {
        let settings = GaitSettings {
            curvature_every: k,
            ..self.settings.clone()
        };
        settings.validate()?;
        self.settings = settings;
        self.reset_curvature();
        Ok(())
    }

    /// Exact `d g / d L` (`dg`, one per constraint row) and `d r / d L`
    /// (`dr`, one per residual) at z and fixed z.
    pub fn step_derivatives(&mut self, z: &[f64], dg: &mut [f64], dr: &mut [f64]) {
        self.ensure_jac(z);
        let ne = self.n_ext();
        let mut dext = vec![0.0; ne];
        for (j, p) in self.points.iter().enumerate() {
            let kj = &self.kjac[j * JAC_NNZ..(j + 1) * JAC_NNZ];
            dext.fill(0.0);
            for i in 0..N_U {
                if p.dh[i] != 0.0 {
                    for e in self.kcol[i]..self.kcol[i + 1] {
                        dext[self.krow[e]] += kj[e] * p.dh[i];
                    }
                }
            }
            let (base, der) = dext.split_at_mut(N_OUT);
            for (d, terms) in der.iter_mut().zip(&self.derived) {
                *d = terms.iter().map(|(o, c)| c * base[*o]).sum();
            }
            let rows = (p.rows.0..p.row_end.0).zip(&self.rows[p.rows.0..p.row_end.0]);
            for (i, row) in rows {
                dg[i] = row.terms().iter().map(|(o, c)| c * dext[*o]).sum();
            }
            let res = (p.rows.1..p.row_end.1).zip(&self.res[p.rows.1..p.row_end.1]);
            for (k, row) in res {
                dr[k] = row.terms().iter().map(|(o, c)| c * dext[*o]).sum();
            }
        }
    }

    /// Gradient of the Lagrangian `f + lambda^T g` at z (`lambda` one per
    /// constraint row, the SQP's sign: `grad f + J^T lambda = 0` at a
    /// solution).
    pub fn lagrangian_gradient(&mut self, z: &[f64], lambda: &[f64], out: &mut [f64]) {
        self.gradient(z, out);
        for (row, &l) in self.rows.iter().zip(lambda) {
            if l == 0.0 {
                continue;
            }
            let local = &self.points[row.point].local;
            for q in row.pat.clone() {
                out[local[self.jac_l[q] as usize]] += l * self.jac_pm[q];
            }
        }
    }

    /// Lower triangle of the exact Hessian of `f + lambda^T g` at z in
    /// [`Problem::hessian_pattern`]: Gauss-Newton plus the per-point
    /// curvature of the compiled second-order kernels
    /// (`HessianModel::Exact`, whatever model the solves use), from a fresh
    /// curvature state; the solves' state is left as it was.
    pub fn exact_hessian(&mut self, z: &[f64], lambda: &[f64], h: &mut [f64]) {
        let fresh = hessian::Curvature::new(&self.points, self.n());
        let saved = (
            self.settings.hessian,
            self.settings.curvature_after_step,
            self.curv.replace(fresh),
        );
        self.settings.hessian = HessianModel::Exact;
        self.settings.curvature_after_step = None;
        self.lagrangian_hessian(z, 1.0, lambda, h);
        (
            self.settings.hessian,
            self.settings.curvature_after_step,
            self.curv,
        ) = saved;
    }
}
