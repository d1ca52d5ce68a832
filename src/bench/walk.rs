//! `seawalk bench walk`: one walking-controller tick (pattern generator:
//! trajectory evaluation through the chain kernel, contact modes, the
//! foot-placement heuristic (17); the balancing controller (18)-(22) and
//! the SEA cascade) against the balancing-controller tick alone on the very
//! same sensed states and desired samples, in the same run.
//!
//! A flat walk is simulated once in closed loop with every sensed state
//! recorded (untimed). The recorded states are then replayed into a fresh
//! walking controller (deterministic: the same inputs give the same
//! ticks), timing each tick and keeping its desired sample; the baseline
//! replays the same sensed states and desired samples into a balancing
//! controller with the walking controller's settings.
//!
//! From a library (`--library`), the walk changes speed (0.14 -> 0.248 m
//! steps through the entries and predictions between), so steps blend (14)
//! from one primitive into the next; the ticks inside a blending SSP are
//! also reported on their own.
use super::alloc_counter;
use super::stats::Stats;
use crate::control::balance::{
    BalanceController, BalanceSettings, DesiredSample, SensedState, TaskStiffness,
};
use crate::gait::Primitive;
use crate::library::Library;
use crate::model::Model;
use crate::sim::controller::{Controller, Sensed};
use crate::sim::simulation::{Recording, Simulation};
use crate::walk::{
    library_reference, walk_scene, Selection, StepReference, StepSequence, WalkController,
    WalkPhase, WalkSettings, WalkSpec,
};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

/// Goal for the median walking tick \[us\] (issue 12).
pub const GOAL_US: f64 = 10.0;

/// Measured numbers.
#[derive(Debug, Clone, Serialize)]
pub struct WalkBench {
    /// Steps walked in the recorded walk.
    pub steps: usize,
    /// Its status (`completed`, `fell`, ...).
    pub walk_status: String,
    /// Ticks timed (every tick of the walk).
    pub ticks: usize,
    /// Walking tick \[us\]: median, p99, min.
    pub walk_us: Stats,
    /// Slowest walking tick \[us\] (a touchdown, where the step is re-anchored).
    pub walk_max_us: f64,
    /// Baseline: the balancing controller alone on the same states \[us\].
    pub balance_us: Stats,
    /// Slowest baseline tick \[us\].
    pub balance_max_us: f64,
    /// `walk_us.median / balance_us.median`.
    pub ratio: f64,
    /// Heap allocations over all timed walking ticks (`None` without the
    /// counting allocator).
    pub walk_allocations: Option<u64>,
    /// The goal \[us\].
    pub goal_us: f64,
    /// Ticks inside the SSP of a step blending between two primitives.
    pub blend_ticks: usize,
    /// Those ticks \[us\] (`None` when no step blended).
    pub blend_us: Option<Stats>,
    /// The other SSP ticks (one primitive) \[us\], the blend's comparison.
    pub ssp_us: Option<Stats>,
}

/// What the benchmark walks.
#[derive(Debug, Clone, Copy)]
pub enum WalkSource<'a> {
    /// One primitive, every step.
    Primitive(&'a Primitive),
    /// A library's primitives at these commanded step lengths, blended.
    Library(&'a Library, &'a [f64]),
}

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum WalkBenchError {
    /// The walk could not be set up.
    #[error(transparent)]
    Walk(#[from] crate::walk::WalkError),
    /// The simulation could not be set up.
    #[error("{0}")]
    Setup(String),
    /// No tick to time.
    #[error("the walk produced no tick")]
    NoTicks,
}

/// Records every sensed state the simulator hands its controller.
struct Recorder {
    inner: WalkController,
    sensed: Rc<RefCell<Vec<Sensed>>>,
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        "walk"
    }
    fn tick(&mut self, s: &Sensed) -> crate::model::Vec6 {
        self.sensed.borrow_mut().push(*s);
        self.inner.step(s)
    }
}

fn controller(
    model: &Model,
    source: WalkSource,
    spec: &WalkSpec,
) -> Result<(crate::sim::scene::Scene, WalkController), WalkBenchError> {
    let setup = |e: String| WalkBenchError::Setup(e);
    let (r, seq) = match source {
        WalkSource::Primitive(p) => (
            StepReference::new(p).map_err(|e| setup(e.to_string()))?,
            None,
        ),
        WalkSource::Library(lib, commanded) => {
            let grid = crate::walk::experiment::PREDICT_GRID_M;
            let r = library_reference(lib, Selection::Predict { grid }, commanded[0])
                .map_err(|e| setup(e.to_string()))?;
            let seq = StepSequence::new(&r, commanded.to_vec()).map_err(setup)?;
            (r, Some(seq))
        }
    };
    let (scene, mut pattern) = walk_scene(model, r, spec)?;
    if let Some(seq) = seq {
        pattern.set_sequence(seq);
    }
    let c = WalkController::new(model, pattern, spec.walk)
        .map_err(|e| WalkBenchError::Setup(e.to_string()))?;
    Ok((scene, c))
}

/// The balancing controller as the walking controller builds it (its
/// contact ramp and fixed stiffnesses).
fn balance_like_walk(model: &Model, spec: &WalkSpec) -> Result<BalanceController, WalkBenchError> {
    let diag =
        |k: [f64; 3]| TaskStiffness::Fixed(Matrix3::from_diagonal(&Vector3::new(k[0], k[1], k[2])));
    let s = BalanceSettings {
        ramp_time: spec.pattern.ramp_time,
        com_stiffness: diag(spec.walk.com_stiffness),
        swing_stiffness: diag(spec.walk.swing_stiffness),
        ..BalanceSettings::default()
    };
    BalanceController::new(model, s).map_err(|e| WalkBenchError::Setup(e.to_string()))
}

fn stats(v: &mut [f64]) -> Result<(Stats, f64), WalkBenchError> {
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Stats::of(v)
        .map(|s| (s, max))
        .ok_or(WalkBenchError::NoTicks)
}

/// Runs the benchmark on `source` for a flat walk of `steps` steps.
pub fn run(model: &Model, source: WalkSource, steps: usize) -> Result<WalkBench, WalkBenchError> {
    let mut spec = WalkSpec::flat("bench-walk", steps);
    spec.walk = WalkSettings::default();
    // 1. The closed loop, recording the sensed states (untimed).
    let (scene, ctl) = controller(model, source, &spec)?;
    let ticks_max = (scene.sim.duration_s / scene.sim.control_dt_s).ceil() as usize + 2;
    let sensed = Rc::new(RefCell::new(Vec::with_capacity(ticks_max)));
    let rec = Recorder {
        inner: ctl,
        sensed: Rc::clone(&sensed),
    };
    let mut sim = Simulation::with_controller(&scene, model.clone(), Box::new(rec))
        .map_err(|e| WalkBenchError::Setup(e.to_string()))?;
    sim.set_recording(Recording::Off)
        .map_err(|e| WalkBenchError::Setup(e.to_string()))?;
    let outcome = sim.run();
    drop(sim);
    let sensed = Rc::try_unwrap(sensed)
        .map_err(|_| WalkBenchError::Setup("sensed states still shared".into()))?
        .into_inner();
    if sensed.is_empty() {
        return Err(WalkBenchError::NoTicks);
    }
    // 2. The walking controller replayed on them, each tick timed.
    let (_, mut walk) = controller(model, source, &spec)?;
    let n = sensed.len();
    let mut t_walk = Vec::with_capacity(n);
    let mut blending = Vec::with_capacity(n);
    let mut desired: Vec<DesiredSample> = Vec::with_capacity(n);
    let a0 = alloc_counter::thread_allocations();
    for s in &sensed {
        let t0 = Instant::now();
        let tau = walk.step(s);
        t_walk.push(t0.elapsed().as_secs_f64() * 1e6);
        std::hint::black_box(tau);
        if let Some(l) = walk.last_tick() {
            desired.push(l.pattern.desired);
        }
        let [from, to] = walk.pattern().frame().primitives;
        let ssp = walk.pattern().phase() == WalkPhase::Ssp;
        blending.push(ssp.then_some(from != to));
    }
    let allocs = alloc_counter::thread_allocations() - a0;
    let ssp_ticks = |blend: bool| -> Vec<f64> {
        t_walk
            .iter()
            .zip(&blending)
            .filter(|(_, b)| **b == Some(blend))
            .map(|(t, _)| *t)
            .collect()
    };
    let (mut t_blend, mut t_ssp) = (ssp_ticks(true), ssp_ticks(false));
    // 3. The baseline: the balancing controller alone, same states and samples.
    let mut bal = balance_like_walk(model, &spec)?;
    let mut t_bal = Vec::with_capacity(n);
    for (s, d) in sensed.iter().zip(&desired) {
        let st = SensedState {
            y: s.y,
            yd: s.yd,
            theta: s.theta,
            thetad: s.thetad,
        };
        let t0 = Instant::now();
        let out = bal.tick(&st, d);
        t_bal.push(t0.elapsed().as_secs_f64() * 1e6);
        let _ = std::hint::black_box(out);
    }
    let (walk_us, walk_max_us) = stats(&mut t_walk)?;
    let (balance_us, balance_max_us) = stats(&mut t_bal)?;
    Ok(WalkBench {
        steps,
        walk_status: outcome.status.label().to_string(),
        ticks: n,
        ratio: walk_us.median / balance_us.median,
        walk_us,
        walk_max_us,
        balance_us,
        balance_max_us,
        walk_allocations: alloc_counter::installed().then_some(allocs),
        goal_us: GOAL_US,
        blend_ticks: t_blend.len(),
        blend_us: Stats::of(&mut t_blend),
        ssp_us: Stats::of(&mut t_ssp),
    })
}
