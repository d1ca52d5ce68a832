//! The multibody abstraction shared by every simulated body (robot, box,
//! see-saw plank): the integrator and the contact code see only this trait.
//!
//! Planar convention (as `docs/architecture.md`): world `x` forward, `z` up, angles
//! about world `+y`. A frame rotated by `phi` maps its local `x` axis to
//! `(cos phi, -sin phi)` and its local `z` axis to `(sin phi, cos phi)`, so a
//! positive angle pitches the frame forward (toe down).
use nalgebra::{Vector2, Vector3};

/// World offset of the frame-local point `(u, w)` for a frame at angle `phi`.
#[inline]
pub fn rotate(phi: f64, u: f64, w: f64) -> Vector2<f64> {
    let (s, c) = phi.sin_cos();
    Vector2::new(u * c + w * s, -u * s + w * c)
}

/// Derivative of [`rotate`] with respect to `phi`: the velocity of the
/// frame-local point per unit angular rate, and (dotted with a force) the
/// moment of that force about the frame origin, positive about `+y`.
#[inline]
pub fn drotate(phi: f64, u: f64, w: f64) -> Vector2<f64> {
    let (s, c) = phi.sin_cos();
    Vector2::new(-u * s + w * c, -u * c - w * s)
}

/// Frame-local coordinates `(u, w)` of the world offset `d` for a frame at
/// angle `phi` (inverse of [`rotate`]).
#[inline]
pub fn unrotate(phi: f64, d: Vector2<f64>) -> Vector2<f64> {
    let (s, c) = phi.sin_cos();
    Vector2::new(d.x * c - d.y * s, d.x * s + d.y * c)
}

/// A contact segment carried by a body: points along the local `x` axis of
/// one of its frames, from `u0` to `u1` \[m\], at local height `w` \[m\]. The
/// points are the nodes of a trapezoidal rule over the segment, so their
/// weights sum to its length and a per-length contact stiffness models a
/// distributed patch (a foot sole, a box face).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index of the body frame the segment is fixed to.
    pub frame: usize,
    /// Start of the segment along the frame `x` axis \[m\] (the heel).
    pub u0: f64,
    /// End of the segment along the frame `x` axis \[m\] (the toe), `> u0`.
    pub u1: f64,
    /// Offset along the frame `z` axis \[m\].
    pub w: f64,
    /// Number of quadrature points, at least 2.
    pub points: usize,
}

impl Segment {
    /// Distance between neighbouring points \[m\].
    #[inline]
    pub fn spacing(&self) -> f64 {
        (self.u1 - self.u0) / (self.points - 1) as f64
    }

    /// Local `x` coordinate \[m\] and quadrature weight \[m\] of point `i`.
    #[inline]
    pub fn node(&self, i: usize) -> (f64, f64) {
        let h = self.spacing();
        let wgt = if i == 0 || i + 1 == self.points {
            0.5 * h
        } else {
            h
        };
        (self.u0 + h * i as f64, wgt)
    }
}

/// A one-sided moving surface other bodies' segments can touch: the local
/// `x` axis of a frame between `u0` and `u1`, solid on the local `-z` side
/// down to `depth` \[m\] (the plank's top and end faces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Index of the body frame the surface lies in.
    pub frame: usize,
    /// Start along the frame `x` axis \[m\].
    pub u0: f64,
    /// End along the frame `x` axis \[m\].
    pub u1: f64,
    /// Depth \[m\] of the solid behind the surface; deeper points are ignored.
    pub depth: f64,
}

/// Mechanical energy of a body \[J\], split as the energy checks need it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Kinetic energy of every moving mass (links and motor rotors) \[J\].
    pub kinetic: f64,
    /// Gravitational potential energy, zero at `z = 0` \[J\].
    pub gravity: f64,
    /// Elastic energy stored in internal springs (SEA springs) \[J\].
    pub elastic: f64,
}

impl Energy {
    /// Total mechanical energy \[J\].
    pub fn total(&self) -> f64 {
        self.kinetic + self.gravity + self.elastic
    }
}

/// A planar multibody in minimal coordinates `q` with velocities `v = q̇`
/// (every coordinate here is additive: positions and angles in a plane).
///
/// All slices are local to the body: `q`, `v` and `f` have [`ndof`]
/// entries, matrices are `ndof × ndof` row-major, a frame Jacobian is
/// `3 × ndof` row-major with rows `(ẋ, ż, φ̇)`. Implementations must not
/// allocate: the integrator calls them several times per step.
///
/// [`ndof`]: Multibody::ndof
pub trait Multibody {
    /// Number of coordinates.
    fn ndof(&self) -> usize;
    /// Number of frames [`frame`](Multibody::frame) can evaluate.
    fn n_frames(&self) -> usize;
    /// Mass matrix `M(q)` into `m` and the generalised force
    /// `f = -h(q, v) + (internal, actuator and applied forces)` into `f`,
    /// everything except contacts, so that `M v̇ = f + Σ Jᵀ F_contact`.
    fn dynamics(&self, q: &[f64], v: &[f64], m: &mut [f64], f: &mut [f64]);
    /// Implicit treatment of the internal forces stiff enough to need it
    /// (springs, dampers, friction): with `K = -∂f/∂q` and `D = -∂f/∂v` of
    /// those forces, adds `dt D + dt² K` into `a` (which holds `M` on entry:
    /// the body's block of the step matrix) and `K v` into `kv`. Only
    /// symmetric positive semi-definite `K`, `D` are allowed, so the step
    /// matrix stays positive definite.
    fn add_stiff_terms(&self, _q: &[f64], _v: &[f64], _dt: f64, _a: &mut [f64], _kv: &mut [f64]) {}
    /// Pose `(x, z, phi)` of frame `id` and its `3 × ndof` Jacobian.
    fn frame(&self, id: usize, q: &[f64], pose: &mut Vector3<f64>, jac: &mut [f64]);
    /// Contact segments of this body.
    fn segments(&self) -> &[Segment];
    /// Surfaces of this body that other bodies can stand on.
    fn surfaces(&self) -> &[Surface] {
        &[]
    }
    /// Mechanical energy at `(q, v)`.
    fn energy(&self, q: &[f64], v: &[f64]) -> Energy;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_helpers_are_consistent() {
        let phi = 0.7;
        let (u, w) = (0.3, -0.1);
        let r = rotate(phi, u, w);
        let back = unrotate(phi, r);
        assert!((back.x - u).abs() < 1e-14 && (back.y - w).abs() < 1e-14);
        let e = 1e-6;
        let fd = (rotate(phi + e, u, w) - rotate(phi - e, u, w)) / (2.0 * e);
        assert!((fd - drotate(phi, u, w)).norm() < 1e-9);
        // Positive angle pitches the local x axis downwards (toe down).
        assert!(rotate(0.1, 1.0, 0.0).y < 0.0);
    }

    #[test]
    fn segment_weights_sum_to_length() {
        let s = Segment {
            frame: 0,
            u0: -0.05,
            u1: 0.2,
            w: 0.0,
            points: 7,
        };
        let total: f64 = (0..7).map(|i| s.node(i).1).sum();
        assert!((total - 0.25).abs() < 1e-14);
        assert!((s.node(6).0 - 0.2).abs() < 1e-14);
    }
}
