//! Damping design for non-diagonal stiffness and mass by the generalized
//! eigenvalue method: with `K phi = omega^2 M phi` and mass-normalised modes
//! `Phi^T M Phi = I`, `Phi^T K Phi = Omega^2`, choose
//! `D = Phi^-T diag(2 xi omega_i) Phi^-1`, so every generalized mode is a
//! decoupled oscillator with damping ratio `xi` (paper: `xi = 0.3`).
//!
//! Computed as `M = L L^T`, `L^-1 K L^-T = V Omega^2 V^T`,
//! `D = L V diag(2 xi omega) V^T L^T` (no inverse of `Phi` needed).
//! 3x3 only (CoM and swing-foot tasks); stack-allocated.
use super::error::{check_finite, check_range, ControlError};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// The paper's sub-critical damping ratio.
pub const XI_DEFAULT: f64 = 0.3;

/// Modal decomposition of `(K, M)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modes {
    /// Natural angular frequencies `omega_i` [rad/s], ascending.
    pub omega: Vector3<f64>,
    /// Mass-normalised mode shapes as columns (`Phi^T M Phi = I`).
    pub phi: Matrix3<f64>,
}

/// Generalized eigen-decomposition `K phi = omega^2 M phi` of SPD `k`, `m`.
pub fn modes(k: &Matrix3<f64>, m: &Matrix3<f64>) -> Result<Modes, ControlError> {
    check_finite("K (damping design)", k.as_slice())?;
    check_finite("M (damping design)", m.as_slice())?;
    let l = spd_cholesky_l("Cartesian mass M", m)?;
    let l_inv = l.try_inverse().ok_or(ControlError::Singular {
        what: "Cartesian mass M",
        rcond: 0.0,
    })?;
    let ks = (k + k.transpose()) * 0.5;
    let a = l_inv * ks * l_inv.transpose();
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let min = eig.eigenvalues.min();
    if min.is_nan() || min <= 1e-12 * eig.eigenvalues.abs().max().max(f64::MIN_POSITIVE) {
        return Err(ControlError::NotPositiveDefinite {
            what: "stiffness K (damping design)",
            min_eigenvalue: min,
        });
    }
    // Sort ascending.
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let mut omega = Vector3::zeros();
    let mut v = Matrix3::zeros();
    for (c, &i) in idx.iter().enumerate() {
        omega[c] = eig.eigenvalues[i].sqrt();
        v.set_column(c, &eig.eigenvectors.column(i));
    }
    Ok(Modes {
        omega,
        phi: l_inv.transpose() * v,
    })
}

/// Damping matrix giving ratio `xi` in every generalized mode of `(k, m)`
/// [same units as `k` times seconds].
pub fn damping_design(
    k: &Matrix3<f64>,
    m: &Matrix3<f64>,
    xi: f64,
) -> Result<Matrix3<f64>, ControlError> {
    check_range("xi", xi, 0.0, 10.0, "damping ratio in [0, 10]")?;
    let md = modes(k, m)?;
    // Phi = L^-T V  =>  L V = M Phi, so D = L V diag V^T L^T = M Phi diag Phi^T M.
    let mphi = ((m + m.transpose()) * 0.5) * md.phi;
    let diag = Matrix3::from_diagonal(&(md.omega * (2.0 * xi)));
    let d = mphi * diag * mphi.transpose();
    Ok((d + d.transpose()) * 0.5)
}

/// Lower Cholesky factor of a symmetric positive definite 3x3 matrix;
/// rejects it when `1 / (tr M tr M^-1)` (within a factor 9 of the
/// reciprocal condition number) is below 1e-13.
pub fn spd_cholesky_l(what: &'static str, m: &Matrix3<f64>) -> Result<Matrix3<f64>, ControlError> {
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    let s = (m + m.transpose()) * 0.5;
    let fail = || ControlError::NotPositiveDefinite {
        what,
        min_eigenvalue: s.symmetric_eigenvalues().min(),
    };
    if (m - m.transpose()).abs().max() > 1e-9 * scale {
        return Err(fail());
    }
    let ch = s.cholesky().ok_or_else(fail)?;
    let rcond = 1.0 / (s.trace() * ch.inverse().trace());
    if rcond.is_nan() || rcond <= 1e-13 {
        return Err(fail());
    }
    Ok(ch.l())
}
