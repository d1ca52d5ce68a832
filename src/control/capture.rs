//! The ankle-strategy bound on a horizontal push: the largest impulse a
//! linear inverted pendulum (CoM height `h`, `omega = sqrt(g / h)`) can
//! absorb with its centre of pressure held at the edge of the support the
//! controller may use, `p = m omega d` with `d` the distance from the CoM
//! to that edge (the capture-point condition `v / omega <= d` for
//! `v = p / m`). Beyond it only the hip strategy (trunk rotation, the
//! (21) residual) or a step can help.
use super::contact::ContactLimits;
use crate::model::{Foot, Model, Vec9};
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
}
