//! Step primitives as a reference generator: the whole-body trajectory
//! `y, ẏ, ÿ` and the planned foot wrenches at any time of the step, placed
//! in the world at the stance sole, mirrored for a right-foot stance, with
//! smooth offsets of the trunk and of the swing sole and an optional time
//! warp (start and stop).
//!
//! The reference holds every primitive of the walk (loaded before it
//! starts, so sampling allocates nothing). A step lifts off with one and
//! lands with another: inside the SSP the decision curves blend (14),
//! `f = β f_from + (1 - β) f_to` with the library's C⁴ `β` and its
//! derivatives by the Leibniz rule, as [`crate::library::Blend`] does, so
//! the legs, the planned wrenches and `α` stay one consistent whole-body
//! motion. With `from == to` the sample is the single primitive's.
//!
//! The offsets go into the generated chain kernel's input (the trunk and
//! swing-sole curves and their derivatives 1..4), so the legs follow from
//! the kernel's IK and the wrenches from its inverse dynamics: a step made
//! longer by the foot-placement heuristic (17) is still a consistent
//! whole-body motion, not a patched joint trajectory.
use super::ramp::Ramp;
use super::swing::SwingLift;
use crate::gait::{
    Coefficients, Curves, GaitError, GaitSettings, Primitive, N_END, N_U, W, Y, YD, YDD,
};
use crate::library::Beta;
use crate::model::{Foot, Vec9};
use nalgebra::Vector3;
use std::cell::Cell;

/// Where one step is placed and how it is bent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepFrame {
    /// The stance foot of this step (the primitive's left foot).
    pub stance: Foot,
    /// World `(x, z)` of the stance sole \[m\].
    pub origin: [f64; 2],
    /// Trunk offsets `(x, z)` relative to the primitive \[m\], over primitive time.
    pub trunk: [Ramp; 2],
    /// Swing-sole offsets `(x, z)` relative to the primitive \[m\]; they
    /// must have reached their end value by touchdown (`t_ssp`).
    pub swing: [Ramp; 2],
    /// Extra swing-sole height (clearance for ground nobody modelled; a
    /// landing on it holds the sole there through the double support).
    pub swing_lift: SwingLift,
    /// Extra trunk x offset and its time derivatives 1..4 at the sampled
    /// instant \[m, m/s, ..\]: the step planner's CoM re-plan
    /// ([`StepReplanner`](super::StepReplanner)), set by the pattern generator every tick.
    pub trunk_extra: [f64; N_END],
    /// Extra swing-sole x offset and its derivatives 1..4 at the sampled
    /// instant (the re-planned foothold); held at its value after `t_ssp`.
    pub swing_extra: [f64; N_END],
    /// Primitive time at which the measured touchdown happened \[s\]
    /// (`INFINITY`: at the primitive's own `t_ssp`). An earlier touchdown
    /// starts the load transfer `α: 1 → 0` there and stretches it over
    /// what is left of the step, so a foot that has landed is loaded
    /// rather than held off the ground until `t_ssp`.
    pub touch: f64,
    /// Trunk lowered by this `[value, rate]` \[m, m/s\]: what takes a leg
    /// at the edge of its reach back inside it (the pattern generator's
    /// reach drop), ramped out by the next step's continuity offset.
    pub trunk_drop: [f64; 2],
    /// The primitive (slot of the [`StepReference`]) the step lifts off
    /// with, and the one it lands with; the SSP blends between them (14).
    pub primitives: [usize; 2],
}

impl StepFrame {
    /// The primitive as optimised, standing on `stance` at `origin`.
    pub fn nominal(stance: Foot, origin: [f64; 2]) -> StepFrame {
        StepFrame {
            stance,
            origin,
            trunk: [Ramp::constant(0.0); 2],
            swing: [Ramp::constant(0.0); 2],
            swing_lift: SwingLift::NONE,
            trunk_extra: [0.0; N_END],
            swing_extra: [0.0; N_END],
            touch: f64::INFINITY,
            trunk_drop: [0.0; 2],
            primitives: [0, 0],
        }
    }

    /// The same frame blending from primitive `from` into `to`.
    pub fn blending(self, from: usize, to: usize) -> StepFrame {
        StepFrame {
            primitives: [from, to],
            ..self
        }
    }
}

/// Time warp of a sample: primitive time `σ` and its first two derivatives
/// with respect to real time (`[σ, 1, 0]` is no warp).
pub type Warp = [f64; 3];

/// One reference sample in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample {
    /// Desired configuration.
    pub y: Vec9,
    /// Desired velocity.
    pub yd: Vec9,
    /// Desired acceleration.
    pub ydd: Vec9,
    /// Planned wrench per foot `[f_x, f_z, τ_y]` at its sole, world-aligned (left, right).
    pub wrench: [Vector3<f64>; 2],
    /// Share `α` of the total wrench carried by the stance foot.
    pub alpha: f64,
}

/// One primitive of the reference: its curves (the swing-sole ends and
/// the trunk's cyclic shift depend on its step length) and coefficients.
#[derive(Debug, Clone)]
struct Slot {
    curves: Curves,
    coeffs: Coefficients,
}

/// A curves input with its key: primitives `[from, to]` and time.
type CachedInput = ([usize; 2], f64, [f64; N_U]);

/// Degree of the blending weight `β` (the library's default: `τ_m`
/// continuous across the blend's seams).
pub const BLEND_DEGREE: usize = 5;

/// Primitives ready to be sampled (no allocation per sample).
#[derive(Debug, Clone)]
pub struct StepReference {
    slots: Vec<Slot>,
    /// The blending weight over its window inside the SSP.
    beta: Beta,
    t_ssp: f64,
    t_dsp: f64,
    /// Largest joint speed and acceleration a reached sample may ask for
    /// \[rad/s, rad/s²\] ([`StepReference::with_joint_bounds`]).
    joint_bounds: [f64; 2],
    /// The last curves input, keyed by primitives and time: a tick samples
    /// the same instant several times (offsets cut to the legs' reach),
    /// and the splines of a blend are evaluated once.
    last_input: Cell<Option<CachedInput>>,
}

impl StepReference {
    /// From a loaded primitive (its settings rebuild the splines); it is
    /// primitive 0, and the blend window is the whole SSP.
    pub fn new(p: &Primitive) -> Result<StepReference, GaitError> {
        Self::from_coefficients(&p.settings, p.coefficients())
    }

    /// From `settings` and full spline `coeffs` (e.g. a library's
    /// prediction): primitive 0, blend window the whole SSP.
    pub fn from_coefficients(
        settings: &GaitSettings,
        coeffs: Coefficients,
    ) -> Result<StepReference, GaitError> {
        let slot = slot(settings, coeffs)?;
        let (t_ssp, t_dsp) = (settings.t_ssp, settings.t_dsp);
        Ok(StepReference {
            slots: vec![slot],
            beta: blend_weight(t_ssp, [0.0, 1.0])?,
            t_ssp,
            t_dsp,
            joint_bounds: [f64::INFINITY; 2],
            last_input: Cell::new(None),
        })
    }

    /// Adds a primitive of the same timing (`settings` and full spline
    /// `coeffs`, e.g. a library's prediction); returns its slot.
    pub fn add(
        &mut self,
        settings: &GaitSettings,
        coeffs: Coefficients,
    ) -> Result<usize, GaitError> {
        let first = &self.slots[0].curves;
        let same = (settings.t_ssp, settings.t_dsp) == (self.t_ssp, self.t_dsp)
            && settings.trunk_coeffs == first.trunk().n_coeffs()
            && settings.swing_coeffs == first.swing().n_coeffs()
            && settings.degree == first.trunk().degree();
        if !same {
            return Err(GaitError::InvalidSetting {
                field: "t_ssp",
                value: settings.t_ssp,
                reason: "a primitive of the walk differs in timing or splines from the first"
                    .into(),
            });
        }
        self.slots.push(slot(settings, coeffs)?);
        Ok(self.slots.len() - 1)
    }

    /// Adds a loaded primitive ([`Self::add`]).
    pub fn add_primitive(&mut self, p: &Primitive) -> Result<usize, GaitError> {
        self.add(&p.settings, p.coefficients())
    }

    /// The blend (14) runs over `[start, end]` (fractions of the SSP,
    /// `0 <= start < end <= 1`; default the whole SSP).
    pub fn with_blend_window(mut self, window: [f64; 2]) -> Result<StepReference, GaitError> {
        self.beta = blend_weight(self.t_ssp, window)?;
        self.last_input.set(None);
        Ok(self)
    }

    /// The blending weight `β`.
    pub fn beta(&self) -> &Beta {
        &self.beta
    }

    /// Number of primitives held.
    pub fn n_primitives(&self) -> usize {
        self.slots.len()
    }

    /// Step length of primitive `i` \[m\].
    pub fn step_length_of(&self, i: usize) -> f64 {
        self.slots[i].curves.step_length()
    }

    /// A sample counts as reached only while every joint speed is at most
    /// `qd_max` and every joint acceleration at most `qdd_max` (default:
    /// [`RefSample::is_reached`] is enough). At the edge of the legs' reach the kernel's IK
    /// is still finite but singular (straight knee): traced after a 12 N s
    /// backward push, the first finite sample after a held one asked the
    /// stance leg for 15 rad/s and 1.8e4 rad/s² (the primitive's own peaks
    /// are 2.2 rad/s and 39 rad/s²), `M ÿ_d` became 1e4-1e7 and the force
    /// distribution failed for 0.3 s.
    pub fn with_joint_bounds(mut self, qd_max: f64, qdd_max: f64) -> StepReference {
        self.joint_bounds = [qd_max, qdd_max];
        self
    }

    /// `s` is reached as a sample ([`RefSample::is_reached`]: finite, knees
    /// bent) and within the joint bounds.
    pub fn reached(&self, s: &RefSample) -> bool {
        let [v, a] = self.joint_bounds;
        s.is_reached() && (3..9).all(|j| s.yd[j].abs() <= v && s.ydd[j].abs() <= a)
    }

    /// Step length L \[m\] (the stance-to-touchdown distance) of
    /// primitive 0, the walk's first.
    pub fn step_length(&self) -> f64 {
        self.step_length_of(0)
    }

    /// Step length at which `frame`'s swing sole lands \[m\].
    pub fn landing_length(&self, frame: &StepFrame) -> f64 {
        self.step_length_of(frame.primitives[1])
    }

    /// Step length at which `frame`'s swing sole lifts off (it starts at
    /// `-L`) \[m\].
    pub fn lift_off_length(&self, frame: &StepFrame) -> f64 {
        self.step_length_of(frame.primitives[0])
    }
    /// Single-support duration \[s\].
    pub fn t_ssp(&self) -> f64 {
        self.t_ssp
    }
    /// Double-support duration \[s\].
    pub fn t_dsp(&self) -> f64 {
        self.t_dsp
    }
    /// Step duration \[s\].
    pub fn duration(&self) -> f64 {
        self.t_ssp + self.t_dsp
    }

    /// The raw kernel outputs at primitive time `t` with the frame's offsets.
    pub fn outputs(&self, frame: &StepFrame, t: f64) -> [f64; crate::gait::N_OUT] {
        let t = t.clamp(0.0, self.duration());
        let mut u = self.curves_input(frame.primitives, t);
        let lift = frame.swing_lift.derivs(t, self.t_ssp);
        let reach = frame.swing_lift.trunk_derivs(t, self.t_ssp);
        for k in 0..N_END {
            u[15 + 3 * k + 1] += lift[k];
            u[3 * k + 1] += reach[k];
        }
        for a in 0..2 {
            let tr = frame.trunk[a].derivs(t);
            let sw = frame.swing[a].derivs(t);
            for k in 0..N_END {
                u[3 * k + a] += tr[k];
                if t < self.t_ssp || k == 0 {
                    u[15 + 3 * k + a] += sw[k];
                }
            }
        }
        u[1] -= frame.trunk_drop[0];
        u[4] -= frame.trunk_drop[1];
        for k in 0..N_END {
            u[3 * k] += frame.trunk_extra[k];
            if t < self.t_ssp || k == 0 {
                u[15 + 3 * k] += frame.swing_extra[k];
            }
        }
        u[30..].copy_from_slice(&self.alpha(frame, t));
        let mut out = [0.0; crate::gait::N_OUT];
        seawalk_generated::gait::gait_point(&u, &mut out);
        out
    }

    /// The decision curves' kernel input at primitive time `t`, blended
    /// (14) from primitive `from` into `to`: `f = f_to + β (f_from - f_to)`,
    /// its `k`-th derivative by the Leibniz rule. Outside the window (β
    /// 0 or 1 with every derivative zero) it is one primitive's exactly.
    fn curves_input(&self, primitives: [usize; 2], t: f64) -> [f64; N_U] {
        if let Some((p, tc, u)) = self.last_input.get() {
            if p == primitives && tc.to_bits() == t.to_bits() {
                return u;
            }
        }
        let u = self.blended_input(primitives, t);
        self.last_input.set(Some((primitives, t, u)));
        u
    }

    /// [`Self::curves_input`] evaluated.
    fn blended_input(&self, [from, to]: [usize; 2], t: f64) -> [f64; N_U] {
        let one = |i: usize| self.slots[i].curves.input(&self.slots[i].coeffs, t);
        let b = self.beta.eval(t);
        if from == to || b == [0.0; N_END] {
            return one(to);
        }
        if b == [1.0, 0.0, 0.0, 0.0, 0.0] {
            return one(from);
        }
        let (u1, mut u) = (one(from), one(to));
        for base in [0, 15] {
            for a in 0..3 {
                let d: [f64; N_END] =
                    std::array::from_fn(|k| u1[base + 3 * k + a] - u[base + 3 * k + a]);
                for k in 0..N_END {
                    let s: f64 = (0..=k).map(|j| BINOM[k][j] * b[j] * d[k - j]).sum();
                    u[base + 3 * k + a] += s;
                }
            }
        }
        u
    }

    /// The stance foot's load share `[α, α̇, α̈]` at primitive time `t`:
    /// the primitive's, or after an early touchdown (`frame.touch <
    /// t_ssp`) the same profile moved to start at the touchdown and
    /// stretched to end at lift-off.
    pub fn alpha(&self, frame: &StepFrame, t: f64) -> [f64; 3] {
        let a = frame.touch;
        let t_end = self.duration();
        if !(a < self.t_ssp && a < t_end) {
            return self.slots[0].curves.alpha(t.clamp(0.0, t_end));
        }
        if t <= a {
            return [1.0, 0.0, 0.0];
        }
        let c = self.t_dsp / (t_end - a);
        let tau = (self.t_ssp + (t.min(t_end) - a) * c).min(t_end);
        let al = self.slots[0].curves.alpha(tau);
        [al[0], al[1] * c, al[2] * c * c]
    }

    /// The world-frame sample at primitive time `warp[0]`.
    pub fn sample(&self, frame: &StepFrame, warp: Warp) -> RefSample {
        let out = self.outputs(frame, warp[0]);
        let alpha = self.alpha(frame, warp[0])[0];
        let v = |o: usize| Vec9::from_fn(|i, _| out[o + i]);
        let (mut y, mut yd, mut ydd) = (v(Y), v(YD), v(YDD));
        let (s1, s2) = (warp[1], warp[2]);
        ydd = ydd * (s1 * s1) + yd * s2;
        yd *= s1;
        y[0] += frame.origin[0];
        y[1] += frame.origin[1];
        let w = Vector3::new(out[W], out[W + 1], out[W + 2]);
        let mut wrench = [w * alpha, w * (1.0 - alpha)];
        if frame.stance == Foot::Right {
            for m in [&mut y, &mut yd, &mut ydd] {
                mirror(m);
            }
            wrench.swap(0, 1);
        }
        RefSample {
            y,
            yd,
            ydd,
            wrench,
            alpha,
        }
    }
}

/// Binomial coefficients `C(k, j)`, `k <= 4` (Leibniz rule of the blend).
const BINOM: [[f64; N_END]; N_END] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0],
];

/// One primitive's slot, its coefficient counts checked against `settings`.
fn slot(settings: &GaitSettings, coeffs: Coefficients) -> Result<Slot, GaitError> {
    let curves = Curves::new(settings)?;
    let ok = coeffs
        .trunk
        .iter()
        .all(|v| v.len() == curves.trunk().n_coeffs())
        && coeffs
            .swing
            .iter()
            .all(|v| v.len() == curves.swing().n_coeffs());
    if !ok {
        return Err(GaitError::InvalidSetting {
            field: "splines",
            value: coeffs.trunk[0].len() as f64,
            reason: "the primitive's coefficient counts do not match its settings".into(),
        });
    }
    Ok(Slot { curves, coeffs })
}

/// `β` of [`BLEND_DEGREE`] over `window` (fractions of an SSP of `t_ssp`).
fn blend_weight(t_ssp: f64, [a, b]: [f64; 2]) -> Result<Beta, GaitError> {
    if !((0.0..1.0).contains(&a) && b > a && b <= 1.0) {
        return Err(GaitError::InvalidSetting {
            field: "blend_window",
            value: a,
            reason: format!("[{a}, {b}]: need 0 <= start < end <= 1 (fractions of the SSP)"),
        });
    }
    Beta::new(BLEND_DEGREE, a * t_ssp, b * t_ssp).map_err(|e| GaitError::InvalidSetting {
        field: "blend_window",
        value: a,
        reason: e.to_string(),
    })
}

/// Smallest knee angle of a sample the legs are taken to reach \[rad\].
/// Near a straight knee the leg IK's rates grow without bound before its
/// angle becomes non-finite: traced on the see-saw, a stance knee driven
/// straight by a 9 mm trunk-height offset asked for ÿ = -102 / -190 /
/// -849 rad/s² at 0.10 / 0.077 / 0.046 rad and 2e9 at 0, and the planned
/// wrench followed (f_x -2e9 N). The primitives' own knees stay above
/// 0.2 rad on flat ground, so this never cuts a flat walk.
pub const MIN_KNEE_RAD: f64 = 0.1;

impl RefSample {
    /// Finite, with both knees bent at least [`MIN_KNEE_RAD`]: a sample
    /// the legs reach with bounded rates.
    pub fn is_reached(&self) -> bool {
        self.is_finite() && self.y[4] >= MIN_KNEE_RAD && self.y[7] >= MIN_KNEE_RAD
    }

    /// Every number is finite (the kernel's leg IK reached its targets).
    pub fn is_finite(&self) -> bool {
        let v = |m: &Vec9| m.iter().all(|x| x.is_finite());
        v(&self.y)
            && v(&self.yd)
            && v(&self.ydd)
            && self.wrench.iter().all(|w| w.iter().all(|x| x.is_finite()))
    }
}

impl StepReference {
    /// The sample at `warp` with the frame's extra trunk offset scaled to
    /// the largest fraction (to 1/256, by bisection) whose sample is reached
    /// ([`Self::reached`]),
    /// and that fraction; `frame.trunk_extra` is left scaled. Fraction 1
    /// when the full offset is reached, or when even none is (then the
    /// unreached sample is returned for the caller to refuse).
    pub fn reachable_sample(&self, frame: &mut StepFrame, warp: Warp) -> (RefSample, f64) {
        let full = frame.trunk_extra;
        let rs = self.sample(frame, warp);
        if self.reached(&rs) || full == [0.0; N_END] {
            return (rs, 1.0);
        }
        let mut at = |scale: f64| {
            frame.trunk_extra = full.map(|v| v * scale);
            self.sample(frame, warp)
        };
        let best = at(0.0);
        if !self.reached(&best) {
            frame.trunk_extra = full;
            return (rs, 1.0);
        }
        let (best, lo) = largest_reached(at, |s| self.reached(s), best, [0.0, 1.0]);
        frame.trunk_extra = full.map(|v| v * lo);
        (best, lo)
    }
}

impl StepReference {
    /// When not even the primitive with the step's own offsets (trunk and
    /// swing ramps, the planned swing-sole offset) is reached, without the
    /// plan's trunk offset: the sample with those offsets scaled toward the
    /// primitive itself (which its legs reach) by the largest fraction (to
    /// 1/256) whose sample is reached, and that fraction. `None` when even
    /// the bare primitive at this origin is not reached. `frame` is not
    /// changed: its ramps go on from where they are on the next tick.
    pub fn toward_primitive(&self, frame: &StepFrame, warp: Warp) -> Option<(RefSample, f64)> {
        let at = |scale: f64| {
            let mut f = *frame;
            f.trunk_extra = [0.0; N_END];
            f.swing_extra = frame.swing_extra.map(|v| v * scale);
            for r in f.trunk.iter_mut().chain(f.swing.iter_mut()) {
                r.from *= scale;
                r.to *= scale;
            }
            self.sample(&f, warp)
        };
        let full = at(1.0);
        if self.reached(&full) {
            return Some((full, 1.0));
        }
        let best = at(0.0);
        if !self.reached(&best) {
            return None;
        }
        Some(largest_reached(at, |s| self.reached(s), best, [0.0, 1.0]))
    }
}

/// The parameter nearest `bad` (to 1/256 of the interval, by bisection)
/// of `[good, bad]` at which `at` gives a `reached` sample, and that
/// sample; `best` is `at(good)`, reached. `bad` may lie below `good` (the
/// least trunk drop that reaches).
pub(super) fn largest_reached(
    mut at: impl FnMut(f64) -> RefSample,
    reached: impl Fn(&RefSample) -> bool,
    mut best: RefSample,
    [mut good, mut bad]: [f64; 2],
) -> (RefSample, f64) {
    for _ in 0..8 {
        let mid = 0.5 * (good + bad);
        let s = at(mid);
        if reached(&s) {
            (good, best) = (mid, s);
        } else {
            bad = mid;
        }
    }
    (best, good)
}

/// Swaps the left and right joint angles of `y` (the map `S` of the
/// cyclicity condition).
pub fn mirror(y: &mut Vec9) {
    for i in 0..3 {
        y.swap_rows(3 + i, 6 + i);
    }
}
