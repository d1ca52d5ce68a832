//! The NLP as data, for rebuilding it outside seawalk (`scripts/gait_ipopt.py`):
//! the grid points' affine input maps, the derived outputs, every constraint
//! row and residual, and f, g at chosen points so that the rebuilt NLP can
//! prove it is the same one before it is solved.
use super::GaitOcp;
use crate::sqp::Problem;
use serde::Serialize;

/// One grid point's input map `u = G z + h` (input i's entries are
/// `ptr[i]..ptr[i+1]` of `cols`/`vals`).
#[derive(Debug, Clone, Serialize)]
pub struct PointMap {
    /// Time [s].
    pub t: f64,
    /// Entry ranges per input.
    pub ptr: Vec<usize>,
    /// Column (free coefficient) of each entry.
    pub cols: Vec<usize>,
    /// Value of each entry.
    pub vals: Vec<f64>,
    /// Constant part of each input.
    pub h: Vec<f64>,
}

/// One row: `sum coef * ext[point][o]` over its terms, with bounds
/// (`None` for an infinite one; JSON has no infinity).
#[derive(Debug, Clone, Serialize)]
pub struct RowExport {
    /// Grid point.
    pub point: usize,
    /// (extended output, coefficient).
    pub terms: Vec<(usize, f64)>,
    /// Lower bound.
    pub lo: Option<f64>,
    /// Upper bound.
    pub hi: Option<f64>,
}

/// f and g at one point.
#[derive(Debug, Clone, Serialize)]
pub struct CheckPoint {
    /// The free coefficients.
    pub z: Vec<f64>,
    /// Objective `0.5 |r|^2` (= the grid cost) [Nm^2 s].
    pub f: f64,
    /// Constraint values.
    pub g: Vec<f64>,
}

/// The whole NLP (module doc). The extended outputs of a point are the
/// kernel's `n_out`, then `derived[d]` as combinations of them.
#[derive(Debug, Clone, Serialize)]
pub struct NlpExport {
    /// Number of free coefficients.
    pub n: usize,
    /// Kernel inputs and outputs per point.
    pub n_in: usize,
    /// Kernel outputs per point.
    pub n_out: usize,
    /// The initial point.
    pub x0: Vec<f64>,
    /// Grid points.
    pub points: Vec<PointMap>,
    /// Derived outputs: (kernel output, coefficient) terms.
    pub derived: Vec<Vec<(usize, f64)>>,
    /// Constraint rows.
    pub rows: Vec<RowExport>,
    /// Cost residuals (`f = 0.5 |r|^2`).
    pub residuals: Vec<RowExport>,
    /// f, g at the points asked for.
    pub checks: Vec<CheckPoint>,
}

impl GaitOcp {
    /// The NLP as data, with f and g evaluated at each of `at` (module doc).
    pub fn export(&mut self, at: &[Vec<f64>]) -> NlpExport {
        let fin = |v: f64| v.is_finite().then_some(v);
        let row = |r: &super::Row| RowExport {
            point: r.point,
            terms: r.terms().to_vec(),
            lo: fin(r.lo),
            hi: fin(r.hi),
        };
        let checks = at
            .iter()
            .map(|z| {
                let mut g = vec![0.0; self.m()];
                self.constraints(z, &mut g);
                CheckPoint {
                    z: z.clone(),
                    f: self.objective(z),
                    g,
                }
            })
            .collect();
        NlpExport {
            n: self.n(),
            n_in: super::N_U,
            n_out: super::N_OUT,
            x0: self.z0.clone(),
            points: self
                .points
                .iter()
                .map(|p| PointMap {
                    t: p.t,
                    ptr: p.ptr.iter().map(|k| k - p.ptr[0]).collect(),
                    cols: p.cols.clone(),
                    vals: p.vals.clone(),
                    h: p.h.to_vec(),
                })
                .collect(),
            derived: self.derived.clone(),
            rows: self.rows.iter().map(row).collect(),
            residuals: self.res.iter().map(row).collect(),
            checks,
        }
    }
}
