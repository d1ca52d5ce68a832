//! SEA motor position control (30)-(31): the desired link torque `tau_d` is
//! turned into a motor position `theta_d = K^-1 tau_d + q` (31), tracked by a
//! cascade of a position loop (gain `K_P`) and a PI velocity loop
//! (`K_V,P`, `K_V,I`) with inertia and torque feedforward (30).
//!
//! Saturation: the commanded motor speed is clamped to `thetad_max`, the
//! motor torque to `tau_m_max`, and the torque is further limited so that the
//! motor (diagonal of `B`) cannot accelerate past `thetad_max` within one
//! tick (this guard also keeps the feedforward `B thetadd_d + tau_d` from
//! driving a motor past its speed limit). Anti-windup: the integral part
//! of the velocity loop is frozen while a joint saturates (conditional
//! integration) and never holds more than `tau_m_max`, so a saturated
//! motor stores no excess that it would release when the limit ends.
use super::error::{check_finite, check_range, ControlError};
use nalgebra::{Matrix6, Vector6};

/// Gains of (30). Defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaGains {
    /// Position loop `K_P` [1/s] (default 66.83).
    pub kp: f64,
    /// Velocity loop integral `K_V,I` [Nm/rad] (default 25.92).
    pub kvi: f64,
    /// Velocity loop proportional `K_V,P` [Nm s/rad] (default 95.31).
    pub kvp: f64,
}

impl Default for SeaGains {
    fn default() -> Self {
        SeaGains {
            kp: 66.83,
            kvi: 25.92,
            kvp: 95.31,
        }
    }
}

/// Actuator limits (7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaLimits {
    /// Motor torque bound [Nm] (default 400).
    pub tau_m_max: f64,
    /// Motor speed bound [rad/s] (default 5.2).
    pub thetad_max: f64,
}

impl Default for SeaLimits {
    fn default() -> Self {
        SeaLimits {
            tau_m_max: 400.0,
            thetad_max: 5.2,
        }
    }
}

/// One tick's input to the cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaInput {
    /// Desired link torque `tau_d` [Nm] and its first two time derivatives
    /// (zero when unknown).
    pub tau_d: Vector6<f64>,
    /// `d tau_d / dt` [Nm/s].
    pub taud_d: Vector6<f64>,
    /// `d^2 tau_d / dt^2` [Nm/s^2].
    pub taudd_d: Vector6<f64>,
    /// Measured link position `q` [rad] and velocity [rad/s].
    pub q: Vector6<f64>,
    /// Measured link velocity [rad/s].
    pub qd: Vector6<f64>,
    /// Desired link acceleration [rad/s^2] (enters `thetadd_d`).
    pub qdd: Vector6<f64>,
    /// Measured motor position `theta` [rad].
    pub theta: Vector6<f64>,
    /// Measured motor velocity [rad/s].
    pub thetad: Vector6<f64>,
}

/// One tick's output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SeaOutput {
    /// Motor torque command `tau_m` [Nm], inside the limits.
    pub tau_m: Vector6<f64>,
    /// Desired motor position `theta_d` (31) [rad].
    pub theta_d: Vector6<f64>,
    /// Velocity-loop reference `thetad_hat` (30) [rad/s], clamped.
    pub thetad_hat: Vector6<f64>,
    /// Bit `i` set when joint `i` hit the torque or speed limit.
    pub saturated: u8,
}

/// The cascade (30)-(31) with its integrator state.
#[derive(Debug, Clone)]
pub struct SeaController {
    k_inv: Matrix6<f64>,
    b: Matrix6<f64>,
    k: Matrix6<f64>,
    gains: SeaGains,
    limits: SeaLimits,
    dt: f64,
    theta_hat: Vector6<f64>,
    integral_next: Vector6<f64>,
    started: bool,
}

impl SeaController {
    /// Set up for stiffness `k`, motor inertia `b` and tick `dt` [s].
    pub fn new(
        k: &Matrix6<f64>,
        b: &Matrix6<f64>,
        gains: SeaGains,
        limits: SeaLimits,
        dt: f64,
    ) -> Result<Self, ControlError> {
        check_finite("K", k.as_slice())?;
        check_finite("B", b.as_slice())?;
        check_range("dt", dt, 1e-6, 0.1, "tick in [1 us, 100 ms]")?;
        check_range("kp", gains.kp, 0.0, 1e5, "gain in [0, 1e5]")?;
        check_range("kvi", gains.kvi, 0.0, 1e6, "gain in [0, 1e6]")?;
        check_range("kvp", gains.kvp, 0.0, 1e6, "gain in [0, 1e6]")?;
        check_range("tau_m_max", limits.tau_m_max, 1e-9, 1e6, "positive")?;
        check_range("thetad_max", limits.thetad_max, 1e-9, 1e4, "positive")?;
        let k_inv = spd_inverse("joint stiffness K", k)?;
        spd_inverse("motor inertia B", b)?;
        Ok(SeaController {
            k_inv,
            b: *b,
            k: *k,
            gains,
            limits,
            dt,
            theta_hat: Vector6::zeros(),
            integral_next: Vector6::zeros(),
            started: false,
        })
    }

    /// Forget the integrator; the next tick starts from the measured motor
    /// position.
    pub fn reset(&mut self) {
        self.started = false;
    }

    /// The velocity loop's integral part `K_V,I (theta_hat - theta)` [Nm]
    /// as the next tick will see it, taking the motor to move at its last
    /// measured speed (bounded by `tau_m_max`).
    pub fn integral(&self) -> Vector6<f64> {
        self.integral_next
    }

    /// `K^-1` [rad/Nm].
    pub fn k_inv(&self) -> &Matrix6<f64> {
        &self.k_inv
    }

    /// One tick of (30)-(31). Allocation-free; non-finite input leaves the
    /// state untouched and returns an error.
    pub fn step(&mut self, u: &SeaInput) -> Result<SeaOutput, ControlError> {
        for (f, v) in [
            ("tau_d", &u.tau_d),
            ("taud_d", &u.taud_d),
            ("taudd_d", &u.taudd_d),
            ("q", &u.q),
            ("qd", &u.qd),
            ("qdd", &u.qdd),
            ("theta", &u.theta),
            ("thetad", &u.thetad),
        ] {
            check_finite(f, v.as_slice())?;
        }
        if !self.started {
            self.theta_hat = u.theta;
            self.started = true;
        }
        // (31) and its derivatives.
        let theta_d = self.k_inv * u.tau_d + u.q;
        let thetad_d = self.k_inv * u.taud_d + u.qd;
        let thetadd_d = self.k_inv * u.taudd_d + u.qdd;
        let g = self.gains;
        let vmax = self.limits.thetad_max;
        let mut out = SeaOutput {
            theta_d,
            ..Default::default()
        };
        let bff = self.b * thetadd_d;
        let tau_link = self.k * (u.theta - u.q);
        let tmax = self.limits.tau_m_max;
        for i in 0..6 {
            let mut sat = false;
            let mut v_hat = g.kp * (theta_d[i] - u.theta[i]) + thetad_d[i];
            let ff = u.tau_d[i] + bff[i];
            if v_hat.abs() > vmax {
                v_hat = v_hat.clamp(-vmax, vmax);
                sat = true;
            }
            // The integral part never holds more than the torque limit.
            let integral = (g.kvi * (self.theta_hat[i] - u.theta[i])).clamp(-tmax, tmax);
            let raw = g.kvp * (v_hat - u.thetad[i]) + integral + ff;
            // Speed guard: the torque that would bring the motor exactly to
            // +-vmax at the end of the tick.
            let bii = self.b[(i, i)];
            let hi = tau_link[i] + bii * (vmax - u.thetad[i]) / self.dt;
            let lo = tau_link[i] + bii * (-vmax - u.thetad[i]) / self.dt;
            let tm = raw.clamp(lo.min(hi), hi.max(lo)).clamp(-tmax, tmax);
            if tm != raw {
                sat = true;
            }
            out.tau_m[i] = tm;
            out.thetad_hat[i] = v_hat;
            // Integrator theta_hat (K_V,I (theta_hat - theta) is the
            // integral of the speed error), by conditional integration:
            // frozen while the joint saturates. (Back-calculation, which
            // moves the integral until the unlimited command equals the
            // applied one, is worse here: the excess comes from the
            // proportional part and the feedforward, so it drives the
            // integral into the opposite bound; docs/control.md has the
            // numbers.)
            let i_new = if sat {
                integral
            } else {
                (integral + self.dt * g.kvi * (v_hat - u.thetad[i])).clamp(-tmax, tmax)
            };
            self.integral_next[i] = i_new;
            // theta_hat for the next tick, which measures theta again.
            self.theta_hat[i] = if g.kvi > 0.0 {
                u.theta[i] + self.dt * u.thetad[i] + i_new / g.kvi
            } else {
                u.theta[i]
            };
            if sat {
                out.saturated |= 1 << i;
            }
        }
        Ok(out)
    }
}

/// Inverse of a symmetric positive definite 6x6 matrix, or a typed error.
pub fn spd_inverse(what: &'static str, m: &Matrix6<f64>) -> Result<Matrix6<f64>, ControlError> {
    let asym = (m - m.transpose()).abs().max();
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    let sym = (m + m.transpose()) * 0.5;
    let min_eig = sym.symmetric_eigenvalues().min();
    if asym > 1e-9 * scale || (min_eig.is_nan() || min_eig <= 1e-12 * scale) {
        return Err(ControlError::NotPositiveDefinite {
            what,
            min_eigenvalue: min_eig,
        });
    }
    sym.cholesky()
        .map(|c| c.inverse())
        .ok_or(ControlError::NotPositiveDefinite {
            what,
            min_eigenvalue: min_eig,
        })
}
