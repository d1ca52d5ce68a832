//! The walking controller behind [`sim::Controller`](crate::sim::controller::Controller):
//! the pattern generator's sample tracked by the balancing controller
//! (18)-(22) with the SEA cascade (30)-(31), the foot-placement heuristic
//! (17) every SSP tick, and a fall detector. Every tick is allocation-free.
use super::fall::{FallDetector, FallState};
use super::pattern::{PatternGenerator, PatternInput, PatternOutput, WalkPhase};
use super::record::{TraceRow, WalkRecord};
use super::replan::{ReplanSettings, ReplanStats};
use crate::control::balance::{
    BalanceController, BalanceSettings, ControlOutput, DesiredSample, SensedState, TaskStiffness,
};
use crate::control::ControlError;
use crate::model::{Foot, Model, Vec6};
use crate::planner::FootPlacement;
use crate::sim::controller::{Controller, Sensed};
use nalgebra::{Matrix3, Vector2, Vector3};
use std::cell::{Cell, RefCell};
use std::rc::Rc;

/// The vertical CoM error the weight estimate integrates is clipped to
/// this \[m\]: the steady error of a ±10 % mass is 6-7 mm, a push's
/// transient dip is larger and must not wind the estimate up.
const WEIGHT_ERROR_CLIP_M: f64 = 0.01;

/// Bounds of the estimated plant-to-model weight ratio `ρ` \[-\]: ±30 %
/// is three times the ±10 % mass mismatch the experiments walk with, so a
/// real mismatch is never clipped, while a run of saturated errors (a
/// fall, a stuck foot) cannot scale gravity and the wrenches without bound.
const WEIGHT_RATIO_BOUNDS: (f64, f64) = (0.7, 1.3);

/// Bound of the reference CoM acceleration handed to the step planner
/// \[m/s²\]: `μ g` with the friction coefficient 0.5 the planner assumes
/// and standard gravity.
const REPLAN_XDD_BOUND: f64 = 0.5 * 9.81;

/// Ticks between rows of the walk record's trace (10 ms at the 1 kHz loop).
const TRACE_EVERY_TICKS: usize = 10;

/// The measured support of a foot is widened by this beyond its outermost
/// touching points \[m\]. Zero: a foot landed on an edge between two
/// points rotated about it with a 10 mm margin (the CoP asked for lay
/// past the edge).
const SUPPORT_MARGIN_M: f64 = 0.0;

/// Below this normal force \[N\] a foot's measured support is not used.
const SUPPORT_MIN_FORCE_N: f64 = 30.0;

/// Settings of [`WalkController`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkSettings {
    /// Apply the foot-placement heuristic (17) during the SSP (default true).
    pub heuristic: bool,
    /// Re-plan with the MPC step planner from the measured CoM state at
    /// every touchdown and on a detected push, and re-base the reference
    /// on the plan (default true; [`StepReplanner`](super::StepReplanner)).
    pub replan: bool,
    /// Settings of the planner coupling.
    pub replan_settings: ReplanSettings,
    /// The heuristic's target is frozen this long before touchdown \[s\]
    /// (default 0.1): a late change could not be reached smoothly.
    pub heuristic_freeze_s: f64,
    /// Largest heuristic adjustment of a step \[m\] (default 0.2).
    pub max_adjust_m: f64,
    /// CoM/trunk stiffness of the balancing controller `[N/m, N/m, N m/rad]`
    /// (diagonal). Default `[1000, 10000, 400]`, close to the designed
    /// `K_CoM,opt` (37) of docs/control.md: the intrinsic stiffness (25) of
    /// the primitive's nearly straight legs (knees 0.25-0.35 rad) is
    /// 2.5e5 N/m vertically, which the 1 kHz loop through the SEA cannot
    /// realise (the robot bounces at 16 Hz with saturated motors).
    pub com_stiffness: [f64; 3],
    /// Swing-sole stiffness `[N/m, N/m, N m/rad]` (diagonal; default
    /// `[3000, 3000, 150]`), fixed for the same reason.
    pub swing_stiffness: [f64; 3],
    /// Integral time of the weight estimate \[s\] (default 4; 0 off): the
    /// vertical CoM error (clipped to ±`WEIGHT_ERROR_CLIP_M`, 10 mm) integrated
    /// into the ratio `ρ` of plant to model weight, which scales the
    /// feedforward gravity and the planned wrenches. Slow against a step
    /// (0.8 s) and a push recovery, so it takes only the steady part (at 1 s
    /// the CoM dip of a push moved `ρ` by ~9 % and halved the mid-SSP
    /// forward push survived). Without it a plant heavier or lighter than the model
    /// walks with the steady height error `Δm g / K_z` (5-6 mm at ±10 %,
    /// which at -10 % straightens the knees into motor saturation and a
    /// fall).
    pub weight_estimate_s: f64,
    /// Hold the heuristic's adjustment while the reference is held
    /// (default true): the error against a stale sample measures how far
    /// the reference froze, not a disturbance.
    pub heuristic_on_valid_reference: bool,
    /// Limit each loaded foot's CoP to the part of its sole the
    /// pressure-sensing sole has seen touching since the foot was loaded
    /// (the union: it only grows while the contact lasts), widened by
    /// `SUPPORT_MARGIN_M` (default false: heel to toe). A foot overhanging
    /// an edge cannot take a CoP over the void, and asking for one rotates
    /// it about the edge. Only growing: a flat foot whose heel lifts
    /// because its CoP moved to the toe keeps its heel in the range.
    pub measured_support: bool,
    /// Damping ratio of the balancing controller's modes (default
    /// [`XI_DEFAULT`](crate::control::damping::XI_DEFAULT), 0.3).
    pub damping_ratio: f64,
    /// Scale of the force distribution's penalty on the trunk residual of
    /// (21) against the CoM's (default 1; `DistributionSettings::slack_scale`).
    pub trunk_priority: f64,
    /// Step adaptation reads the CoM velocity without the angular
    /// momentum's share, `ẋ + L / (m h)` against the nominal primitive's
    /// ([`NominalMomentum`](super::NominalMomentum)): `[heuristic (17),
    /// planner]` (default both false: `ẋ`).
    pub momentum_velocity: [bool; 2],
}

impl WalkSettings {
    /// Step adaptation on or off: the heuristic (17) and the MPC re-plan
    /// together (the experiments' `--no-adaptation`).
    pub fn set_adaptation(&mut self, on: bool) {
        self.heuristic = on;
        self.replan = on;
    }
}

impl Default for WalkSettings {
    fn default() -> Self {
        WalkSettings {
            heuristic: true,
            replan: true,
            replan_settings: ReplanSettings::default(),
            heuristic_freeze_s: 0.1,
            max_adjust_m: 0.2,
            com_stiffness: [1000.0, 10000.0, 400.0],
            swing_stiffness: [3000.0, 3000.0, 150.0],
            weight_estimate_s: 4.0,
            heuristic_on_valid_reference: true,
            measured_support: false,
            damping_ratio: crate::control::damping::XI_DEFAULT,
            trunk_priority: 1.0,
            momentum_velocity: [false; 2],
        }
    }
}

/// What the last tick did (for logs and experiments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkTick {
    /// Pattern output (desired sample, phase, step).
    pub pattern: PatternOutput,
    /// Desired CoM `(x, z)` \[m\].
    pub com_desired: [f64; 2],
    /// Measured CoM `(x, z)` \[m\].
    pub com_measured: [f64; 2],
    /// Heuristic adjustment of the current touchdown target \[m\].
    pub adjust_x: f64,
    /// Fall detector state.
    pub fall: FallState,
}

/// A touchdown as it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// Time \[s\].
    pub t: f64,
    /// Step index.
    pub step: usize,
    /// The foot that touched down.
    pub foot: Foot,
    /// Planned (nominal primitive) touchdown x \[m\].
    pub planned_x: f64,
    /// Target x after the heuristic \[m\].
    pub target_x: f64,
    /// Measured sole x at touchdown \[m\].
    pub measured_x: f64,
    /// Measured CoM x, velocity \[m, m/s\].
    pub com: [f64; 2],
}

/// Walking on one primitive (module doc).
pub struct WalkController {
    model: Model,
    ctl: BalanceController,
    pattern: PatternGenerator,
    heuristic: FootPlacement,
    settings: WalkSettings,
    fall: FallDetector,
    last: Vec6,
    failures: usize,
    reference_failures: usize,
    t0: Option<f64>,
    last_tick: Option<WalkTick>,
    record: Rc<RefCell<WalkRecord>>,
    planner_stats: Rc<Cell<Option<ReplanStats>>>,
    mass: f64,
    /// `sqrt(g / h)` of the planner's point mass \[1/s\].
    omega: f64,
    /// Estimated plant weight over the model's \[-\].
    weight_ratio: f64,
    /// Sole range seen touching since each foot was loaded \[m\].
    support: [Option<[f64; 2]>; 2],
    /// This tick's reference was out of reach and the last one held.
    held: bool,
    /// The balancing controller's last output (diagnosis: requested
    /// torques, wrenches, saturation flags).
    last_control: Option<ControlOutput>,
    /// The nominal primitive's `L(σ)` (when [`WalkSettings::momentum_velocity`] asks).
    momentum: Option<super::NominalMomentum>,
    /// `L / (m h)` of the last sensed state \[m/s\].
    momentum_vx: f64,
}

impl WalkController {
    /// A walking controller (the balancing controller with default settings
    /// and the pattern's contact ramp).
    pub fn new(
        model: &Model,
        mut pattern: PatternGenerator,
        settings: WalkSettings,
    ) -> Result<WalkController, ControlError> {
        if settings.replan {
            pattern
                .enable_replan(model, settings.replan_settings)
                .map_err(|_| ControlError::BadSetting {
                    field: "replan",
                    value: pattern.reference().t_ssp(),
                    reason: "the step planner refused the primitive's timing or CoM height",
                })?;
        }
        let diag = |k: [f64; 3]| {
            TaskStiffness::Fixed(Matrix3::from_diagonal(&Vector3::new(k[0], k[1], k[2])))
        };
        let bs = BalanceSettings {
            ramp_time: pattern.settings().ramp_time,
            com_stiffness: diag(settings.com_stiffness),
            swing_stiffness: diag(settings.swing_stiffness),
            xi: settings.damping_ratio,
            ..BalanceSettings::default()
        };
        let mut bs = bs;
        bs.distribution.slack_scale[2] = settings.trunk_priority;
        let r = pattern.reference();
        let p = pattern.settings();
        let duration =
            p.hold_s + 4.0 * r.t_dsp() + p.steps as f64 * r.duration() + p.rest_blend_s + 60.0;
        // The record ticks with the balancing controller.
        let record = WalkRecord::new(duration, bs.dt, TRACE_EVERY_TICKS, p.steps);
        let record = Rc::new(RefCell::new(record));
        let ctl = BalanceController::new(model, bs)?;
        let heuristic = FootPlacement::new(&crate::planner::PlannerSettings::default());
        let omega = 1.0 / heuristic.b1;
        let momentum = settings
            .momentum_velocity
            .contains(&true)
            .then(|| super::NominalMomentum::new(model, pattern.reference(), 1e-3));
        Ok(WalkController {
            momentum,
            momentum_vx: 0.0,
            planner_stats: Rc::new(Cell::new(None)),
            mass: model.total_mass(),
            omega,
            weight_ratio: 1.0,
            support: [None; 2],
            held: false,
            last_control: None,
            model: model.clone(),
            ctl,
            pattern,
            heuristic,
            settings,
            fall: FallDetector::default(),
            last: Vec6::zeros(),
            failures: 0,
            reference_failures: 0,
            t0: None,
            last_tick: None,
            record,
        })
    }

    /// The pattern generator.
    pub fn pattern(&self) -> &PatternGenerator {
        &self.pattern
    }
    /// The last tick's record.
    pub fn last_tick(&self) -> Option<&WalkTick> {
        self.last_tick.as_ref()
    }
    /// The record (shared: it stays readable after the controller moved
    /// into a simulation).
    pub fn record(&self) -> Rc<RefCell<WalkRecord>> {
        Rc::clone(&self.record)
    }
    /// What the step planner's calls did (shared, like [`Self::record`];
    /// `None` until the first plan, or without re-planning).
    pub fn planner_stats(&self) -> Rc<Cell<Option<ReplanStats>>> {
        Rc::clone(&self.planner_stats)
    }
    /// Ticks the balancing controller refused (non-finite input).
    pub fn failures(&self) -> usize {
        self.failures
    }
    /// Ticks whose reference was non-finite (the last valid one was held).
    pub fn reference_failures(&self) -> usize {
        self.reference_failures
    }
    /// The fall detector.
    pub fn fall(&self) -> &FallDetector {
        &self.fall
    }
    /// The balancing controller's output of the last tick it accepted.
    pub fn last_control(&self) -> Option<&ControlOutput> {
        self.last_control.as_ref()
    }
    /// The balancing controller (diagnosis: its force distribution's last
    /// QPs).
    pub fn balance(&self) -> &BalanceController {
        &self.ctl
    }
    /// Estimated plant weight over the model's (1 until measured).
    pub fn weight_ratio(&self) -> f64 {
        self.weight_ratio
    }

    /// Integrates the clipped vertical CoM error `e_z` (measured - desired) into
    /// the weight ratio `ρ` (PI on the CoM height: `ρ̇ = -K_z e_z / (m g
    /// T_i)`) and applies it to the sample: the base's vertical
    /// acceleration gets `(ρ - 1) g`, which in `M ÿ_d + h` is exactly
    /// gravity scaled by `ρ` for every link (the base z column of `M` is
    /// `Σ m_i J_i,z^T`), and the planned wrenches are scaled by `ρ`.
    fn apply_weight_estimate(&mut self, e_z: f64, d: &mut DesiredSample) {
        let t_i = self.settings.weight_estimate_s;
        if t_i <= 0.0 {
            return;
        }
        let g = self.model.gravity_accel();
        if e_z.is_finite() {
            let k = self.settings.com_stiffness[1] / (self.mass * g * t_i);
            let e = e_z.clamp(-WEIGHT_ERROR_CLIP_M, WEIGHT_ERROR_CLIP_M);
            let dt = self.ctl.settings().dt;
            self.weight_ratio = (self.weight_ratio - dt * k * e)
                .clamp(WEIGHT_RATIO_BOUNDS.0, WEIGHT_RATIO_BOUNDS.1);
        }
        let rho = self.weight_ratio;
        d.ydd[1] += (rho - 1.0) * g;
        for w in d.wrench.iter_mut() {
            *w *= rho;
        }
    }

    /// `(L - L_nominal(σ)) / (m h)` \[m/s\]: the CoM velocity error's
    /// share that is only angular momentum (0 without the table).
    fn momentum_error(&self, sigma: f64) -> f64 {
        match &self.momentum {
            Some(table) => {
                self.momentum_vx
                    - super::momentum_velocity(table.at(sigma), self.mass, self.com_h())
            }
            None => 0.0,
        }
    }

    /// The planner's CoM height `g / ω²` \[m\].
    fn com_h(&self) -> f64 {
        self.model.gravity_accel() / (self.omega * self.omega)
    }

    /// `L / (m h)` at the sensed state, from the momentum the balancing
    /// tick computed (used by the next tick).
    fn note_momentum(&mut self, s: &Sensed, com: &Vector2<f64>) {
        if let (Some(_), Some(o)) = (&self.momentum, &self.last_control) {
            let l = crate::control::capture::momentum_about_com(&o.base_momentum, &s.y, com);
            self.momentum_vx = super::momentum_velocity(l, self.mass, self.com_h());
        }
    }

    /// Narrows each loaded foot's CoP range to its measured contact.
    fn apply_measured_support(&mut self, s: &Sensed) {
        for i in 0..2 {
            let seen = &mut self.support[i];
            match s.contact_extent[i] {
                Some(e) if s.contact_fz[i] > SUPPORT_MIN_FORCE_N => {
                    let u = seen.map_or(e, |o| [o[0].min(e[0]), o[1].max(e[1])]);
                    *seen = Some(u);
                }
                _ => *seen = None,
            }
            let g = self.model.foot_of(Foot::ALL[i]);
            let range = seen.map_or([g.heel, g.toe], |u| {
                [u[0] - SUPPORT_MARGIN_M, u[1] + SUPPORT_MARGIN_M]
            });
            self.ctl.set_support(i, range);
        }
    }

    /// One tick; `tau_m` and the record.
    pub fn step(&mut self, s: &Sensed) -> Vec6 {
        let (soles, out) = self.pattern_sample(s);
        let com_d = self.model.com(&out.desired.y);
        let com_m = self.model.com(&s.y);
        let mut desired = out.desired;
        self.apply_weight_estimate(com_m[1] - com_d[1], &mut desired);
        let jd = self.model.com_jacobian(&out.desired.y) * out.desired.yd;
        let jm = self.model.com_jacobian(&s.y) * s.yd;
        let lag = self.pattern.blend_lag();
        let com = TickCom {
            desired: com_d,
            measured: com_m,
            vx: jm[0],
            err: [com_m[0] - com_d[0] - lag[0], jm[0] - jd[0] - lag[1]],
        };
        let dv = self.momentum_error(out.sigma);
        let [dv_heuristic, dv_plan] = self
            .settings
            .momentum_velocity
            .map(|on| on as u8 as f64 * dv);
        if self.settings.replan {
            self.replan_if_due(&out, &com, &soles, dv_plan);
        }
        let adjust = self.heuristic_adjust(&out, [com.err[0], com.err[1] + dv_heuristic]);
        self.balance_tick(s, &desired);
        self.note_momentum(s, &com_m);
        let fall = self.fall.update(&s.y, &soles, com_m, com_d);
        self.record_tick(s, &out, &soles, &com, adjust, fall);
        self.last_tick = Some(WalkTick {
            pattern: out,
            com_desired: [com_d[0], com_d[1]],
            com_measured: [com_m[0], com_m[1]],
            adjust_x: adjust,
            fall,
        });
        self.last
    }

    /// The measured soles and the pattern's sample at this tick. A reference
    /// the legs cannot reach (non-finite IK, or joint speeds or
    /// accelerations beyond the motors', [`PatternOutput::reached`]): the
    /// last valid sample is held rather than the torque.
    fn pattern_sample(&mut self, s: &Sensed) -> ([Vector3<f64>; 2], PatternOutput) {
        let t0 = *self.t0.get_or_insert(s.t);
        let soles = [
            self.model.sole_pose(Foot::Left, &s.y),
            self.model.sole_pose(Foot::Right, &s.y),
        ];
        let input = PatternInput {
            t: s.t - t0,
            soles,
            contact_fz: s.contact_fz,
            contact_extent: s.contact_extent,
        };
        let mut out = self.pattern.update(&self.model, &input);
        self.held = !out.reached || out.desired.check().is_err();
        if self.held {
            self.reference_failures += 1;
            if let Some(l) = &self.last_tick {
                out.desired = l.pattern.desired;
            }
        }
        (soles, out)
    }

    /// Step planner: at a touchdown, or when the capture-point error
    /// against the plan says the robot was pushed, plan from the measured
    /// CoM state (the new plan applies from the next tick).
    /// `dv`: added to the measured CoM velocity (the angular momentum's share).
    fn replan_if_due(
        &mut self,
        out: &PatternOutput,
        com: &TickCom,
        soles: &[Vector3<f64>; 2],
        dv: f64,
    ) {
        // The reference's CoM acceleration (sum of the planned f_x over m),
        // bounded by what friction allows.
        let xdd = ((out.desired.wrench[0][0] + out.desired.wrench[1][0]) / self.mass)
            .clamp(-REPLAN_XDD_BOUND, REPLAN_XDD_BOUND);
        let cp = com.err[0] + (com.err[1] + dv) / self.omega;
        let push = self.pattern.replanner().is_some_and(|r| {
            let rs = r.settings();
            let phase_ok = !rs.mid_step_dsp_only || out.phase == WalkPhase::Dsp;
            rs.mid_step && phase_ok && cp.abs() > rs.push_threshold_m
        });
        if out.plan_due || push {
            let state = [com.measured[0], com.vx + dv, xdd];
            self.pattern
                .replan(&self.model, state, soles, !out.plan_due);
            if let Some(r) = self.pattern.replanner() {
                self.planner_stats.set(Some(r.stats()));
            }
        }
    }

    /// Heuristic (17): moves the touchdown target with the capture-point
    /// error `err` against the plan during the SSP (until the freeze); the
    /// adjustment in force otherwise.
    fn heuristic_adjust(&mut self, out: &PatternOutput, err: [f64; 2]) -> f64 {
        let t_ssp = self.pattern.reference().t_ssp();
        let stale = self.held && self.settings.heuristic_on_valid_reference;
        if self.settings.heuristic
            && !stale
            && out.phase == WalkPhase::Ssp
            && out.sigma < t_ssp - self.settings.heuristic_freeze_s
        {
            let planned = self.pattern.nominal_touchdown_x() + self.pattern.plan_adjust();
            let stance_x = self.pattern.frame().origin[0];
            let target = self.heuristic.target(planned, stance_x, err);
            let max = self.settings.max_adjust_m;
            let adjust = (target - planned).clamp(-max, max);
            self.pattern.set_step_adjust(adjust, 0.0);
            adjust
        } else if let Some(l) = &self.last_tick {
            l.adjust_x
        } else {
            0.0
        }
    }

    /// The balancing controller's tick; a refused tick keeps the last torque.
    fn balance_tick(&mut self, s: &Sensed, desired: &DesiredSample) {
        let sensed = SensedState {
            y: s.y,
            yd: s.yd,
            theta: s.theta,
            thetad: s.thetad,
        };
        if self.settings.measured_support {
            self.apply_measured_support(s);
        }
        match self.ctl.tick(&sensed, desired) {
            Ok(o) => {
                self.last = o.tau_m;
                self.last_control = Some(o);
            }
            Err(_) => self.failures += 1,
        }
    }

    /// Adds this tick to the record: the touchdown, the walking steps'
    /// CoT and tracking figures, the first fall and the decimated trace.
    fn record_tick(
        &mut self,
        s: &Sensed,
        out: &PatternOutput,
        soles: &[Vector3<f64>; 2],
        com: &TickCom,
        adjust: f64,
        fall: FallState,
    ) {
        let mut rec = self.record.borrow_mut();
        if out.touchdown {
            let foot = self.pattern.stance().other();
            let planned_x = self.pattern.nominal_touchdown_x();
            let touchdown = Touchdown {
                t: s.t,
                step: out.step,
                foot,
                planned_x,
                target_x: planned_x + self.pattern.plan_adjust() + adjust,
                measured_x: soles[foot.index()].x,
                com: [com.measured[0], com.vx],
            };
            WalkRecord::push_bounded(&mut rec.touchdowns, touchdown);
        }
        if matches!(out.phase, WalkPhase::Ssp | WalkPhase::Dsp) {
            if out.new_step && out.step == 1 {
                rec.cot_span[0] = Some(com.measured[0]);
            }
            let qd: Vec6 = s.yd.fixed_rows::<6>(3).into();
            rec.cot
                .add(self.ctl.settings().dt, &qd, &s.tau, &s.thetad, &self.last);
            rec.add_walking_tick(com.measured, com.desired);
        }
        rec.max_pitch = rec.max_pitch.max(s.y[2].abs());
        if fall.is_fall() && rec.detector.is_none() {
            rec.detector = Some((s.t, fall));
        }
        if rec.ticks % rec.trace_every == 0 {
            let row = TraceRow {
                t: s.t,
                phase: out.phase,
                step: out.step,
                com_desired: [com.desired[0], com.desired[1]],
                com_measured: [com.measured[0], com.measured[1]],
                com_vx: com.vx,
                pitch: [out.desired.y[2], s.y[2]],
                adjust_x: adjust,
                reach: if self.held {
                    [-1.0; 2]
                } else {
                    self.pattern.reach_scale()
                },
            };
            WalkRecord::push_bounded(&mut rec.trace, row);
        }
        rec.ticks += 1;
    }
}

/// The CoM figures one tick computes once and its steps share.
struct TickCom {
    /// Desired CoM `(x, z)` \[m\].
    desired: Vector2<f64>,
    /// Measured CoM `(x, z)` \[m\].
    measured: Vector2<f64>,
    /// Measured CoM x velocity \[m/s\].
    vx: f64,
    /// CoM x error `[e, ė]` against the plan (the blend lag taken out).
    err: [f64; 2],
}

impl Controller for WalkController {
    fn name(&self) -> &str {
        "walk"
    }
    fn tick(&mut self, sensed: &Sensed) -> Vec6 {
        self.step(sensed)
    }
}
