//! Force distribution (20)-(21) under the contact model (6) and the SEA's
//! torque limits:
//!
//! ```text
//! min_W  sum_i (W_i - W_i^d)^T Q (W_i - W_i^d)                 (20)
//! s.t.   sum_i G_i W_i = b                                      (21)
//!        contact rows of foot i, scaled by its weight s_i       (6)
//!        tau_lo <= tau(W) <= tau_hi  for the balancing legs     (torque rows)
//! ```
//!
//! `G_i` maps foot `i`'s wrench to the unactuated (CoM/trunk) coordinates and
//! `b` collects `W_x`, feedforward and interaction terms; the controller
//! builds both. A foot with `s_i = 0` is not a variable. The torque rows
//! ([`TorqueRows`]) keep the link torque (22) of each balancing leg inside
//! what its SEA can deliver in the next tick (link-torque bound, and the
//! torque rate the motor's speed limit allows); see `docs/control.md`.
//!
//! (21) is an exact (L1) penalty: the solution is that of
//!
//! ```text
//! min (W - W^d)^T Q (W - W^d) + rho |r|_1 + eps |r|^2,  r = sum G_i W_i - b
//! ```
//!
//! under the hard contact and torque rows. It equals the hard solution of
//! (20)-(21) whenever (21) is feasible with multipliers below `rho`, so the
//! wrenches stay continuous when a request becomes infeasible (a quadratic
//! penalty jumps there), and the marginal value of a smaller residual is
//! bounded by `rho`: the soft solution cannot buy a tiny residual
//! reduction with a large internal force between two feet whose lever arms
//! differ by micrometres (the loop that made the robot fall after a
//! backward push, issue 15). The hard QP is solved first; the penalised one
//! (residuals as six extra non-negative variables) only when the hard one
//! is infeasible or a multiplier of (21) exceeds `rho`. With (21)
//! penalised, the penalised problem is infeasible only when some leg's
//! torque rows exclude every wrench its contact rows admit: a foot being
//! lifted or set down carries almost no load, so its leg's torque is
//! nearly `tau0`, which the rate bound may exclude. Then the torque rows
//! are dropped (the contact model wins; status `Soft`,
//! `torque_rows_dropped`). Dropping only the conflicting leg's rows was
//! measured worse on the push table (`docs/walking.md`). If even that fails numerically, every wrench is set to the
//! smallest admissible one and the status says so. No path returns NaN.
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
mod rows;

use super::contact::{ContactLimits, CONTACT_ROWS};
use super::error::{check_range, ControlError};
use super::qp::{DenseQp, QpProblem, QpSettings, QpStatus};
use nalgebra::{Matrix3, Vector3};

/// QP variables: two feet.
pub const NV: usize = 6;
/// Torque rows per balancing leg (three joints, lower and upper bound).
pub const TORQUE_ROWS: usize = 6;
/// QP rows: (21) plus the contact and torque rows of two feet.
pub const NC: usize = 3 + 2 * (CONTACT_ROWS + TORQUE_ROWS);
/// Variables of the penalised problem: the wrenches and `r = r+ - r-`.
pub const NS: usize = NV + 6;
/// Rows of the penalised problem: those of the hard one and `r+-` >= 0.
pub const MS: usize = NC + 6;

/// Settings of the force distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistributionSettings {
    /// Diagonal of `Q` for `[f_x, f_z, tau_y]` (default `[1, 1, 100]`: one
    /// Nm of ankle torque costs like 10 N of force, i.e. 10 cm of CoP).
    pub q_diag: Vector3<f64>,
    /// Contact limits used by the controller (default
    /// [`ContactLimits::control`]).
    pub limits: ContactLimits,
    /// Weight `rho` of the L1 penalty on the (21) residual [cost per N or
    /// Nm] (default 1e5). (21) is given up only where its multiplier would
    /// exceed `rho`. Larger: (21) held harder near infeasibility, but a
    /// residual reduction pays up to `rho / (2 Q)` N of internal force per
    /// metre of lever difference between the feet.
    pub slack_weight: f64,
    /// Scale of `rho` per residual of (21), `[F_x, F_z, M_phi]` (default
    /// `[1, 1, 1]`). A larger trunk scale makes the CoM task give way
    /// first when (21) cannot be met (a CoP at the toe): the trunk keeps
    /// its posture and the CoM drifts, which a step can catch.
    pub slack_scale: Vector3<f64>,
    /// QP solver settings.
    pub qp: QpSettings,
}

impl Default for DistributionSettings {
    fn default() -> Self {
        DistributionSettings {
            q_diag: Vector3::new(1.0, 1.0, 100.0),
            limits: ContactLimits::control(),
            slack_weight: 1e5,
            slack_scale: Vector3::new(1.0, 1.0, 1.0),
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
        for v in self.slack_scale.iter() {
            check_range("slack_scale", *v, 1e-3, 1e3, "scales in [1e-3, 1e3]")?;
        }
        self.limits.validate()?;
        self.qp.validate()?;
        Ok(())
    }
}

/// The link torque of one balancing leg as an affine function of its foot
/// wrench, `tau_leg = tau0 + a W`, with the bounds it must respect
/// (`f64::INFINITY` where unbounded; a bound pair that excludes `tau0 +
/// a W` for every admissible `W` is given up, see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueRows {
    /// `d tau_leg / d W` (3x3, `-J_leg^T`) [Nm per N or Nm].
    pub a: Matrix3<f64>,
    /// `tau_leg` at `W = 0` [Nm].
    pub tau0: Vector3<f64>,
    /// Lower bounds [Nm].
    pub lo: Vector3<f64>,
    /// Upper bounds [Nm].
    pub hi: Vector3<f64>,
}

impl TorqueRows {
    /// No torque bounds.
    pub fn none() -> Self {
        TorqueRows {
            a: Matrix3::zeros(),
            tau0: Vector3::zeros(),
            lo: Vector3::repeat(f64::NEG_INFINITY),
            hi: Vector3::repeat(f64::INFINITY),
        }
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
    /// The leg's link torque and its bounds ([`TorqueRows::none`]: none).
    pub torque: TorqueRows,
}

/// How the distribution ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DistributionStatus {
    /// (20)-(21) solved; (21) holds to solver precision.
    Optimal,
    /// (21) infeasible under (6) and the torque rows, or only at a price
    /// above `rho`: the L1-penalised solution, residual norm reported.
    Soft {
        /// `|sum G_i W_i - b|` [N, Nm].
        residual: f64,
    },
    /// No foot is balancing: all wrenches zero.
    NoContact,
    /// Every QP failed (numerics): wrenches set to the minimal admissible.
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
    /// Some torque row is active at the solution: the SEA limits shaped
    /// the wrenches.
    pub torque_limited: bool,
    /// The torque rows conflicted with the contact rows and were dropped
    /// (the status is then `Soft`).
    pub torque_rows_dropped: bool,
    /// Active-set changes used (all QPs of the solve).
    pub iterations: usize,
}

/// Workspace of the force distribution: the QP data and solvers, sized once.
#[derive(Debug, Clone)]
pub struct ForceDistribution {
    settings: DistributionSettings,
    qp: DenseQp<NV, NC>,
    prob: QpProblem<NV, NC>,
    soft_qp: DenseQp<NS, MS>,
    soft_prob: QpProblem<NS, MS>,
    /// First torque row per problem, and how many there are (hard QP).
    torque_span: (usize, usize),
}

impl ForceDistribution {
    /// A workspace with validated settings.
    pub fn new(settings: DistributionSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        Ok(ForceDistribution {
            settings,
            qp: DenseQp::new(settings.qp)?,
            prob: QpProblem::new(0, 0, 0)?,
            soft_qp: DenseQp::new(settings.qp)?,
            soft_prob: QpProblem::new(0, 0, 0)?,
            torque_span: (0, 0),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &DistributionSettings {
        &self.settings
    }

    /// The hard QP (20)-(21) of the last solve, for benchmarks and
    /// inspection.
    pub fn last_problem(&self) -> &QpProblem<NV, NC> {
        &self.prob
    }

    /// The L1-penalised QP of the last solve that needed it.
    pub fn last_soft_problem(&self) -> &QpProblem<NS, MS> {
        &self.soft_prob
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
            torque_limited: false,
            torque_rows_dropped: false,
            iterations: 0,
        };
        if nf == 0 {
            return out;
        }
        let act = &idx[..nf];
        let rho = self.settings.slack_weight * self.settings.slack_scale;
        let st = self.build_hard(feet, act, b);
        out.iterations = self.qp.iterations();
        let hard_ok = st == QpStatus::Solved
            && self.qp.lambda()[..3]
                .iter()
                .zip(rho.iter())
                .all(|(l, r)| l.abs() <= *r);
        let mut status = DistributionStatus::Optimal;
        let mut x = [0.0; NV];
        let mut solved = hard_ok;
        if hard_ok {
            x.copy_from_slice(&self.qp.x()[..NV]);
            out.torque_limited = self.any_active(self.qp.active_set(), self.torque_span);
        } else {
            for with_torque in [true, false] {
                let (st, span) = self.build_soft(feet, act, b, with_torque);
                out.iterations += self.soft_qp.iterations();
                if st == QpStatus::Solved {
                    x.copy_from_slice(&self.soft_qp.x()[..NV]);
                    out.torque_limited = self.any_active(self.soft_qp.active_set(), span);
                    out.torque_rows_dropped = !with_torque;
                    // Not the first attempt's failure: this one solved.
                    status = DistributionStatus::Soft { residual: 0.0 };
                    solved = true;
                    break;
                }
                status = DistributionStatus::Failed(st);
            }
        }
        if solved {
            for (k, &i) in act.iter().enumerate() {
                out.w[i] = Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
            }
        } else {
            for &i in act {
                let lim = &self.settings.limits;
                let (pmin, pmax) = lim.cop_bounds(feet[i].heel, feet[i].toe);
                let fz = feet[i].weight.clamp(0.0, 1.0) * lim.fz_min;
                out.w[i] = Vector3::new(0.0, fz, -0.5 * (pmin + pmax) * fz);
            }
        }
        let mut r = -b;
        for &i in act {
            r += feet[i].g * out.w[i];
        }
        out.residual = r;
        if let DistributionStatus::Soft { residual } = &mut status {
            *residual = r.norm();
        }
        out.status = status;
        out
    }

    fn any_active(&self, active: &[usize], (first, count): (usize, usize)) -> bool {
        active.iter().any(|&i| i >= first && i < first + count)
    }
}
