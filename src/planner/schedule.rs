//! Contact sequence over the horizon and the load split (9) between feet.
use super::{Phase, PlannerSettings};

/// A sole the planner knows or chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FootRef {
    /// A known sole at this x relative to the stance sole [m].
    Known(f64),
    /// The k-th future foothold (0 = next touchdown), a decision variable.
    Var(usize),
}

/// One phase of the contact sequence, on plan time `[t0, t1)` [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start [s].
    pub t0: f64,
    /// End [s].
    pub t1: f64,
    /// Time into the phase at `t0` [s] (non-zero only for the first segment).
    pub tau0: f64,
    /// Sole carrying the load first (the only one in SSP; the rear one in DSP).
    pub rear: FootRef,
    /// Sole taking over in DSP (`None` in SSP).
    pub front: Option<FootRef>,
}

/// Weight `alpha` of the rear foot during a DSP at normalised time
/// `u = tau / t_dsp` in [0, 1]: `1 - (10u^3 - 15u^4 + 6u^5)`, going from 1 to 0
/// with first and second derivatives zero at both ends, so the planned
/// wrenches are C2 across touchdown and lift-off.
pub fn alpha(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    1.0 - u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// The contact sequence of one plan: at most `max_steps + 2` segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    segments: Vec<Segment>,
    n_steps: usize,
    touchdowns: Vec<f64>,
    t_dsp: f64,
}

impl Schedule {
    /// Empty schedule with room for the settings' horizon (allocates).
    pub fn with_capacity(s: &PlannerSettings) -> Self {
        let cap = 2 * s.max_steps() + 3;
        Schedule {
            segments: Vec::with_capacity(cap),
            n_steps: 0,
            touchdowns: Vec::with_capacity(cap),
            t_dsp: s.t_dsp,
        }
    }

    /// Fill in the sequence from `phase` at `t_in_phase` over the horizon;
    /// `previous_rel` is the rear/swing-origin sole relative to the stance
    /// sole [m]. Allocation-free once sized by [`Self::with_capacity`].
    pub fn build(&mut self, s: &PlannerSettings, phase: Phase, t_in_phase: f64, previous_rel: f64) {
        self.segments.clear();
        self.touchdowns.clear();
        self.t_dsp = s.t_dsp;
        let mut t = 0.0;
        let mut cur = FootRef::Known(0.0);
        let mut k = 0;
        let (mut in_ssp, mut tau) = match phase {
            Phase::Ssp => (true, t_in_phase),
            Phase::Dsp => (false, t_in_phase),
        };
        let mut rear_dsp = FootRef::Known(previous_rel);
        while t < s.horizon {
            if in_ssp {
                let t1 = t + s.t_ssp - tau;
                self.segments.push(Segment {
                    t0: t,
                    t1,
                    tau0: tau,
                    rear: cur,
                    front: None,
                });
                t = t1;
                if t < s.horizon {
                    self.touchdowns.push(t);
                    rear_dsp = cur;
                    cur = FootRef::Var(k);
                    k += 1;
                }
            } else {
                let t1 = t + s.t_dsp - tau;
                let front = if phase == Phase::Dsp && self.segments.is_empty() {
                    FootRef::Known(0.0)
                } else {
                    cur
                };
                self.segments.push(Segment {
                    t0: t,
                    t1,
                    tau0: tau,
                    rear: rear_dsp,
                    front: Some(front),
                });
                cur = front;
                t = t1;
            }
            in_ssp = !in_ssp;
            tau = 0.0;
        }
        self.n_steps = k;
    }

    /// Copy `other` into `self` without allocating (within capacity); the
    /// derived `clone_from` would allocate new vectors.
    pub fn copy_from(&mut self, other: &Schedule) {
        self.segments.clone_from(&other.segments);
        self.touchdowns.clone_from(&other.touchdowns);
        self.n_steps = other.n_steps;
        self.t_dsp = other.t_dsp;
    }

    /// Number of future footholds (touchdowns strictly inside the horizon).
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }
    /// Touchdown times of the future footholds [s].
    pub fn touchdowns(&self) -> &[f64] {
        &self.touchdowns
    }
    /// The segments in time order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Loaded soles at plan time `t` [s] with their load shares (summing to
    /// 1); the second entry is `None` in SSP.
    pub fn support(&self, t: f64) -> [(FootRef, f64); 2] {
        let seg = self
            .segments
            .iter()
            .find(|g| t < g.t1)
            .or(self.segments.last())
            .copied()
            .unwrap_or(Segment {
                t0: 0.0,
                t1: 0.0,
                tau0: 0.0,
                rear: FootRef::Known(0.0),
                front: None,
            });
        match seg.front {
            None => [(seg.rear, 1.0), (seg.rear, 0.0)],
            Some(front) => {
                let a = alpha((t - seg.t0 + seg.tau0) / self.t_dsp);
                [(seg.rear, a), (front, 1.0 - a)]
            }
        }
    }
}
