//! The tangent stored with its source primitive (`tangent.json` beside
//! `primitive.json`), so that the online warm solve pays only the
//! prediction (an axpy) and the iterations: the tangent is a property of
//! the source solution, computed once when that primitive is solved
//! ([`crate::gait::optimize_with_tangent`]).
//!
//! The file holds the source solution's free vector and active
//! multipliers themselves (the prediction starts from exactly what the
//! tangent was taken at), `dz / dL`, `dlambda / dL` on the active rows,
//! and the settings of the NLP it belongs to. Before use it is checked
//! against the source primitive and the solver it seeds
//! ([`StoredTangent::check`]); a missing, unreadable, old-format or stale
//! file is no error: the solve falls back to the plain warm start and says
//! why ([`super::StartKind::Plain`]).
use super::super::{GaitError, GaitOcp, GaitSettings, Primitive};
use super::StepTangent;
use crate::sqp::Problem;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `format` of a tangent file.
pub const TANGENT_FORMAT: &str = "seawalk-step-tangent";
/// `version` of the tangent file this build writes and reads.
pub const TANGENT_VERSION: u32 = 1;
/// File name beside `primitive.json`.
pub const TANGENT_FILE: &str = "tangent.json";

/// Largest difference, relative to `1 + |z|`, between the primitive's free
/// vector and the tangent's source vector for the tangent to be the
/// primitive's (a re-solved primitive differs by far more).
const SOURCE_TOL: f64 = 1e-12;

/// One active row of the source solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveRow {
    /// Constraint row of the NLP.
    pub row: usize,
    /// Its multiplier at the source solution.
    pub lambda: f64,
    /// `dlambda / dL`.
    pub dlambda: f64,
}

/// The content of `tangent.json` (module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredTangent {
    /// Always [`TANGENT_FORMAT`].
    pub format: String,
    /// [`TANGENT_VERSION`] of the build that wrote it.
    pub version: u32,
    /// Step length of the source solution [m].
    pub step_length: f64,
    /// The settings the source was solved with (the NLP it belongs to).
    pub settings: GaitSettings,
    /// Free coefficients of the NLP.
    pub n: usize,
    /// Constraint rows of the NLP.
    pub m: usize,
    /// The source solution's free vector.
    pub z: Vec<f64>,
    /// `dz / dL`.
    pub dz: Vec<f64>,
    /// Rows with a nonzero multiplier (or its derivative) at the source
    /// solution: every other row's predicted multiplier is 0.
    pub active: Vec<ActiveRow>,
    /// Wall time of computing the tangent at the source [s].
    pub tangent_s: f64,
    /// Of which the exact Hessian [s].
    pub hessian_s: f64,
}

/// The settings with the fields that do not shape the NLP (the solver's)
/// set to their defaults, and the step length to 0: two NLPs with equal
/// keys differ only by a re-target.
fn nlp_key(s: &GaitSettings) -> GaitSettings {
    let d = GaitSettings::default();
    GaitSettings {
        step_length: 0.0,
        max_iter: d.max_iter,
        tol: d.tol,
        hessian: d.hessian,
        curvature_after_step: d.curvature_after_step,
        curvature_every: d.curvature_every,
        ..s.clone()
    }
}

impl StoredTangent {
    /// The tangent `t` taken at the solution `(z, lambda)` of `ocp`.
    pub fn new(ocp: &GaitOcp, z: &[f64], lambda: &[f64], t: &StepTangent, tangent_s: f64) -> Self {
        let active = (0..lambda.len())
            .filter(|&i| lambda[i] != 0.0 || t.dlambda[i] != 0.0)
            .map(|i| ActiveRow {
                row: i,
                lambda: lambda[i],
                dlambda: t.dlambda[i],
            })
            .collect();
        StoredTangent {
            format: TANGENT_FORMAT.into(),
            version: TANGENT_VERSION,
            step_length: t.step_length,
            settings: ocp.settings().clone(),
            n: ocp.n(),
            m: ocp.m(),
            z: z.to_vec(),
            dz: t.dz.clone(),
            active,
            tangent_s,
            hessian_s: t.hessian_s,
        }
    }

    /// Computes the tangent at the solution `(z, lambda)` of `ocp`
    /// ([`super::tangent`], on rayon's pool as the solves run) and keeps
    /// what the online prediction needs. The OCP is left at its step length.
    pub fn compute(ocp: &mut GaitOcp, z: &[f64], lambda: &[f64]) -> Result<Self, GaitError> {
        let t0 = std::time::Instant::now();
        let t = rayon::scope(|_| super::tangent(ocp, z, lambda))?;
        Ok(Self::new(ocp, z, lambda, &t, t0.elapsed().as_secs_f64()))
    }

    /// Parses a `tangent.json`; `file` names it in the error.
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, GaitError> {
        serde_json::from_str(text).map_err(|e| GaitError::File {
            file: file.to_string(),
            field: format!("line {} column {}", e.line(), e.column()),
            reason: e.to_string(),
        })
    }

    /// Reads the tangent file at `path`; the reason it cannot be used
    /// (missing, unreadable, malformed, another format or version) as the
    /// error, for the plain-start fallback.
    pub fn read(path: &Path) -> Result<Self, String> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{shown}: {e}"))?;
        let head: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{shown}: {e}"))?;
        let (format, version) = (head.get("format"), head.get("version"));
        if format.and_then(|f| f.as_str()) != Some(TANGENT_FORMAT) {
            return Err(format!("{shown}: not a {TANGENT_FORMAT} file"));
        }
        if version.and_then(|v| v.as_u64()) != Some(TANGENT_VERSION.into()) {
            return Err(format!(
                "{shown}: format version {} (this build reads {TANGENT_VERSION})",
                version.map_or("absent".into(), |v| v.to_string())
            ));
        }
        Self::from_json_str(&text, &shown).map_err(|e| e.to_string())
    }

    /// Whether the tangent can seed `ocp` (the NLP at any step length)
    /// from the solution `source`: the same NLP (settings up to the step
    /// length and the solver's fields; sizes), and taken at that
    /// primitive's solution. The reason when not.
    pub fn check(&self, source: &Primitive, ocp: &GaitOcp) -> Result<(), String> {
        if self.format != TANGENT_FORMAT || self.version != TANGENT_VERSION {
            return Err(format!(
                "format {} version {} (this build reads {TANGENT_FORMAT} {TANGENT_VERSION})",
                self.format, self.version
            ));
        }
        if nlp_key(&self.settings) != nlp_key(ocp.settings()) {
            return Err("taken for other gait settings than the solver's".into());
        }
        let sizes = [self.z.len(), self.dz.len(), self.m];
        if (self.n, sizes) != (ocp.n(), [ocp.n(), ocp.n(), ocp.m()]) {
            return Err(format!(
                "sizes n = {}, m = {} (z {}, dz {}) against the solver's n = {}, m = {}",
                self.n,
                self.m,
                self.z.len(),
                self.dz.len(),
                ocp.n(),
                ocp.m()
            ));
        }
        if let Some(a) = self.active.iter().find(|a| a.row >= self.m) {
            return Err(format!("active row {} outside the {} rows", a.row, self.m));
        }
        if source.step_length != self.step_length {
            return Err(format!(
                "taken at L = {} m, the source primitive is L = {} m",
                self.step_length, source.step_length
            ));
        }
        let zp = source
            .free_vector(ocp.curves())
            .map_err(|e| e.to_string())?;
        let off = zp
            .iter()
            .zip(&self.z)
            .map(|(p, q)| (p - q).abs() / (1.0 + q.abs()))
            .fold(0.0f64, f64::max);
        if off > SOURCE_TOL {
            return Err(format!(
                "stale: the primitive's coefficients differ from the tangent's source by {off:.1e} (re-solved after its tangent)"
            ));
        }
        Ok(())
    }

    /// The predicted solution `(z, lambda)` at `step_length` (multipliers
    /// one per row; a sign change is cut to 0, as [`StepTangent::predict`]).
    pub fn predict(&self, step_length: f64) -> (Vec<f64>, Vec<f64>) {
        let dl = step_length - self.step_length;
        let z = self
            .z
            .iter()
            .zip(&self.dz)
            .map(|(v, d)| v + dl * d)
            .collect();
        let mut lambda = vec![0.0; self.m];
        for a in &self.active {
            lambda[a.row] = super::predicted_multiplier(a.lambda, a.dlambda, dl);
        }
        (z, lambda)
    }
}
