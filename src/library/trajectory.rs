//! Evaluable step trajectories: one stored or predicted primitive
//! ([`StepTrajectory`]), or a blend of two ([`super::Blend`]).
//!
//! Both give, at any time of the step, the kernel input of the decision
//! curves; the generated chain kernel turns it into y..ydd, the link
//! torques and their derivatives and the contact wrench, and the SEA
//! relations (3)-(4) give theta, thetad and tau_m. Sampling allocates
//! nothing (the controller's tick may call it).
use super::{LibraryError, Task};
use crate::gait::{
    eval_point, motor_side, Coefficients, Curves, GaitSettings, Primitive, Sample, FOOT_Z, N_U,
    TAU, TAUD, TAUDD, YD, YDD,
};
use crate::model::{Model, Vec6, Vec9};
use nalgebra::Vector3;

/// A step trajectory the controller can evaluate at any t in `[0, duration]`
/// (t is clamped into that interval).
pub trait Trajectory {
    /// The robot (SEA data) it is evaluated with.
    fn model(&self) -> &Model;
    /// Step duration `t_ssp + t_dsp` [s].
    fn duration(&self) -> f64;
    /// Single-support duration [s] (touchdown time).
    fn t_ssp(&self) -> f64;
    /// Step length at lift-off (the swing sole starts at `-L_from`) [m].
    fn step_from(&self) -> f64;
    /// Step length at touchdown (the swing sole lands at `L_to`; the trunk
    /// ends `L_to` ahead of the mirrored start of the next step) [m].
    fn step_to(&self) -> f64;
    /// Kernel input `[P, .., P'''', S, .., S'''', alpha, alphad, alphadd]` at t.
    fn input(&self, t: f64) -> [f64; N_U];

    /// Everything at t: kernel outputs, motor side, DSP weight.
    fn sample(&self, t: f64) -> Sample {
        let t = t.clamp(0.0, self.duration());
        let u = self.input(t);
        let out = eval_point(&u);
        let (theta, thetad, tau_m) = motor_side(self.model(), &out);
        Sample {
            t,
            out,
            theta: theta.into(),
            thetad: thetad.into(),
            tau_m: tau_m.into(),
            alpha: u[30],
        }
    }

    /// [`Self::sample`] with named fields.
    fn point(&self, t: f64) -> TrajectoryPoint {
        TrajectoryPoint::from(&self.sample(t))
    }

    /// Samples every `dt` from 0 to the duration (both included).
    fn samples(&self, dt: f64) -> Vec<Sample> {
        let n = (self.duration() / dt).round() as usize;
        (0..=n)
            .map(|k| self.sample((k as f64 * dt).min(self.duration())))
            .collect()
    }
}

/// One time point of a step trajectory, with named fields: what the
/// balancing controller and the SEA cascade consume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint {
    /// Time in the step [s].
    pub t: f64,
    /// Configuration `[x, z, phi, q_lh, q_lk, q_la, q_rh, q_rk, q_ra]` [m, rad].
    pub y: Vec9,
    /// Its velocity.
    pub yd: Vec9,
    /// Its acceleration.
    pub ydd: Vec9,
    /// Link-side joint torques tau [Nm].
    pub tau: Vec6,
    /// d tau / dt [Nm/s].
    pub taud: Vec6,
    /// d^2 tau / dt^2 [Nm/s^2].
    pub taudd: Vec6,
    /// Motor positions theta = q + K^-1 tau (3) [rad].
    pub theta: Vec6,
    /// Motor speeds [rad/s].
    pub thetad: Vec6,
    /// Motor torques tau_m = B thetadd + tau (4) [Nm].
    pub tau_m: Vec6,
    /// Left and right foot wrenches `[f_x, f_z, tau_y]`, each at its own
    /// sole frame, world-aligned [N, N m].
    pub wrench: [Vector3<f64>; 2],
    /// DSP weight alpha of the left foot (9).
    pub alpha: f64,
    /// Swing (right) heel and toe heights [m] (meaningful in the SSP).
    pub swing_heel_toe_z: [f64; 2],
}

impl From<&Sample> for TrajectoryPoint {
    fn from(s: &Sample) -> Self {
        let v9 = |o: usize| Vec9::from_fn(|i, _| s.out[o + i]);
        let v6 = |o: usize| Vec6::from_fn(|i, _| s.out[o + i]);
        let [wl, wr] = s.wrenches();
        TrajectoryPoint {
            t: s.t,
            y: v9(0),
            yd: v9(YD),
            ydd: v9(YDD),
            tau: v6(TAU),
            taud: v6(TAUD),
            taudd: v6(TAUDD),
            theta: Vec6::from(s.theta),
            thetad: Vec6::from(s.thetad),
            tau_m: Vec6::from(s.tau_m),
            wrench: [Vector3::from(wl), Vector3::from(wr)],
            alpha: s.alpha,
            swing_heel_toe_z: [s.out[FOOT_Z], s.out[FOOT_Z + 1]],
        }
    }
}

/// One primitive (stored or predicted) as an evaluable trajectory.
#[derive(Debug, Clone)]
pub struct StepTrajectory {
    task: Task,
    settings: GaitSettings,
    curves: Curves,
    coeffs: Coefficients,
    model: Model,
}

impl StepTrajectory {
    /// From full spline coefficients for `settings` (whose `step_length` is the task's).
    pub fn new(
        model: &Model,
        settings: &GaitSettings,
        task: Task,
        coeffs: Coefficients,
    ) -> Result<Self, LibraryError> {
        let curves = Curves::new(settings)?;
        let (nt, ns) = (curves.trunk().n_coeffs(), curves.swing().n_coeffs());
        if coeffs.trunk.iter().any(|c| c.len() != nt) || coeffs.swing.iter().any(|c| c.len() != ns)
        {
            return Err(LibraryError::Task {
                task: task.label(),
                reason: format!(
                    "its splines do not have {nt} trunk / {ns} swing coefficients as its settings say"
                ),
            });
        }
        Ok(StepTrajectory {
            task,
            settings: settings.clone(),
            curves,
            coeffs,
            model: model.clone(),
        })
    }

    /// From the free parameter vector (after the cyclic projector) for `settings`.
    pub fn from_free(
        model: &Model,
        settings: &GaitSettings,
        task: Task,
        z: &[f64],
    ) -> Result<Self, LibraryError> {
        let curves = Curves::new(settings)?;
        if z.len() != curves.n_free() {
            return Err(LibraryError::Task {
                task: task.label(),
                reason: format!(
                    "{} free parameters, the settings need {}",
                    z.len(),
                    curves.n_free()
                ),
            });
        }
        let coeffs = curves.expand(z);
        Self::new(model, settings, task, coeffs)
    }

    /// From a solved `primitive.json`.
    pub fn from_primitive(model: &Model, p: &Primitive, task: Task) -> Result<Self, LibraryError> {
        Self::new(model, &p.settings, task, p.coefficients())
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }
    /// The settings (timing, grid, limits) of the primitive.
    pub fn settings(&self) -> &GaitSettings {
        &self.settings
    }
    /// The decision curves' splines.
    pub fn curves(&self) -> &Curves {
        &self.curves
    }
    /// The spline coefficients.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coeffs
    }
    /// The free parameter vector (after the projector).
    pub fn free_vector(&self) -> Vec<f64> {
        self.curves.free_of(&self.coeffs)
    }
}

impl Trajectory for StepTrajectory {
    fn model(&self) -> &Model {
        &self.model
    }
    fn duration(&self) -> f64 {
        self.settings.duration()
    }
    fn t_ssp(&self) -> f64 {
        self.settings.t_ssp
    }
    fn step_from(&self) -> f64 {
        self.task.step_length
    }
    fn step_to(&self) -> f64 {
        self.task.step_length
    }
    fn input(&self, t: f64) -> [f64; N_U] {
        self.curves
            .input(&self.coeffs, t.clamp(0.0, self.duration()))
    }
}
