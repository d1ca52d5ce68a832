//! Settings of the sparse active-set QP: plain pub fields with defaults,
//! builder-style setters, and [`SparseQpSettings::validate`] (called by
//! `SparseQp::new`).
use super::status::SparseQpError;

/// Settings of [`SparseQp`](super::SparseQp).
#[derive(Debug, Clone, PartialEq)]
pub struct SparseQpSettings {
    /// Active-set iterations (one KKT factorisation each) before giving up
    /// on the active-set method (default 40). A warm start from the right
    /// active set needs 1; a cold start on an OCP transcription 3-15.
    pub max_iter: u32,
    /// Active-set iterations after which an unfinished solve switches to
    /// the interior-point stage (default 10; 0: never), or earlier when the
    /// candidate count stalls. The active set
    /// moves a constrained arc by one stage per iteration, the interior
    /// point's count does not grow with the horizon.
    pub interior_after: u32,
    /// Relative tolerance of the KKT certificate (default 1e-9):
    /// stationarity relative to the largest of `|q|, |P x|, |A^T y|, 1`,
    /// feasibility and complementarity relative to `1 + |bound|`.
    pub tol: f64,
    /// Static regularisation of the factorised KKT matrix (default 1e-10):
    /// `+reg` on the Hessian block, `-reg` on the active rows. Iterative
    /// refinement against the unregularised matrix removes its effect.
    pub static_reg: f64,
    /// Static regularisation of the active rows in the factorised KKT
    /// matrix (default 1e-7): keeps the factorisation stable when the
    /// working set holds linearly dependent rows (their multipliers stay
    /// bounded); refinement against the exact matrix removes it where the
    /// set is independent.
    pub dual_reg: f64,
    /// Iterative refinement steps per solve (default 10); refinement stops
    /// early once the residual is below `refine_tol`.
    pub refine_steps: u32,
    /// Refinement of an active-set or interior-point solve stops once the
    /// residual is below this, relative to `1 + |rhs|` (default 1e-15).
    /// The SQP's QPs use 1e-12 (`SparseActiveSet`): one solve and residual
    /// fewer per active-set iteration, the same iterate counts on the
    /// scaling families (1e-10 broke the double integrator at N = 1000:
    /// 25 SQP iterations instead of 11). Not the default: on one of the 60
    /// random QPs cut to one active-set iteration, the repair started from
    /// that less refined iterate stalled at KKT 2e-7.
    pub refine_tol: f64,
    /// Fall back to clarabel (interior point, same data) when the active-set
    /// method fails to certify a solution (default true). The fallback's
    /// active set seeds the next solve.
    pub fallback: bool,
    /// Iteration limit of the clarabel fallback (default 200).
    pub fallback_max_iter: u32,
    /// Feasibility and gap tolerance of the clarabel fallback (default 1e-10).
    pub fallback_tol: f64,
}

impl Default for SparseQpSettings {
    fn default() -> Self {
        SparseQpSettings {
            max_iter: 40,
            interior_after: 10,
            tol: 1e-9,
            static_reg: 1e-10,
            dual_reg: 1e-7,
            refine_steps: 10,
            refine_tol: 1e-15,
            fallback: true,
            fallback_max_iter: 200,
            fallback_tol: 1e-10,
        }
    }
}

macro_rules! setter {
    ($name:ident, $t:ty) => {
        #[doc = concat!("Builder-style setter of [`SparseQpSettings::", stringify!($name), "`].")]
        pub fn $name(mut self, v: $t) -> Self {
            self.$name = v;
            self
        }
    };
}

impl SparseQpSettings {
    setter!(max_iter, u32);
    setter!(interior_after, u32);
    setter!(tol, f64);
    setter!(static_reg, f64);
    setter!(dual_reg, f64);
    setter!(refine_steps, u32);
    setter!(refine_tol, f64);
    setter!(fallback, bool);
    setter!(fallback_max_iter, u32);
    setter!(fallback_tol, f64);

    /// Check every field; the error names the field, its value and why.
    pub fn validate(&self) -> Result<(), SparseQpError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(SparseQpError::InvalidSetting {
                field,
                value,
                reason,
            })
        };
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, "must be at least 1");
        }
        if !(self.tol > 0.0 && self.tol < 1e-3) {
            return bad("tol", self.tol, "must lie in (0, 1e-3)");
        }
        if !(self.static_reg >= 0.0 && self.static_reg < 1e-3) {
            return bad("static_reg", self.static_reg, "must lie in [0, 1e-3)");
        }
        if !(self.dual_reg >= 0.0 && self.dual_reg < 1e-2) {
            return bad("dual_reg", self.dual_reg, "must lie in [0, 1e-2)");
        }
        if !(self.refine_tol > 0.0 && self.refine_tol < 1e-6) {
            return bad("refine_tol", self.refine_tol, "must lie in (0, 1e-6)");
        }
        if self.fallback_max_iter == 0 {
            return bad("fallback_max_iter", 0.0, "must be at least 1");
        }
        if !(self.fallback_tol > 0.0 && self.fallback_tol < 1e-3) {
            return bad("fallback_tol", self.fallback_tol, "must lie in (0, 1e-3)");
        }
        Ok(())
    }
}
