//! Force distribution (20)-(21) under the contact model (6):
//!
//! ```text
//! min_W  sum_i (W_i - W_i^d)^T Q (W_i - W_i^d)                 (20)
//! s.t.   sum_i G_i W_i = b                                      (21)
//!        contact rows of foot i, scaled by its weight s_i       (6)
//! ```
//!
//! `G_i` maps foot `i`'s wrench to the unactuated (CoM/trunk) coordinates and
//! `b` collects `W_x`, feedforward and interaction terms; the controller
//! builds both. A foot with `s_i = 0` is not a variable.
//!
//! Infeasible (21) (e.g. the compliance asks for a CoP outside the foot):
//! the documented fallback makes (21) soft,
//! `min (W - W^d)^T Q (W - W^d) + rho |sum G_i W_i - b|^2` under the hard
//! contact rows, which is always feasible; the residual of (21) is reported.
//! If even that fails numerically, every wrench is set to the smallest
//! admissible one and the status says so. No path returns NaN.
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
use super::contact::{foot_rows_capped, ContactLimits, CONTACT_ROWS};
use super::error::{check_range, ControlError};
use super::qp::{DenseQp, QpProblem, QpSettings, QpStatus};
use nalgebra::{Matrix3, Vector3};

/// QP variables: two feet.
pub const NV: usize = 6;
/// QP rows: (21) plus the contact rows of two feet.
pub const NC: usize = 3 + 2 * CONTACT_ROWS;

/// Settings of the force distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistributionSettings {
    /// Diagonal of `Q` for `[f_x, f_z, tau_y]` (default `[1, 1, 100]`: one
    /// Nm of ankle torque costs like 10 N of force, i.e. 10 cm of CoP).
    pub q_diag: Vector3<f64>,
    /// Contact limits used by the controller (default
    /// [`ContactLimits::control`]).
    pub limits: ContactLimits,
    /// Weight `rho` of the (21) residual in the soft fallback, relative to
    /// `Q` (default 1e6). Larger: closer to (21), worse conditioned.
    pub slack_weight: f64,
    /// QP solver settings.
    pub qp: QpSettings,
}

impl Default for DistributionSettings {
    fn default() -> Self {
        DistributionSettings {
            q_diag: Vector3::new(1.0, 1.0, 100.0),
            limits: ContactLimits::control(),
            slack_weight: 1e6,
            qp: QpSettings::default(),
        }
    }
}

impl DistributionSettings {
    /// Check every field.
    pub fn validate(&self) -> Result<(), ControlError> {
        for v in self.q_diag.iter() {
            check_range("q_diag", *v, 1e-9, 1e9, "weights in [1e-9, 1e9]")?;
        }
        check_range("slack_weight", self.slack_weight, 1.0, 1e12, "in [1, 1e12]")?;
        self.limits.validate()?;
        self.qp.validate()?;
        Ok(())
    }
}

/// One foot's data for a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootInput {
    /// Contact weight `s in [0, 1]`; 0 = not balancing (not a variable).
    pub weight: f64,
    /// `G_i` (3x3): foot wrench -> unactuated coordinates.
    pub g: Matrix3<f64>,
    /// Desired wrench `W_i^d` (planned) [N, N, Nm].
    pub w_des: Vector3<f64>,
    /// Sole extent along its x axis [m], `heel < 0 < toe`.
    pub heel: f64,
    /// Toe end [m].
    pub toe: f64,
    /// Normal-force bound before weight scaling [N] (`f64::INFINITY`: the
    /// contact limits' `fz_max`).
    pub fz_cap: f64,
}

/// How the distribution ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DistributionStatus {
    /// (20)-(21) solved; (21) holds to solver precision.
    Optimal,
    /// (21) infeasible under (6): soft fallback, residual norm reported.
    Soft {
        /// `|sum G_i W_i - b|` [N, Nm].
        residual: f64,
    },
    /// No foot is balancing: all wrenches zero.
    NoContact,
    /// Both QPs failed (numerics): wrenches set to the minimal admissible.
    Failed(QpStatus),
}

/// Result of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distribution {
    /// Wrench per foot (zero when the foot is not balancing).
    pub w: [Vector3<f64>; 2],
    /// How it ended.
    pub status: DistributionStatus,
    /// Residual `sum G_i W_i - b` of (21).
    pub residual: Vector3<f64>,
    /// Active-set changes used.
    pub iterations: usize,
}

/// Workspace of the force distribution: the QP data and solver, sized once.
#[derive(Debug, Clone)]
pub struct ForceDistribution {
    settings: DistributionSettings,
    qp: DenseQp<NV, NC>,
    prob: QpProblem<NV, NC>,
}

impl ForceDistribution {
    /// A workspace with validated settings.
    pub fn new(settings: DistributionSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        Ok(ForceDistribution {
            settings,
            qp: DenseQp::new(settings.qp)?,
            prob: QpProblem::new(0, 0, 0)?,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &DistributionSettings {
        &self.settings
    }

    /// The QP of the last solve (the soft one if the fallback ran), for
    /// benchmarks and inspection.
    pub fn last_problem(&self) -> &QpProblem<NV, NC> {
        &self.prob
    }

    /// Solve for the foot wrenches. Allocation-free; never NaN.
    pub fn solve(&mut self, feet: &[FootInput; 2], b: &Vector3<f64>) -> Distribution {
        let mut idx = [usize::MAX; 2];
        let mut nf = 0;
        for (i, f) in feet.iter().enumerate() {
            if f.weight > 0.0 {
                idx[nf] = i;
                nf += 1;
            }
        }
        let mut out = Distribution {
            w: [Vector3::zeros(); 2],
            status: DistributionStatus::NoContact,
            residual: -b,
            iterations: 0,
        };
        if nf == 0 {
            return out;
        }
        let st = self.build(feet, &idx[..nf], b, false);
        let mut status = DistributionStatus::Optimal;
        let mut qst = st;
        if st.is_infeasible() || st.is_errored() {
            qst = self.build(feet, &idx[..nf], b, true);
            status = DistributionStatus::Soft { residual: 0.0 };
        }
        out.iterations = self.qp.iterations();
        if qst == QpStatus::Solved {
            for (k, &i) in idx[..nf].iter().enumerate() {
                let x = self.qp.x();
                out.w[i] = Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
            }
        } else {
            status = DistributionStatus::Failed(qst);
            for &i in &idx[..nf] {
                let lim = &self.settings.limits;
                let (pmin, pmax) = lim.cop_bounds(feet[i].heel, feet[i].toe);
                let fz = feet[i].weight.clamp(0.0, 1.0) * lim.fz_min;
                out.w[i] = Vector3::new(0.0, fz, -0.5 * (pmin + pmax) * fz);
            }
        }
        let mut r = -b;
        for &i in &idx[..nf] {
            r += feet[i].g * out.w[i];
        }
        out.residual = r;
        if let DistributionStatus::Soft { residual } = &mut status {
            *residual = r.norm();
        }
        out.status = status;
        out
    }

    /// Fill the QP (hard or soft (21)) and solve it.
    fn build(
        &mut self,
        feet: &[FootInput; 2],
        act: &[usize],
        b: &Vector3<f64>,
        soft: bool,
    ) -> QpStatus {
        let n = 3 * act.len();
        let n_eq = if soft { 0 } else { 3 };
        let n_in = CONTACT_ROWS * act.len();
        if self.prob.resize(n, n_eq, n_in).is_err() {
            return QpStatus::NonConvex;
        }
        let q = self.settings.q_diag;
        let p = &mut self.prob;
        for (k, &i) in act.iter().enumerate() {
            for r in 0..3 {
                p.h[3 * k + r][3 * k + r] = 2.0 * q[r];
                p.c[3 * k + r] = -2.0 * q[r] * feet[i].w_des[r];
            }
        }
        if soft {
            let rho = self.settings.slack_weight;
            for (k1, &i1) in act.iter().enumerate() {
                for (k2, &i2) in act.iter().enumerate() {
                    let gg = feet[i1].g.transpose() * feet[i2].g;
                    for r in 0..3 {
                        for c in 0..3 {
                            p.h[3 * k1 + r][3 * k2 + c] += 2.0 * rho * gg[(r, c)];
                        }
                    }
                }
                let gb = feet[i1].g.transpose() * b;
                for r in 0..3 {
                    p.c[3 * k1 + r] -= 2.0 * rho * gb[r];
                }
            }
        } else {
            for row in 0..3 {
                for (k, &i) in act.iter().enumerate() {
                    for c in 0..3 {
                        p.a[row][3 * k + c] = feet[i].g[(row, c)];
                    }
                }
                p.b[row] = b[row];
            }
        }
        for (k, &i) in act.iter().enumerate() {
            let f = &feet[i];
            let (g, h) = foot_rows_capped(&self.settings.limits, f.heel, f.toe, f.weight, f.fz_cap);
            for r in 0..CONTACT_ROWS {
                let row = n_eq + CONTACT_ROWS * k + r;
                for c in 0..3 {
                    p.a[row][3 * k + c] = g[r][c];
                }
                p.b[row] = h[r];
            }
        }
        self.qp.solve(&self.prob)
    }
}
