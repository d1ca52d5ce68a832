//! The pattern generator: turns a primitive into a walk, tick by tick.
//!
//! Timeline (Fig. 8 of the paper: start, cyclic steps, stop):
//!
//! 1. **stand**: at rest in the primitive's touchdown posture (rear foot =
//!    first stance foot at the origin, front foot `L` ahead), both feet
//!    balancing, the static wrench split;
//! 2. **start**: the primitive's double support, time-warped: primitive
//!    time `σ` runs from `t_ssp` to the step's end with `σ̇` rising from 0
//!    to 1 along the C⁴ smooth step over `2 t_dsp`, so the robot leaves rest
//!    smoothly and arrives on the cyclic gait with the primitive's own
//!    velocity; the planned wrenches blend from the static split to the
//!    primitive's by `σ̇`;
//! 3. **walk**: steps mirrored left/right; each step is placed at its stance
//!    sole as *measured* at the end of the previous step, and the jump this
//!    would cause in the reference is taken out by a trunk and swing-sole
//!    offset that ramps to zero over the next SSP (C⁴). The swing foot's
//!    touchdown target moves with the foot-placement heuristic (17) and the
//!    step planner (set by [`PatternGenerator::set_step_adjust`]);
//! 4. **stop**: the last step's double support time-warped with `σ̇` falling
//!    from 1 to 0 over `2 t_dsp`, then rest with the wrenches blending back
//!    to the static split.
//!
//! Contact modes follow the plan with the balancing controller's ramp
//! (`ramp_time`): the swing foot switches to balancing at touchdown — early
//! when the measured normal force says it already touched — and the rear
//! foot switches to interaction `ramp_time` before lift-off, so its weight
//! reaches zero exactly at lift-off, and only if the other foot carries load.
use super::ramp::{smooth_step, Ramp};
use super::reference::{largest_reached, RefSample, StepFrame, StepReference, Warp};
use super::replan::{ReplanInput, ReplanSettings, StepReplanner, SwingRetarget};
use super::sequence::StepSequence;
use super::swing::SwingLift;
use crate::control::balance::DesiredSample;
use crate::gait::N_END;
use crate::model::{Foot, Model, Vec9};
use crate::planner::{Phase, PlannerError, PlannerSettings};
use crate::sim::controller::static_balance;
use nalgebra::Vector3;
use serde::Serialize;

/// A sole held at an early contact is pressed this far into the ground
/// it met \[m\], so that it stays in contact until the planned touchdown.
const PRESS_M: f64 = 0.005;

/// Deepest reach below the planned touchdown \[m\]
/// (`PatternSettings::reach_down_speed`): the see-saw's step down off the
/// tipped plank is its 50 mm thickness; a foot that has found nothing by
/// then touches down where it is.
const REACH_DEPTH_MAX_M: f64 = 0.1;

/// Largest reach drop of the trunk \[m\] (the primitive's CoM walks at
/// about 0.975 m).
const DROP_MAX_M: f64 = 0.05;

/// Added to the least drop that reaches \[m\]: the least one leaves the
/// knee at the edge of the joint bounds (traced: stance-leg accelerations
/// pinned at the bound tick after tick, motor torques chattering at
/// ±400 N m).
const DROP_MARGIN_M: f64 = 0.01;

/// Rate at which a reach drop recovers when no longer needed \[m/s\]:
/// slow against a step, so the trunk rises back gently.
const DROP_RECOVERY_M_S: f64 = 0.05;

/// Where the walk is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WalkPhase {
    /// Standing before the start.
    Stand,
    /// The start transition (double support, speeding up).
    Start,
    /// Single support of a step.
    Ssp,
    /// Double support of a step.
    Dsp,
    /// The stop transition (double support, slowing down).
    Stop,
    /// Standing after the stop.
    Stopped,
}

/// Settings of [`PatternGenerator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PatternSettings {
    /// Standing time before the start \[s\] (default 0.3).
    pub hold_s: f64,
    /// Number of steps walked after the start transition (default 20).
    pub steps: usize,
    /// Contact-mode ramp of the balancing controller \[s\] (default 0.05).
    pub ramp_time: f64,
    /// Measured normal force above which a foot counts as touched down \[N\]
    /// (default 60, about a tenth of the weight).
    pub touchdown_force_n: f64,
    /// Earliest touchdown accepted, as a fraction of the SSP (default 0.6).
    pub early_touchdown_fraction: f64,
    /// An early touchdown counts only with the swing sole this close to
    /// its target \[m\] (default infinite: anywhere; on ground nobody
    /// modelled, contact short of the target is a stub).
    pub touchdown_window_m: f64,
    /// Standing time after the stop over which the wrenches return to the
    /// static split \[s\] (default 0.5).
    pub rest_blend_s: f64,
    /// Extra swing height at mid-swing \[m\] (default 0; the see-saw
    /// experiment lifts the feet over what nobody modelled).
    pub swing_lift_m: f64,
    /// Descent of the swing lift as a fraction of the SSP (default 0: a
    /// C⁴ bump peaking at mid-swing; > 0: the clearance shape of
    /// [`SwingLift`], up over `swing_rise`, held, down over this last part).
    pub swing_fall: f64,
    /// Rise of the clearance shape as a fraction of the SSP (default 0.5).
    pub swing_rise: f64,
    /// An early contact near the target is held until the planned
    /// touchdown instead of switching the foot to balancing there (default
    /// false). With a swing lift the sole is held where it met the ground,
    /// pressed `PRESS_M` into it. Switched at the contact, a foot landing
    /// early on ground nobody modelled gets the primitive's load share of a
    /// swing foot, about none, until `t_ssp`: it floats in balancing mode,
    /// bounces off and drifts back.
    pub hold_early_contact: bool,
    /// On an early touchdown, start the load transfer to the landed foot
    /// there instead of at `t_ssp` (default false; the push experiment's
    /// step adaptation switches it on,
    /// [`set_push_adaptation`](super::experiment::set_push_adaptation)).
    pub early_load_transfer: bool,
    /// A sample out of the legs' reach even without the plan's trunk
    /// offset is taken with the step's other offsets cut toward the
    /// primitive ([`StepReference::toward_primitive`]) instead of holding
    /// the last sample (default true). Traced after a 12 N s backward push
    /// in the DSP: held for 0.2 s from the lift-off of the sixth step, the
    /// stance leg folded and the hip fell; with the cut the reference is
    /// no longer held but the stance leg folds all the same. Since a
    /// nearly straight knee is out of reach too
    /// ([`RefSample::is_reached`](super::reference::RefSample::is_reached)),
    /// the cut helps or is neutral in every experiment measured: quick push
    /// scan mid-SSP forward and DSP backward with adaptation +2 N s, flat
    /// and quick mismatch unchanged, see-saw mean largest CoM x 0.86 -> 0.96 m.
    pub reach_base_cut: bool,
    /// Part of the SSP over which the continuity offset takes the trunk
    /// down after a step down (default 1: the whole SSP, as every other
    /// offset; the see-saw experiment's is 0.6). Traced on the tipped see-saw: a foot landing 15-20 mm
    /// lower at the end of the DSP left the trunk that much above the
    /// primitive into the SSP, and the new stance knee went straight onto
    /// its stop (the primitive's stance knee has millimetres of reserve at
    /// mid-stance). See-saw, 8 start positions, mean largest CoM x: 1.05 m
    /// over the whole SSP; 0.8 / 0.7 / 0.6 / 0.5 / 0.4 / 0.3 of it: 1.17 /
    /// 1.49 / 1.60 / 1.27 / 1.46 / 1.16 m. Not the default: at 0.6 for
    /// every walk flat and mismatch are unchanged, but the quick push scan
    /// moves (mid-SSP forward balancing / adapted 4 / 16 -> 8 / 12 N s, DSP
    /// backward balancing 14 -> 10).
    pub step_down_fraction: f64,
    /// A swing foot that carries no load at the planned touchdown reaches
    /// on down for the ground at this speed \[m/s\], the trunk with it,
    /// and touches down when loaded (or `REACH_DEPTH_MAX_M` down, or at
    /// the step's last `ramp_time`) (default 0: it touches down at `t_ssp`
    /// wherever it is; [`SwingLift`]).
    pub reach_down_speed: f64,
}

impl Default for PatternSettings {
    fn default() -> Self {
        PatternSettings {
            hold_s: 0.3,
            steps: 20,
            ramp_time: 0.05,
            touchdown_force_n: 60.0,
            early_touchdown_fraction: 0.6,
            touchdown_window_m: f64::INFINITY,
            rest_blend_s: 0.5,
            swing_lift_m: 0.0,
            swing_fall: 0.0,
            swing_rise: 0.5,
            hold_early_contact: false,
            early_load_transfer: false,
            reach_base_cut: true,
            step_down_fraction: 1.0,
            reach_down_speed: 0.0,
        }
    }
}

/// What the generator measures each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternInput {
    /// Time since the controller started \[s\].
    pub t: f64,
    /// Measured sole poses `(x, z, φ)` (left, right).
    pub soles: [Vector3<f64>; 2],
    /// Measured normal force per foot \[N\] (left, right).
    pub contact_fz: [f64; 2],
    /// The part of each sole that touches (`Sensed::contact_extent`).
    pub contact_extent: [Option<[f64; 2]>; 2],
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternOutput {
    /// The sample for the balancing controller.
    pub desired: DesiredSample,
    /// Phase.
    pub phase: WalkPhase,
    /// Index of the current step (0 = the start transition).
    pub step: usize,
    /// Primitive time `σ` in the current step \[s\].
    pub sigma: f64,
    /// A touchdown was registered in this tick (the swing foot entered balancing).
    pub touchdown: bool,
    /// A new step began in this tick (its frame is [`PatternGenerator::frame`]).
    pub new_step: bool,
    /// The touchdown's plan is due in this tick (at the touchdown).
    pub plan_due: bool,
    /// The sample is within the legs' reach and the joint bounds
    /// ([`StepReference::reached`]); otherwise the controller holds the
    /// last one.
    pub reached: bool,
}

/// State of the current step.
#[derive(Debug, Clone, Copy)]
struct StepState {
    index: usize,
    frame: StepFrame,
    /// Real time the step began \[s\].
    t0: f64,
    touched: bool,
    /// An early contact is held until the planned touchdown.
    held: bool,
    /// Time of touchdown in primitive time \[s\].
    t_touch: f64,
    /// The touchdown's plan was made.
    planned: bool,
}

/// Builds the reference of a walk from one primitive (module doc).
#[derive(Debug, Clone)]
pub struct PatternGenerator {
    reference: StepReference,
    settings: PatternSettings,
    origin: [f64; 2],
    step: StepState,
    /// Touchdown target adjustment `(x, z)` of the current swing foot \[m\].
    adjust: [f64; 2],
    static_wrench: [[Vector3<f64>; 2]; 2],
    t_stop: Option<f64>,
    phase: WalkPhase,
    /// The step planner coupling (None: the primitive alone).
    replan: Option<StepReplanner>,
    /// CoM x moved per metre of trunk x offset (feet fixed) \[-\].
    com_per_trunk: f64,
    /// Planned foothold difference of the current swing foot, re-targeted
    /// smoothly \[m\].
    swing_plan: SwingRetarget,
    /// Planned foothold difference for the next step \[m\].
    next_plan: f64,
    /// Primitive time of the last update \[s\].
    last_sigma: f64,
    /// The part of the plan's trunk x offset left out of the last sample
    /// because the legs could not reach it \[m, trunk units\].
    reach_deficit: f64,
    /// Samples whose trunk offset was cut to the legs' reach.
    reach_bounded: usize,
    /// Fractions the last sample reached of the plan's trunk offset and
    /// of the step's other offsets \[-\].
    reach_scale: [f64; 2],
    /// The last sample is reached ([`StepReference::reached`]).
    reached: bool,
    /// Reach drop of the trunk \[m\] and the time it was set \[s\].
    drop: [f64; 2],
    /// The step tasks and the primitive per step (None: primitive 0 alone).
    sequence: Option<StepSequence>,
    /// Commanded step length of the current step minus its primitive's
    /// \[m\]: a swing-sole offset under the planner's foothold difference.
    choice_offset: f64,
}

impl PatternGenerator {
    /// A generator whose first stance (left) sole stands at `origin` `(x, z)`.
    pub fn new(
        model: &Model,
        reference: StepReference,
        settings: PatternSettings,
        origin: [f64; 2],
    ) -> PatternGenerator {
        // The motors' speed limit, and the acceleration the lightest motor
        // still has torque for while its link carries the largest torque:
        // a reference beyond either is not reached.
        let sea = model.sea();
        let b_min = (0..6).map(|j| sea.B[(j, j)]).fold(f64::INFINITY, f64::min);
        let spare = (sea.tau_m_max - sea.tau_max).max(0.25 * sea.tau_m_max);
        let reference = reference.with_joint_bounds(sea.thetad_max, spare / b_min);
        let frame = StepFrame::nominal(Foot::Left, origin);
        let t_ssp0 = reference.t_ssp();
        let mut g = PatternGenerator {
            step: StepState {
                index: 0,
                frame,
                t0: settings.hold_s,
                touched: true,
                held: false,
                t_touch: reference.t_ssp(),
                planned: true,
            },
            reference,
            settings,
            origin,
            adjust: [0.0; 2],
            static_wrench: [[Vector3::zeros(); 2]; 2],
            t_stop: None,
            phase: WalkPhase::Stand,
            replan: None,
            com_per_trunk: 1.0,
            swing_plan: SwingRetarget::new(t_ssp0),
            next_plan: 0.0,
            last_sigma: 0.0,
            reach_deficit: 0.0,
            reach_bounded: 0,
            reach_scale: [1.0; 2],
            reached: true,
            drop: [0.0; 2],
            sequence: None,
            choice_offset: 0.0,
        };
        let y0 = g.initial_posture();
        g.static_wrench[0] = static_balance(model, &y0).1;
        // CoM x per trunk x offset at mid-SSP (feet fixed): the trunk offset
        // that moves the CoM by the planned difference.
        let mut f = StepFrame::nominal(Foot::Left, origin);
        let t_mid = [0.5 * g.reference.t_ssp(), 0.0, 0.0];
        let c0 = model.com(&g.reference.sample(&f, t_mid).y)[0];
        f.trunk_extra[0] = 0.01;
        let c1 = model.com(&g.reference.sample(&f, t_mid).y)[0];
        let r = (c1 - c0) / 0.01;
        if r.is_finite() && r > 0.2 {
            g.com_per_trunk = r;
        }
        g
    }

    /// Couples the MPC step planner ([`StepReplanner`](super::StepReplanner)): from now on
    /// [`Self::replan`] re-bases the reference on plans from the measured
    /// CoM state. The planner gets the primitive's timing, speed and CoM
    /// height.
    pub fn enable_replan(
        &mut self,
        model: &Model,
        settings: ReplanSettings,
    ) -> Result<(), PlannerError> {
        let r = &self.reference;
        let mut ps = PlannerSettings::for_model(model);
        ps.t_ssp = r.t_ssp();
        ps.t_dsp = r.t_dsp();
        let f = StepFrame::nominal(Foot::Left, [0.0, 0.0]);
        let y = r.sample(&f, [0.5 * r.t_ssp(), 0.0, 0.0]).y;
        ps.com_height = model.com(&y)[1];
        let v_des = r.step_length() / r.duration();
        self.replan = Some(StepReplanner::new(ps, settings, v_des)?);
        Ok(())
    }

    /// Walks the step tasks of `sequence` (a primitive of the reference
    /// chosen per step and blended into inside the SSP) instead of
    /// primitive 0 alone; set before the walk starts.
    pub fn set_sequence(&mut self, sequence: StepSequence) {
        self.sequence = Some(sequence);
    }

    /// The step tasks, when walking a sequence.
    pub fn sequence(&self) -> Option<&StepSequence> {
        self.sequence.as_ref()
    }

    /// The planner coupling, when enabled.
    pub fn replanner(&self) -> Option<&StepReplanner> {
        self.replan.as_ref()
    }

    /// CoM x moved per metre of trunk x offset \[-\].
    pub fn com_per_trunk(&self) -> f64 {
        self.com_per_trunk
    }

    /// Planned foothold difference of the current swing foot (the target
    /// of its blend) \[m\].
    pub fn plan_adjust(&self) -> f64 {
        self.swing_plan.target()
    }

    /// The part of a CoM error `[e, ė]` that is only the blend toward the
    /// current plan (the reference is on its way there): subtract it to
    /// measure the error against the plan.
    pub fn blend_lag(&self) -> [f64; 2] {
        match &self.replan {
            Some(rp) if self.walking() => {
                let t = self.step.t0 + self.last_sigma;
                let c = rp.target(t);
                let o = rp.offset(t);
                [c[0] - o[0], c[1] - o[1]]
            }
            _ => [0.0; 2],
        }
    }

    fn walking(&self) -> bool {
        self.step.index > 0 && matches!(self.phase, WalkPhase::Ssp | WalkPhase::Dsp)
    }

    /// Plans from the measured CoM state `[x, ẋ, ẍ]` with the measured
    /// soles (at a touchdown, or on a detected push when `push`): the new
    /// plan's CoM difference blends into the trunk reference and its
    /// foothold difference moves the swing target (SSP) or the next
    /// step's (DSP). False when no plan was made (not walking, the last
    /// step, too close to touchdown, or no usable plan).
    pub fn replan(
        &mut self,
        model: &Model,
        com: [f64; 3],
        soles: &[Vector3<f64>; 2],
        push: bool,
    ) -> bool {
        if !self.walking() || self.step.index >= self.settings.steps || self.t_stop.is_some() {
            return false;
        }
        let Some(rp) = self.replan.as_mut() else {
            return false;
        };
        let r = &self.reference;
        let f = self.step.frame;
        let (t_ssp, t_dsp) = (r.t_ssp(), r.t_dsp());
        let (l_off, l_on) = (r.lift_off_length(&f), r.landing_length(&f));
        let sigma = self.last_sigma;
        let t = self.step.t0 + sigma;
        if push && !rp.may_plan(t) {
            return false;
        }
        let st = f.stance.index();
        let o = f.origin[0];
        let (phase, t_in, measured, nominal) = if self.step.touched {
            let t_in = (sigma - t_ssp).clamp(0.0, t_dsp - 1e-6);
            (
                Phase::Dsp,
                t_in,
                [soles[1 - st].x, soles[st].x],
                [o + l_on, o],
            )
        } else {
            if sigma > t_ssp - rp.settings().freeze_s {
                return false;
            }
            (Phase::Ssp, sigma, [soles[st].x, o - l_off], [o, o - l_off])
        };
        let [p_off, p_on] = f.primitives;
        let nf = StepFrame::nominal(f.stance, f.origin).blending(p_off, p_on);
        let ns = r.sample(&nf, [sigma, 1.0, 0.0]);
        let m = model.total_mass();
        let com_n = [
            model.com(&ns.y)[0],
            (model.com_jacobian(&ns.y) * ns.yd)[0],
            (ns.wrench[0][0] + ns.wrench[1][0]) / m,
        ];
        let input = ReplanInput {
            t,
            phase,
            t_in_phase: t_in,
            com_measured: com,
            com_nominal: com_n,
            soles_measured: measured,
            soles_nominal: nominal,
            push,
        };
        let Some(foothold) = rp.plan(&input) else {
            return false;
        };
        if phase == Phase::Ssp {
            self.swing_plan
                .retarget(sigma, self.choice_offset + foothold);
        } else {
            // The next step is anchored at the measured front sole, so its
            // target moves by the difference of the planned steps, not of
            // the world footholds.
            self.next_plan = foothold - (measured[0] - nominal[0]);
        }
        true
    }

    /// The plan's trunk and swing-sole x offsets (derivatives 0..4) at
    /// primitive time `sigma` of the current step.
    fn plan_offsets(&self, sigma: f64) -> ([f64; N_END], [f64; N_END]) {
        let Some(rp) = &self.replan else {
            return ([0.0; N_END], [0.0; N_END]);
        };
        if self.step.index == 0 {
            return ([0.0; N_END], [0.0; N_END]);
        }
        let t = self.step.t0 + sigma;
        let mut trunk = rp.offset(t);
        for v in trunk.iter_mut() {
            *v /= self.com_per_trunk;
        }
        (trunk, self.swing_plan.derivs(sigma))
    }

    /// The standing posture the walk starts from (place the robot here).
    pub fn initial_posture(&self) -> Vec9 {
        let f = StepFrame::nominal(Foot::Left, self.origin);
        self.reference
            .sample(&f, [self.reference.t_ssp(), 0.0, 0.0])
            .y
    }

    /// The primitive.
    pub fn reference(&self) -> &StepReference {
        &self.reference
    }
    /// The settings.
    pub fn settings(&self) -> &PatternSettings {
        &self.settings
    }
    /// The current step's frame.
    pub fn frame(&self) -> &StepFrame {
        &self.step.frame
    }
    /// Current phase.
    pub fn phase(&self) -> WalkPhase {
        self.phase
    }
    /// The current step's stance foot.
    pub fn stance(&self) -> Foot {
        self.step.frame.stance
    }
    /// Nominal touchdown x of the current swing foot \[m\] (its landing
    /// primitive's, without adjustment).
    pub fn nominal_touchdown_x(&self) -> f64 {
        self.step.frame.origin[0] + self.reference.landing_length(&self.step.frame)
    }

    /// Whether a swing sole at `x` is within the touchdown window of its
    /// target: contact farther away is a stub, not a landing.
    fn near_target(&self, x: f64) -> bool {
        let target = self.nominal_touchdown_x() + self.plan_adjust() + self.adjust[0];
        (x - target).abs() <= self.settings.touchdown_window_m
    }

    /// Moves the current swing foot's touchdown target by `(dx, dz)` \[m\]
    /// relative to the primitive (heuristic (17), step planner); takes
    /// effect through the swing-sole offset, which reaches it at touchdown.
    pub fn set_step_adjust(&mut self, dx: f64, dz: f64) {
        self.adjust = [dx, dz];
    }

    /// Advances to time `input.t` and returns the desired sample.
    pub fn update(&mut self, model: &Model, input: &PatternInput) -> PatternOutput {
        let new_step = self.advance_step(model, input);
        let (warp, phase, blend) = self.warp_at(input.t);
        // Swing target of this step (the heuristic may move it every tick).
        if self.step.index > 0 && !self.step.touched {
            let sw = &mut self.step.frame.swing;
            sw[0].to = self.adjust[0];
            sw[1].to = self.adjust[1];
        }
        let sigma = warp[0];
        let (trunk_extra, swing_extra) = self.plan_offsets(sigma);
        self.step.frame.trunk_extra = trunk_extra;
        self.step.frame.swing_extra = swing_extra;
        self.last_sigma = sigma;
        let rs = self.reachable_sample(warp, input.t);
        let (contact, touchdown) = self.contacts(phase, sigma, input);
        if touchdown {
            self.land_swing(model, input, sigma, &rs, 0.0);
        } else if self.step.held {
            self.land_swing(model, input, sigma, &rs, -PRESS_M);
        }
        let plan_due = self.plan_due(touchdown);
        let wrench = self.blended_wrench(phase, blend, &rs);
        if self.phase != WalkPhase::Stop && phase == WalkPhase::Stop {
            self.freeze_rest_wrench(model);
        }
        self.phase = phase;
        PatternOutput {
            desired: DesiredSample {
                y: rs.y,
                yd: rs.yd,
                ydd: rs.ydd,
                wrench,
                contact,
            },
            phase,
            step: self.step.index,
            sigma,
            touchdown,
            new_step,
            plan_due,
            reached: self.reached,
        }
    }

    /// Whether the touchdown's plan is due (once per step; `touchdown`: the
    /// swing foot landed in this tick).
    fn plan_due(&mut self, touchdown: bool) -> bool {
        let due = self.step.touched && !self.step.planned && touchdown;
        if due {
            self.step.planned = true;
        }
        due
    }

    /// A touchdown (or a held early contact) with a swing lift: the lift
    /// holds the landed sole where it touched, `press` higher (`rs`, this
    /// tick's sample, says where the reference had it); the first call counts.
    fn land_swing(
        &mut self,
        model: &Model,
        input: &PatternInput,
        sigma: f64,
        rs: &RefSample,
        press: f64,
    ) {
        let lift = &self.step.frame.swing_lift;
        if lift.height > 0.0 || lift.reach_speed > 0.0 {
            let foot = self.step.frame.stance.other();
            let dz = input.soles[foot.index()].y - model.sole_pose(foot, &rs.y).y + press;
            let t_ssp = self.reference.t_ssp();
            self.step.frame.swing_lift.land(sigma, t_ssp, dz);
        }
    }

    /// Samples so far whose plan trunk offset was cut to the legs' reach.
    pub fn reach_bounded(&self) -> usize {
        self.reach_bounded
    }
    /// Fractions the last sample reached of the plan's trunk offset and of
    /// the step's other offsets \[-\] (both 1 when nothing was cut).
    pub fn reach_scale(&self) -> [f64; 2] {
        self.reach_scale
    }

    /// The sample at `warp` with the plan's trunk offset cut to the legs'
    /// reach ([`StepReference::reachable_sample`]): late in a DSP after a
    /// push the rear leg cannot follow a trunk 5-6 cm ahead with its sole
    /// flat, and holding the last valid sample froze the reference and made
    /// it jump at the next step. The cut part is carried into the next
    /// step's continuity offset.
    fn reachable_sample(&mut self, warp: Warp, t: f64) -> RefSample {
        let full = self.step.frame.trunk_extra[0];
        let d0 = (self.drop[0] - DROP_RECOVERY_M_S * (t - self.drop[1]).max(0.0)).max(0.0);
        let rate = if d0 > 0.0 { -DROP_RECOVERY_M_S } else { 0.0 };
        self.step.frame.trunk_drop = [d0, rate];
        self.drop = [d0, t];
        let (mut rs, mut scale) = self.reference.reachable_sample(&mut self.step.frame, warp);
        if !self.reference.reached(&rs) {
            if let Some(s) = self.lowered_sample(warp, d0, t) {
                (rs, scale) = (s, 1.0);
            }
        }
        let mut base = 1.0;
        if !self.reference.reached(&rs) && self.settings.reach_base_cut {
            if let Some((s, b)) = self.reference.toward_primitive(&self.step.frame, warp) {
                (rs, scale, base) = (s, 0.0, b);
            }
        }
        self.reach_deficit = full * (1.0 - scale);
        self.reach_scale = [scale, base];
        self.reached = self.reference.reached(&rs);
        if scale < 1.0 {
            self.reach_bounded += 1;
        }
        rs
    }

    /// The sample with the trunk lowered by the least drop in `(d0,
    /// DROP_MAX_M]` (to 1/256 of the interval, by bisection) that brings it
    /// within reach, keeping the plan's full trunk x offset (the frame's
    /// `trunk_extra`); `None` (frame unchanged) when even `DROP_MAX_M` does
    /// not. The primitive walks on nearly straight knees, so the leg that
    /// leaves its reach is an over-stretched one: traced after a 12 N s
    /// backward push, the new step's reference was out of reach from its
    /// first tick and held for 0.23 s while the robot tipped backward.
    fn lowered_sample(&mut self, warp: Warp, d0: f64, t: f64) -> Option<RefSample> {
        let frame = self.step.frame;
        let at = |d: f64| {
            let mut f = frame;
            f.trunk_drop = [d, 0.0];
            self.reference.sample(&f, warp)
        };
        let best = at(DROP_MAX_M);
        if !self.reference.reached(&best) {
            return None;
        }
        let reached = |s: &RefSample| self.reference.reached(s);
        let (best, hi) = largest_reached(&at, reached, best, [DROP_MAX_M, d0]);
        // The least drop puts the knee at the edge of the bounds; a margin
        // keeps it off the edge.
        let d = (hi + DROP_MARGIN_M).min(DROP_MAX_M);
        let s = at(d);
        let (d, best) = if self.reference.reached(&s) {
            (d, s)
        } else {
            (hi, best)
        };
        self.step.frame.trunk_drop = [d, 0.0];
        self.drop = [d, t];
        Some(best)
    }

    /// Step transitions: the start ends after `2 t_dsp`, a step after the
    /// primitive's duration (none once stopping). True when a new step began.
    fn advance_step(&mut self, model: &Model, input: &PatternInput) -> bool {
        let t = input.t;
        let t_warp = 2.0 * self.reference.t_dsp();
        let t_end = self.reference.duration();
        if self.step.index == 0 {
            if t >= self.step.t0 + t_warp {
                self.next_step(model, input, self.step.t0 + t_warp);
                return true;
            }
        } else if self.t_stop.is_none() && t - self.step.t0 >= t_end {
            let t0 = self.step.t0 + t_end;
            self.next_step(model, input, t0);
            return true;
        }
        false
    }

    /// Primitive time and warp `[σ, σ̇, σ̈]` at time `t`, the phase, and the
    /// blend of the planned wrenches against the static split (1: planned).
    /// Starts the stop at the last step's touchdown.
    fn warp_at(&mut self, t: f64) -> (Warp, WalkPhase, f64) {
        let r = &self.reference;
        let (t_ssp, t_end) = (r.t_ssp(), r.duration());
        let t_warp = 2.0 * r.t_dsp();
        if self.step.index == 0 {
            let tau = t - self.step.t0;
            if tau < 0.0 {
                return ([t_ssp, 0.0, 0.0], WalkPhase::Stand, 0.0);
            }
            let s = tau / t_warp;
            let sigma = t_ssp + t_warp * integral_smooth_step(s);
            return (
                [sigma, smooth_step(s, 0), smooth_step(s, 1) / t_warp],
                WalkPhase::Start,
                smooth_step(s, 0),
            );
        }
        if let Some(ts) = self.t_stop {
            let tau = t - ts;
            let s = tau / t_warp;
            if s < 1.0 {
                let sigma = t_ssp + t_warp * (s.max(0.0) - integral_smooth_step(s));
                return (
                    [sigma, 1.0 - smooth_step(s, 0), -smooth_step(s, 1) / t_warp],
                    WalkPhase::Stop,
                    1.0 - smooth_step(s, 0),
                );
            }
            let rest = (tau - t_warp) / self.settings.rest_blend_s;
            return (
                [t_end, 0.0, 0.0],
                WalkPhase::Stopped,
                1.0 - smooth_step(rest, 0),
            );
        }
        let sigma = t - self.step.t0;
        let last = self.step.index >= self.settings.steps;
        if last && sigma >= t_ssp {
            // Decelerate from this touchdown on.
            self.t_stop = Some(self.step.t0 + t_ssp);
            let s = (sigma - t_ssp) / t_warp;
            let sg = t_ssp + t_warp * (s - integral_smooth_step(s));
            return (
                [sg, 1.0 - smooth_step(s, 0), -smooth_step(s, 1) / t_warp],
                WalkPhase::Stop,
                1.0 - smooth_step(s, 0),
            );
        }
        let ph = if sigma < t_ssp {
            WalkPhase::Ssp
        } else {
            WalkPhase::Dsp
        };
        ([sigma, 1.0, 0.0], ph, 1.0)
    }

    /// Contact flags (left, right) at primitive time `sigma`, and whether the
    /// swing foot touched down in this tick (at `t_ssp`, or early when the
    /// measured normal force says so).
    fn contacts(
        &mut self,
        phase: WalkPhase,
        sigma: f64,
        input: &PatternInput,
    ) -> ([bool; 2], bool) {
        let t_ssp = self.reference.t_ssp();
        let t_end = self.reference.duration();
        let st = self.step.frame.stance.index();
        let sw = 1 - st;
        let mut contact = [true, true];
        let mut touchdown = false;
        if matches!(phase, WalkPhase::Ssp | WalkPhase::Dsp) {
            if !self.step.touched {
                let early = sigma >= self.settings.early_touchdown_fraction * t_ssp
                    && self.loaded(input, sw)
                    && self.near_target(input.soles[sw].x);
                if early && self.settings.hold_early_contact && sigma < t_ssp {
                    self.step.held = true;
                } else if (sigma >= t_ssp && !self.reaching(sigma, input, sw)) || early {
                    self.step.touched = true;
                    self.step.t_touch = sigma;
                    if self.settings.early_load_transfer {
                        self.step.frame.touch = sigma;
                    }
                    touchdown = true;
                }
            }
            contact[sw] = self.step.touched;
            // Release the rear (stance) foot ramp_time before lift-off, and
            // only once the new stance foot carries weight.
            let releasing = sigma >= t_end - self.settings.ramp_time
                && input.contact_fz[sw] > self.settings.touchdown_force_n;
            contact[st] = !(releasing && self.step.index < self.settings.steps);
        } else if phase == WalkPhase::Start {
            let releasing = sigma >= t_end - self.settings.ramp_time;
            // The rear (left) foot lifts off at the end of the start.
            contact[st] = !(releasing && self.settings.steps > 0);
        }
        (contact, touchdown)
    }

    /// Whether foot `sw` carries load (its normal force above
    /// `touchdown_force_n`); when reaching for the ground
    /// (`PatternSettings::reach_down_speed`) also touching on a part of its
    /// sole that reaches under the ankle: a toe on an edge with the heel
    /// over lower ground is a stub, not a landing.
    fn loaded(&self, input: &PatternInput, sw: usize) -> bool {
        let under_ankle = || input.contact_extent[sw].is_some_and(|e| e[0] <= 0.0 && e[1] >= 0.0);
        input.contact_fz[sw] > self.settings.touchdown_force_n
            && (self.settings.reach_down_speed <= 0.0 || under_ankle())
    }

    /// Whether swing foot `sw`, not [`Self::loaded`], goes on reaching for
    /// the ground at primitive time `sigma` past the planned touchdown
    /// (`PatternSettings::reach_down_speed`).
    fn reaching(&self, sigma: f64, input: &PatternInput, sw: usize) -> bool {
        let s = &self.settings;
        let t_ssp = self.reference.t_ssp();
        s.reach_down_speed > 0.0
            && !self.loaded(input, sw)
            && sigma < self.reference.duration() - s.ramp_time
            && self.step.frame.swing_lift.reach_depth(sigma, t_ssp) < REACH_DEPTH_MAX_M
    }

    /// The planned wrenches blended with the static split (the initial one,
    /// or the final rest posture's once stopping) by `blend`.
    fn blended_wrench(&self, phase: WalkPhase, blend: f64, rs: &RefSample) -> [Vector3<f64>; 2] {
        let stopping = phase == WalkPhase::Stopped || phase == WalkPhase::Stop;
        let w_static = self.static_wrench[usize::from(stopping)];
        [
            rs.wrench[0] * blend + w_static[0] * (1.0 - blend),
            rs.wrench[1] * blend + w_static[1] * (1.0 - blend),
        ]
    }

    /// The static split at the final rest posture (computed once, as the
    /// stop begins).
    fn freeze_rest_wrench(&mut self, model: &Model) {
        let t_end = self.reference.duration();
        let mut f = self.step.frame;
        f.trunk = [Ramp::constant(f.trunk[0].to), Ramp::constant(f.trunk[1].to)];
        let (trunk_end, swing_end) = self.plan_offsets(t_end);
        f.trunk_extra = [trunk_end[0], 0.0, 0.0, 0.0, 0.0];
        f.swing_extra = [swing_end[0], 0.0, 0.0, 0.0, 0.0];
        let y_rest = self.reference.sample(&f, [t_end, 0.0, 0.0]).y;
        self.static_wrench[1] = static_balance(model, &y_rest).1;
    }

    /// Ends the current step at real time `t0` and places the next one at
    /// the measured sole of the foot that touched down.
    fn next_step(&mut self, _model: &Model, input: &PatternInput, t0: f64) {
        let old = self.step.frame;
        let old_t0 = self.step.t0;
        let t_ssp = self.reference.t_ssp();
        let l = self.reference.landing_length(&old);
        let new_stance = old.stance.other();
        let m = input.soles[new_stance.index()];
        let origin = [m.x, m.y];
        // Where the old step's trunk reference ends, relative to the new
        // origin, minus where the new step's starts: the offset that keeps
        // the reference continuous; it ramps to zero over the SSP.
        let end_trunk = [old.trunk[0].to, old.trunk[1].to];
        // A trunk offset cut to the legs' reach at the old step's end goes on
        // from where the cut left it.
        let mut dx = old.origin[0] + l + end_trunk[0] - origin[0] - self.reach_deficit;
        self.reach_deficit = 0.0;
        // The plan's CoM difference is relative to the anchored primitive:
        // it drops by the anchor's shift, which the continuity offset
        // takes back (in trunk units) so the reference does not jump.
        let shift = origin[0] - (old.origin[0] + l);
        if let Some(rp) = self.replan.as_mut() {
            if rp.shift_anchor(shift) {
                dx += shift / self.com_per_trunk;
            }
        }
        // The step task: the commanded length plus the plan's foothold
        // difference picks the landing primitive; what its own length
        // leaves stays a swing-sole offset.
        let from = old.primitives[1];
        let (to, offset) = match self.sequence.as_mut() {
            Some(seq) => seq.choose(self.step.index + 1, self.next_plan, from),
            None => (from, 0.0),
        };
        self.choice_offset = offset;
        self.swing_plan.reset(offset + self.next_plan);
        self.next_plan = 0.0;
        // The reach drop at the old step's end is taken over by the
        // continuity offset, which ramps it out over the SSP.
        let reach = old.swing_lift.trunk_derivs(t0 - old_t0, t_ssp)[0];
        let dz = old.origin[1] + end_trunk[1] - old.trunk_drop[0] + reach - origin[1];
        self.drop = [0.0, t0];
        let ramp = |from: f64| Ramp {
            from,
            to: 0.0,
            t0: 0.0,
            duration: t_ssp,
        };
        // A trunk above the primitive (the new stance sole landed lower)
        // comes down early in the SSP, before the stance knee straightens.
        let ramp_z = |from: f64| Ramp {
            duration: if from > 0.0 {
                t_ssp * self.settings.step_down_fraction
            } else {
                t_ssp
            },
            ..ramp(from)
        };
        // The rear foot (old stance) relative to the new origin, against the
        // primitive's lift-off pose at -L.
        let rear = input.soles[old.stance.index()];
        let sx = rear.x - origin[0] + l;
        let sz = rear.y - origin[1];
        self.adjust = [0.0; 2];
        self.step = StepState {
            index: self.step.index + 1,
            frame: StepFrame {
                stance: new_stance,
                origin,
                trunk: [ramp(dx), ramp_z(dz)],
                swing: [ramp(sx), ramp(sz)],
                swing_lift: SwingLift {
                    reach_speed: self.settings.reach_down_speed,
                    ..SwingLift::new(
                        self.settings.swing_lift_m,
                        self.settings.swing_rise,
                        self.settings.swing_fall,
                    )
                },
                trunk_extra: [0.0; N_END],
                swing_extra: [0.0; N_END],
                touch: f64::INFINITY,
                trunk_drop: [0.0; 2],
                primitives: [from, to],
            },
            t0,
            touched: false,
            held: false,
            t_touch: t_ssp,
            planned: false,
        };
    }
}

/// `∫₀ˢ r(u) du` of the smooth step (`s/2`-symmetric, 1/2 at `s = 1`),
/// continued linearly beyond 1.
pub fn integral_smooth_step(s: f64) -> f64 {
    if s <= 0.0 {
        return 0.0;
    }
    if s >= 1.0 {
        return 0.5 + (s - 1.0);
    }
    let s2 = s * s;
    s2 * s2 * s2 * (21.0 + s * (-60.0 + s * (67.5 + s * (-35.0 + 7.0 * s))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_of_the_smooth_step_matches_quadrature() {
        let n = 10_000;
        let mut acc = 0.0;
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            acc += smooth_step(s, 0) / n as f64;
            if i % 1000 == 999 {
                let s1 = (i + 1) as f64 / n as f64;
                assert!((acc - integral_smooth_step(s1)).abs() < 1e-7, "s {s1}");
            }
        }
        assert!((integral_smooth_step(1.0) - 0.5).abs() < 1e-12);
    }
}
