//! Constraint rows of one grid point, as linear combinations of kernel outputs.
use super::point::{motor_speed_terms, motor_torque_terms, FOOT_Z, TAU, W, Y};
use super::{Actuation, GaitError, GaitSettings};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// Constraint groups, each checked in its own unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// Joint position limits from the URDF, knee >= knee_min [rad].
    JointLimits,
    /// |tau| <= tau_max [Nm].
    LinkTorque,
    /// |tau_m| <= tau_m_max (7) [Nm].
    MotorTorque,
    /// |thetad| <= speed_fraction * thetad_max (7) [rad/s].
    MotorSpeed,
    /// f_z >= fz_min (6) [N].
    Unilateral,
    /// |f_x| <= mu f_z (6) [N].
    Friction,
    /// CoP within cop_fraction of the foot (6) [m].
    Cop,
    /// Swing heel and toe above the ground, >= clearance mid-swing [m]
    /// (on a staircase: above the stair it lifts off from, then >= clearance
    /// above the highest stair mid-swing, then above the stair it lands on).
    Clearance,
}

impl Group {
    /// Every group, in report order.
    pub const ALL: [Group; 8] = [
        Group::JointLimits,
        Group::LinkTorque,
        Group::MotorTorque,
        Group::MotorSpeed,
        Group::Unilateral,
        Group::Friction,
        Group::Cop,
        Group::Clearance,
    ];
    /// snake_case name (as in JSON).
    pub fn name(&self) -> &'static str {
        match self {
            Group::JointLimits => "joint_limits",
            Group::LinkTorque => "link_torque",
            Group::MotorTorque => "motor_torque",
            Group::MotorSpeed => "motor_speed",
            Group::Unilateral => "unilateral",
            Group::Friction => "friction",
            Group::Cop => "cop",
            Group::Clearance => "clearance",
        }
    }
    /// Unit of the group's violation.
    pub fn unit(&self) -> &'static str {
        match self {
            Group::JointLimits => "rad",
            Group::LinkTorque | Group::MotorTorque => "Nm",
            Group::MotorSpeed => "rad/s",
            Group::Unilateral | Group::Friction => "N",
            Group::Cop | Group::Clearance => "m",
        }
    }
    /// Whether the group is in the OCP for this actuation.
    pub fn applies(&self, a: Actuation) -> bool {
        a == Actuation::Sea || !matches!(self, Group::MotorTorque | Group::MotorSpeed)
    }
}

/// One constraint row: `lo <= sum coef * out[idx] <= hi`.
#[derive(Debug, Clone, PartialEq)]
pub struct RowSpec {
    /// Which group it belongs to.
    pub group: Group,
    /// (output index, coefficient).
    pub terms: Vec<(usize, f64)>,
    /// Lower bound (-inf for none).
    pub lo: f64,
    /// Upper bound (+inf for none).
    pub hi: f64,
}

/// The physical limits of the OCP, before the optimiser's margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Joint lower limits (knee raised to knee_min) [rad].
    pub q_lo: [f64; 6],
    /// Joint upper limits [rad].
    pub q_hi: [f64; 6],
    /// Link torque limit [Nm].
    pub tau: f64,
    /// Motor torque limit [Nm].
    pub tau_m: f64,
    /// Motor speed limit (with speed_fraction) [rad/s].
    pub thetad: f64,
    /// Smallest normal force [N].
    pub fz_min: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// CoP range along the sole [m].
    pub cop: (f64, f64),
    /// Swing clearance [m] and the window (start, end) [s] where it applies.
    pub clearance: (f64, f64, f64),
    /// Step height h [m]. The swing foot crosses the edge from the stair it
    /// lifts off from (at -h) to the stance stair (0) in the first half of
    /// the clearance window and the edge to the stair it lands on (h) in the
    /// second half: so its heel and toe stay above -h before the window,
    /// clear both -h and 0 in the first half, 0 and h in the second half,
    /// and stay above h after it. On flat ground (h = 0) this is "above the
    /// ground, clearance inside the window".
    pub step_height: f64,
}

impl Limits {
    /// Limits from the model and settings.
    pub fn new(model: &Model, s: &GaitSettings) -> Limits {
        let (lo, hi) = model.joint_limits();
        let mut q_lo: [f64; 6] = std::array::from_fn(|i| lo[i]);
        for knee in [1, 4] {
            q_lo[knee] = q_lo[knee].max(s.knee_min);
        }
        let f = model.foot();
        let (c, h) = (
            0.5 * (f.heel + f.toe),
            0.5 * (f.toe - f.heel) * s.cop_fraction,
        );
        let w = 0.5 * s.clearance_window * s.t_ssp;
        Limits {
            q_lo,
            q_hi: std::array::from_fn(|i| hi[i]),
            tau: model.sea().tau_max,
            tau_m: model.sea().tau_m_max,
            thetad: s.speed_fraction * model.sea().thetad_max,
            fz_min: s.fz_min,
            mu: s.friction,
            cop: (c - h, c + h),
            clearance: (s.clearance, 0.5 * s.t_ssp - w, 0.5 * s.t_ssp + w),
            step_height: s.step_height,
        }
    }

    /// The settings' limits against the URDF's: `knee_min` at or above a
    /// knee's upper limit leaves no knee angle (the SQP would only report
    /// an inconsistent row bound, naming neither the setting nor the URDF).
    pub fn check(&self, s: &GaitSettings) -> Result<(), GaitError> {
        for knee in [1, 4] {
            if self.q_lo[knee] >= self.q_hi[knee] {
                return Err(GaitError::InvalidSetting {
                    field: "knee_min",
                    value: s.knee_min,
                    reason: format!(
                        "must be below the URDF's upper knee limit {} rad",
                        self.q_hi[knee]
                    ),
                });
            }
        }
        Ok(())
    }

    /// Rows at time t, with bounds tightened by `margin` (relative to each
    /// limit's size) so that they hold between grid points too.
    /// `swing` is true strictly inside the SSP.
    /// The clearance window is widened by `pad` at both ends (the grid step
    /// on the optimiser's grid, so that the grid points bracketing the
    /// window's ends are constrained; 0 for the exact window).
    pub fn rows(
        &self,
        model: &Model,
        a: Actuation,
        t: f64,
        swing: bool,
        margin: f64,
        pad: f64,
    ) -> Vec<RowSpec> {
        let inf = f64::INFINITY;
        let mut r = Vec::new();
        let mut push = |group, terms, lo, hi| {
            r.push(RowSpec {
                group,
                terms,
                lo,
                hi,
            })
        };
        for i in 0..6 {
            let d = margin * (self.q_hi[i] - self.q_lo[i]);
            push(
                Group::JointLimits,
                vec![(Y + 3 + i, 1.0)],
                self.q_lo[i] + d,
                self.q_hi[i] - d,
            );
        }
        let sym = |lim: f64| (-lim * (1.0 - margin), lim * (1.0 - margin));
        for i in 0..6 {
            let (lo, hi) = sym(self.tau);
            push(Group::LinkTorque, vec![(TAU + i, 1.0)], lo, hi);
        }
        if a == Actuation::Sea {
            for i in 0..6 {
                let (lo, hi) = sym(self.tau_m);
                push(Group::MotorTorque, motor_torque_terms(model, i), lo, hi);
            }
            for i in 0..6 {
                let (lo, hi) = sym(self.thetad);
                push(Group::MotorSpeed, motor_speed_terms(model, i), lo, hi);
            }
        }
        let (fx, fz, ty) = (W, W + 1, W + 2);
        push(Group::Unilateral, vec![(fz, 1.0)], self.fz_min, inf);
        let mu = self.mu * (1.0 - margin);
        push(Group::Friction, vec![(fx, 1.0), (fz, -mu)], -inf, 0.0);
        push(Group::Friction, vec![(fx, -1.0), (fz, -mu)], -inf, 0.0);
        let (pmin, pmax) = self.cop;
        let shrink = margin * (pmax - pmin);
        let (pmin, pmax) = (pmin + shrink, pmax - shrink);
        // p = -tau_y / f_z in [pmin, pmax]  <=>  -tau_y - pmin f_z >= 0, pmax f_z + tau_y >= 0.
        push(Group::Cop, vec![(ty, -1.0), (fz, -pmin)], 0.0, inf);
        push(Group::Cop, vec![(ty, 1.0), (fz, pmax)], 0.0, inf);
        if swing {
            let (c, t0, t1) = self.clearance;
            // Compared with a tolerance so that a point on an end is inside on
            // every grid (0.45 vs 0.44999999999999996).
            let pad = pad.max(1e-9);
            // The stairs the swing foot may be over (module doc of `Limits`):
            // the lift-off stair (-h) until the window's middle, the stance
            // stair (0) inside the window, the landing stair (h) from the
            // window's middle; the clearance applies inside the window.
            let (h, mid) = (self.step_height, 0.5 * (t0 + t1));
            let cl = c * (1.0 + margin);
            let mut lo = f64::NEG_INFINITY;
            if t <= mid + pad {
                lo = lo.max(-h + if t >= t0 - pad { cl } else { 0.0 });
            }
            if t >= t0 - pad && t <= t1 + pad {
                lo = lo.max(cl);
            }
            if t >= mid - pad {
                lo = lo.max(h + if t <= t1 + pad { cl } else { 0.0 });
            }
            for o in [FOOT_Z, FOOT_Z + 1] {
                push(Group::Clearance, vec![(o, 1.0)], lo, inf);
            }
        }
        r
    }

    /// Violation of every group at one sample, in the group's unit (0 when
    /// satisfied), against the true limits (no margin).
    pub fn violations(
        &self,
        model: &Model,
        a: Actuation,
        t: f64,
        swing: bool,
        out: &[f64],
    ) -> Vec<(Group, f64)> {
        self.rows(model, a, t, swing, 0.0, 0.0)
            .iter()
            .map(|r| {
                let v: f64 = r.terms.iter().map(|(o, c)| c * out[*o]).sum();
                let mut viol = (r.lo - v).max(v - r.hi).max(0.0);
                // Wrench rows are in N (or N m); express the CoP in metres.
                if r.group == Group::Cop {
                    viol /= out[W + 1].max(1e-9);
                }
                (r.group, viol)
            })
            .collect()
    }
}
