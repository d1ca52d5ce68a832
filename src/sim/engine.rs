//! The fixed-step integrator over a set of [`Multibody`] bodies in contact
//! with the static [`Terrain`] and with each other's [`Surface`]s.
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
//! stays symmetric positive definite and a Cholesky solves it.
//!
//! [`Integrator::Rk4`], classical explicit Runge–Kutta, is offered for
//! accuracy checks on smooth problems (energy conservation); it is not
//! stiff-stable and needs small steps with contacts.
use super::body::{drotate, rotate, unrotate, Energy, Multibody, Segment, Surface};
use super::contact::{ContactParamError, ContactParams};
use super::dense::{cholesky_in_place, cholesky_solve, envelope_cholesky, envelope_solve};
use super::terrain::Terrain;
use nalgebra::{Matrix3, Vector2, Vector3};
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
            dt: 5e-4,
            integrator: Integrator::SemiImplicitEuler,
            max_penetration: 0.05,
        }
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

#[derive(Debug, Clone, Copy)]
enum Target {
    Terrain,
    /// The surfaces of another body: global frame ids and the surfaces.
    Body {
        n: usize,
        frames: [usize; MAX_SURFACES],
        surfaces: [Option<Surface>; MAX_SURFACES],
    },
}

/// Most surfaces one body may expose (the plank has 3).
pub const MAX_SURFACES: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Pair {
    frame: usize,
    seg: Segment,
    seg_index: usize,
    target: Target,
    first_point: usize,
}

/// Friction anchor of one point against one target, in the target's
/// coordinates (world for terrain, surface-local for a moving surface).
#[derive(Debug, Clone, Copy, Default)]
struct Anchor {
    active: bool,
    surface: usize,
    a: Vector2<f64>,
}

#[derive(Debug, Clone)]
struct FrameCache {
    body: usize,
    pose: Vector3<f64>,
    vel: Vector3<f64>,
    jac: Vec<f64>,
    cols: Vec<usize>,
}

/// Contact summary of the last force evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactStats {
    /// Deepest penetration \[m\].
    pub max_depth: f64,
    /// Number of quadrature points in contact.
    pub points_in_contact: usize,
}

/// Everything one force evaluation needs: geometry caches and matrices.
#[derive(Debug, Clone)]
struct Core {
    contact: ContactParams,
    terrain: Terrain,
    n: usize,
    offsets: Vec<usize>,
    ndofs: Vec<usize>,
    frame_first: Vec<usize>,
    seg_first: Vec<usize>,
    frames: Vec<FrameCache>,
    pairs: Vec<Pair>,
    anchors: Vec<Anchor>,
    seg_wrench: Vec<Vector3<f64>>,
    stats: ContactStats,
    m: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    kv: Vec<f64>,
    lm: Vec<f64>,
    lf: Vec<f64>,
    lkv: Vec<f64>,
    first: Vec<usize>,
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
        let s = &settings;
        if !(s.dt > 0.0 && s.dt.is_finite() && s.dt <= 0.01) {
            return Err(EngineError::Settings {
                field: "dt_s",
                value: s.dt,
                reason: "must be in (0, 0.01]",
            });
        }
        if !(s.max_penetration > 0.0 && s.max_penetration.is_finite()) {
            return Err(EngineError::Settings {
                field: "max_penetration",
                value: s.max_penetration,
                reason: "must be > 0",
            });
        }
        contact.validate()?;
        let ndofs: Vec<usize> = bodies.iter().map(|b| b.ndof()).collect();
        let n: usize = ndofs.iter().sum();
        for (what, x) in [("q", q0), ("v", v0)] {
            if x.len() != n {
                return Err(EngineError::Dimension {
                    what,
                    expected: n,
                    got: x.len(),
                });
            }
        }
        if let Some(i) = q0.iter().chain(v0).position(|x| !x.is_finite()) {
            return Err(EngineError::NotFinite(i));
        }
        let mut offsets = Vec::with_capacity(bodies.len());
        let mut frame_first = Vec::with_capacity(bodies.len());
        let mut seg_first = Vec::with_capacity(bodies.len());
        let mut frames = Vec::new();
        let (mut off, mut nseg) = (0, 0);
        for (b, body) in bodies.iter().enumerate() {
            offsets.push(off);
            off += ndofs[b];
            frame_first.push(frames.len());
            seg_first.push(nseg);
            nseg += body.segments().len();
            for _ in 0..body.n_frames() {
                frames.push(FrameCache {
                    body: b,
                    pose: Vector3::zeros(),
                    vel: Vector3::zeros(),
                    jac: vec![0.0; 3 * ndofs[b]],
                    cols: Vec::with_capacity(ndofs[b]),
                });
            }
        }
        for (b, body) in bodies.iter().enumerate() {
            if body.surfaces().len() > MAX_SURFACES {
                return Err(EngineError::Segment {
                    body: b,
                    segment: 0,
                    reason: "a body may expose at most MAX_SURFACES surfaces",
                });
            }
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
                let mut push = |target| {
                    pairs.push(Pair {
                        frame: frame_first[b] + seg.frame,
                        seg: *seg,
                        seg_index: seg_first[b] + si,
                        target,
                        first_point: npoints,
                    });
                    npoints += seg.points;
                };
                push(Target::Terrain);
                for (ob, other) in bodies.iter().enumerate() {
                    let ss = other.surfaces();
                    if ob == b || ss.is_empty() {
                        continue;
                    }
                    let mut frames = [0; MAX_SURFACES];
                    let mut surfaces = [None; MAX_SURFACES];
                    for (k, s) in ss.iter().take(MAX_SURFACES).enumerate() {
                        frames[k] = frame_first[ob] + s.frame;
                        surfaces[k] = Some(*s);
                    }
                    push(Target::Body {
                        n: ss.len().min(MAX_SURFACES),
                        frames,
                        surfaces,
                    });
                }
            }
        }
        let nmax = ndofs.iter().copied().max().unwrap_or(0);
        let core = Core {
            contact,
            terrain,
            n,
            offsets,
            ndofs,
            frame_first,
            seg_first,
            frames,
            pairs,
            anchors: vec![Anchor::default(); npoints],
            seg_wrench: vec![Vector3::zeros(); nseg],
            stats: ContactStats::default(),
            m: vec![0.0; n * n],
            f: vec![0.0; n],
            a: vec![0.0; n * n],
            kv: vec![0.0; n],
            lm: vec![0.0; nmax * nmax],
            lf: vec![0.0; nmax],
            lkv: vec![0.0; nmax],
            first: vec![0; n],
        };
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
                if let Err(index) = envelope_cholesky(&mut c.a, n, &mut c.first) {
                    return StepStatus::Singular { index };
                }
                for i in 0..n {
                    c.f[i] = dt * (c.f[i] - dt * c.kv[i]);
                }
                envelope_solve(&c.a, n, &c.first, &mut c.f);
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

impl Core {
    /// `out = M⁻¹ (f + contact)` at `(q, v)`.
    fn accel(
        &mut self,
        bodies: &[&dyn Multibody],
        q: &[f64],
        v: &[f64],
        update: bool,
        out: &mut [f64],
    ) -> Result<(), usize> {
        let n = self.n;
        self.eval(bodies, q, v, None, update);
        self.a.copy_from_slice(&self.m);
        cholesky_in_place(&mut self.a, n)?;
        out.copy_from_slice(&self.f);
        cholesky_solve(&self.a, n, out);
        Ok(())
    }

    /// Fill `m`, `f` (with contacts) and, with `lin = Some(dt)`, the step
    /// matrix `a = M + dt D + dt² K` and `kv = K v`.
    fn eval(
        &mut self,
        bodies: &[&dyn Multibody],
        q: &[f64],
        v: &[f64],
        lin: Option<f64>,
        update: bool,
    ) {
        let n = self.n;
        // With `lin` the step matrix is assembled directly into `a`; `m` is
        // only needed by the explicit scheme.
        self.f.fill(0.0);
        if lin.is_some() {
            self.a.fill(0.0);
            self.kv.fill(0.0);
        } else {
            self.m.fill(0.0);
        }
        for (b, body) in bodies.iter().enumerate() {
            let (o, nb) = (self.offsets[b], self.ndofs[b]);
            let (qb, vb) = (&q[o..o + nb], &v[o..o + nb]);
            let lm = &mut self.lm[..nb * nb];
            let lf = &mut self.lf[..nb];
            lm.fill(0.0);
            lf.fill(0.0);
            body.dynamics(qb, vb, lm, lf);
            self.f[o..o + nb].copy_from_slice(lf);
            if lin.is_none() {
                for i in 0..nb {
                    self.m[(o + i) * n + o..(o + i) * n + o + nb]
                        .copy_from_slice(&lm[i * nb..(i + 1) * nb]);
                }
            }
            if let Some(dt) = lin {
                let lkv = &mut self.lkv[..nb];
                lkv.fill(0.0);
                body.add_stiff_terms(qb, vb, dt, lm, lkv);
                for i in 0..nb {
                    self.a[(o + i) * n + o..(o + i) * n + o + nb]
                        .copy_from_slice(&lm[i * nb..(i + 1) * nb]);
                }
                self.kv[o..o + nb].copy_from_slice(lkv);
            }
            for fi in 0..body.n_frames() {
                let fc = &mut self.frames[self.frame_first[b] + fi];
                body.frame(fi, qb, &mut fc.pose, &mut fc.jac);
                fc.cols.clear();
                let mut vel = Vector3::zeros();
                for (j, vj) in vb.iter().enumerate() {
                    let (j0, j1, j2) = (fc.jac[j], fc.jac[nb + j], fc.jac[2 * nb + j]);
                    if j0 != 0.0 || j1 != 0.0 || j2 != 0.0 {
                        fc.cols.push(j);
                        vel += Vector3::new(j0, j1, j2) * *vj;
                    }
                }
                fc.vel = vel;
            }
        }
        for w in self.seg_wrench.iter_mut() {
            *w = Vector3::zeros();
        }
        self.stats = ContactStats::default();
        for p in 0..self.pairs.len() {
            self.eval_pair(p, lin, update);
        }
    }

    fn eval_pair(&mut self, p: usize, lin: Option<f64>, update: bool) {
        let pair = self.pairs[p];
        let (pose_a, vel_a) = (self.frames[pair.frame].pose, self.frames[pair.frame].vel);
        let o_a = Vector2::new(pose_a.x, pose_a.y);
        let (nsurf, sframes, surfs) = match pair.target {
            Target::Terrain => (0, [0; MAX_SURFACES], [None; MAX_SURFACES]),
            Target::Body {
                n,
                frames,
                surfaces,
            } => (n, frames, surfaces),
        };
        let c = self.contact;
        let mut ga = Vector3::zeros();
        let mut gb = [Vector3::zeros(); MAX_SURFACES];
        let (mut kaa, mut caa) = (Matrix3::zeros(), Matrix3::zeros());
        let mut kab = [Matrix3::zeros(); MAX_SURFACES];
        let mut cab = kab;
        let mut kbb = kab;
        let mut cbb = kab;
        let mut touched = [false; MAX_SURFACES + 1];
        let (sa, ca) = pose_a.z.sin_cos();
        let w = pair.seg.w;
        for i in 0..pair.seg.points {
            let (u, wgt) = pair.seg.node(i);
            // rotate / drotate of (u, w) with the frame's sin and cos.
            let pt = o_a + Vector2::new(u * ca + w * sa, -u * sa + w * ca);
            let dr = Vector2::new(-u * sa + w * ca, -u * ca - w * sa);
            let pdot = Vector2::new(vel_a.x + dr.x * vel_a.z, vel_a.y + dr.y * vel_a.z);
            // (surface slot, depth, outward normal, closest point, its
            // velocity, its moment-arm derivative on the surface body)
            let mut hit = None;
            if nsurf == 0 {
                hit = self.terrain.query(pt).map(|h| {
                    (
                        0,
                        h.depth,
                        h.normal,
                        h.point,
                        Vector2::zeros(),
                        Vector2::zeros(),
                    )
                });
            } else {
                // A point inside the plank belongs to its nearest face.
                for k in 0..nsurf {
                    let Some(s) = surfs[k] else { continue };
                    let fs = &self.frames[sframes[k]];
                    let o_s = Vector2::new(fs.pose.x, fs.pose.y);
                    let loc = unrotate(fs.pose.z, pt - o_s);
                    let inside = loc.x >= s.u0 && loc.x <= s.u1 && loc.y < 0.0 && loc.y > -s.depth;
                    let better = hit.map_or(true, |h: (usize, f64, _, _, _, _)| -loc.y < h.1);
                    if inside && better {
                        let drs = drotate(fs.pose.z, loc.x, 0.0);
                        let cpt = o_s + rotate(fs.pose.z, loc.x, 0.0);
                        let v = fs.vel;
                        let cdot = Vector2::new(v.x + drs.x * v.z, v.y + drs.y * v.z);
                        hit = Some((k, -loc.y, rotate(fs.pose.z, 0.0, 1.0), cpt, cdot, drs));
                    }
                }
            }
            let anchor = &mut self.anchors[pair.first_point + i];
            let Some((k, depth, nrm, cpt, cdot, drs)) = hit else {
                if update {
                    anchor.active = false;
                }
                continue;
            };
            touched[k] = true;
            self.stats.points_in_contact += 1;
            self.stats.max_depth = self.stats.max_depth.max(depth);
            let tan = Vector2::new(nrm.y, -nrm.x);
            let vrel = pdot - cdot;
            let rate = -vrel.dot(&nrm);
            let vt = vrel.dot(&tan);
            // Anchor coordinates: world for terrain, surface-local otherwise.
            let sp = (nsurf > 0).then(|| self.frames[sframes[k]].pose);
            let to_world = |a: Vector2<f64>| match sp {
                None => a,
                Some(f) => Vector2::new(f.x, f.y) + rotate(f.z, a.x, a.y),
            };
            let to_local = |a: Vector2<f64>| match sp {
                None => a,
                Some(f) => unrotate(f.z, a - Vector2::new(f.x, f.y)),
            };
            let (f_n, kn, dn) = c.normal(depth, rate, wgt);
            let mut stretch = 0.0;
            if anchor.active && anchor.surface == k {
                stretch = (pt - to_world(anchor.a)).dot(&tan);
            } else if update {
                *anchor = Anchor {
                    active: true,
                    surface: k,
                    a: to_local(cpt),
                };
            }
            if update {
                let smax = c.max_stretch(f_n, wgt);
                if stretch.abs() > smax {
                    let s_new = smax * stretch.signum();
                    let aw = to_world(anchor.a) + tan * (stretch - s_new);
                    anchor.a = to_local(aw);
                    stretch = s_new;
                }
            }
            let (f_t, kt, dt_t) = c.friction(stretch, vt, f_n, wgt);
            let force = nrm * f_n + tan * f_t;
            let wa = Vector3::new(force.x, force.y, dr.dot(&force));
            ga += wa;
            self.seg_wrench[pair.seg_index] += wa;
            if nsurf > 0 {
                gb[k] += Vector3::new(force.x, force.y, drs.dot(&force));
            }
            if let Some(dt) = lin {
                // Point tangents K_p = k_n n nᵀ + k_t t tᵀ and
                // C_p = dt D_p + dt² K_p, mapped to the frame by Aᵀ (.) A.
                let kp = sym2(&nrm, kn, &tan, kt);
                let cp = sym2(&nrm, dt * dn + dt * dt * kn, &tan, dt * dt_t + dt * dt * kt);
                add_ata(&mut kaa, &kp, &dr, &dr);
                add_ata(&mut caa, &cp, &dr, &dr);
                if nsurf > 0 {
                    add_ata(&mut kab[k], &kp, &dr, &drs);
                    add_ata(&mut cab[k], &cp, &dr, &drs);
                    add_ata(&mut kbb[k], &kp, &drs, &drs);
                    add_ata(&mut cbb[k], &cp, &drs, &drs);
                }
            }
        }
        if !touched.iter().any(|&t| t) {
            return;
        }
        let fa = pair.frame;
        self.add_force(fa, &ga, 1.0);
        if lin.is_some() {
            let mut ya = kaa * vel_a;
            self.add_block(fa, fa, &caa, 1.0);
            for k in 0..nsurf {
                if !touched[k] {
                    continue;
                }
                let fb = sframes[k];
                let vb = self.frames[fb].vel;
                ya -= kab[k] * vb;
                self.add_kv(fb, &(kbb[k] * vb - kab[k].transpose() * vel_a));
                self.add_block(fa, fb, &cab[k], -1.0);
                self.add_block(fb, fa, &cab[k].transpose(), -1.0);
                self.add_block(fb, fb, &cbb[k], 1.0);
            }
            self.add_kv(fa, &ya);
        }
        for k in 0..nsurf {
            if touched[k] {
                self.add_force(sframes[k], &gb[k], -1.0);
            }
        }
    }

    /// `f\[body of frame\] += sign Jᵀ g`.
    fn add_force(&mut self, frame: usize, g: &Vector3<f64>, sign: f64) {
        let fc = &self.frames[frame];
        let (o, nb) = (self.offsets[fc.body], self.ndofs[fc.body]);
        for &j in &fc.cols {
            self.f[o + j] +=
                sign * (fc.jac[j] * g.x + fc.jac[nb + j] * g.y + fc.jac[2 * nb + j] * g.z);
        }
    }

    fn add_kv(&mut self, frame: usize, g: &Vector3<f64>) {
        let fc = &self.frames[frame];
        let (o, nb) = (self.offsets[fc.body], self.ndofs[fc.body]);
        for &j in &fc.cols {
            self.kv[o + j] += fc.jac[j] * g.x + fc.jac[nb + j] * g.y + fc.jac[2 * nb + j] * g.z;
        }
    }

    /// `a\[rows of fr, cols of fc\] += sign J_frᵀ c J_fc`.
    fn add_block(&mut self, fr: usize, fc: usize, c: &Matrix3<f64>, sign: f64) {
        let n = self.n;
        let (r, k) = (&self.frames[fr], &self.frames[fc]);
        let (or, nr) = (self.offsets[r.body], self.ndofs[r.body]);
        let (ok, nk) = (self.offsets[k.body], self.ndofs[k.body]);
        for &j in &k.cols {
            // t = c * J_fc[:, j]
            let jc = Vector3::new(k.jac[j], k.jac[nk + j], k.jac[2 * nk + j]);
            let t = c * jc * sign;
            for &i in &r.cols {
                self.a[(or + i) * n + ok + j] +=
                    r.jac[i] * t.x + r.jac[nr + i] * t.y + r.jac[2 * nr + i] * t.z;
            }
        }
    }
}

/// `a n nᵀ + b t tᵀ` as `\[xx, xz, zz\]`.
#[inline]
fn sym2(n: &Vector2<f64>, a: f64, t: &Vector2<f64>, b: f64) -> [f64; 3] {
    [
        a * n.x * n.x + b * t.x * t.x,
        a * n.x * n.y + b * t.x * t.y,
        a * n.y * n.y + b * t.y * t.y,
    ]
}

/// `m += A_lᵀ K A_r` with `A = \[I₂ | d\]` (2×3) and symmetric 2×2 `K`.
#[inline]
fn add_ata(m: &mut Matrix3<f64>, k: &[f64; 3], dl: &Vector2<f64>, dr: &Vector2<f64>) {
    let (kxx, kxz, kzz) = (k[0], k[1], k[2]);
    // K d_r and d_lᵀ K.
    let kr = (kxx * dr.x + kxz * dr.y, kxz * dr.x + kzz * dr.y);
    let lk = (kxx * dl.x + kxz * dl.y, kxz * dl.x + kzz * dl.y);
    m[(0, 0)] += kxx;
    m[(0, 1)] += kxz;
    m[(1, 0)] += kxz;
    m[(1, 1)] += kzz;
    m[(0, 2)] += kr.0;
    m[(1, 2)] += kr.1;
    m[(2, 0)] += lk.0;
    m[(2, 1)] += lk.1;
    m[(2, 2)] += dl.x * kr.0 + dl.y * kr.1;
}
