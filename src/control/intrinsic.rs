//! Intrinsic Cartesian stiffness of the robot (23)-(29) from the model:
//! the CoM/trunk task `[x_com, z_com, phi]` and the swing sole, with one
//! stance sole fixed.
use super::error::{check_finite, ControlError};
use super::stiffness::{
    cartesian_mass, closed_chain_stiffness, projected_stiffness, stance_map, Mat3x6, Mat3x9, Mat9x6,
};
use crate::model::{Foot, Mat6, Model, Vec9};
use nalgebra::Matrix3;

/// Jacobian of the task `[x_com, z_com, phi]` (24): CoM rows plus the trunk
/// rotation row `e_phi`.
pub fn task_jacobian(model: &Model, y: &Vec9) -> Mat3x9 {
    let jc = model.com_jacobian(y);
    let mut j = Mat3x9::zeros();
    j.fixed_view_mut::<2, 9>(0, 0).copy_from(&jc);
    j[(2, 2)] = 1.0;
    j
}

/// Task position `[x_com, z_com, phi]` [m, m, rad].
pub fn task_position(model: &Model, y: &Vec9) -> nalgebra::Vector3<f64> {
    let c = model.com(y);
    nalgebra::Vector3::new(c[0], c[1], y[2])
}

/// Everything (23)-(29) gives for one stance foot at one posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceStiffness {
    /// Stance foot.
    pub stance: Foot,
    /// `T`: `qd -> yd` with the stance sole fixed (23).
    pub t: Mat9x6,
    /// Constrained CoM Jacobian (24), 3x6.
    pub j_com: Mat3x6,
    /// Constrained swing-sole Jacobian (27), 3x6.
    pub j_swing: Mat3x6,
    /// `K_CoM` (25) [N/m, N/rad, Nm/rad].
    pub k_com: Matrix3<f64>,
    /// `K_SF` (28) of the other sole relative to the stance sole.
    pub k_swing: Matrix3<f64>,
    /// CoM Cartesian mass (29) [kg, kg m, kg m^2].
    pub m_com: Matrix3<f64>,
    /// Swing-sole Cartesian mass (29).
    pub m_swing: Matrix3<f64>,
}

/// (23)-(29) for `stance` at posture `y` with joint compliance `k_inv`.
pub fn stance_stiffness(
    model: &Model,
    y: &Vec9,
    stance: Foot,
    k_inv: &Mat6,
) -> Result<StanceStiffness, ControlError> {
    check_finite("y", y.as_slice())?;
    let t = stance_map(&model.sole_jacobian(stance, y))?;
    let j_com = task_jacobian(model, y) * t;
    let j_swing = model.sole_jacobian(stance.other(), y) * t;
    let m = model.mass_matrix(y);
    Ok(StanceStiffness {
        stance,
        t,
        j_com,
        j_swing,
        k_com: projected_stiffness(&j_com, k_inv)?,
        k_swing: projected_stiffness(&j_swing, k_inv)?,
        m_com: cartesian_mass(&j_com, &m, &t)?,
        m_swing: cartesian_mass(&j_swing, &m, &t)?,
    })
}

/// Double support: the paper's parallel sum (26) and the exact closed-chain
/// stiffness (both soles fixed) for comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleSupportStiffness {
    /// (26): `K_CoM,L + K_CoM,R`.
    pub k_sum: Matrix3<f64>,
    /// Both soles fixed, springs only.
    pub k_closed_chain: Matrix3<f64>,
}

/// (26) and the exact closed-chain stiffness at `y`.
pub fn double_support_stiffness(
    model: &Model,
    y: &Vec9,
    k: &Mat6,
    k_inv: &Mat6,
) -> Result<DoubleSupportStiffness, ControlError> {
    let l = stance_stiffness(model, y, Foot::Left, k_inv)?;
    let r = stance_stiffness(model, y, Foot::Right, k_inv)?;
    Ok(DoubleSupportStiffness {
        k_sum: l.k_com + r.k_com,
        k_closed_chain: closed_chain_stiffness(&l.j_com, &l.j_swing, k)?,
    })
}
