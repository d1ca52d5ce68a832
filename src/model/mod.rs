//! Typed, allocation-free wrapper over the generated model kernels.
//!
//! Conventions (docs/architecture.md): `y = [x, z, phi, q_lh, q_lk, q_la, q_rh, q_rk,
//! q_ra]`; x forward, z up, rotations about +y (positive phi pitches the trunk
//! forward, positive knee angle is flexion); gravity 9.81 m/s^2 along -z. A
//! foot wrench `W = [f_x, f_z, tau_y]` acts on the robot at the sole frame,
//! world-aligned, as the generalized force `J^T W`; its centre of pressure
//! along the sole is `p = -tau_y / f_z` ([`cop`]).
//!
//! All methods take and return fixed-size nalgebra types on the stack: no heap
//! allocation anywhere on these paths.
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use seawalk_generated::model as k;

/// The raw generated kernels (flat arrays, column-major), for callers that
/// need the `*_jac` Jacobian kernels or their own buffers.
pub use seawalk_generated::model as kernels;

mod error;
mod friction;
mod posture;
mod provenance;
mod sea;
mod sea_torque;
pub mod stamp;
pub mod urdf;

pub use error::ModelError;
pub use friction::{motor_friction, COULOMB_SPEED};
pub use posture::Posture;
pub use provenance::Provenance;
pub use sea::{SeaParams, SeaSource, BUNDLED_SEA_TOML, DEFAULT_SEA_FILE};
pub use sea_torque::{SeaSample, SeaState, StanceTorques};

/// Configuration, velocity, ... of the 9 planar coordinates.
pub type Vec9 = SVector<f64, 9>;
/// 9x9 joint-space matrix (M, dh/dyd, ...).
pub type Mat9 = SMatrix<f64, 9, 9>;
/// Joint-side 6-vector (tau, q, theta).
pub type Vec6 = SVector<f64, 6>;
/// Joint-side 6x6 matrix (K, B).
pub type Mat6 = SMatrix<f64, 6, 6>;
/// Sole Jacobian (rows: xd, zd, phid).
pub type Mat3x9 = SMatrix<f64, 3, 9>;
/// CoM Jacobian (rows: xd, zd).
pub type Mat2x9 = SMatrix<f64, 2, 9>;

/// Number of bodies (links with mass) and of `link_poses` entries.
pub const N_LINKS: usize = k::N_BODIES;
/// Body names in kernel order: trunk, l_thigh, l_shank, l_foot, r_thigh, r_shank, r_foot.
pub const LINK_NAMES: [&str; N_LINKS] = k::BODY_NAMES;
/// Joint names in the order of q.
pub const JOINT_NAMES: [&str; 6] = k::JOINT_NAMES;

/// A foot (and its sole frame).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Foot {
    /// Left foot, sole frame `l_sole`, joints q[0..3].
    Left,
    /// Right foot, sole frame `r_sole`, joints q[3..6].
    Right,
}

impl Foot {
    /// Both feet, left first.
    pub const ALL: [Foot; 2] = [Foot::Left, Foot::Right];
    /// The other foot.
    pub fn other(self) -> Foot {
        match self {
            Foot::Left => Foot::Right,
            Foot::Right => Foot::Left,
        }
    }
    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Heel and toe of a foot along its sole x axis, measured from the sole frame [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootGeometry {
    /// Heel position, negative (behind the sole frame).
    pub heel: f64,
    /// Toe position, positive.
    pub toe: f64,
}

/// Centre of pressure along the sole of a wrench `[f_x, f_z, tau_y]`
/// (`p = -tau_y / f_z`); `None` when the foot is unloaded.
pub fn cop(w: &Vector3<f64>) -> Option<f64> {
    (w[1] > 0.0).then(|| -w[2] / w[1])
}

/// The robot: generated kernels of the bundled URDF plus runtime SEA data.
///
/// Cheap to clone; constant after construction (Pinocchio's Model/Data split
/// without the Data: every kernel output lives on the caller's stack).
#[derive(Debug, Clone)]
pub struct Model {
    sea: SeaParams,
    k_inv: Mat6,
}

macro_rules! arr {
    ($v:expr) => {
        $v.as_slice().try_into().expect("fixed-size vector")
    };
}

impl Model {
    /// The bundled robot with `urdf/c_runner.toml`.
    pub fn bundled() -> Model {
        Model::with_sea(SeaParams::bundled()).expect("bundled SEA data is valid")
    }

    /// The bundled kinematics/dynamics with other SEA data (e.g. a designed K).
    pub fn with_sea(sea: SeaParams) -> Result<Model, ModelError> {
        let k_inv = sea.K.try_inverse().ok_or(ModelError::SingularStiffness)?;
        Ok(Model { sea, k_inv })
    }

    /// SEA data.
    pub fn sea(&self) -> &SeaParams {
        &self.sea
    }
    /// K^-1, precomputed.
    pub fn k_inv(&self) -> &Mat6 {
        &self.k_inv
    }
    /// Total mass [kg].
    pub fn total_mass(&self) -> f64 {
        k::TOTAL_MASS
    }
    /// Body masses [kg], `LINK_NAMES` order.
    pub fn body_masses(&self) -> [f64; N_LINKS] {
        k::BODY_MASSES
    }
    /// Gravitational acceleration used by the kernels [m/s^2].
    pub fn gravity_accel(&self) -> f64 {
        k::GRAVITY
    }
    /// Foot geometry (both feet are alike in the bundled robot; left is returned).
    pub fn foot(&self) -> FootGeometry {
        self.foot_of(Foot::Left)
    }
    /// Geometry of one foot.
    pub fn foot_of(&self, f: Foot) -> FootGeometry {
        let [heel, toe] = k::FOOT_EXTENT[f.index()];
        FootGeometry { heel, toe }
    }
    /// Joint limits from the URDF: (lower, upper) [rad].
    pub fn joint_limits(&self) -> (Vec6, Vec6) {
        (Vec6::from(k::JOINT_LOWER), Vec6::from(k::JOINT_UPPER))
    }

    /// Standing posture: knees bent (hip -0.3, knee 0.6, ankle -0.3 rad), trunk
    /// upright, both soles flat on z = 0 at x = 0 (CoM height about 0.94 m).
    pub fn nominal_posture(&self) -> Vec9 {
        Posture::Nominal.configuration(self)
    }

    /// A random configuration: base within +-1 m / +-1 rad, joints uniform
    /// within their URDF limits (tests, `model eval --random`, benchmarks).
    pub fn random_configuration(&self, rng: &mut crate::util::Rng) -> Vec9 {
        let (lo, hi) = self.joint_limits();
        Vec9::from_fn(|i, _| {
            if i < 3 {
                rng.range(-1.0, 1.0)
            } else {
                rng.range(lo[i - 3], hi[i - 3])
            }
        })
    }

    /// Joint-space inertia M(y).
    pub fn mass_matrix(&self, y: &Vec9) -> Mat9 {
        let mut o = [0.0; 81];
        k::mass_matrix(arr!(y), &mut o);
        Mat9::from_column_slice(&o)
    }
    /// Bias h(y, yd) = C(y, yd) yd + g(y).
    pub fn bias(&self, y: &Vec9, yd: &Vec9) -> Vec9 {
        let mut o = [0.0; 9];
        k::bias(arr!(y), arr!(yd), &mut o);
        Vec9::from(o)
    }
    /// Coriolis matrix C(y, yd) = sum_b m_b Jc_b^T Jdc_b: `C yd = h - g` and
    /// `Mdot - 2C` is skew-symmetric (what PD+ and passivity arguments need).
    pub fn coriolis_matrix(&self, y: &Vec9, yd: &Vec9) -> Mat9 {
        let mut o = [0.0; 81];
        k::coriolis_matrix(arr!(y), arr!(yd), &mut o);
        Mat9::from_column_slice(&o)
    }
    /// C(y, yd) v without forming C (PD+ feedforward `C(y, yd) yd_d`).
    pub fn coriolis_product(&self, y: &Vec9, yd: &Vec9, v: &Vec9) -> Vec9 {
        let mut o = [0.0; 9];
        k::coriolis_product(arr!(y), arr!(yd), arr!(v), &mut o);
        Vec9::from(o)
    }
    /// Gravity torques g(y).
    pub fn gravity(&self, y: &Vec9) -> Vec9 {
        let mut o = [0.0; 9];
        k::gravity(arr!(y), &mut o);
        Vec9::from(o)
    }
    /// Centre of mass (x, z) [m].
    pub fn com(&self, y: &Vec9) -> Vector2<f64> {
        let mut o = [0.0; 2];
        k::com(arr!(y), &mut o);
        Vector2::from(o)
    }
    /// CoM Jacobian (2x9).
    pub fn com_jacobian(&self, y: &Vec9) -> Mat2x9 {
        let mut o = [0.0; 18];
        k::com_jacobian(arr!(y), &mut o);
        Mat2x9::from_column_slice(&o)
    }
    /// Sole pose (x, z, phi) in the world.
    pub fn sole_pose(&self, f: Foot, y: &Vec9) -> Vector3<f64> {
        let mut o = [0.0; 3];
        match f {
            Foot::Left => k::sole_pose_l(arr!(y), &mut o),
            Foot::Right => k::sole_pose_r(arr!(y), &mut o),
        }
        Vector3::from(o)
    }
    /// Sole Jacobian (3x9, rows xd, zd, phid).
    pub fn sole_jacobian(&self, f: Foot, y: &Vec9) -> Mat3x9 {
        let mut o = [0.0; 27];
        match f {
            Foot::Left => k::sole_jacobian_l(arr!(y), &mut o),
            Foot::Right => k::sole_jacobian_r(arr!(y), &mut o),
        }
        Mat3x9::from_column_slice(&o)
    }
    /// Jd(y, yd) yd of a sole (the velocity-product acceleration term).
    pub fn sole_jd_yd(&self, f: Foot, y: &Vec9, yd: &Vec9) -> Vector3<f64> {
        let mut o = [0.0; 3];
        match f {
            Foot::Left => k::sole_jd_yd_l(arr!(y), arr!(yd), &mut o),
            Foot::Right => k::sole_jd_yd_r(arr!(y), arr!(yd), &mut o),
        }
        Vector3::from(o)
    }
    /// Time derivative of the sole Jacobian, Jd(y, yd).
    pub fn sole_jd(&self, f: Foot, y: &Vec9, yd: &Vec9) -> Mat3x9 {
        let mut o = [0.0; 27];
        match f {
            Foot::Left => k::sole_jd_l(arr!(y), arr!(yd), &mut o),
            Foot::Right => k::sole_jd_r(arr!(y), arr!(yd), &mut o),
        }
        Mat3x9::from_column_slice(&o)
    }
    /// Second time derivative of the sole Jacobian, Jdd(y, yd, ydd).
    pub fn sole_jdd(&self, f: Foot, y: &Vec9, yd: &Vec9, ydd: &Vec9) -> Mat3x9 {
        let mut o = [0.0; 27];
        match f {
            Foot::Left => k::sole_jdd_l(arr!(y), arr!(yd), arr!(ydd), &mut o),
            Foot::Right => k::sole_jdd_r(arr!(y), arr!(yd), arr!(ydd), &mut o),
        }
        Mat3x9::from_column_slice(&o)
    }
    /// Inverse dynamics O = M ydd + h (left side of (2)).
    pub fn inverse_dynamics(&self, y: &Vec9, yd: &Vec9, ydd: &Vec9) -> Vec9 {
        let mut o = [0.0; 9];
        k::inverse_dynamics(arr!(y), arr!(yd), arr!(ydd), &mut o);
        Vec9::from(o)
    }
    /// First time derivative of O along a trajectory.
    pub fn inverse_dynamics_d(&self, y: &Vec9, yd: &Vec9, ydd: &Vec9, yddd: &Vec9) -> Vec9 {
        let mut o = [0.0; 9];
        k::inverse_dynamics_d(arr!(y), arr!(yd), arr!(ydd), arr!(yddd), &mut o);
        Vec9::from(o)
    }
    /// Second time derivative of O along a trajectory (11).
    pub fn inverse_dynamics_dd(
        &self,
        y: &Vec9,
        yd: &Vec9,
        ydd: &Vec9,
        yddd: &Vec9,
        ydddd: &Vec9,
    ) -> Vec9 {
        let mut o = [0.0; 9];
        k::inverse_dynamics_dd(
            arr!(y),
            arr!(yd),
            arr!(ydd),
            arr!(yddd),
            arr!(ydddd),
            &mut o,
        );
        Vec9::from(o)
    }
    /// M, h and both sole Jacobians in one fused kernel (shared subexpressions).
    pub fn mass_bias_sole_jacobians(&self, y: &Vec9, yd: &Vec9) -> (Mat9, Vec9, [Mat3x9; 2]) {
        let (mut m, mut h, mut jl, mut jr) = ([0.0; 81], [0.0; 9], [0.0; 27], [0.0; 27]);
        k::mass_bias_sole_jacobians(arr!(y), arr!(yd), &mut m, &mut h, &mut jl, &mut jr);
        (
            Mat9::from_column_slice(&m),
            Vec9::from(h),
            [
                Mat3x9::from_column_slice(&jl),
                Mat3x9::from_column_slice(&jr),
            ],
        )
    }
    /// (x, z, phi) of every body frame, `LINK_NAMES` order (knee = shank
    /// origin, ankle = foot origin).
    pub fn link_poses(&self, y: &Vec9) -> [Vector3<f64>; N_LINKS] {
        let mut o = [0.0; 3 * N_LINKS];
        k::link_poses(arr!(y), &mut o);
        std::array::from_fn(|i| Vector3::new(o[3 * i], o[3 * i + 1], o[3 * i + 2]))
    }
    /// M(y) with every body's mass and inertia scaled (model mismatch).
    pub fn mass_matrix_scaled(&self, y: &Vec9, scale: &[f64; N_LINKS]) -> Mat9 {
        let mut o = [0.0; 81];
        k::mass_matrix_scaled(arr!(y), scale, &mut o);
        Mat9::from_column_slice(&o)
    }
    /// h(y, yd) with every body's mass and inertia scaled (model mismatch).
    pub fn bias_scaled(&self, y: &Vec9, yd: &Vec9, scale: &[f64; N_LINKS]) -> Vec9 {
        let mut o = [0.0; 9];
        k::bias_scaled(arr!(y), arr!(yd), scale, &mut o);
        Vec9::from(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_posture_stands_on_both_soles() {
        let m = Model::bundled();
        let y = m.nominal_posture();
        for f in Foot::ALL {
            let s = m.sole_pose(f, &y);
            assert!(
                s[1].abs() < 1e-12 && s[2].abs() < 1e-12 && s[0].abs() < 1e-12,
                "{s:?}"
            );
        }
        let c = m.com(&y);
        assert!((c[1] - 0.94).abs() < 0.01, "CoM height {}", c[1]);
    }

    #[test]
    fn cop_sign_convention() {
        // 100 N at 5 cm in front of the sole frame: tau_y = r x F = -p f_z.
        let w = Vector3::new(0.0, 100.0, -0.05 * 100.0);
        assert!((cop(&w).unwrap() - 0.05).abs() < 1e-15);
        assert!(cop(&Vector3::new(0.0, 0.0, 1.0)).is_none());
    }
}
