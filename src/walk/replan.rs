//! The step planner coupled to the walk (paper Sec. V): at each touchdown,
//! and mid-step when a push is detected, the MPC step planner plans from
//! the *measured* CoM state, and the walk's reference is re-based on that
//! plan.
//!
//! Two plans are solved from the same feet and phase: one from the
//! measured CoM state, one from the CoM state of the nominal primitive at
//! this instant. Their difference `Δ(t)` (CoM x over the 2 s horizon, a
//! degree-5 B-spline, so C⁴) and the difference of their next footholds
//! are what the disturbance changes: the reference becomes the primitive
//! plus `Δ` (as a trunk offset through the kernel's IK, so the whole body
//! stays consistent) with the foothold moved by the foothold difference.
//! Undisturbed walking gives `Δ ≈ 0`, so the nominal walk is the
//! primitive. The switch from the previous `Δ` to the new one is blended
//! by the C⁴ smooth step over `blend_s`, so the reference stays C⁴ in time.
//!
//! The nominal plan depends only on the nominal state relative to the
//! stance sole (the planner works in stance-relative coordinates), and at
//! every regular touchdown that state is the same: it is solved once and
//! reused while the relative state repeats (a cyclic primitive's steps
//! differ only by translation and mirroring, and the planner is
//! sagittal), which halves the planner's cost per touchdown.
//!
//! ## Memory allocation
//! [`StepReplanner::new`] allocates (the planners); everything else does not.
use super::ramp::smooth_step;
use crate::gait::N_END;
use crate::planner::{Phase, PlanStatus, Planner, PlannerSettings, PlannerState, WarmStart};
use crate::spline::BSpline;
use crate::util::cpu_clock::CpuClock;
use serde::Serialize;

/// Settings of the planner coupling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReplanSettings {
    /// Also plan mid-step when a push is detected (default false: measured
    /// worse than planning at touchdowns only in three of the four rows of
    /// the push table; see docs/walking.md).
    pub mid_step: bool,
    /// Mid-step plans only in the double support (default false: in both
    /// phases); `mid_step` must be on too. The push experiment's step
    /// adaptation uses both: over the table at push offsets 0 and +0.03 s
    /// the mid-SSP backward row fell from 23.0 / 29.0 N s to 11.0 / 10.5
    /// with plans in both phases, and rose to 23.5 / 29.5 with DSP plans
    /// only (docs/walking.md).
    pub mid_step_dsp_only: bool,
    /// Capture-point error `|e_x + ė_x / ω|` \[m\] beyond which a push is
    /// detected and the planner runs mid-step (default 0.015; the flat
    /// walk's tracking error stays below 3 mm).
    pub push_threshold_m: f64,
    /// Shortest time between two plans \[s\] (default 0.1, the push's duration).
    pub min_interval_s: f64,
    /// Blend from the previous plan to the new one \[s\] (default 0.1; at most
    /// `min_interval_s`, so one blend ends before the next begins).
    pub blend_s: f64,
    /// No mid-step plan this close to the planned touchdown \[s\] (default
    /// 0.1): the swing foot could not reach a new target smoothly.
    pub freeze_s: f64,
}

impl Default for ReplanSettings {
    fn default() -> Self {
        ReplanSettings {
            mid_step: false,
            mid_step_dsp_only: false,
            push_threshold_m: 0.015,
            min_interval_s: 0.1,
            blend_s: 0.1,
            freeze_s: 0.1,
        }
    }
}

/// What the walk's planner calls did (for `metrics.json`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ReplanStats {
    /// Planner solves (measured state, and nominal state unless cached).
    pub solves: usize,
    /// Plans that reused the cached nominal plan instead of solving it.
    pub nominal_cached: usize,
    /// Plans made (at touchdowns and on detected pushes).
    pub plans: usize,
    /// Of which mid-step, on a detected push.
    pub push_plans: usize,
    /// Plans whose measured state had no feasible plan (the least-violating
    /// fallback was used).
    pub infeasible: usize,
    /// Plans dropped because a solve gave no usable plan.
    pub failed: usize,
    /// Longest single solve, wall clock \[ms\] (includes the time the
    /// thread was preempted on a loaded machine).
    pub max_solve_ms: f64,
    /// Longest single solve in this thread's CPU time \[ms\] (the solver's
    /// own work).
    pub max_solve_cpu_ms: f64,
    /// Mean solve \[ms\].
    pub mean_solve_ms: f64,
}

/// One `Δ` curve: CoM x difference \[m\] as a spline in time since `t0`,
/// minus `bias` (anchor shifts since the plan).
#[derive(Debug, Clone)]
struct Offset {
    coeffs: Vec<f64>,
    t0: f64,
    bias: f64,
    /// Foothold difference of the step it was planned for \[m\].
    foothold: f64,
    active: bool,
}

impl Offset {
    fn new(n: usize) -> Offset {
        Offset {
            coeffs: vec![0.0; n],
            t0: 0.0,
            bias: 0.0,
            foothold: 0.0,
            active: false,
        }
    }
}

/// The last solved nominal plan: its stance-relative problem (the key)
/// and its stance-relative CoM coefficients and next step length.
#[derive(Debug, Clone)]
struct NominalCache {
    /// `[phase is DSP, t_in_phase, x - stance, ẋ, ẍ, previous - stance]`.
    key: Option<[f64; 6]>,
    coeffs: Vec<f64>,
    step: f64,
    /// Time of the nominal planner's last solve \[s\] (its warm start).
    solved_t: Option<f64>,
}

impl NominalCache {
    /// Two requests closer than this (each key entry) share the plan.
    const TOL: f64 = 1e-9;

    fn key(input: &ReplanInput) -> [f64; 6] {
        let (c, s) = (input.com_nominal, input.soles_nominal);
        [
            f64::from(u8::from(input.phase == Phase::Dsp)),
            input.t_in_phase,
            c[0] - s[0],
            c[1],
            c[2],
            s[1] - s[0],
        ]
    }

    fn hit(&self, key: &[f64; 6]) -> bool {
        self.key
            .is_some_and(|k| k.iter().zip(key).all(|(a, b)| (a - b).abs() <= Self::TOL))
    }
}

/// Where the walk is when a plan is requested.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplanInput {
    /// Time of the request on the pattern's clock \[s\].
    pub t: f64,
    /// Gait phase for the planner and time in that phase \[s\].
    pub phase: Phase,
    /// Time since the phase began \[s\].
    pub t_in_phase: f64,
    /// Measured CoM `[x, ẋ, ẍ]` \[m, m/s, m/s²\].
    pub com_measured: [f64; 3],
    /// The nominal primitive's CoM `[x, ẋ, ẍ]` at this instant.
    pub com_nominal: [f64; 3],
    /// Measured (stance, previous) sole x \[m\] (the planner's meaning).
    pub soles_measured: [f64; 2],
    /// The same soles where the nominal primitive has them \[m\].
    pub soles_nominal: [f64; 2],
    /// The request is a detected push, not a touchdown.
    pub push: bool,
}

/// The planner coupling (module doc).
#[derive(Debug, Clone)]
pub struct StepReplanner {
    settings: ReplanSettings,
    measured: Planner,
    nominal: Planner,
    spline: BSpline,
    horizon: f64,
    v_des: f64,
    cur: Offset,
    prev: Offset,
    blend_t0: f64,
    last_plan_t: Option<f64>,
    stats: ReplanStats,
    total_solve_ms: f64,
    cache: NominalCache,
}

impl StepReplanner {
    /// A coupling for planner settings `ps` (the primitive's timing and
    /// CoM height must be in them) and walking speed `v_des` \[m/s\].
    pub fn new(
        ps: PlannerSettings,
        settings: ReplanSettings,
        v_des: f64,
    ) -> Result<StepReplanner, crate::planner::PlannerError> {
        let measured = Planner::new(ps)?;
        let nominal = Planner::new(ps)?;
        let n = ps.n_free + crate::planner::N_FIXED;
        let spline = BSpline::clamped_uniform(ps.degree, n, 0.0, ps.horizon).map_err(|_| {
            crate::planner::PlannerError::BadSetting {
                field: "degree",
                value: ps.degree as f64,
                reason: "no B-spline basis of this degree and size",
            }
        })?;
        Ok(StepReplanner {
            settings: settings.clamped(),
            measured,
            nominal,
            spline,
            horizon: ps.horizon,
            v_des,
            cur: Offset::new(n),
            prev: Offset::new(n),
            blend_t0: f64::NEG_INFINITY,
            last_plan_t: None,
            stats: ReplanStats::default(),
            total_solve_ms: 0.0,
            cache: NominalCache {
                key: None,
                coeffs: vec![0.0; n],
                step: 0.0,
                solved_t: None,
            },
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ReplanSettings {
        &self.settings
    }
    /// What the planner calls did so far.
    pub fn stats(&self) -> ReplanStats {
        self.stats
    }
    /// Time of the last plan \[s\], if any.
    pub fn last_plan_t(&self) -> Option<f64> {
        self.last_plan_t
    }
    /// True when a push-triggered plan is allowed at `t` (outside the
    /// minimum interval since the last plan).
    pub fn may_plan(&self, t: f64) -> bool {
        match self.last_plan_t {
            Some(t0) => t - t0 >= self.settings.min_interval_s - 1e-9,
            None => true,
        }
    }

    /// Plans from `input`; on success the new `Δ` starts blending in at
    /// `input.t` and its foothold difference is returned.
    pub fn plan(&mut self, input: &ReplanInput) -> Option<f64> {
        let v_des = self.v_des;
        let mk = |com: [f64; 3], soles: [f64; 2]| PlannerState {
            phase: input.phase,
            t_in_phase: input.t_in_phase,
            com,
            stance_x: soles[0],
            previous_x: soles[1],
            v_des,
            com_z: None,
        };
        let sm = mk(input.com_measured, input.soles_measured);
        let sn = mk(input.com_nominal, input.soles_nominal);
        let warm = warm_since(self.last_plan_t, input.t);
        let (t, c) = (std::time::Instant::now(), CpuClock::Thread.now_s());
        let pm = self.measured.solve(&sm, warm);
        note_solve(&mut self.stats, &mut self.total_solve_ms, t, c);
        let key = NominalCache::key(input);
        if self.cache.hit(&key) {
            self.stats.nominal_cached += 1;
        } else {
            // The nominal planner's own warm start: shifted from its last solve.
            let warm_n = warm_since(self.cache.solved_t, input.t);
            let (t, c) = (std::time::Instant::now(), CpuClock::Thread.now_s());
            let pn = self.nominal.solve(&sn, warm_n);
            note_solve(&mut self.stats, &mut self.total_solve_ms, t, c);
            self.cache.solved_t = Some(input.t);
            self.cache.key = None;
            if let (PlanStatus::Solved, Some(dn)) = (pn.status(), pn.next_step_length()) {
                for (c, b) in self.cache.coeffs.iter_mut().zip(pn.coefficients()) {
                    *c = *b;
                }
                self.cache.step = dn;
                self.cache.key = Some(key);
            }
        }
        let usable_m = matches!(pm.status(), PlanStatus::Solved | PlanStatus::Infeasible);
        let dm = match pm.next_step_length() {
            Some(d) if usable_m && self.cache.key.is_some() => d,
            _ => {
                self.stats.failed += 1;
                return None;
            }
        };
        if pm.status() == PlanStatus::Infeasible {
            self.stats.infeasible += 1;
        }
        // The blend in progress (if any) has ended: min_interval >= blend.
        std::mem::swap(&mut self.prev, &mut self.cur);
        let shift = sm.stance_x - sn.stance_x;
        for ((c, a), b) in self
            .cur
            .coeffs
            .iter_mut()
            .zip(pm.coefficients())
            .zip(&self.cache.coeffs)
        {
            *c = a - b + shift;
        }
        let dn = self.cache.step;
        self.cur.t0 = input.t;
        self.cur.bias = 0.0;
        self.cur.foothold = (sm.stance_x + dm) - (sn.stance_x + dn);
        self.cur.active = true;
        self.blend_t0 = input.t;
        self.last_plan_t = Some(input.t);
        self.stats.plans += 1;
        if input.push {
            self.stats.push_plans += 1;
        }
        Some(self.cur.foothold)
    }

    /// The walk's anchor moved forward by `a` \[m\] (a new step placed at
    /// the measured sole): `Δ` is relative to the anchored primitive, so it
    /// drops by `a`. Returns whether a plan is active (without one, `Δ`
    /// stays 0).
    pub fn shift_anchor(&mut self, a: f64) -> bool {
        self.cur.bias += a;
        self.prev.bias += a;
        self.cur.active
    }

    fn eval(&self, o: &Offset, t: f64) -> [f64; N_END] {
        let mut out = [0.0; N_END];
        if !o.active {
            return out;
        }
        let tau = (t - o.t0).clamp(0.0, self.horizon);
        for (k, v) in out.iter_mut().enumerate() {
            *v = self.spline.eval(&o.coeffs, tau, k);
        }
        out[0] -= o.bias;
        out
    }

    /// `Δ` (CoM x) and its time derivatives 0..4 at `t` \[m, m/s, ..\],
    /// moving from the previous plan to the current one: every derivative
    /// is blended with the same C⁴ weight `β(t)` over `blend_s`, but the
    /// weight's own derivatives are left out. The blend only takes out the
    /// tracking error the new plan starts from (the robot is already
    /// there), so it must not feed forward an acceleration nobody needs.
    pub fn offset(&self, t: f64) -> [f64; N_END] {
        let c = self.eval(&self.cur, t);
        let s = (t - self.blend_t0) / self.settings.blend_s;
        if s >= 1.0 {
            return c;
        }
        let p = self.eval(&self.prev, t);
        let b = smooth_step(s, 0);
        let mut out = [0.0; N_END];
        for k in 0..N_END {
            out[k] = p[k] + b * (c[k] - p[k]);
        }
        out
    }

    /// The current plan's own `Δ` value and velocity at `t` (the target
    /// of the blend; the heuristic measures errors against it).
    pub fn target(&self, t: f64) -> [f64; 2] {
        let c = self.eval(&self.cur, t);
        [c[0], c[1]]
    }
}

/// A planner's warm start at time `t`: shifted by the time since its last
/// solve at `last`, or cold before the first.
fn warm_since(last: Option<f64>, t: f64) -> WarmStart {
    match last {
        Some(t0) => WarmStart::Shift { elapsed: t - t0 },
        None => WarmStart::Cold,
    }
}

/// Counts one solve begun at wall time `t` and thread CPU time `cpu` \[s\].
fn note_solve(stats: &mut ReplanStats, total_ms: &mut f64, t: std::time::Instant, cpu: f64) {
    let (dt, dcpu) = (
        t.elapsed().as_secs_f64() * 1e3,
        (CpuClock::Thread.now_s() - cpu) * 1e3,
    );
    stats.solves += 1;
    *total_ms += dt;
    stats.max_solve_ms = stats.max_solve_ms.max(dt);
    stats.max_solve_cpu_ms = stats.max_solve_cpu_ms.max(dcpu);
    stats.mean_solve_ms = *total_ms / stats.solves as f64;
}

/// Most swing re-targets kept per step (further ones are dropped).
const MAX_RETARGETS: usize = 8;

/// The swing sole's x offset from the planned foothold differences: the
/// step's initial difference `base` ramped in over the SSP with the C⁴
/// smooth step `s(σ / t_ssp)`, plus each mid-step re-target's change `δ_i`
/// ramped in from its primitive time `σ_i` to touchdown, so the foot
/// reaches the newest target at `t_ssp` and every derivative up to the 4th
/// stays continuous.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingRetarget {
    t_ssp: f64,
    base: f64,
    steps: [(f64, f64); MAX_RETARGETS],
    n: usize,
}

impl SwingRetarget {
    /// No offset, for an SSP of `t_ssp` \[s\].
    pub fn new(t_ssp: f64) -> SwingRetarget {
        SwingRetarget {
            t_ssp,
            base: 0.0,
            steps: [(0.0, 0.0); MAX_RETARGETS],
            n: 0,
        }
    }
    /// A new step whose swing target differs by `base` \[m\].
    pub fn reset(&mut self, base: f64) {
        self.base = base;
        self.n = 0;
    }
    /// The target difference the foot reaches at touchdown \[m\].
    pub fn target(&self) -> f64 {
        self.base + self.steps[..self.n].iter().map(|s| s.0).sum::<f64>()
    }
    /// Moves the target to `total` \[m\] from primitive time `sigma` on
    /// (`sigma < t_ssp`). False when the list is full.
    pub fn retarget(&mut self, sigma: f64, total: f64) -> bool {
        if self.n == MAX_RETARGETS || sigma >= self.t_ssp {
            return false;
        }
        self.steps[self.n] = (total - self.target(), sigma);
        self.n += 1;
        true
    }
    /// Offset and its derivatives 0..4 at primitive time `sigma`.
    pub fn derivs(&self, sigma: f64) -> [f64; N_END] {
        let mut out = [0.0; N_END];
        let mut add = |amount: f64, s0: f64| {
            let d = self.t_ssp - s0;
            let mut scale = amount;
            for (k, o) in out.iter_mut().enumerate() {
                *o += scale * smooth_step((sigma - s0) / d, k);
                scale /= d;
            }
        };
        add(self.base, 0.0);
        for &(amount, s0) in &self.steps[..self.n] {
            add(amount, s0);
        }
        out
    }
}

impl ReplanSettings {
    /// The settings with `blend_s` at most `min_interval_s` and every time
    /// positive.
    fn clamped(mut self) -> ReplanSettings {
        self.min_interval_s = self.min_interval_s.max(1e-3);
        self.blend_s = self.blend_s.clamp(1e-3, self.min_interval_s);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A touchdown (start of DSP) with the front sole at `o + 0.14` and
    /// the measured CoM `err` ahead of the nominal one.
    fn touchdown(o: f64, t: f64, err: f64) -> ReplanInput {
        ReplanInput {
            t,
            phase: Phase::Dsp,
            t_in_phase: 0.0,
            com_measured: [o + 0.07 + err, 0.2 + 2.0 * err, 0.0],
            com_nominal: [o + 0.07, 0.18, 0.0],
            soles_measured: [o + 0.14, o],
            soles_nominal: [o + 0.14, o],
            push: false,
        }
    }

    fn replanner() -> StepReplanner {
        let mut ps = PlannerSettings::for_model(&crate::model::Model::bundled());
        ps.t_ssp = 0.6;
        ps.t_dsp = 0.2;
        StepReplanner::new(ps, ReplanSettings::default(), 0.175).expect("planner")
    }

    #[test]
    fn the_nominal_plan_is_reused_translated_and_equals_a_fresh_solve() {
        let mut a = replanner();
        a.plan(&touchdown(0.0, 1.5, 0.01)).expect("first plan");
        let fa = a.plan(&touchdown(2.8, 2.3, 0.02)).expect("second plan");
        assert_eq!((a.stats().solves, a.stats().nominal_cached), (3, 1));
        let mut b = replanner();
        let fb = b.plan(&touchdown(2.8, 2.3, 0.02)).expect("fresh plan");
        assert!((fa - fb).abs() < 1e-8, "foothold {fa} vs {fb}");
        // The plan starts from the measured state: Δ is the CoM error there.
        assert!(
            (a.target(2.3)[0] - 0.02).abs() < 1e-6,
            "{:?}",
            a.target(2.3)
        );
        for dt in [0.0, 0.3, 0.9, 1.7] {
            let (x, y) = (a.target(2.3 + dt), b.target(2.3 + dt));
            for k in 0..2 {
                assert!((x[k] - y[k]).abs() < 1e-8, "dt {dt} k {k}: {x:?} vs {y:?}");
            }
        }
        // Another nominal instant is solved, not reused.
        let mut other = touchdown(5.0, 3.1, 0.0);
        other.t_in_phase = 0.05;
        other.com_nominal[0] += 0.01;
        a.plan(&other).expect("third plan");
        assert_eq!((a.stats().solves, a.stats().nominal_cached), (5, 1));
    }

    #[test]
    fn swing_retargets_are_c4_and_reach_the_newest_target() {
        let mut r = SwingRetarget::new(0.6);
        r.reset(0.05);
        assert!(r.retarget(0.25, 0.12));
        assert!(r.retarget(0.4, 0.09));
        assert!((r.target() - 0.09).abs() < 1e-15);
        assert!((r.derivs(0.6)[0] - 0.09).abs() < 1e-12);
        assert_eq!(r.derivs(0.0), [0.0; N_END]);
        let h = 1e-6;
        for &s in &[0.1, 0.25 + 1e-3, 0.33, 0.41, 0.55] {
            for k in 1..N_END {
                let fd = (r.derivs(s + h)[k - 1] - r.derivs(s - h)[k - 1]) / (2.0 * h);
                let an = r.derivs(s)[k];
                assert!(
                    (fd - an).abs() < 1e-4 * (1.0 + an.abs()),
                    "s {s} k {k}: {fd} vs {an}"
                );
            }
        }
        // Continuous at a re-target's start: the new term starts flat.
        let (a, b) = (r.derivs(0.4 - 1e-9), r.derivs(0.4 + 1e-9));
        for k in 0..N_END {
            assert!((a[k] - b[k]).abs() < 1e-5 * (1.0 + a[k].abs()), "k {k}");
        }
    }
}
