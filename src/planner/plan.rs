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

/// A loaded foot in a [`Sample`]: [`FootLoad`] plus the sole's height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampleFoot {
    /// Sole x in the world [m].
    pub x: f64,
    /// Sole height relative to the stance sole [m] (0 on flat ground).
    pub z: f64,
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
    /// CoM height relative to the stance sole [m].
    pub com_z: f64,
    /// CoM horizontal acceleration [m/s^2].
    pub com_xdd: f64,
    /// CoM vertical acceleration [m/s^2] (0: constant height).
    pub com_zdd: f64,
    /// Loaded feet (one in SSP, two in DSP while both carry load).
    pub feet: Vec<SampleFoot>,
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
    /// With the height spline: z coefficients (relative to the stance sole).
    pub(super) vertical: bool,
    pub(super) zcoeffs: Vec<f64>,
    /// Heights of the future footholds and of the previous sole relative to
    /// the stance sole [m] (height spline only).
    pub(super) foot_heights: Vec<f64>,
    pub(super) previous_z: f64,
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
            vertical: false,
            zcoeffs: vec![0.0; n],
            foot_heights: Vec::with_capacity(s.max_steps()),
            previous_z: 0.0,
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
    /// CoM height [m] of the constant-height plan; with the height spline
    /// its height at t = 0 (see [`Self::com_z`]).
    pub fn height(&self) -> f64 {
        self.height
    }
    /// True when the plan has the CoM height spline.
    pub fn has_height_spline(&self) -> bool {
        self.vertical
    }
    /// CoM `[z, zd, zdd]` at plan time `t`, z relative to the stance sole
    /// [m, m/s, m/s^2]; `[height, 0, 0]` at constant height.
    pub fn com_z(&self, t: f64) -> [f64; 3] {
        if !self.vertical {
            return [self.height, 0.0, 0.0];
        }
        let e = |k| self.spline.eval(&self.zcoeffs, t, k);
        [e(0), e(1), e(2)]
    }
    /// Spline coefficients of the CoM height relative to the stance sole
    /// (height spline only; empty otherwise).
    pub fn z_coefficients(&self) -> &[f64] {
        if self.vertical {
            &self.zcoeffs
        } else {
            &[]
        }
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

    /// Height of a sole relative to the stance sole [m] (0 at constant
    /// height; with the height spline the state's `step_heights`, the last
    /// one repeated, and `previous_z` for the previous sole).
    fn foot_z(&self, f: FootRef) -> f64 {
        if !self.vertical {
            return 0.0;
        }
        sole_height(
            f,
            &self.foot_heights,
            self.previous_x - self.stance_x,
            self.previous_z,
        )
    }

    /// Loaded soles at `t` with their wrenches: the point-mass wrench
    /// `m (g + zdd_c, xdd_c)` with zero moment about the CoM moved to the
    /// load-weighted point `r = sum alpha_i s_i` (height `e = sum alpha_i
    /// e_i`), each foot carrying `alpha_i` of it at its own sole with the
    /// same CoP offset. Feet with zero share are left out. Returns the count.
    pub fn foot_loads(&self, t: f64, out: &mut [FootLoad; 2]) -> usize {
        let mut z = [0.0; 2];
        self.loads(t, out, &mut z)
    }

    /// [`Self::foot_loads`] with the sole heights in `heights`.
    fn loads(&self, t: f64, out: &mut [FootLoad; 2], heights: &mut [f64; 2]) -> usize {
        let [x, _, xdd] = self.com(t);
        let [z, _, zdd] = self.com_z(t);
        let sup = self.schedule.support(t);
        let r: f64 = sup.iter().map(|(f, a)| a * self.foot_x(*f)).sum();
        let e: f64 = sup.iter().map(|(f, a)| a * self.foot_z(*f)).sum();
        let fx = self.mass * xdd;
        let fz = self.mass * (self.gravity + zdd);
        // Moment about +y of the wrench at (r, e) that has zero moment about
        // the CoM (x, z): tau_r = (z - e) f_x + (r - x) f_z.
        let tau_r = (z - e) * fx + (r - x) * fz;
        let mut n = 0;
        for (f, a) in sup {
            if a > 0.0 {
                out[n] = FootLoad {
                    x: self.foot_x(f),
                    w: [a * fx, a * fz, a * tau_r],
                };
                heights[n] = self.foot_z(f);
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
                let [z, _, zdd] = self.com_z(t);
                let mut loads = [FootLoad {
                    x: 0.0,
                    w: [0.0; 3],
                }; 2];
                let mut heights = [0.0; 2];
                let k = self.loads(t, &mut loads, &mut heights);
                Sample {
                    t,
                    com_x: x,
                    com_z: z,
                    com_xdd: xdd,
                    com_zdd: zdd,
                    feet: (0..k)
                        .map(|i| SampleFoot {
                            x: loads[i].x,
                            z: heights[i],
                            w: loads[i].w,
                        })
                        .collect(),
                }
            })
            .collect()
    }
}

/// Height of sole `f` relative to the stance sole [m]: the k-th future
/// foothold at `heights[k]` (the last entry repeated, 0 without entries),
/// the previous sole (at `previous_rel` from the stance sole) at
/// `previous_z`, the stance sole at 0.
pub(super) fn sole_height(f: FootRef, heights: &[f64], previous_rel: f64, previous_z: f64) -> f64 {
    match f {
        FootRef::Var(k) => heights.get(k).or(heights.last()).copied().unwrap_or(0.0),
        FootRef::Known(p) if p == previous_rel && p != 0.0 => previous_z,
        FootRef::Known(_) => 0.0,
    }
}
