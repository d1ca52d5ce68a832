//! What the walking controller records while it runs: a decimated trace of
//! planned vs measured CoM and trunk pitch, the touchdowns, the cost of
//! transport integrals and the worst tracking errors. Everything is
//! preallocated: a full buffer drops rows rather than allocating in a tick.
use super::controller::Touchdown;
use super::cot::CotAccumulator;
use super::pattern::WalkPhase;
use crate::gait::PowerModel;
use nalgebra::Vector2;
use serde::Serialize;

/// One trace row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time \[s\].
    pub t: f64,
    /// Phase.
    pub phase: WalkPhase,
    /// Step index.
    pub step: usize,
    /// Desired CoM x, z \[m\].
    pub com_desired: [f64; 2],
    /// Measured CoM x, z \[m\].
    pub com_measured: [f64; 2],
    /// Measured CoM x velocity \[m/s\].
    pub com_vx: f64,
    /// Desired and measured trunk pitch \[rad\].
    pub pitch: [f64; 2],
    /// Heuristic adjustment of the touchdown target \[m\].
    pub adjust_x: f64,
    /// Fractions the legs reached of the plan's trunk offset and of the
    /// step's other offsets (1: all; -1: out of reach, the last sample held).
    pub reach: [f64; 2],
}

/// The record of one walk.
#[derive(Debug, Clone)]
pub struct WalkRecord {
    /// Trace rows, every `trace_every` ticks.
    pub trace: Vec<TraceRow>,
    /// Ticks between trace rows.
    pub trace_every: usize,
    /// Touchdowns.
    pub touchdowns: Vec<Touchdown>,
    /// Cost-of-transport integrals over the walking steps only (start and
    /// stop excluded, as for the primitive's own figures).
    pub cot: CotAccumulator,
    /// Measured CoM x when the first walking step began and at the last
    /// walking step's end \[m\].
    pub cot_span: [Option<f64>; 2],
    /// Largest |desired - measured| CoM x, z during the steps \[m\].
    pub max_com_error: [f64; 2],
    /// Sum of squared CoM x errors and their count (for the RMS).
    pub com_error_sq: (f64, usize),
    /// Largest |trunk pitch| \[rad\].
    pub max_pitch: f64,
    /// Ticks seen.
    pub ticks: usize,
    /// The first fall the controller's detector saw, with its time \[s\].
    pub detector: Option<(f64, super::fall::FallState)>,
}

impl WalkRecord {
    /// Room for `duration_s` at a tick of `dt` with a row every `trace_every` ticks.
    pub fn new(duration_s: f64, dt: f64, trace_every: usize, steps: usize) -> WalkRecord {
        let rows = (duration_s / dt / trace_every.max(1) as f64).ceil() as usize + 8;
        WalkRecord {
            trace: Vec::with_capacity(rows),
            trace_every: trace_every.max(1),
            touchdowns: Vec::with_capacity(steps + 8),
            cot: CotAccumulator::new(PowerModel::default()),
            cot_span: [None; 2],
            max_com_error: [0.0; 2],
            com_error_sq: (0.0, 0),
            max_pitch: 0.0,
            ticks: 0,
            detector: None,
        }
    }

    /// RMS of the CoM x tracking error during the steps \[m\].
    pub fn com_error_rms(&self) -> f64 {
        if self.com_error_sq.1 == 0 {
            0.0
        } else {
            (self.com_error_sq.0 / self.com_error_sq.1 as f64).sqrt()
        }
    }

    /// Distance over which the CoT integrals ran \[m\].
    pub fn cot_distance(&self) -> Option<f64> {
        match self.cot_span {
            [Some(a), Some(b)] => Some(b - a),
            _ => None,
        }
    }

    /// Adds a walking tick's CoM tracking (measured and desired `(x, z)`):
    /// the CoT span's end, the worst errors and the RMS sums.
    pub(crate) fn add_walking_tick(&mut self, com_m: Vector2<f64>, com_d: Vector2<f64>) {
        self.cot_span[1] = Some(com_m[0]);
        let ex = (com_m[0] - com_d[0]).abs();
        let ez = (com_m[1] - com_d[1]).abs();
        self.max_com_error[0] = self.max_com_error[0].max(ex);
        self.max_com_error[1] = self.max_com_error[1].max(ez);
        self.com_error_sq.0 += ex * ex;
        self.com_error_sq.1 += 1;
    }

    /// Pushes `x` if there is room (never reallocates).
    pub(crate) fn push_bounded<T>(v: &mut Vec<T>, x: T) {
        if v.len() < v.capacity() {
            v.push(x);
        }
    }
}
