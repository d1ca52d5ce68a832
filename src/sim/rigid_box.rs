//! A planar rigid box: the simplest [`Multibody`], used by the analytic
//! contact checks (drop, slope, see-saw load). It goes through exactly the
//! same contact and integrator code as the robot.
use super::body::{drotate, rotate, Energy, Multibody, Segment};
use nalgebra::Vector3;

/// Uniform box of `mass` \[kg\], `width` × `height` \[m\]; coordinates
/// `q = (x, z, phi)` of its centre; one contact segment on its bottom face
/// (frame 0).
#[derive(Debug, Clone)]
pub struct RigidBox {
    mass: f64,
    width: f64,
    height: f64,
    gravity: f64,
    segs: [Segment; 1],
}

impl RigidBox {
    /// A box with `points` contact points on its bottom face, under gravity
    /// `gravity` \[m/s²\] along `-z`.
    pub fn new(mass: f64, width: f64, height: f64, points: usize, gravity: f64) -> RigidBox {
        RigidBox {
            mass,
            width,
            height,
            gravity,
            segs: [Segment {
                frame: 0,
                u0: -0.5 * width,
                u1: 0.5 * width,
                w: 0.0,
                points,
            }],
        }
    }
    /// Mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Rotational inertia about the centre \[kg m²\].
    pub fn inertia(&self) -> f64 {
        self.mass * (self.width * self.width + self.height * self.height) / 12.0
    }
    /// Height \[m\].
    pub fn height(&self) -> f64 {
        self.height
    }
    /// Width \[m\].
    pub fn width(&self) -> f64 {
        self.width
    }
}

impl Multibody for RigidBox {
    fn ndof(&self) -> usize {
        3
    }
    fn n_frames(&self) -> usize {
        1
    }
    fn dynamics(&self, _q: &[f64], _v: &[f64], m: &mut [f64], f: &mut [f64]) {
        m[0] = self.mass;
        m[4] = self.mass;
        m[8] = self.inertia();
        f[0] = 0.0;
        f[1] = -self.mass * self.gravity;
        f[2] = 0.0;
    }
    fn frame(&self, _id: usize, q: &[f64], pose: &mut Vector3<f64>, jac: &mut [f64]) {
        let w = -0.5 * self.height;
        let r = rotate(q[2], 0.0, w);
        let dr = drotate(q[2], 0.0, w);
        *pose = Vector3::new(q[0] + r.x, q[1] + r.y, q[2]);
        jac.copy_from_slice(&[1.0, 0.0, dr.x, 0.0, 1.0, dr.y, 0.0, 0.0, 1.0]);
    }
    fn segments(&self) -> &[Segment] {
        &self.segs
    }
    fn energy(&self, q: &[f64], v: &[f64]) -> Energy {
        Energy {
            kinetic: 0.5 * (self.mass * (v[0] * v[0] + v[1] * v[1]) + self.inertia() * v[2] * v[2]),
            gravity: self.mass * self.gravity * q[1],
            elastic: 0.0,
        }
    }
}
