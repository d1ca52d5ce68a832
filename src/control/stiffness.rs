//! Intrinsic Cartesian stiffness (23)-(29) as linear algebra on Jacobians.
//!
//! Coordinates: `y = [x, z, phi, q]` (9). The task `v_x = [xd_com, zd_com,
//! phid]` stacks the CoM velocity and the trunk rotation (24); its Jacobian
//! is `J_X = [J_com; e_phi]` (3x9).
//!
//! With the stance sole fixed, `J_s,b xd_b + J_s,q qd = 0` (23), so
//! `yd = T qd` with `T = [-J_s,b^-1 J_s,q; I]` (9x6) and the constrained
//! Jacobian of any task is `J_constr = J_task T` (3x6): (24) for the CoM,
//! (27) for the swing sole. Then (25)/(28) `K_task = (J K^-1 J^T)^-1` and
//! (29) `M_cart = (J M_red^-1 J^T)^-1` with the constrained mass
//! `M_red = T^T M T` (the 9x9 `M` restricted to motions that keep the
//! stance sole fixed; this is what "based on the same constraint" means in
//! our base coordinates).
use super::error::ControlError;
use nalgebra::{Matrix3, Matrix6, SMatrix};

/// 3x9 Jacobian (rows: task velocity, columns: `yd`).
pub type Mat3x9 = SMatrix<f64, 3, 9>;
/// 3x6 constrained Jacobian (columns: `qd`).
pub type Mat3x6 = SMatrix<f64, 3, 6>;
/// 9x6 map `qd -> yd` with a sole fixed.
pub type Mat9x6 = SMatrix<f64, 9, 6>;
/// 9x9 mass matrix.
pub type Mat9 = SMatrix<f64, 9, 9>;

/// `T = [-J_s,b^-1 J_s,q; I]` for the stance sole Jacobian `j_sole` (23).
pub fn stance_map(j_sole: &Mat3x9) -> Result<Mat9x6, ControlError> {
    let jb: Matrix3<f64> = j_sole.fixed_view::<3, 3>(0, 0).into_owned();
    let jq: Mat3x6 = j_sole.fixed_view::<3, 6>(0, 3).into_owned();
    let jb_inv = jb.try_inverse().ok_or(ControlError::Singular {
        what: "stance sole Jacobian (base columns)",
        rcond: 0.0,
    })?;
    let mut t = Mat9x6::zeros();
    t.fixed_view_mut::<3, 6>(0, 0).copy_from(&(-(jb_inv * jq)));
    t.fixed_view_mut::<6, 6>(3, 0)
        .copy_from(&Matrix6::identity());
    Ok(t)
}

/// Inverse of an SPD 3x3 "compliance" `C`, i.e. a stiffness or mass; typed
/// error when `C` is singular (a task direction the joints cannot move).
/// Conditioning is estimated as `1 / (tr C tr C^-1)`, within a factor 9 of
/// the true reciprocal condition number, with no eigen-decomposition.
pub fn invert_compliance(
    what: &'static str,
    c: &Matrix3<f64>,
) -> Result<Matrix3<f64>, ControlError> {
    let s = (c + c.transpose()) * 0.5;
    let Some(ch) = s.cholesky() else {
        let ev = s.symmetric_eigenvalues();
        let mx = ev.abs().max();
        return Err(ControlError::Singular {
            what,
            rcond: if mx > 0.0 { ev.min() / mx } else { 0.0 },
        });
    };
    let inv = ch.inverse();
    let rcond = 1.0 / (s.trace() * inv.trace());
    if rcond.is_nan() || rcond <= 1e-13 {
        return Err(ControlError::Singular { what, rcond });
    }
    Ok((inv + inv.transpose()) * 0.5)
}

/// (25)/(28): `(J K^-1 J^T)^-1` for a constrained task Jacobian `j` and the
/// joint compliance `k_inv = K^-1`.
pub fn projected_stiffness(j: &Mat3x6, k_inv: &Matrix6<f64>) -> Result<Matrix3<f64>, ControlError> {
    invert_compliance("task compliance J K^-1 J^T", &(j * k_inv * j.transpose()))
}

/// (29): `(J M_red^-1 J^T)^-1` with `M_red = T^T M T`.
pub fn cartesian_mass(j: &Mat3x6, m: &Mat9, t: &Mat9x6) -> Result<Matrix3<f64>, ControlError> {
    let m_red: Matrix6<f64> = t.transpose() * m * t;
    let m_red = (m_red + m_red.transpose()) * 0.5;
    let chol = m_red
        .cholesky()
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "constrained mass T^T M T",
            min_eigenvalue: m_red.symmetric_eigenvalues().min(),
        })?;
    let x = chol.solve(&j.transpose());
    invert_compliance("task mobility J M^-1 J^T", &(j * x))
}

/// `G` (6x3) with `qd = G v_x` when the other sole is fixed too:
/// `[J_other T; J_CoM T] qd = [0; v_x]`.
fn closed_chain_map(
    j_com_l: &Mat3x6,
    j_other_l: &Mat3x6,
) -> Result<SMatrix<f64, 6, 3>, ControlError> {
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 6>(0, 0).copy_from(j_other_l);
    a.fixed_view_mut::<3, 6>(3, 0).copy_from(j_com_l);
    let a_inv = a.try_inverse().ok_or(ControlError::Singular {
        what: "double-support closed chain",
        rcond: 0.0,
    })?;
    Ok(a_inv.fixed_view::<6, 3>(0, 3).into_owned())
}

/// Exact closed-chain CoM stiffness with both soles fixed: the other sole's
/// constraint `J_o T qd = 0` and the task `J_CoM T qd = v_x` fix `qd`
/// uniquely (`qd = G v_x`), so the spring energy gives `G^T K G`. (26) is
/// the parallel-spring approximation of this.
pub fn closed_chain_stiffness(
    j_com_l: &Mat3x6,
    j_other_l: &Mat3x6,
    k: &Matrix6<f64>,
) -> Result<Matrix3<f64>, ControlError> {
    let g = closed_chain_map(j_com_l, j_other_l)?;
    let kc = g.transpose() * k * g;
    Ok((kc + kc.transpose()) * 0.5)
}

/// CoM Cartesian mass with both soles fixed: `G^T (T^T M T) G`, the
/// kinetic-energy metric of the 3-dof closed chain (29 in double support).
pub fn closed_chain_mass(
    j_com: &Mat3x6,
    j_other: &Mat3x6,
    m: &Mat9,
    t: &Mat9x6,
) -> Result<Matrix3<f64>, ControlError> {
    let g = closed_chain_map(j_com, j_other)?;
    let mc = g.transpose() * (t.transpose() * m * t) * g;
    Ok((mc + mc.transpose()) * 0.5)
}
