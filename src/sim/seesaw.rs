//! The see-saw: a rigid plank on a fixed pivot, with its own rotational
//! dynamics, loaded by whatever stands on it and stopped by the ground.
//!
//! One coordinate, the plank angle `psi` about `+y` (positive tips the
//! front end down). The plank is a uniform rectangle; its top face and both
//! end faces are [`Surface`]s the feet touch, its underside is a contact
//! [`Segment`] against the static terrain, which is what stops the tipping.
use super::body::{drotate, rotate, Energy, Multibody, Segment, Surface};
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

/// Geometry and inertia of a see-saw (scene `[\[seesaw\]]`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct SeesawSpec {
    /// Pivot position `(x, z)` \[m\], fixed in the world.
    pub pivot: [f64; 2],
    /// Plank length behind the pivot \[m\].
    pub back: f64,
    /// Plank length in front of the pivot \[m\].
    pub front: f64,
    /// Plank thickness \[m\].
    pub thickness: f64,
    /// Height of the top face above the pivot \[m\] (`thickness / 2` puts the
    /// pivot on the plank's mid-line).
    pub top: f64,
    /// Plank mass \[kg\].
    pub mass: f64,
    /// Initial angle \[rad\].
    #[serde(default)]
    pub angle: f64,
    /// Viscous pivot friction \[N m s/rad\].
    #[serde(default)]
    pub damping: f64,
}

impl SeesawSpec {
    /// Checks the numbers; returns the offending field and reason.
    pub fn validate(&self) -> Result<(), (&'static str, &'static str)> {
        let pos = |x: f64| x > 0.0 && x.is_finite();
        if !(self.pivot[0].is_finite() && self.pivot[1].is_finite()) {
            return Err(("pivot", "must be finite"));
        }
        for (name, x) in [
            ("back", self.back),
            ("front", self.front),
            ("thickness", self.thickness),
            ("mass", self.mass),
        ] {
            if !pos(x) {
                return Err((name, "must be > 0"));
            }
        }
        if !self.top.is_finite() {
            return Err(("top", "must be finite"));
        }
        if !(self.angle.is_finite() && self.angle.abs() < 1.0) {
            return Err(("angle", "must be finite and below 1 rad in magnitude"));
        }
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return Err(("damping", "must be >= 0"));
        }
        Ok(())
    }
}

/// The see-saw body.
#[derive(Debug, Clone)]
pub struct Seesaw {
    spec: SeesawSpec,
    gravity: f64,
    com: [f64; 2],
    inertia: f64,
    segs: [Segment; 1],
    surfs: [Surface; 3],
}

/// Frame ids of the plank.
const TOP: usize = 0;
const UNDER: usize = 1;
const BACK: usize = 2;
const FRONT: usize = 3;

impl Seesaw {
    /// Builds the plank from a validated spec, under gravity `gravity`.
    pub fn new(spec: SeesawSpec, gravity: f64) -> Seesaw {
        let s = spec;
        let len = s.back + s.front;
        let com = [0.5 * (s.front - s.back), s.top - 0.5 * s.thickness];
        let inertia = s.mass * (len * len + s.thickness * s.thickness) / 12.0
            + s.mass * (com[0] * com[0] + com[1] * com[1]);
        let half = 0.5 * s.thickness;
        Seesaw {
            spec,
            gravity,
            com,
            inertia,
            segs: [Segment {
                frame: UNDER,
                u0: -s.back,
                u1: s.front,
                w: 0.0,
                points: 9,
            }],
            surfs: [
                Surface {
                    frame: TOP,
                    u0: -s.back,
                    u1: s.front,
                    depth: s.thickness,
                },
                Surface {
                    frame: BACK,
                    u0: -half,
                    u1: half,
                    depth: 0.5 * len,
                },
                Surface {
                    frame: FRONT,
                    u0: -half,
                    u1: half,
                    depth: 0.5 * len,
                },
            ],
        }
    }
    /// The spec.
    pub fn spec(&self) -> &SeesawSpec {
        &self.spec
    }
    /// Rotational inertia about the pivot \[kg m²\].
    pub fn inertia(&self) -> f64 {
        self.inertia
    }
    /// Centre of mass in the plank frame (pivot origin) \[m\].
    pub fn com_local(&self) -> [f64; 2] {
        self.com
    }
    /// Gravity torque about the pivot at angle `psi` \[N m\] (positive tips
    /// the front down).
    pub fn gravity_torque(&self, psi: f64) -> f64 {
        let (s, c) = psi.sin_cos();
        self.spec.mass * self.gravity * (self.com[0] * c + self.com[1] * s)
    }
    /// Height \[m\] of the plank's top face above world `x` at angle `psi`,
    /// `None` where the plank does not reach.
    pub fn top_height(&self, psi: f64, x: f64) -> Option<f64> {
        let c = self.outline(psi);
        let (a, b) = (c[0], c[1]);
        ((a[0]..=b[0]).contains(&x) && b[0] > a[0])
            .then(|| a[1] + (x - a[0]) / (b[0] - a[0]) * (b[1] - a[1]))
    }
    /// World corners of the plank outline at angle `psi` (for drawing):
    /// back-top, front-top, front-bottom, back-bottom.
    pub fn outline(&self, psi: f64) -> [[f64; 2]; 4] {
        let s = &self.spec;
        let b = s.top - s.thickness;
        let p = |u, w| {
            let r = rotate(psi, u, w);
            [s.pivot[0] + r.x, s.pivot[1] + r.y]
        };
        [
            p(-s.back, s.top),
            p(s.front, s.top),
            p(s.front, b),
            p(-s.back, b),
        ]
    }
    fn frame_local(&self, id: usize) -> (f64, f64, f64) {
        let s = &self.spec;
        let mid = s.top - 0.5 * s.thickness;
        match id {
            TOP => (0.0, s.top, 0.0),
            UNDER => (0.0, s.top - s.thickness, 0.0),
            BACK => (-s.back, mid, -FRAC_PI_2),
            _ => (s.front, mid, FRAC_PI_2),
        }
    }
}

impl Multibody for Seesaw {
    fn ndof(&self) -> usize {
        1
    }
    fn n_frames(&self) -> usize {
        4
    }
    fn dynamics(&self, q: &[f64], v: &[f64], m: &mut [f64], f: &mut [f64]) {
        m[0] = self.inertia;
        f[0] = self.gravity_torque(q[0]) - self.spec.damping * v[0];
    }
    fn add_stiff_terms(&self, _q: &[f64], _v: &[f64], dt: f64, a: &mut [f64], _kv: &mut [f64]) {
        a[0] += dt * self.spec.damping;
    }
    fn frame(&self, id: usize, q: &[f64], pose: &mut Vector3<f64>, jac: &mut [f64]) {
        let (u, w, dphi) = self.frame_local(id.min(FRONT));
        let r = rotate(q[0], u, w);
        let dr = drotate(q[0], u, w);
        let p = self.spec.pivot;
        *pose = Vector3::new(p[0] + r.x, p[1] + r.y, q[0] + dphi);
        jac.copy_from_slice(&[dr.x, dr.y, 1.0]);
    }
    fn segments(&self) -> &[Segment] {
        &self.segs
    }
    fn surfaces(&self) -> &[Surface] {
        &self.surfs
    }
    fn energy(&self, q: &[f64], v: &[f64]) -> Energy {
        let zc = self.spec.pivot[1] + rotate(q[0], self.com[0], self.com[1]).y;
        Energy {
            kinetic: 0.5 * self.inertia * v[0] * v[0],
            gravity: self.spec.mass * self.gravity * zc,
            elastic: 0.0,
        }
    }
}
