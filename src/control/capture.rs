//! The ankle-strategy bound on a horizontal push: the largest impulse a
//! linear inverted pendulum (CoM height `h`, `omega = sqrt(g / h)`) can
//! absorb with its centre of pressure held at the edge of the support the
//! controller may use, `p = m omega d` with `d` the distance from the CoM
//! to that edge (the capture-point condition `v / omega <= d` for
//! `v = p / m`). Beyond it only the hip strategy (trunk rotation, the
//! (21) residual) or a step can help.
//!
//! A push at height `H` above the soles also brings the angular momentum
//! `L = p (H - h)` about the CoM. With the centroidal dynamics
//! `xdd = omega^2 (x - cop) - Ld / (m h)` the quantity the CoP has to hold
//! is the capture point with the angular momentum added,
//! `xi_L = x + xd / omega + L / (m h omega)` ([`momentum_capture_point`]):
//! it obeys `xid_L = omega (xi_L - cop) - L / (m h)`, so the ankle strategy
//! (posture held, `L` back to 0) captures iff `xi_L <= cop_max`, i.e.
//! `p <= m omega d h / H` ([`AnkleBound::for_push_height`]); keeping `L`
//! (the trunk as a flywheel) is the hip strategy. Derivation in
//! `docs/control.md`.
use super::contact::ContactLimits;
use crate::model::{Foot, Mat9, Model, Vec9};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// The bound for both directions at one posture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AnkleBound {
    /// Largest forward impulse [N s].
    pub forward_ns: f64,
    /// Largest backward impulse (a magnitude) [N s].
    pub backward_ns: f64,
    /// CoM to the toe-side CoP bound [m].
    pub reach_forward_m: f64,
    /// CoM to the heel-side CoP bound [m].
    pub reach_backward_m: f64,
    /// CoM height above the soles [m].
    pub com_height_m: f64,
    /// `sqrt(g / h)` [1/s].
    pub omega: f64,
    /// Mass the impulse acts on [kg].
    pub mass_kg: f64,
    /// Height of the push above the soles [m]; the CoM height for the
    /// plain `m omega d` (a push without angular impulse).
    pub push_height_m: f64,
}

impl AnkleBound {
    /// The bound for a push at `push_height_m` above the soles: its angular
    /// impulse `p (H - h)` about the CoM must be cancelled by the ground
    /// force under the ankle strategy, which scales the bound by `h / H`.
    /// A non-positive or non-finite height returns `self` unchanged.
    pub fn for_push_height(&self, push_height_m: f64) -> AnkleBound {
        if push_height_m <= 0.0 || !push_height_m.is_finite() {
            return *self;
        }
        let f = self.com_height_m / push_height_m;
        let m_omega = self.mass_kg * self.omega;
        AnkleBound {
            forward_ns: m_omega * self.reach_forward_m.max(0.0) * f,
            backward_ns: m_omega * self.reach_backward_m.max(0.0) * f,
            push_height_m,
            ..*self
        }
    }
}

/// The usable CoP range of both flat soles along x, `(lo, hi)` [m], and
/// their mean height [m], at posture `y` under `limits`.
pub fn support(model: &Model, y: &Vec9, limits: &ContactLimits) -> (f64, f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut z = 0.0;
    for f in Foot::ALL {
        let s = model.sole_pose(f, y);
        let g = model.foot_of(f);
        let (pmin, pmax) = limits.cop_bounds(g.heel, g.toe);
        let c = s[2].cos();
        lo = lo.min(s[0] + pmin * c);
        hi = hi.max(s[0] + pmax * c);
        z += 0.5 * s[1];
    }
    (lo, hi, z)
}

/// The centroidal angular momentum [N m s] (about the CoM `com`, positive
/// pitching forward) from the base rows of the generalized momentum
/// `M(y) yd`: they are the linear momentum and the angular momentum about
/// the base origin `(y_0, y_1)`.
pub fn centroidal_angular_momentum(m: &Mat9, y: &Vec9, yd: &Vec9, com: &Vector2<f64>) -> f64 {
    momentum_about_com(&(m.fixed_rows::<3>(0) * yd), y, com)
}

/// The angular momentum about the CoM `com` [N m s] from the base rows `p`
/// of `M(y) ẏ` (linear momentum `x, z`, angular momentum about the base
/// origin `(y_0, y_1)`): the base's moment moved to the CoM.
pub fn momentum_about_com(p: &Vector3<f64>, y: &Vec9, com: &Vector2<f64>) -> f64 {
    p[2] - (com[1] - y[1]) * p[0] + (com[0] - y[0]) * p[1]
}

/// Height above the soles [m] of the simulator's push point `offset_m` up
/// the trunk axis from the base origin, at posture `y` (soles' mean height).
pub fn push_height(model: &Model, y: &Vec9, offset_m: f64) -> f64 {
    let z: f64 = Foot::ALL
        .iter()
        .map(|&f| 0.5 * model.sole_pose(f, y)[1])
        .sum();
    y[1] + offset_m * y[2].cos() - z
}

/// The capture point with the centroidal angular momentum `l` [N m s]
/// (about the CoM, positive pitching forward) added,
/// `x + xd / omega + l / (m h omega)` [m], with `m`, `h`, `omega` those of
/// `b`: the point the CoP must be able to reach for the ankle strategy to
/// capture the state.
pub fn momentum_capture_point(x: f64, xd: f64, l: f64, b: &AnkleBound) -> f64 {
    x + (xd + l / (b.mass_kg * b.com_height_m)) / b.omega
}

/// The bound at posture `y` with flat soles, CoP limited by `limits`
/// (the controller's margin), pushing a robot of `mass_kg` (the plant's
/// mass, which a mass mismatch makes differ from the model's).
pub fn ankle_strategy_bound(
    model: &Model,
    y: &Vec9,
    limits: &ContactLimits,
    mass_kg: f64,
) -> AnkleBound {
    let com = model.com(y);
    let (lo, hi, z) = support(model, y, limits);
    let h = com[1] - z;
    let omega = (model.gravity_accel() / h).sqrt();
    let (df, db) = (hi - com[0], com[0] - lo);
    AnkleBound {
        forward_ns: mass_kg * omega * df.max(0.0),
        backward_ns: mass_kg * omega * db.max(0.0),
        reach_forward_m: df,
        reach_backward_m: db,
        com_height_m: h,
        omega,
        mass_kg,
        push_height_m: h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_is_m_omega_d_and_grows_with_the_margin() {
        let model = Model::bundled();
        let y = model.nominal_posture();
        let m = model.total_mass();
        let b = ankle_strategy_bound(&model, &y, &ContactLimits::control(), m);
        // CoM about 0.94 m up, 17.5 mm ahead of the soles; foot -0.09..0.17.
        assert!((b.com_height_m - 0.94).abs() < 0.01, "{b:?}");
        let d = b.reach_forward_m + b.reach_backward_m;
        assert!((d - 0.9 * 0.26).abs() < 1e-3, "{b:?}");
        assert!(b.reach_forward_m > b.reach_backward_m);
        let w = (model.gravity_accel() / b.com_height_m).sqrt();
        assert!((b.forward_ns - m * w * b.reach_forward_m).abs() < 1e-9);
        let p = ankle_strategy_bound(&model, &y, &ContactLimits::planning(), m);
        assert!(p.forward_ns < b.forward_ns && p.backward_ns < b.backward_ns);
    }

    /// Integrates the centroidal model `xdd = omega^2 (x - cop) - Ld / (m
    /// h)` from the state a push of `p` at height `push_h` leaves (`xd = p
    /// / m`, `L = p (H - h)`), with the CoP on the toe bound and `L`
    /// brought back to 0 within 5 ms (the ankle strategy); true if the CoM
    /// turns back before it passes the bound.
    fn captured(b: &AnkleBound, p: f64, push_h: f64) -> bool {
        let (m, h, w) = (b.mass_kg, b.com_height_m, b.omega);
        let (tau, dt) = (0.005, 1e-5);
        let l0 = p * (push_h - h);
        let (mut x, mut xd, mut t) = (0.0, p / m, 0.0);
        while t < 5.0 {
            let ld = if t < tau { -l0 / tau } else { 0.0 };
            xd += dt * (w * w * (x - b.reach_forward_m) - ld / (m * h));
            x += dt * xd;
            t += dt;
            if xd < 0.0 {
                return true;
            }
            if x > b.reach_forward_m {
                return false;
            }
        }
        false
    }

    #[test]
    fn push_height_bound_is_what_the_centroidal_model_captures() {
        let model = Model::bundled();
        let y = model.nominal_posture();
        let b = ankle_strategy_bound(&model, &y, &ContactLimits::control(), 70.0);
        let push_h = push_height(&model, &y, 0.2);
        assert!((push_h - b.com_height_m - 0.2).abs() < 0.05, "{push_h}");
        let a = b.for_push_height(push_h);
        assert!(a.forward_ns < b.forward_ns && a.backward_ns < b.backward_ns);
        let l = |p: f64| p * (push_h - b.com_height_m);
        for (p, want) in [(0.98 * a.forward_ns, true), (1.02 * a.forward_ns, false)] {
            assert_eq!(captured(&b, p, push_h), want, "{p} of {a:?}");
            // The momentum capture point decides it before any motion.
            let xi = momentum_capture_point(0.0, p / b.mass_kg, l(p), &b);
            assert_eq!(xi <= b.reach_forward_m, want, "{xi} {b:?}");
        }
        // The plain m omega d overstates what the ankle strategy can take
        // from a push above the CoM; at the CoM height it is exact.
        assert!(!captured(&b, 0.98 * b.forward_ns, push_h));
        assert!(captured(&b, 0.98 * b.forward_ns, b.com_height_m));
        assert!(!captured(&b, 1.02 * b.forward_ns, b.com_height_m));
        assert_eq!(b.for_push_height(b.com_height_m), b);
    }

    #[test]
    fn a_translation_carries_no_angular_momentum_about_the_com() {
        let model = Model::bundled();
        let mut rng = crate::util::Rng::new(3);
        for _ in 0..20 {
            let y = model.random_configuration(&mut rng);
            let m = model.mass_matrix(&y);
            let c = model.com(&y);
            for axis in 0..2 {
                let mut yd = Vec9::zeros();
                yd[axis] = 1.0;
                let l = centroidal_angular_momentum(&m, &y, &yd, &c);
                assert!(l.abs() < 1e-9, "axis {axis}: {l}");
            }
            // A rigid rotation about the CoM: positive, the same about any
            // base origin.
            let mut yd = Vec9::zeros();
            yd[2] = 1.0;
            yd[0] = -(c[1] - y[1]);
            yd[1] = c[0] - y[0];
            let p = m.fixed_rows::<3>(0) * yd;
            assert!(p[0].abs() < 1e-9 && p[1].abs() < 1e-9, "{p:?}");
            assert!(centroidal_angular_momentum(&m, &y, &yd, &c) > 0.1);
        }
    }
}
