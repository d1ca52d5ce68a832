//! Verification of a primitive on a fine (1 ms) grid, independent of the
//! optimiser's grid: every constraint group's worst violation in its own
//! unit, the cost re-evaluated, stance contact and cyclicity.
use super::constraints::{Group, Limits};
use super::curves::{Coefficients, Curves};
use super::point::{self, motor_side, N_OUT, TAU, W, Y, YD, YDD};
use super::{Actuation, GaitSettings};
use crate::model::{Foot, Model, Vec9};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Step of the verification grid [s].
pub const FINE_DT: f64 = 0.001;

/// Worst violation of one constraint group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupViolation {
    /// The group.
    pub group: Group,
    /// Unit of `worst`.
    pub unit: String,
    /// Worst violation (0 when satisfied everywhere).
    pub worst: f64,
    /// Time of the worst violation [s].
    pub t: f64,
    /// `worst` relative to the size of the group's limit (dimensionless).
    pub relative: f64,
}

/// One fine-grid sample of the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Kernel outputs (y, yd, ydd, tau, taud, taudd, W, foot heights).
    pub out: [f64; N_OUT],
    /// Motor positions theta [rad].
    pub theta: [f64; 6],
    /// Motor speeds thetad [rad/s].
    pub thetad: [f64; 6],
    /// Motor torques tau_m [Nm].
    pub tau_m: [f64; 6],
    /// DSP weight alpha of the left foot.
    pub alpha: f64,
}

impl Sample {
    /// Left and right foot wrenches `alpha W`, `(1 - alpha) W`.
    pub fn wrenches(&self) -> [[f64; 3]; 2] {
        let w = [self.out[W], self.out[W + 1], self.out[W + 2]];
        [w.map(|v| self.alpha * v), w.map(|v| (1.0 - self.alpha) * v)]
    }
}

/// The outcome of [`verify`].
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// Worst violation per group of the OCP (those that apply to its actuation).
    pub groups: Vec<GroupViolation>,
    /// For the rigid variant: the SEA groups (motor torque, motor speed) the
    /// trajectory would need (empty for the SEA OCP).
    pub sea_groups: Vec<GroupViolation>,
    /// Cost (5) (or `∫ tau^T tau` for rigid) on the fine grid [Nm^2 s].
    pub cost: f64,
    /// Largest stance-sole pose error (left always, right in the DSP) [m, rad].
    pub stance_error: f64,
    /// Largest cyclicity error of y, yd, ydd: `y(t_f) - (S y(0) + L e_x + h e_z)`.
    pub cyclic_error: f64,
    /// The samples (for trajectory.csv and the plots).
    pub samples: Vec<Sample>,
    /// Times of the samples where one of the OCP's groups is violated by
    /// more than `tol` (the points a refinement adds, [`crate::gait::optimize`]).
    pub violated_at: Vec<f64>,
    /// Relative violation below which a group counts as holding: the SQP's
    /// tolerance ([`GaitSettings::tol`]). The optimiser meets its constraints
    /// only to that level, which matters where a bound has no margin: the
    /// swing heel and toe on the ground near lift-off and touchdown, and
    /// refinement points resting on it (measured: 1e-16 to 6e-11 m).
    pub tol: f64,
}

impl Verification {
    /// Largest relative violation over the OCP's groups.
    pub fn max_relative(&self) -> f64 {
        self.groups.iter().map(|g| g.relative).fold(0.0, f64::max)
    }
    /// The group with the largest relative violation, if any is violated
    /// beyond `tol`.
    pub fn worst_group(&self) -> Option<&GroupViolation> {
        self.groups
            .iter()
            .filter(|g| g.relative > self.tol)
            .max_by(|a, b| a.relative.total_cmp(&b.relative))
    }
}

/// Size of a group's limit, to make violations relative.
pub fn limit_scale(l: &Limits, g: Group, model: &Model) -> f64 {
    match g {
        Group::JointLimits => 1.0,
        Group::LinkTorque => l.tau,
        Group::MotorTorque => l.tau_m,
        Group::MotorSpeed => l.thetad,
        Group::Unilateral | Group::Friction => model.total_mass() * model.gravity_accel(),
        Group::Cop => l.cop.1 - l.cop.0,
        Group::Clearance => l.clearance.0.max(0.01),
    }
}

/// Samples the primitive every [`FINE_DT`] and checks it (module doc).
pub fn verify(model: &Model, s: &GaitSettings, curves: &Curves, c: &Coefficients) -> Verification {
    let limits = Limits::new(model, s);
    let tf = s.duration();
    let k_end = (tf / FINE_DT).round() as usize;
    let mut samples = Vec::with_capacity(k_end + 1);
    let mut worst: Vec<GroupViolation> = Group::ALL
        .iter()
        .map(|&g| GroupViolation {
            group: g,
            unit: g.unit().to_string(),
            worst: 0.0,
            t: 0.0,
            relative: 0.0,
        })
        .collect();
    let (mut cost, mut stance) = (0.0, 0.0f64);
    let goal_r = Vector3::new(s.step_length, s.step_height, 0.0);
    let mut violated_at = Vec::new();
    let scale = Group::ALL.map(|g| limit_scale(&limits, g, model));
    for k in 0..=k_end {
        let t = (k as f64 * FINE_DT).min(tf);
        let u = curves.input(c, t);
        let out = point::eval(&u);
        let (theta, thetad, tau_m) = motor_side(model, &out);
        let swing = t > 0.0 && t < s.t_ssp;
        let mut violated = false;
        for (g, v) in limits.violations(model, Actuation::Sea, t, swing, &out) {
            violated |= v > s.tol * scale[g as usize] && g.applies(s.actuation);
            let w = &mut worst[g as usize];
            if v > w.worst {
                w.worst = v;
                w.t = t;
            }
        }
        if violated {
            violated_at.push(t);
        }
        let y = Vec9::from_fn(|i, _| out[Y + i]);
        stance = stance.max(model.sole_pose(Foot::Left, &y).norm());
        if t >= s.t_ssp {
            stance = stance.max((model.sole_pose(Foot::Right, &y) - goal_r).norm());
        }
        if k < k_end {
            let e: f64 = match s.actuation {
                Actuation::Sea => tau_m.norm_squared(),
                Actuation::Rigid => (0..6).map(|i| out[TAU + i].powi(2)).sum(),
            };
            cost += FINE_DT * e;
        }
        samples.push(Sample {
            t,
            out,
            theta: theta.into(),
            thetad: thetad.into(),
            tau_m: tau_m.into(),
            alpha: u[30],
        });
    }
    for w in &mut worst {
        w.relative = w.worst / scale[w.group as usize];
    }
    let (first, last) = (&samples[0].out, &samples[samples.len() - 1].out);
    let mut cyclic = 0.0f64;
    for base in [Y, YD, YDD] {
        for i in 0..9 {
            let mirrored = match i {
                0..=2 => {
                    first[base + i]
                        + if base == Y {
                            curves.trunk_shift(i)
                        } else {
                            0.0
                        }
                }
                3..=5 => first[base + i + 3],
                _ => first[base + i - 3],
            };
            cyclic = cyclic.max((last[base + i] - mirrored).abs());
        }
    }
    let (groups, sea_groups) = worst
        .into_iter()
        .partition(|g| g.group.applies(s.actuation));
    let sea_groups = if s.actuation == Actuation::Rigid {
        sea_groups
    } else {
        Vec::new()
    };
    Verification {
        groups,
        sea_groups,
        cost,
        stance_error: stance,
        cyclic_error: cyclic,
        samples,
        violated_at,
        tol: s.tol,
    }
}
