//! Static terrain: flat ground or a piecewise-linear height profile (steps
//! up and down, slopes). The see-saw, which moves, is a body
//! ([`super::seesaw`]), not terrain.
//!
//! The solid is everything below the profile. A point inside it gets the
//! closest boundary point and the outward normal, so a foot that hits the
//! riser of a step is pushed back horizontally, not lifted onto the step.
use nalgebra::Vector2;
use thiserror::Error;

/// Invalid terrain description.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TerrainError {
    /// Fewer than two profile points.
    #[error("a profile needs at least 2 points, got {0}")]
    TooFewPoints(usize),
    /// A coordinate is NaN or infinite.
    #[error("point {index} is not finite")]
    NotFinite {
        /// Index of the offending point.
        index: usize,
    },
    /// `x` decreases from one point to the next.
    #[error("x must not decrease: point {index} has x = {x} after {prev}")]
    NotMonotone {
        /// Index of the offending point.
        index: usize,
        /// Its `x` \[m\].
        x: f64,
        /// The previous point's `x` \[m\].
        prev: f64,
    },
}

/// Where a point is inside the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainContact {
    /// Penetration depth \[m\], `> 0`.
    pub depth: f64,
    /// Outward unit normal of the surface at the closest point.
    pub normal: Vector2<f64>,
    /// Closest point on the surface (world `(x, z)`) \[m\].
    pub point: Vector2<f64>,
}

/// The static terrain.
#[derive(Debug, Clone, PartialEq)]
pub enum Terrain {
    /// The plane `z = height` \[m\].
    Flat {
        /// Ground height \[m\].
        height: f64,
    },
    /// A piecewise-linear profile, flat beyond its end points.
    Profile(Profile),
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain::Flat { height: 0.0 }
    }
}

/// Piecewise-linear height profile through points `(x_i, z_i)` with `x`
/// non-decreasing; equal consecutive `x` make a vertical step.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    xs: Vec<f64>,
    zs: Vec<f64>,
}

impl Profile {
    /// Checks and stores the points `\[x, z\]` \[m\].
    pub fn new(points: &[[f64; 2]]) -> Result<Profile, TerrainError> {
        if points.len() < 2 {
            return Err(TerrainError::TooFewPoints(points.len()));
        }
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(TerrainError::NotFinite { index: i });
            }
            if i > 0 && p[0] < points[i - 1][0] {
                return Err(TerrainError::NotMonotone {
                    index: i,
                    x: p[0],
                    prev: points[i - 1][0],
                });
            }
        }
        Ok(Profile {
            xs: points.iter().map(|p| p[0]).collect(),
            zs: points.iter().map(|p| p[1]).collect(),
        })
    }

    /// The points `\[x, z\]` \[m\].
    pub fn points(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.xs.iter().zip(&self.zs).map(|(&x, &z)| [x, z])
    }

    /// Height \[m\] at `x` (right-continuous at vertical steps).
    pub fn height(&self, x: f64) -> f64 {
        let n = self.xs.len();
        // NaN goes here too, so the search below cannot underflow.
        if x.is_nan() || x < self.xs[0] {
            return self.zs[0];
        }
        if x >= self.xs[n - 1] {
            return self.zs[n - 1];
        }
        // Last vertex with x_i <= x; its successor is strictly to the right.
        let i = self.xs.partition_point(|&xi| xi <= x) - 1;
        let t = (x - self.xs[i]) / (self.xs[i + 1] - self.xs[i]);
        self.zs[i] + t * (self.zs[i + 1] - self.zs[i])
    }

    fn query(&self, p: Vector2<f64>) -> Option<TerrainContact> {
        let h = self.height(p.x);
        if p.y >= h {
            return None;
        }
        // The vertical distance bounds the distance to the boundary, so only
        // segments overlapping [x - dv, x + dv] can hold the closest point.
        let dv = h - p.y;
        let n = self.xs.len();
        let mut best = (dv, Vector2::new(p.x, h), Vector2::new(0.0, 1.0));
        let lo = self
            .xs
            .partition_point(|&xi| xi < p.x - dv)
            .saturating_sub(1);
        let hi = self.xs.partition_point(|&xi| xi <= p.x + dv).min(n - 1);
        for k in lo..hi {
            let a = Vector2::new(self.xs[k], self.zs[k]);
            let b = Vector2::new(self.xs[k + 1], self.zs[k + 1]);
            consider_segment(p, a, b, &mut best);
        }
        // Flat extensions beyond the end points.
        if p.x - dv < self.xs[0] {
            let c = Vector2::new(p.x.min(self.xs[0]), self.zs[0]);
            consider_point(p, c, Vector2::new(0.0, 1.0), &mut best);
        }
        if p.x + dv > self.xs[n - 1] {
            let c = Vector2::new(p.x.max(self.xs[n - 1]), self.zs[n - 1]);
            consider_point(p, c, Vector2::new(0.0, 1.0), &mut best);
        }
        let (depth, point, normal) = best;
        Some(TerrainContact {
            depth,
            normal,
            point,
        })
    }
}

/// Keep `c` if it is closer to `p` than the best so far; the normal points
/// from `p` to `c` (outward, since `p` is inside), or `fallback` if `c ≈ p`.
fn consider_point(
    p: Vector2<f64>,
    c: Vector2<f64>,
    fallback: Vector2<f64>,
    best: &mut (f64, Vector2<f64>, Vector2<f64>),
) {
    let d = c - p;
    let dist = d.norm();
    if dist < best.0 {
        let n = if dist > 1e-12 { d / dist } else { fallback };
        *best = (dist, c, n);
    }
}

fn consider_segment(
    p: Vector2<f64>,
    a: Vector2<f64>,
    b: Vector2<f64>,
    best: &mut (f64, Vector2<f64>, Vector2<f64>),
) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 == 0.0 {
        return;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    let c = a + ab * t;
    let len = len2.sqrt();
    // Left-to-right segment: rotating its direction by +90° points up/out.
    let fallback = Vector2::new(-ab.y / len, ab.x / len);
    consider_point(p, c, fallback, best);
}

impl Terrain {
    /// Ground height \[m\] under `x`.
    pub fn height(&self, x: f64) -> f64 {
        match self {
            Terrain::Flat { height } => *height,
            Terrain::Profile(p) => p.height(x),
        }
    }

    /// Penetration of the world point `p` = `(x, z)`, or `None` if outside.
    #[inline]
    pub fn query(&self, p: Vector2<f64>) -> Option<TerrainContact> {
        match self {
            Terrain::Flat { height } => (p.y < *height).then(|| TerrainContact {
                depth: height - p.y,
                normal: Vector2::new(0.0, 1.0),
                point: Vector2::new(p.x, *height),
            }),
            Terrain::Profile(pr) => pr.query(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step() -> Profile {
        // Flat at 0, vertical step up by 0.05 at x = 1, slope down after x = 2.
        Profile::new(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 0.05],
            [2.0, 0.05],
            [3.0, -0.05],
        ])
        .unwrap()
    }

    #[test]
    fn heights_follow_the_profile() {
        let p = step();
        assert_eq!(p.height(-5.0), 0.0);
        assert_eq!(p.height(0.5), 0.0);
        assert_eq!(p.height(1.0), 0.05);
        assert!((p.height(2.5) - 0.0).abs() < 1e-15);
        assert_eq!(p.height(9.0), -0.05);
    }

    #[test]
    fn step_riser_pushes_back_and_top_pushes_up() {
        let t = Terrain::Profile(step());
        // Just right of the riser, low: closest is the riser, normal -x.
        let c = t.query(Vector2::new(1.002, 0.03)).unwrap();
        assert!((c.depth - 0.002).abs() < 1e-12);
        assert!((c.normal - Vector2::new(-1.0, 0.0)).norm() < 1e-12);
        // Further right, shallow: the top face, normal +z.
        let c = t.query(Vector2::new(1.5, 0.049)).unwrap();
        assert!((c.depth - 0.001).abs() < 1e-12);
        assert!((c.normal - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        assert!(t.query(Vector2::new(0.5, 0.01)).is_none());
        // On the slope the normal tilts forward and is unit length.
        let c = t.query(Vector2::new(2.5, -0.01)).unwrap();
        assert!(c.normal.x > 0.0 && (c.normal.norm() - 1.0).abs() < 1e-12);
        let expect = 0.01 / (1.0f64 + 0.01).sqrt(); // distance to the line
        assert!((c.depth - expect).abs() < 1e-12);
    }

    #[test]
    fn bad_profiles_are_rejected() {
        assert_eq!(
            Profile::new(&[[0.0, 0.0]]),
            Err(TerrainError::TooFewPoints(1))
        );
        assert!(matches!(
            Profile::new(&[[0.0, 0.0], [-1.0, 0.0]]),
            Err(TerrainError::NotMonotone { index: 1, .. })
        ));
        assert!(matches!(
            Profile::new(&[[0.0, f64::NAN], [1.0, 0.0]]),
            Err(TerrainError::NotFinite { index: 0 })
        ));
    }
}
