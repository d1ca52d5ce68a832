//! The controller interface the simulator calls at every control tick
//! (1 kHz by default; the motor torque is held between ticks), and the two
//! built-in controllers: `passive` (zero torque) and `stand` (joint PD with
//! static gravity feed-forward). The balancing controller of `src/control`
//! implements the same trait.
use crate::model::{Foot, Mat6, Model, Vec6, Vec9};
use nalgebra::{SMatrix, SVector, Vector3};

/// What a controller sees at a tick: the robot's sensors after noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// Simulated time \[s\].
    pub t: f64,
    /// Configuration `y` (base estimate and link encoders).
    pub y: Vec9,
    /// Velocity `ẏ`.
    pub yd: Vec9,
    /// Motor positions `θ` (motor encoders) \[rad\].
    pub theta: Vec6,
    /// Motor velocities `θ̇` \[rad/s\].
    pub thetad: Vec6,
    /// Link torques `τ` (spring deflection) \[N m\].
    pub tau: Vec6,
    /// Normal force on each sole \[N\] (left, right): the foot load cells
    /// that touchdown detection reads (noise-free).
    pub contact_fz: [f64; 2],
    /// The part `[x_min, x_max]` of each sole (its frame's x, heel to toe)
    /// that touches, from pressure-sensing soles (noise-free; `None`: no
    /// contact) \[m\]: a foot overhanging an edge touches only in part.
    pub contact_extent: [Option<[f64; 2]>; 2],
}

/// A robot controller: sensed state in, motor torque command `τ_m` out.
///
/// `tick` is called once per control period and must not allocate; the
/// returned torques are held (zero-order hold) until the next tick, then
/// saturated by the simulated drives.
pub trait Controller {
    /// Short name for logs and summaries.
    fn name(&self) -> &str;
    /// Motor torque command \[N m\] for the sensed state.
    fn tick(&mut self, sensed: &Sensed) -> Vec6;
}

/// Zero motor torque: the robot is held only by its springs and motor
/// inertia, and falls.
#[derive(Debug, Clone, Copy, Default)]
pub struct Passive;

impl Controller for Passive {
    fn name(&self) -> &str {
        "passive"
    }
    fn tick(&mut self, _sensed: &Sensed) -> Vec6 {
        Vec6::zeros()
    }
}

/// Gains of [`Stand`] (the `[controller]` keys of a `stand` scene; each
/// has a default).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StandGains {
    /// Link-side joint stiffness `K_q` \[N m/rad\]. Default 1000: both ankles
    /// together well above the robot's gravitational toppling stiffness
    /// `m g h ≈ 620 N m/rad`, which the springs in series with a motor PD
    /// alone (below K ≈ 420 N m/rad per ankle) do not beat: a pure motor
    /// PD lets the robot topple slowly backwards.
    pub kp: f64,
    /// Link-side joint damping `D_q` \[N m s/rad\]. Default 40. Much more
    /// destabilises the feet: a foot rocking on its contact is a ~400 rad/s
    /// mode that the 1 kHz loop through the SEA cannot damp.
    pub kd: f64,
    /// Motor position gain `K_θ` of the inner loop \[N m/rad\]. Default
    /// 12000: inner-loop bandwidth `√((K_θ + K)/B) ≈ 88 rad/s`, several
    /// times the whole-body rocking mode (~6 rad/s) and the trunk mode.
    pub motor_kp: f64,
    /// Motor damping `D_θ` on `θ̇ - q̇` (spring deflection rate) \[N m s/rad\].
    /// Default 220 (inner loop damping ratio about 0.8).
    pub motor_kd: f64,
}

impl StandGains {
    /// The first gain that is negative or not finite, by name.
    pub fn validate(&self) -> Result<(), &'static str> {
        for (name, x) in [
            ("kp", self.kp),
            ("kd", self.kd),
            ("motor_kp", self.motor_kp),
            ("motor_kd", self.motor_kd),
        ] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(name);
            }
        }
        Ok(())
    }
}

impl Default for StandGains {
    fn default() -> Self {
        StandGains {
            kp: 1000.0,
            kd: 40.0,
            motor_kp: 12000.0,
            motor_kd: 220.0,
        }
    }
}

/// Joint PD on the link side around a reference posture, with the static
/// double-support torques as feed-forward, realised through the SEA by a
/// motor position loop (the desired torque becomes a motor position with
/// (31)):
///
/// ```text
/// τ_d = τ_ref + K_q (q_ref - q) - D_q q̇
/// θ_d = q + K⁻¹ τ_d                                   (31)
/// τ_m = τ_d + K_θ (θ_d - θ) - D_θ (θ̇ - q̇)
/// ```
///
/// Measured (tests/sim_robot.rs): the mean pose holds to below 1 mm over
/// 10 s, but the whole-body rocking mode on the ankles stays lightly damped
/// (about ±2 mm at the hip after the start transient): a joint PD cannot
/// damp it strongly through the SEA; the balancing controller can.
///
/// `τ_ref` balances gravity at the reference with the minimum-norm split
/// of the support wrench between the two soles, so the posture is an
/// equilibrium and the feet carry no internal squeeze.
#[derive(Debug, Clone)]
pub struct Stand {
    gains: StandGains,
    k_inv: Mat6,
    q_ref: Vec6,
    tau_ref: Vec6,
}

impl Stand {
    /// A stand controller holding `y_ref` (both soles on the ground).
    pub fn new(model: &Model, y_ref: &Vec9, gains: StandGains) -> Stand {
        Stand {
            gains,
            k_inv: *model.k_inv(),
            q_ref: y_ref.fixed_rows::<6>(3).into(),
            tau_ref: static_torques(model, y_ref),
        }
    }
    /// The feed-forward link torques \[N m\].
    pub fn tau_ref(&self) -> &Vec6 {
        &self.tau_ref
    }
}

/// Link torques holding `y` still in double support: `g(y) = [0; τ] +
/// J_lᵀ W_l + J_rᵀ W_r` with the minimum-norm wrenches for the base rows.
pub fn static_torques(model: &Model, y: &Vec9) -> Vec6 {
    static_balance(model, y).0
}

/// The static double-support balance at `y`: link torques and the
/// minimum-norm sole wrenches `[f_x, f_z, tau_y]` (left, right).
pub fn static_balance(model: &Model, y: &Vec9) -> (Vec6, [Vector3<f64>; 2]) {
    let g = model.gravity(y);
    let jl = model.sole_jacobian(Foot::Left, y);
    let jr = model.sole_jacobian(Foot::Right, y);
    // A (3x6) maps [W_l; W_r] to the base rows of Σ Jᵀ W.
    let mut a = SMatrix::<f64, 3, 6>::zeros();
    for r in 0..3 {
        for c in 0..3 {
            a[(r, c)] = jl[(c, r)];
            a[(r, 3 + c)] = jr[(c, r)];
        }
    }
    let gb = Vector3::new(g[0], g[1], g[2]);
    let aat = a * a.transpose();
    let w: SVector<f64, 6> = match aat.try_inverse() {
        Some(inv) => a.transpose() * (inv * gb),
        None => SVector::zeros(),
    };
    let mut tau = Vec6::zeros();
    for i in 0..6 {
        let mut s = g[3 + i];
        for r in 0..3 {
            s -= jl[(r, 3 + i)] * w[r] + jr[(r, 3 + i)] * w[3 + r];
        }
        tau[i] = s;
    }
    (
        tau,
        [
            Vector3::new(w[0], w[1], w[2]),
            Vector3::new(w[3], w[4], w[5]),
        ],
    )
}

impl Controller for Stand {
    fn name(&self) -> &str {
        "stand"
    }
    fn tick(&mut self, s: &Sensed) -> Vec6 {
        let g = &self.gains;
        let q: Vec6 = s.y.fixed_rows::<6>(3).into();
        let qd: Vec6 = s.yd.fixed_rows::<6>(3).into();
        let tau_d = self.tau_ref + (self.q_ref - q) * g.kp - qd * g.kd;
        let theta_d = q + self.k_inv * tau_d;
        tau_d + (theta_d - s.theta) * g.motor_kp - (s.thetad - qd) * g.motor_kd
    }
}

/// The diagonal matrix with `x` on its diagonal (for damper specs).
pub fn diag6(x: f64) -> Mat6 {
    Mat6::identity() * x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_torques_balance_gravity_with_feet_wrenches() {
        let model = Model::bundled();
        let y = model.nominal_posture();
        let tau = static_torques(&model, &y);
        // Recover the wrenches and check the full equation (2) at rest.
        let g = model.gravity(&y);
        let jl = model.sole_jacobian(Foot::Left, &y);
        let jr = model.sole_jacobian(Foot::Right, &y);
        // Base rows fix the total support: f_z sums to m g.
        let st = Stand::new(&model, &y, StandGains::default());
        assert_eq!(st.tau_ref(), &tau);
        let mut a = SMatrix::<f64, 9, 6>::zeros();
        for r in 0..9 {
            for c in 0..3 {
                a[(r, c)] = jl[(c, r)];
                a[(r, 3 + c)] = jr[(c, r)];
            }
        }
        let mut rhs = g;
        for i in 0..6 {
            rhs[3 + i] -= tau[i];
        }
        // rhs must lie in the range of A (least squares residual ~ 0).
        let w = a.svd(true, true).solve(&rhs, 1e-12).unwrap();
        assert!((a * w - rhs).norm() < 1e-8 * g.norm());
        let fz = w[1] + w[4];
        let mg = model.total_mass() * model.gravity_accel();
        assert!((fz - mg).abs() < 1e-6 * mg, "fz {fz} vs m g {mg}");
    }
}
