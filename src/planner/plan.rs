//! A computed plan: CoM spline, footholds, contact sequence, and the foot
//! wrenches they imply.
use super::schedule::{FootRef, Schedule};
use super::{PlanStatus, PlannerSettings};
use crate::spline::BSpline;
use serde::Serialize;

/// One loaded foot at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootLoad {
    /// Sole x in the world [m].
    pub x: f64,
    /// Wrench on the robot at the sole, world-aligned `[f_x, f_z, tau_y]`
    /// [N, N, Nm]; CoP `p = -tau_y / f_z`.
    #[serde(rename = "W")]
    pub w: [f64; 3],
}

/// The plan at one instant (one entry of `samples` in `seawalk plan --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Plan time [s].
    pub t: f64,
    /// CoM x [m] (world).
    pub com_x: f64,
    /// CoM height [m].
    pub com_z: f64,
    /// CoM horizontal acceleration [m/s^2].
    pub com_xdd: f64,
    /// CoM vertical acceleration [m/s^2] (0: constant height).
    pub com_zdd: f64,
    /// Loaded feet (one in SSP, two in DSP while both carry load).
    pub feet: Vec<FootLoad>,
}

/// Result of a planning call; see [`PlanStatus`] for when it is valid.
#[derive(Debug, Clone)]
pub struct Plan {
    pub(super) status: PlanStatus,
    pub(super) iterations: usize,
    pub(super) spline: BSpline,
    /// Spline coefficients of x relative to the stance sole [m].
    pub(super) coeffs: Vec<f64>,
    pub(super) footholds_rel: Vec<f64>,
    pub(super) schedule: Schedule,
    pub(super) stance_x: f64,
    pub(super) previous_x: f64,
    pub(super) height: f64,
    pub(super) mass: f64,
    pub(super) gravity: f64,
    pub(super) max_violation: f64,
    pub(super) cost: f64,
    pub(super) tie_break: f64,
}

impl Plan {
    pub(super) fn empty(s: &PlannerSettings, spline: BSpline) -> Self {
        let n = spline.n_coeffs();
        Plan {
            status: PlanStatus::InvalidInput,
            iterations: 0,
            spline,
            coeffs: vec![0.0; n],
            footholds_rel: Vec::with_capacity(s.max_steps()),
            schedule: Schedule::with_capacity(s),
            stance_x: 0.0,
            previous_x: 0.0,
            height: s.com_height,
            mass: s.mass,
            gravity: s.gravity,
            max_violation: f64::INFINITY,
            cost: f64::NAN,
            tie_break: f64::NAN,
        }
    }

    /// How the solve ended.
    pub fn status(&self) -> PlanStatus {
        self.status
    }
    /// QP active-set changes (both fallback phases included).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Future footholds in touchdown order, world x [m].
    pub fn footholds(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.footholds_rel.iter().map(move |d| d + self.stance_x)
    }
    /// Touchdown times of [`Self::footholds`] [s].
    pub fn touchdowns(&self) -> &[f64] {
        self.schedule.touchdowns()
    }
    /// Length of the next step, relative to the stance sole [m].
    pub fn next_step_length(&self) -> Option<f64> {
        self.footholds_rel.first().copied()
    }
    /// Largest violation of (6) on the grid [m of CoP]: 0 when solved, the
    /// fallback's slack when infeasible.
    pub fn max_violation(&self) -> f64 {
        self.max_violation
    }
    /// Value of (15) (terminal terms and `a2 int xdd^2`).
    pub fn cost(&self) -> f64 {
        self.cost
    }
    /// Value of the tie-break term.
    pub fn tie_break(&self) -> f64 {
        self.tie_break
    }
    /// CoM height [m].
    pub fn height(&self) -> f64 {
        self.height
    }
    /// The contact sequence.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }
    /// Spline coefficients of the CoM x relative to the stance sole [m].
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs
    }

    /// CoM `[x, xd, xdd]` at plan time `t` (world x) [m, m/s, m/s^2].
    pub fn com(&self, t: f64) -> [f64; 3] {
        let e = |k| self.spline.eval(&self.coeffs, t, k);
        [e(0) + self.stance_x, e(1), e(2)]
    }

    fn foot_x(&self, f: FootRef) -> f64 {
        self.stance_x
            + match f {
                FootRef::Known(p) => p,
                FootRef::Var(k) => self.footholds_rel.get(k).copied().unwrap_or(f64::NAN),
            }
    }

    /// Loaded soles at `t` with their wrenches: the point-mass wrench
    /// `m (g + xdd_c)` moved to the load-weighted point `r = sum alpha_i s_i`,
    /// each foot carrying `alpha_i` of it at its own sole with the same CoP
    /// offset. Feet with zero share are left out. Returns the count.
    pub fn foot_loads(&self, t: f64, out: &mut [FootLoad; 2]) -> usize {
        let [x, _, xdd] = self.com(t);
        let sup = self.schedule.support(t);
        let r: f64 = sup.iter().map(|(f, a)| a * self.foot_x(*f)).sum();
        let fx = self.mass * xdd;
        let fz = self.mass * self.gravity;
        // Moment about +y of the wrench at r that has zero moment about the
        // CoM (x, h): tau_r = h f_x + (r - x) f_z.
        let tau_r = self.height * fx + (r - x) * fz;
        let mut n = 0;
        for (f, a) in sup {
            if a > 0.0 {
                out[n] = FootLoad {
                    x: self.foot_x(f),
                    w: [a * fx, a * fz, a * tau_r],
                };
                n += 1;
            }
        }
        n
    }

    /// Samples every `dt` over the horizon (allocates; for output).
    pub fn samples(&self, dt: f64) -> Vec<Sample> {
        let (_, t1) = self.spline.domain();
        let n = (t1 / dt).round() as usize;
        (0..=n)
            .map(|i| {
                let t = (i as f64 * dt).min(t1);
                let [x, _, xdd] = self.com(t);
                let mut loads = [FootLoad {
                    x: 0.0,
                    w: [0.0; 3],
                }; 2];
                let k = self.foot_loads(t, &mut loads);
                Sample {
                    t,
                    com_x: x,
                    com_z: self.height,
                    com_xdd: xdd,
                    com_zdd: 0.0,
                    feet: loads[..k].to_vec(),
                }
            })
            .collect()
    }
}
