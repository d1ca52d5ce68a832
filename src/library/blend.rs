//! Blending two primitives (14): `y(t) = beta(t) y_1(t) + (1 - beta(t)) y_2(t)`.
//!
//! The blend is applied to the decision curves (trunk pose and swing-sole
//! pose), the configuration's independent coordinates under the stance
//! contact; the joints follow from them by the same closed-form leg IK as in
//! the OCP. So the trunk part of y is exactly (14), the stance sole stays
//! exactly on the ground during the transition (a blend of joint angles
//! would move it), and the swing sole lifts off where primitive 1 does and
//! lands where primitive 2 does.
//!
//! beta is a clamped B-spline from 1 to 0 over a window inside the SSP: its
//! first `degree` coefficients are 1 and the last `degree` are 0, so beta is
//! exactly 1 before the window, 0 after it, and `C^(degree-1)` everywhere.
//! The paper's cubic (degree 3) makes y, yd, ydd continuous; the motor
//! torque (4) contains the 4th derivative of y, so a continuous tau_m (and a
//! continuous motor speed) needs degree 5, the default here.
use super::trajectory::{StepTrajectory, Trajectory};
use super::LibraryError;
use crate::gait::{limit_scale, Actuation, GaitSettings, Group, Limits, Sample, N_U, W};
use crate::model::Model;
use crate::spline::BSpline;
use serde::{Deserialize, Serialize};

/// Settings of a blend.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlendSettings {
    /// Degree of beta (default 5: tau_m continuous; 3 is the paper's C^2 cubic).
    pub degree: usize,
    /// Start of the transition as a fraction of the SSP (default 0.0).
    pub start: f64,
    /// End of the transition as a fraction of the SSP (default 1.0: touchdown).
    pub end: f64,
    /// Choose the window (default true): of the windows with start in
    /// 0, 0.1, .., 0.4 and end in 0.6, 0.7, .., 1.0 (fractions of the SSP,
    /// at least 0.3 long), the one whose blend keeps the largest smallest
    /// relative limit margin; `start` and `end` are then ignored.
    pub auto_window: bool,
}

impl Default for BlendSettings {
    fn default() -> Self {
        BlendSettings {
            degree: 5,
            start: 0.0,
            end: 1.0,
            auto_window: true,
        }
    }
}

impl BlendSettings {
    /// A fixed window `[start, end]` (fractions of the SSP) of beta's `degree`.
    pub fn fixed(degree: usize, start: f64, end: f64) -> Self {
        BlendSettings {
            degree,
            start,
            end,
            auto_window: false,
        }
    }
}

/// The blending weight beta(t): 1 before the window, 0 after it.
#[derive(Debug, Clone)]
pub struct Beta {
    spline: BSpline,
    coeffs: Vec<f64>,
    window: (f64, f64),
}

impl Beta {
    /// beta of `degree` (>= 3) over `[t0, t1]`.
    pub fn new(degree: usize, t0: f64, t1: f64) -> Result<Beta, LibraryError> {
        let bad = |reason: String| LibraryError::BadOption {
            option: "blend settings",
            text: format!("degree {degree}, window [{t0}, {t1}] s"),
            reason,
        };
        if !(3..=crate::spline::MAX_DEGREE).contains(&degree) {
            return Err(bad("degree must be 3 (C^2, the paper's) or more".into()));
        }
        if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
            return Err(bad("the window must have t1 > t0".into()));
        }
        let n = 2 * degree;
        let spline = BSpline::clamped_uniform(degree, n, t0, t1).map_err(|e| bad(e.to_string()))?;
        let mut coeffs = vec![0.0; n];
        coeffs[..degree].fill(1.0);
        Ok(Beta {
            spline,
            coeffs,
            window: (t0, t1),
        })
    }

    /// The window `[t0, t1]` [s].
    pub fn window(&self) -> (f64, f64) {
        self.window
    }

    /// beta and its derivatives 1..4 at t.
    pub fn eval(&self, t: f64) -> [f64; 5] {
        let (t0, t1) = self.window;
        if t < t0 {
            return [1.0, 0.0, 0.0, 0.0, 0.0];
        }
        if t > t1 {
            return [0.0; 5];
        }
        std::array::from_fn(|k| self.spline.eval(&self.coeffs, t, k))
    }
}

/// Binomial coefficients C(k, j) for k <= 4.
const BINOM: [[f64; 5]; 5] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0],
];

/// A transition from primitive 1 (`from`) to primitive 2 (`to`) within one step.
#[derive(Debug, Clone)]
pub struct Blend {
    from: StepTrajectory,
    to: StepTrajectory,
    beta: Beta,
    settings: BlendSettings,
}

impl Blend {
    /// Blends two primitives of the same timing and discretisation.
    pub fn new(
        from: StepTrajectory,
        to: StepTrajectory,
        settings: BlendSettings,
    ) -> Result<Blend, LibraryError> {
        let (a, b) = (from.settings(), to.settings());
        let same = |x: &GaitSettings| (x.t_ssp, x.t_dsp, x.degree, x.trunk_coeffs, x.swing_coeffs);
        if same(a) != same(b) {
            return Err(LibraryError::Task {
                task: to.task().label(),
                reason: format!(
                    "cannot blend from {}: the timing or splines differ",
                    from.task().label()
                ),
            });
        }
        let ok = (0.0..1.0).contains(&settings.start)
            && settings.end > settings.start
            && settings.end <= 1.0;
        if !ok {
            return Err(LibraryError::BadOption {
                option: "blend settings",
                text: format!("start {}, end {}", settings.start, settings.end),
                reason: "need 0 <= start < end <= 1 (fractions of the SSP)".into(),
            });
        }
        let t_ssp = a.t_ssp;
        let beta = Beta::new(
            settings.degree,
            settings.start * t_ssp,
            settings.end * t_ssp,
        )?;
        let mut blend = Blend {
            from,
            to,
            beta,
            settings,
        };
        if settings.auto_window {
            blend.choose_window()?;
        }
        Ok(blend)
    }

    /// The window of the candidates (see [`BlendSettings::auto_window`])
    /// with the largest smallest relative margin over the SSP (2 ms grid).
    fn choose_window(&mut self) -> Result<(), LibraryError> {
        let t_ssp = self.to.t_ssp();
        let s = self.to.settings().clone();
        let mut best: Option<(f64, Beta, f64, f64)> = None;
        for i in 0..5 {
            for j in 0..5 {
                let (a, b) = (0.1 * i as f64, 0.6 + 0.1 * j as f64);
                if b - a < 0.3 - 1e-9 {
                    continue;
                }
                self.beta = Beta::new(self.settings.degree, a * t_ssp, b * t_ssp)?;
                let n = (t_ssp / 0.002).round() as usize;
                let samples: Vec<Sample> = (0..=n).map(|k| self.sample(k as f64 * 0.002)).collect();
                let m = check_limits(self.model(), &s, &samples).min_relative_margin;
                if best.as_ref().map_or(true, |x| m > x.0 + 1e-12) {
                    best = Some((m, self.beta.clone(), a, b));
                }
            }
        }
        if let Some((_, beta, a, b)) = best {
            self.beta = beta;
            self.settings.start = a;
            self.settings.end = b;
        }
        Ok(())
    }

    /// Primitive 1.
    pub fn from(&self) -> &StepTrajectory {
        &self.from
    }
    /// Primitive 2.
    pub fn to(&self) -> &StepTrajectory {
        &self.to
    }
    /// beta.
    pub fn beta(&self) -> &Beta {
        &self.beta
    }
    /// The settings.
    pub fn settings(&self) -> &BlendSettings {
        &self.settings
    }
}

impl Trajectory for Blend {
    fn model(&self) -> &crate::model::Model {
        self.to.model()
    }
    fn duration(&self) -> f64 {
        self.to.duration()
    }
    fn t_ssp(&self) -> f64 {
        self.to.t_ssp()
    }
    fn step_from(&self) -> f64 {
        self.from.step_from()
    }
    fn step_to(&self) -> f64 {
        self.to.step_to()
    }
    fn input(&self, t: f64) -> [f64; N_U] {
        let u1 = self.from.input(t);
        let mut u = self.to.input(t);
        let b = self.beta.eval(t);
        if b.iter().all(|v| *v == 0.0) {
            return u;
        }
        // f = f2 + beta (f1 - f2): Leibniz for the k-th derivative.
        for base in [0, 15] {
            for a in 0..3 {
                let d: [f64; 5] =
                    std::array::from_fn(|k| u1[base + 3 * k + a] - u[base + 3 * k + a]);
                for k in 0..5 {
                    let s: f64 = (0..=k).map(|j| BINOM[k][j] * b[j] * d[k - j]).sum();
                    u[base + 3 * k + a] += s;
                }
            }
        }
        u
    }
}

/// Worst margin of one constraint group along a trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupMargin {
    /// The group.
    pub group: Group,
    /// Unit of `margin`.
    pub unit: String,
    /// Smallest distance to the limit over the trajectory (negative: violated).
    pub margin: f64,
    /// Time of the smallest margin [s].
    pub t: f64,
    /// `margin` relative to the size of the group's limit (the torque and
    /// speed limits, m g for forces, the CoP range, 1 rad for joints, the
    /// clearance; `+inf` for a clearance that is only touched at lift-off
    /// and touchdown, where the sole is on the ground by construction).
    pub relative: f64,
}

/// Limits of a trajectory on the SEA robot (motor torque and speed with the
/// SEA model, link torque, contact wrenches, CoP, swing clearance, joints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitCheck {
    /// Worst margin per group.
    pub groups: Vec<GroupMargin>,
    /// Every margin >= 0.
    pub within_limits: bool,
    /// Peak |tau_m| [Nm].
    pub peak_motor_torque: f64,
    /// Peak |thetad| [rad/s].
    pub peak_motor_speed: f64,
    /// Largest stance-sole pose error (left sole away from the origin) [m].
    pub stance_error: f64,
    /// Smallest margin relative to the size of its group's limit (the
    /// torque and speed limits, m g for forces, the CoP range, 1 rad for
    /// joints, the clearance).
    pub min_relative_margin: f64,
}

impl LimitCheck {
    /// The group with the smallest margin relative to its limit (the
    /// margins themselves are in each group's unit, N against m; a
    /// clearance only touched at lift-off and touchdown is never it).
    pub fn worst(&self) -> Option<&GroupMargin> {
        self.groups
            .iter()
            .min_by(|a, b| a.relative.total_cmp(&b.relative))
    }
}

/// Checks `samples` of a trajectory on the SEA robot against the limits of
/// `settings` (the true limits, no optimiser margin).
pub fn check_limits(model: &Model, settings: &GaitSettings, samples: &[Sample]) -> LimitCheck {
    let limits = Limits::new(model, settings);
    let mut groups: Vec<GroupMargin> = Group::ALL
        .iter()
        .map(|&g| GroupMargin {
            group: g,
            unit: g.unit().to_string(),
            margin: f64::INFINITY,
            t: 0.0,
            relative: f64::INFINITY,
        })
        .collect();
    let (mut pt, mut ps, mut stance) = (0.0f64, 0.0f64, 0.0f64);
    for s in samples {
        let swing = s.t > 0.0 && s.t < settings.t_ssp;
        for r in limits.rows(model, Actuation::Sea, s.t, swing, 0.0, 0.0) {
            let v: f64 = r.terms.iter().map(|(o, c)| c * s.out[*o]).sum();
            let mut m = (v - r.lo).min(r.hi - v);
            if r.group == Group::Cop {
                m /= s.out[W + 1].max(1e-9);
            }
            // An unevaluable point (legs out of reach) violates everything.
            let m = if m.is_nan() { f64::NEG_INFINITY } else { m };
            let g = &mut groups[r.group as usize];
            if m < g.margin {
                g.margin = m;
                g.t = s.t;
            }
        }
        pt = s.tau_m.iter().fold(pt, |a, v| a.max(v.abs()));
        ps = s.thetad.iter().fold(ps, |a, v| a.max(v.abs()));
        let y = crate::model::Vec9::from_fn(|i, _| s.out[i]);
        stance = stance.max(model.sole_pose(crate::model::Foot::Left, &y).norm());
    }
    groups.retain(|g| g.margin.is_finite() || g.margin == f64::NEG_INFINITY);
    for g in &mut groups {
        // The swing sole touches the ground at lift-off and touchdown by
        // construction: a clearance margin of 0 there is not a tight limit.
        g.relative = if g.group == Group::Clearance && g.margin >= -1e-9 {
            f64::INFINITY
        } else {
            g.margin / limit_scale(&limits, g.group, model)
        };
    }
    let min_relative_margin = groups
        .iter()
        .map(|g| g.relative)
        .fold(f64::INFINITY, f64::min);
    LimitCheck {
        min_relative_margin,
        within_limits: groups.iter().all(|g| g.margin >= 0.0),
        groups,
        peak_motor_torque: pt,
        peak_motor_speed: ps,
        stance_error: stance,
    }
}
