//! One force evaluation of the [`Engine`](super::engine::Engine): body
//! dynamics, frame caches, and the contact forces with their per-frame
//! tangents assembled into the step matrix `M + dt D + dt² K`.
use super::body::{drotate, rotate, unrotate, Multibody, Segment, Surface};
use super::contact::ContactParams;
use super::terrain::Terrain;
use crate::util::dense::{cholesky_in_place, cholesky_solve};
use nalgebra::{Matrix3, Vector2, Vector3};
#[derive(Debug, Clone, Copy)]
pub(super) enum Target {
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
pub(super) struct Pair {
    pub(super) frame: usize,
    pub(super) seg: Segment,
    pub(super) seg_index: usize,
    pub(super) target: Target,
    pub(super) first_point: usize,
}

/// Friction anchor of one point against one target, in the target's
/// coordinates (world for terrain, surface-local for a moving surface).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Anchor {
    pub(super) active: bool,
    pub(super) surface: usize,
    pub(super) a: Vector2<f64>,
}

#[derive(Debug, Clone)]
pub(super) struct FrameCache {
    pub(super) body: usize,
    pub(super) pose: Vector3<f64>,
    pub(super) vel: Vector3<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) cols: Vec<usize>,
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
pub(super) struct Core {
    pub(super) contact: ContactParams,
    pub(super) terrain: Terrain,
    pub(super) n: usize,
    pub(super) offsets: Vec<usize>,
    pub(super) ndofs: Vec<usize>,
    pub(super) frame_first: Vec<usize>,
    pub(super) seg_first: Vec<usize>,
    pub(super) frames: Vec<FrameCache>,
    pub(super) pairs: Vec<Pair>,
    pub(super) anchors: Vec<Anchor>,
    pub(super) seg_wrench: Vec<Vector3<f64>>,
    /// Range `[u_min, u_max]` of each segment's points in contact in the
    /// last force evaluation (`[INF, -INF]`: none).
    pub(super) seg_extent: Vec<[f64; 2]>,
    pub(super) stats: ContactStats,
    pub(super) m: Vec<f64>,
    pub(super) f: Vec<f64>,
    pub(super) a: Vec<f64>,
    pub(super) kv: Vec<f64>,
    pub(super) lm: Vec<f64>,
    pub(super) lf: Vec<f64>,
    pub(super) lkv: Vec<f64>,
    pub(super) first: Vec<usize>,
    pub(super) inv: Vec<f64>,
}

/// A pair's target unpacked: `n` surfaces (0 for the terrain) with their
/// global frame ids.
struct TargetView {
    n: usize,
    frames: [usize; MAX_SURFACES],
    surfaces: [Option<Surface>; MAX_SURFACES],
}

impl TargetView {
    fn of(t: &Target) -> TargetView {
        match *t {
            Target::Terrain => TargetView {
                n: 0,
                frames: [0; MAX_SURFACES],
                surfaces: [None; MAX_SURFACES],
            },
            Target::Body {
                n,
                frames,
                surfaces,
            } => TargetView {
                n,
                frames,
                surfaces,
            },
        }
    }
}

/// A quadrature point of a segment: world position, velocity, the
/// derivative of its position with respect to the frame angle (moment arm)
/// and its trapezoid weight \[m\].
struct PointState {
    pos: Vector2<f64>,
    vel: Vector2<f64>,
    arm: Vector2<f64>,
    weight: f64,
}

impl PointState {
    /// The point `(u, w)` of a frame at `pose` moving with `vel`
    /// (`rotate`/`drotate` with the frame's sine and cosine hoisted).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn new(
        pose: &Vector3<f64>,
        vel: &Vector3<f64>,
        sa: f64,
        ca: f64,
        u: f64,
        w: f64,
        weight: f64,
    ) -> PointState {
        let arm = Vector2::new(-u * sa + w * ca, -u * ca - w * sa);
        PointState {
            pos: Vector2::new(pose.x, pose.y) + Vector2::new(u * ca + w * sa, -u * sa + w * ca),
            vel: Vector2::new(vel.x + arm.x * vel.z, vel.y + arm.y * vel.z),
            arm,
            weight,
        }
    }
}

/// Where a point touches its target.
#[derive(Clone, Copy)]
struct Hit {
    /// Surface slot of the target (0 for the terrain).
    slot: usize,
    /// Penetration depth \[m\].
    depth: f64,
    /// Outward normal of the surface.
    normal: Vector2<f64>,
    /// Closest surface point.
    point: Vector2<f64>,
    /// Its velocity.
    point_vel: Vector2<f64>,
    /// Its moment-arm derivative on the surface body (zero on the terrain).
    arm: Vector2<f64>,
}

/// The force of one point and what its tangents need.
struct PointForce {
    force: Vector2<f64>,
    tan: Vector2<f64>,
    vrel: Vector2<f64>,
    /// `(k_n, d_n)` of the normal law.
    normal_tangents: (f64, f64),
    /// `(k_t, d_t)` of the friction law.
    friction_tangents: (f64, f64),
}

/// Per-pair sums: wrenches of the segment's frame (`a`) and of each target
/// surface's frame (`b`), and, when linearised, `C = dt D + dt² K` per frame
/// pair and `K v` per frame as 3-vectors (`Aᵀ K_p v_rel` per point: cheaper
/// than accumulating K itself).
#[derive(Default)]
struct PairSums {
    ga: Vector3<f64>,
    gb: [Vector3<f64>; MAX_SURFACES],
    caa: Matrix3<f64>,
    cab: [Matrix3<f64>; MAX_SURFACES],
    cbb: [Matrix3<f64>; MAX_SURFACES],
    ya: Vector3<f64>,
    yb: [Vector3<f64>; MAX_SURFACES],
    touched: [bool; MAX_SURFACES + 1],
}

impl PairSums {
    /// Add one point's force (and, with `lin = Some(dt)`, its tangents
    /// `K_p = k_n n nᵀ + k_t t tᵀ`, `C_p = dt D_p + dt² K_p` mapped to the
    /// frames by `Aᵀ (.) A`); returns the wrench on the segment's frame.
    #[inline]
    fn add(
        &mut self,
        hit: &Hit,
        pt: &PointState,
        f: &PointForce,
        on_body: bool,
        lin: Option<f64>,
    ) -> Vector3<f64> {
        let k = hit.slot;
        self.touched[k] = true;
        let (dr, drs, force) = (&pt.arm, &hit.arm, &f.force);
        let wa = Vector3::new(force.x, force.y, dr.dot(force));
        self.ga += wa;
        if on_body {
            self.gb[k] += Vector3::new(force.x, force.y, drs.dot(force));
        }
        if let Some(dt) = lin {
            let (nrm, tan, vrel) = (&hit.normal, &f.tan, &f.vrel);
            let ((kn, dn), (kt, dt_t)) = (f.normal_tangents, f.friction_tangents);
            let kp = sym2(nrm, kn, tan, kt);
            let cp = sym2(nrm, dt * dn + dt * dt * kn, tan, dt * dt_t + dt * dt * kt);
            let kv = Vector2::new(
                kp[0] * vrel.x + kp[1] * vrel.y,
                kp[1] * vrel.x + kp[2] * vrel.y,
            );
            self.ya += Vector3::new(kv.x, kv.y, dr.dot(&kv));
            add_ata(&mut self.caa, &cp, dr, dr);
            if on_body {
                self.yb[k] -= Vector3::new(kv.x, kv.y, drs.dot(&kv));
                add_ata(&mut self.cab[k], &cp, dr, drs);
                add_ata(&mut self.cbb[k], &cp, drs, drs);
            }
        }
        wa
    }
}

impl Core {
    /// `out = M⁻¹ (f + contact)` at `(q, v)`.
    pub(super) fn accel(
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
        cholesky_in_place(&mut self.a, n, n)?;
        out.copy_from_slice(&self.f);
        cholesky_solve(&self.a, n, n, out);
        Ok(())
    }

    /// Fill `m`, `f` (with contacts) and, with `lin = Some(dt)`, the step
    /// matrix `a = M + dt D + dt² K` and `kv = K v`.
    pub(super) fn eval(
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
            if bodies.len() == 1 {
                // A lone body's block is the whole matrix: no scratch copies.
                let mat = if lin.is_some() {
                    &mut self.a
                } else {
                    &mut self.m
                };
                body.dynamics(qb, vb, mat, &mut self.f);
                if let Some(dt) = lin {
                    body.add_stiff_terms(qb, vb, dt, &mut self.a, &mut self.kv);
                }
            } else {
                let lm = &mut self.lm[..nb * nb];
                let lf = &mut self.lf[..nb];
                lm.fill(0.0);
                lf.fill(0.0);
                body.dynamics(qb, vb, lm, lf);
                self.f[o..o + nb].copy_from_slice(lf);
                if let Some(dt) = lin {
                    let lkv = &mut self.lkv[..nb];
                    lkv.fill(0.0);
                    body.add_stiff_terms(qb, vb, dt, lm, lkv);
                    self.kv[o..o + nb].copy_from_slice(lkv);
                }
                let dst = if lin.is_some() {
                    &mut self.a
                } else {
                    &mut self.m
                };
                for i in 0..nb {
                    dst[(o + i) * n + o..(o + i) * n + o + nb]
                        .copy_from_slice(&lm[i * nb..(i + 1) * nb]);
                }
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
        for e in self.seg_extent.iter_mut() {
            *e = [f64::INFINITY, f64::NEG_INFINITY];
        }
        self.stats = ContactStats::default();
        for p in 0..self.pairs.len() {
            self.eval_pair(p, lin, update);
        }
    }

    /// Contact forces of one (segment, target) pair at its quadrature
    /// points, and their tangents into the step matrix when `lin = Some(dt)`.
    pub(super) fn eval_pair(&mut self, p: usize, lin: Option<f64>, update: bool) {
        let pair = self.pairs[p];
        let target = TargetView::of(&pair.target);
        let (pose_a, vel_a) = (self.frames[pair.frame].pose, self.frames[pair.frame].vel);
        let (sa, ca) = pose_a.z.sin_cos();
        let seg = pair.seg;
        let (h, npts) = (seg.spacing(), seg.points);
        let mut sums = PairSums::default();
        for i in 0..npts {
            // Trapezoid node i (as `Segment::node`, spacing hoisted).
            let u = seg.u0 + h * i as f64;
            let wgt = if i == 0 || i + 1 == npts { 0.5 * h } else { h };
            let pt = PointState::new(&pose_a, &vel_a, sa, ca, u, seg.w, wgt);
            let ip = pair.first_point + i;
            let Some(hit) = self.hit(&target, pt.pos) else {
                if update {
                    self.anchors[ip].active = false;
                }
                continue;
            };
            self.stats.points_in_contact += 1;
            let e = &mut self.seg_extent[pair.seg_index];
            *e = [e[0].min(u), e[1].max(u)];
            self.stats.max_depth = self.stats.max_depth.max(hit.depth);
            let surface_pose = (target.n > 0).then(|| self.frames[target.frames[hit.slot]].pose);
            let f = self.point_force(ip, &hit, &pt, surface_pose, update);
            self.seg_wrench[pair.seg_index] += sums.add(&hit, &pt, &f, target.n > 0, lin);
        }
        if sums.touched.iter().any(|&t| t) {
            self.scatter(pair.frame, &target, &sums, lin.is_some());
        }
    }

    /// Where the point `pt` touches the target: the terrain, or the nearest
    /// face of the target body (a point inside the plank belongs to its
    /// nearest face).
    fn hit(&self, target: &TargetView, pt: Vector2<f64>) -> Option<Hit> {
        if target.n == 0 {
            return self.terrain.query(pt).map(|h| Hit {
                slot: 0,
                depth: h.depth,
                normal: h.normal,
                point: h.point,
                point_vel: Vector2::zeros(),
                arm: Vector2::zeros(),
            });
        }
        let mut hit: Option<Hit> = None;
        for k in 0..target.n {
            let Some(s) = target.surfaces[k] else {
                continue;
            };
            let fs = &self.frames[target.frames[k]];
            let o_s = Vector2::new(fs.pose.x, fs.pose.y);
            let loc = unrotate(fs.pose.z, pt - o_s);
            let inside = loc.x >= s.u0 && loc.x <= s.u1 && loc.y < 0.0 && loc.y > -s.depth;
            if inside && hit.map_or(true, |h| -loc.y < h.depth) {
                let drs = drotate(fs.pose.z, loc.x, 0.0);
                let v = fs.vel;
                hit = Some(Hit {
                    slot: k,
                    depth: -loc.y,
                    normal: rotate(fs.pose.z, 0.0, 1.0),
                    point: o_s + rotate(fs.pose.z, loc.x, 0.0),
                    point_vel: Vector2::new(v.x + drs.x * v.z, v.y + drs.y * v.z),
                    arm: drs,
                });
            }
        }
        hit
    }

    /// Normal and friction force of one point in contact, with their
    /// tangents. The friction spring stretches from the point's anchor
    /// (world coordinates on the terrain, surface-local on a moving body,
    /// `surface_pose`); with `update` the anchor is set on first touch and
    /// slides so the stick force never exceeds the Coulomb cone.
    fn point_force(
        &mut self,
        ip: usize,
        hit: &Hit,
        pt: &PointState,
        surface_pose: Option<Vector3<f64>>,
        update: bool,
    ) -> PointForce {
        let c = self.contact;
        let tan = Vector2::new(hit.normal.y, -hit.normal.x);
        let vrel = pt.vel - hit.point_vel;
        let rate = -vrel.dot(&hit.normal);
        let to_world = |a: Vector2<f64>| match surface_pose {
            None => a,
            Some(f) => Vector2::new(f.x, f.y) + rotate(f.z, a.x, a.y),
        };
        let to_local = |a: Vector2<f64>| match surface_pose {
            None => a,
            Some(f) => unrotate(f.z, a - Vector2::new(f.x, f.y)),
        };
        let (f_n, kn, dn) = c.normal(hit.depth, rate, pt.weight);
        let anchor = &mut self.anchors[ip];
        let mut stretch = 0.0;
        if anchor.active && anchor.surface == hit.slot {
            stretch = (pt.pos - to_world(anchor.a)).dot(&tan);
        } else if update {
            *anchor = Anchor {
                active: true,
                surface: hit.slot,
                a: to_local(hit.point),
            };
        }
        if update {
            let smax = c.max_stretch(f_n, pt.weight);
            if stretch.abs() > smax {
                let s_new = smax * stretch.signum();
                let aw = to_world(anchor.a) + tan * (stretch - s_new);
                anchor.a = to_local(aw);
                stretch = s_new;
            }
        }
        let (f_t, kt, dt) = c.friction(stretch, vrel.dot(&tan), f_n, pt.weight);
        PointForce {
            force: hit.normal * f_n + tan * f_t,
            tan,
            vrel,
            normal_tangents: (kn, dn),
            friction_tangents: (kt, dt),
        }
    }

    /// Add the pair's sums to the frames' forces and, with `lin`, its
    /// blocks to the step matrix and `K v`.
    fn scatter(&mut self, fa: usize, target: &TargetView, sums: &PairSums, lin: bool) {
        self.add_force(fa, &sums.ga, 1.0);
        if lin {
            self.add_block(fa, fa, &sums.caa, 1.0);
            for k in (0..target.n).filter(|&k| sums.touched[k]) {
                let fb = target.frames[k];
                self.add_kv(fb, &sums.yb[k]);
                self.add_block(fa, fb, &sums.cab[k], -1.0);
                self.add_block(fb, fa, &sums.cab[k].transpose(), -1.0);
                self.add_block(fb, fb, &sums.cbb[k], 1.0);
            }
            self.add_kv(fa, &sums.ya);
        }
        for k in (0..target.n).filter(|&k| sums.touched[k]) {
            self.add_force(target.frames[k], &sums.gb[k], -1.0);
        }
    }

    /// `f\[body of frame\] += sign Jᵀ g`.
    pub(super) fn add_force(&mut self, frame: usize, g: &Vector3<f64>, sign: f64) {
        let fc = &self.frames[frame];
        let (o, nb) = (self.offsets[fc.body], self.ndofs[fc.body]);
        for &j in &fc.cols {
            self.f[o + j] +=
                sign * (fc.jac[j] * g.x + fc.jac[nb + j] * g.y + fc.jac[2 * nb + j] * g.z);
        }
    }

    pub(super) fn add_kv(&mut self, frame: usize, g: &Vector3<f64>) {
        let fc = &self.frames[frame];
        let (o, nb) = (self.offsets[fc.body], self.ndofs[fc.body]);
        for &j in &fc.cols {
            self.kv[o + j] += fc.jac[j] * g.x + fc.jac[nb + j] * g.y + fc.jac[2 * nb + j] * g.z;
        }
    }

    /// `a\[rows of fr, cols of fc\] += sign J_frᵀ c J_fc`.
    pub(super) fn add_block(&mut self, fr: usize, fc: usize, c: &Matrix3<f64>, sign: f64) {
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
pub(super) fn sym2(n: &Vector2<f64>, a: f64, t: &Vector2<f64>, b: f64) -> [f64; 3] {
    [
        a * n.x * n.x + b * t.x * t.x,
        a * n.x * n.y + b * t.x * t.y,
        a * n.y * n.y + b * t.y * t.y,
    ]
}

/// `m += A_lᵀ K A_r` with `A = \[I₂ | d\]` (2×3) and symmetric 2×2 `K`.
#[inline]
pub(super) fn add_ata(m: &mut Matrix3<f64>, k: &[f64; 3], dl: &Vector2<f64>, dr: &Vector2<f64>) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix2x3};

    #[test]
    fn hand_written_tangent_mapping_matches_the_matrix_product() {
        let n = Vector2::new(0.6, 0.8);
        let t = Vector2::new(0.8, -0.6);
        let (dl, dr) = (Vector2::new(0.1, -0.3), Vector2::new(-0.2, 0.05));
        let k = sym2(&n, 3.0, &t, 2.0);
        let kp = n * n.transpose() * 3.0 + t * t.transpose() * 2.0;
        assert!((Matrix2::new(k[0], k[1], k[1], k[2]) - kp).amax() < 1e-15);
        let al = Matrix2x3::new(1.0, 0.0, dl.x, 0.0, 1.0, dl.y);
        let ar = Matrix2x3::new(1.0, 0.0, dr.x, 0.0, 1.0, dr.y);
        let mut m = Matrix3::zeros();
        add_ata(&mut m, &k, &dl, &dr);
        assert!((m - al.transpose() * kp * ar).amax() < 1e-14);
    }
}
