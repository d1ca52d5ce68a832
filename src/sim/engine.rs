//! The fixed-step integrator over a set of [`Multibody`] bodies in contact
//! with the static [`Terrain`] and with each other's [`Surface`](super::body::Surface)s.
//!
//! Default integrator: **linearly implicit (semi-implicit) Euler**,
//! implicit in the contact forces and the stiff internal forces. With the
//! stiff force linearised, `K = -∂f/∂q` and `D = -∂f/∂v`, one step solves
//!
//! ```text
//! (M + dt D + dt² K) Δv = dt (f - dt K v),   v⁺ = v + Δv,   q⁺ = q + dt v⁺
//! ```
//!
//! which is backward Euler to first order: stable for contact stiffnesses
//! and damper rates far beyond `1/dt²` and `1/dt`, and symplectic Euler for
//! everything not linearised. `K` and `D` are assembled per frame from the
//! per-point contact tangents (`k_n n nᵀ + k_t t tᵀ`), so the step matrix
//! stays symmetric positive definite and a Cholesky solves it (an envelope
//! Cholesky in reversed coordinate order: bodies list loosely coupled
//! internal coordinates such as motor angles last, and those cost almost
//! nothing to eliminate first).
//!
//! [`Integrator::Rk4`], classical explicit Runge–Kutta, is offered for
//! accuracy checks on smooth problems (energy conservation); it is not
//! stiff-stable and needs small steps with contacts.
use super::assembly::{Anchor, Core, FrameCache, Pair, Target};
pub use super::assembly::{ContactStats, MAX_SURFACES};
use super::body::{Energy, Multibody};
use super::contact::{ContactParamError, ContactParams};
use super::terrain::Terrain;
use crate::util::dense::{envelope_cholesky, envelope_solve};
use nalgebra::Vector3;
use thiserror::Error;

/// Time-stepping scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Linearly implicit Euler, implicit in contacts and stiff internal
    /// forces (default; first order, stiff-stable).
    SemiImplicitEuler,
    /// Classical explicit 4th-order Runge–Kutta (accuracy checks only).
    Rk4,
}

/// Default fixed step \[s\] (scene files and [`EngineSettings`] alike).
pub const DEFAULT_DT_S: f64 = 5e-4;
/// Largest accepted step \[s\]: the contact defaults are stable up to
/// about 2 ms (scene files and [`Engine::new`] alike).
pub const MAX_DT_S: f64 = 2e-3;
/// Default penetration \[m\] counted as divergence (tunnelling).
pub const DEFAULT_MAX_PENETRATION_M: f64 = 0.05;

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSettings {
    /// Fixed step \[s\]. Default 0.5 ms; the contact defaults are stable up to
    /// about 2 ms, accuracy of impacts degrades above 0.5 ms.
    pub dt: f64,
    /// Scheme. Default [`Integrator::SemiImplicitEuler`].
    pub integrator: Integrator,
    /// Penetration \[m\] beyond which a run is reported as diverged (a body
    /// tunnelled through the ground). Default 0.05.
    pub max_penetration: f64,
}

impl Default for EngineSettings {
    fn default() -> Self {
        EngineSettings {
            dt: DEFAULT_DT_S,
            integrator: Integrator::SemiImplicitEuler,
            max_penetration: DEFAULT_MAX_PENETRATION_M,
        }
    }
}

impl EngineSettings {
    /// Ok when every field is in range (called by [`Engine::new`]).
    pub fn validate(&self) -> Result<(), EngineError> {
        if !(self.dt > 0.0 && self.dt.is_finite() && self.dt <= MAX_DT_S) {
            return Err(EngineError::Settings {
                field: "dt_s",
                value: self.dt,
                reason: "must be in (0, MAX_DT_S = 0.002]",
            });
        }
        if !(self.max_penetration > 0.0 && self.max_penetration.is_finite()) {
            return Err(EngineError::Settings {
                field: "max_penetration",
                value: self.max_penetration,
                reason: "must be > 0",
            });
        }
        Ok(())
    }
}

/// Misuse caught when building an [`Engine`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EngineError {
    /// A setting is out of range.
    #[error("sim.{field} = {value}: {reason}")]
    Settings {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A contact parameter is out of range.
    #[error(transparent)]
    Contact(#[from] ContactParamError),
    /// The initial state does not have the bodies' total size.
    #[error("initial {what} has {got} entries, the bodies have {expected} coordinates")]
    Dimension {
        /// `q` or `v`.
        what: &'static str,
        /// Sum of the bodies' `ndof`.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A body declares an unusable segment.
    #[error("body {body} segment {segment}: {reason}")]
    Segment {
        /// Body index.
        body: usize,
        /// Segment index within the body.
        segment: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The initial state is not finite.
    #[error("initial state has a non-finite entry at index {0}")]
    NotFinite(usize),
}

/// How a step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// The step was taken.
    Ok,
    /// The step matrix lost positive definiteness at this pivot (the state
    /// was left unchanged).
    Singular {
        /// Pivot index.
        index: usize,
    },
    /// The new state has a NaN or infinity (the state was left unchanged).
    NonFinite,
}

impl StepStatus {
    /// `true` unless the step failed.
    pub fn is_ok(&self) -> bool {
        matches!(self, StepStatus::Ok)
    }
}

#[derive(Debug, Clone)]
struct Rk4Ws {
    q: Vec<f64>,
    v: Vec<f64>,
    dq: [Vec<f64>; 4],
    dv: [Vec<f64>; 4],
}

/// The simulation engine: global state `q`, `v` (the bodies' coordinates
/// concatenated in order), friction anchors and all workspaces, sized once.
#[derive(Debug, Clone)]
pub struct Engine {
    settings: EngineSettings,
    core: Core,
    q: Vec<f64>,
    v: Vec<f64>,
    steps: u64,
    rk: Rk4Ws,
}

/// Where each body's coordinates, frames and segments start in the global
/// arrays, and one frame cache per body frame.
struct Layout {
    n: usize,
    ndofs: Vec<usize>,
    offsets: Vec<usize>,
    frame_first: Vec<usize>,
    seg_first: Vec<usize>,
    frames: Vec<FrameCache>,
    nseg: usize,
}

impl Layout {
    fn of(bodies: &[&dyn Multibody]) -> Layout {
        let ndofs: Vec<usize> = bodies.iter().map(|b| b.ndof()).collect();
        let mut l = Layout {
            n: ndofs.iter().sum(),
            offsets: Vec::with_capacity(bodies.len()),
            frame_first: Vec::with_capacity(bodies.len()),
            seg_first: Vec::with_capacity(bodies.len()),
            frames: Vec::new(),
            nseg: 0,
            ndofs,
        };
        let mut off = 0;
        for (b, body) in bodies.iter().enumerate() {
            let nd = l.ndofs[b];
            l.offsets.push(off);
            off += nd;
            l.frame_first.push(l.frames.len());
            l.seg_first.push(l.nseg);
            l.nseg += body.segments().len();
            l.frames.extend((0..body.n_frames()).map(|_| FrameCache {
                body: b,
                pose: Vector3::zeros(),
                vel: Vector3::zeros(),
                jac: vec![0.0; 3 * nd],
                cols: Vec::with_capacity(nd),
            }));
        }
        l
    }
}

/// The initial state has the bodies' total size and is finite.
fn check_state(n: usize, q0: &[f64], v0: &[f64]) -> Result<(), EngineError> {
    for (what, x) in [("q", q0), ("v", v0)] {
        if x.len() != n {
            return Err(EngineError::Dimension {
                what,
                expected: n,
                got: x.len(),
            });
        }
    }
    match q0.iter().chain(v0).position(|x| !x.is_finite()) {
        Some(i) => Err(EngineError::NotFinite(i)),
        None => Ok(()),
    }
}

/// The surfaces of body `ob` (global frame indices) as a contact target.
fn body_target(ob: usize, other: &dyn Multibody, frame_first: &[usize]) -> Option<Target> {
    let ss = other.surfaces();
    if ss.is_empty() {
        return None;
    }
    let mut frames = [0; MAX_SURFACES];
    let mut surfaces = [None; MAX_SURFACES];
    for (k, s) in ss.iter().take(MAX_SURFACES).enumerate() {
        frames[k] = frame_first[ob] + s.frame;
        surfaces[k] = Some(*s);
    }
    Some(Target::Body {
        n: ss.len().min(MAX_SURFACES),
        frames,
        surfaces,
    })
}

/// Every (segment, target) contact pair: each segment against the terrain
/// and against every other body's surfaces; returns them with the total
/// number of contact points (one friction anchor each).
fn contact_pairs(
    bodies: &[&dyn Multibody],
    layout: &Layout,
) -> Result<(Vec<Pair>, usize), EngineError> {
    if let Some(b) = bodies
        .iter()
        .position(|b| b.surfaces().len() > MAX_SURFACES)
    {
        return Err(EngineError::Segment {
            body: b,
            segment: 0,
            reason: "a body may expose at most MAX_SURFACES surfaces",
        });
    }
    let mut pairs = Vec::new();
    let mut npoints = 0;
    for (b, body) in bodies.iter().enumerate() {
        for (si, seg) in body.segments().iter().enumerate() {
            let bad = |reason| EngineError::Segment {
                body: b,
                segment: si,
                reason,
            };
            if seg.points < 2 {
                return Err(bad("needs at least 2 points"));
            }
            if seg.u1.partial_cmp(&seg.u0) != Some(std::cmp::Ordering::Greater) {
                return Err(bad("needs u1 > u0"));
            }
            if seg.frame >= body.n_frames() {
                return Err(bad("frame index out of range"));
            }
            let others = bodies
                .iter()
                .enumerate()
                .filter(|(ob, _)| *ob != b)
                .filter_map(|(ob, other)| body_target(ob, *other, &layout.frame_first));
            for target in std::iter::once(Target::Terrain).chain(others) {
                pairs.push(Pair {
                    frame: layout.frame_first[b] + seg.frame,
                    seg: *seg,
                    seg_index: layout.seg_first[b] + si,
                    target,
                    first_point: npoints,
                });
                npoints += seg.points;
            }
        }
    }
    Ok((pairs, npoints))
}

impl Core {
    /// Every buffer of the assembly sized once for `layout`.
    fn sized(
        layout: Layout,
        pairs: Vec<Pair>,
        npoints: usize,
        terrain: Terrain,
        contact: ContactParams,
    ) -> Core {
        let n = layout.n;
        let nmax = layout.ndofs.iter().copied().max().unwrap_or(0);
        Core {
            contact,
            terrain,
            n,
            offsets: layout.offsets,
            ndofs: layout.ndofs,
            frame_first: layout.frame_first,
            seg_first: layout.seg_first,
            frames: layout.frames,
            pairs,
            anchors: vec![Anchor::default(); npoints],
            seg_wrench: vec![Vector3::zeros(); layout.nseg],
            seg_extent: vec![[f64::INFINITY, f64::NEG_INFINITY]; layout.nseg],
            stats: ContactStats::default(),
            m: vec![0.0; n * n],
            f: vec![0.0; n],
            a: vec![0.0; n * n],
            kv: vec![0.0; n],
            lm: vec![0.0; nmax * nmax],
            lf: vec![0.0; nmax],
            lkv: vec![0.0; nmax],
            first: vec![0; n],
            inv: vec![0.0; n],
        }
    }
}

impl Engine {
    /// Sizes every workspace for `bodies` (which must be passed, in the
    /// same order, to every later call) and sets the initial state.
    pub fn new(
        bodies: &[&dyn Multibody],
        q0: &[f64],
        v0: &[f64],
        terrain: Terrain,
        contact: ContactParams,
        settings: EngineSettings,
    ) -> Result<Engine, EngineError> {
        settings.validate()?;
        contact.validate()?;
        let layout = Layout::of(bodies);
        check_state(layout.n, q0, v0)?;
        let (pairs, npoints) = contact_pairs(bodies, &layout)?;
        let n = layout.n;
        let core = Core::sized(layout, pairs, npoints, terrain, contact);
        let z = || vec![0.0; n];
        Ok(Engine {
            settings,
            core,
            q: q0.to_vec(),
            v: v0.to_vec(),
            steps: 0,
            rk: Rk4Ws {
                q: z(),
                v: z(),
                dq: [z(), z(), z(), z()],
                dv: [z(), z(), z(), z()],
            },
        })
    }

    /// The settings.
    pub fn settings(&self) -> &EngineSettings {
        &self.settings
    }
    /// Simulated time \[s\].
    pub fn time(&self) -> f64 {
        // Counted, not accumulated: no round-off drift over long runs.
        self.steps as f64 * self.settings.dt
    }
    /// Global coordinates.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// Global velocities.
    pub fn v(&self) -> &[f64] {
        &self.v
    }
    /// Coordinates of body `b`.
    pub fn body_q(&self, b: usize) -> &[f64] {
        let o = self.core.offsets[b];
        &self.q[o..o + self.core.ndofs[b]]
    }
    /// Velocities of body `b`.
    pub fn body_v(&self, b: usize) -> &[f64] {
        let o = self.core.offsets[b];
        &self.v[o..o + self.core.ndofs[b]]
    }
    /// The static terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.core.terrain
    }
    /// The contact parameters.
    pub fn contact(&self) -> &ContactParams {
        &self.core.contact
    }
    /// Contact wrench `\[f_x, f_z, tau_y\]` (world-aligned, about the frame
    /// origin, acting on the body) on segment `seg` of body `body` from the
    /// last force evaluation (the start of the last step).
    pub fn segment_wrench(&self, body: usize, seg: usize) -> Vector3<f64> {
        self.core.seg_wrench[self.core.seg_first[body] + seg]
    }
    /// The part `[u_min, u_max]` of segment `seg` of body `body` (along
    /// the segment, frame `x`) whose points touched in the last force
    /// evaluation; `None` when none did.
    pub fn segment_contact_extent(&self, body: usize, seg: usize) -> Option<[f64; 2]> {
        let e = self.core.seg_extent[self.core.seg_first[body] + seg];
        (e[0] <= e[1]).then_some(e)
    }
    /// Contact summary of the last force evaluation.
    pub fn contact_stats(&self) -> ContactStats {
        self.core.stats
    }
    /// Pose `(x, z, phi)` of frame `id` of body `b` at the start of the last
    /// step.
    pub fn frame_pose(&self, b: usize, id: usize) -> Vector3<f64> {
        self.core.frames[self.core.frame_first[b] + id].pose
    }

    /// Total mechanical energy of all bodies (contacts excluded).
    pub fn energy(&self, bodies: &[&dyn Multibody]) -> Energy {
        let mut e = Energy::default();
        for (b, body) in bodies.iter().enumerate() {
            let x = body.energy(self.body_q(b), self.body_v(b));
            e.kinetic += x.kinetic;
            e.gravity += x.gravity;
            e.elastic += x.elastic;
        }
        e
    }

    /// Advance one step of `dt`. Never errors: a failed step leaves the
    /// state unchanged and says why.
    pub fn step(&mut self, bodies: &[&dyn Multibody]) -> StepStatus {
        let dt = self.settings.dt;
        let n = self.core.n;
        let status = match self.settings.integrator {
            Integrator::SemiImplicitEuler => {
                let c = &mut self.core;
                c.eval(bodies, &self.q, &self.v, Some(dt), true);
                // Factor in reversed coordinate order (reversing a row-major
                // matrix is reversing its storage): bodies list their
                // loosely coupled internal coordinates last (the robot's
                // motors), so they are eliminated first and the envelope
                // Cholesky does almost no work on them.
                c.a.reverse();
                if let Err(index) = envelope_cholesky(&mut c.a, n, &mut c.first, &mut c.inv) {
                    return StepStatus::Singular {
                        index: n - 1 - index,
                    };
                }
                for i in 0..n {
                    c.f[i] = dt * (c.f[i] - dt * c.kv[i]);
                }
                c.f.reverse();
                envelope_solve(&c.a, n, &c.first, &c.inv, &mut c.f);
                c.f.reverse();
                if c.f.iter().any(|x| !x.is_finite()) {
                    return StepStatus::NonFinite;
                }
                for i in 0..n {
                    self.v[i] += c.f[i];
                    self.q[i] += dt * self.v[i];
                }
                StepStatus::Ok
            }
            Integrator::Rk4 => self.rk4(bodies, dt),
        };
        if status.is_ok() {
            self.steps += 1;
        }
        status
    }

    fn rk4(&mut self, bodies: &[&dyn Multibody], dt: f64) -> StepStatus {
        let n = self.core.n;
        let rk = &mut self.rk;
        for k in 0..4 {
            let h = [0.0, 0.5, 0.5, 1.0][k] * dt;
            for i in 0..n {
                let (dq, dv) = if k == 0 {
                    (0.0, 0.0)
                } else {
                    (rk.dq[k - 1][i], rk.dv[k - 1][i])
                };
                rk.q[i] = self.q[i] + h * dq;
                rk.v[i] = self.v[i] + h * dv;
            }
            // Anchors are updated at the start state only, held in stages.
            if let Err(index) = self.core.accel(bodies, &rk.q, &rk.v, k == 0, &mut rk.dv[k]) {
                return StepStatus::Singular { index };
            }
            rk.dq[k].copy_from_slice(&rk.v);
        }
        let mut ok = true;
        for i in 0..n {
            let qn = self.q[i]
                + dt / 6.0 * (rk.dq[0][i] + 2.0 * rk.dq[1][i] + 2.0 * rk.dq[2][i] + rk.dq[3][i]);
            let vn = self.v[i]
                + dt / 6.0 * (rk.dv[0][i] + 2.0 * rk.dv[1][i] + 2.0 * rk.dv[2][i] + rk.dv[3][i]);
            ok &= qn.is_finite() && vn.is_finite();
            rk.q[i] = qn;
            rk.v[i] = vn;
        }
        if !ok {
            return StepStatus::NonFinite;
        }
        self.q.copy_from_slice(&rk.q);
        self.v.copy_from_slice(&rk.v);
        StepStatus::Ok
    }
}
