//! Stiffness design (35)-(36): choose the biarticular joint stiffness
//!
//! ```text
//! K_var = [K11 K12 0; K12 K22 K23; 0 K23 K33]   per leg (hip, knee, ankle)
//! ```
//!
//! (same on both legs) so that the projected intrinsic stiffness (25) comes
//! as close as possible, in the Frobenius norm summed over a posture set, to
//! the desired Cartesian stiffness (35)
//! `K_CoM,var = [K_x,opt 0 0; 0 K_z K_zphi; 0 K_zphi K_phi]`, whose free
//! entries are fitted at the same time within their bounds.
//!
//! Bounds. (35) as printed: `2000 <= K_z <= 8000`, `200 <= K_phi <= 1000`,
//! `|K_zphi| <= 1000`. (36) is garbled in the paper; we read it as
//! `200 <= K11, K22, K33 <= 800`, `|K12|, |K23| <= 1000`, consistent with its
//! result (37) where `K11 = K22 = 200` sit on their lower bound. `K` must
//! stay positive definite (checked on every trial point).
//!
//! Gradient: with `C = J K^-1 J^T`, `K_c = C^-1`,
//! `dK_c = K_c J K^-1 dK K^-1 J^T K_c`.
use super::error::{check_finite, ControlError};
use super::fit::{bounded_lsq, FitResult, MAX_PARAMS};
use super::intrinsic::{task_jacobian, task_position};
use super::stiffness::{projected_stiffness, stance_map, Mat3x6};
use crate::model::{Foot, Mat6, Model, Vec9};
use nalgebra::{Matrix3, Vector3};

/// Parameter order of the joint stiffness: `[K11, K12, K22, K23, K33]`.
pub const JOINT_PARAMS: [&str; 5] = ["K11", "K12", "K22", "K23", "K33"];

/// What the projected stiffness is fitted to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CartesianTarget {
    /// (35) with fixed `K_x` [N/m] and free `K_z, K_phi, K_zphi`.
    Var {
        /// `K_x,opt` from (33)-(34).
        k_x: f64,
    },
    /// A fixed matrix (tests: a target reachable by construction).
    Fixed(Matrix3<f64>),
}

/// Bounds of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitBounds {
    /// Lower bounds of `[K11, K12, K22, K23, K33]` [Nm/rad].
    pub joint_lo: [f64; 5],
    /// Upper bounds of the joint parameters.
    pub joint_hi: [f64; 5],
    /// Lower bounds of `[K_z, K_phi, K_zphi]`.
    pub cart_lo: [f64; 3],
    /// Upper bounds of `[K_z, K_phi, K_zphi]`.
    pub cart_hi: [f64; 3],
    /// Smallest eigenvalue the per-leg `K_var` may have [Nm/rad] (default
    /// 100). Without it the fit drives `K_var` to singular: softening one
    /// joint-space direction without limit is the cheapest way to a soft
    /// `K_x`, but a spring that yields to no load cannot carry the robot.
    pub min_eigenvalue: f64,
}

impl Default for FitBounds {
    fn default() -> Self {
        FitBounds {
            joint_lo: [200.0, -1000.0, 200.0, -1000.0, 200.0],
            joint_hi: [800.0, 1000.0, 800.0, 1000.0, 800.0],
            cart_lo: [2000.0, 200.0, -1000.0],
            cart_hi: [8000.0, 1000.0, 1000.0],
            min_eigenvalue: 100.0,
        }
    }
}

/// Result of the design.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessFit {
    /// Per-leg `K_var` (hip, knee, ankle) [Nm/rad]: the paper's `K_opt`.
    pub k_leg: Matrix3<f64>,
    /// Full 6x6 joint stiffness (both legs).
    pub k_joint: Mat6,
    /// Fitted `K_CoM,var` (35) (or the fixed target).
    pub k_com_var: Matrix3<f64>,
    /// Projected stiffness (25) of `k_joint` at the first posture.
    pub k_com_first: Matrix3<f64>,
    /// RMS over postures of `|K_CoM - K_CoM,var|_F`.
    pub rms_frobenius: f64,
    /// Solver details.
    pub solver: FitResult,
}

/// Joint stiffness of both legs from the five parameters.
pub fn joint_stiffness(p: &[f64]) -> Mat6 {
    let leg = Matrix3::new(p[0], p[1], 0.0, p[1], p[2], p[3], 0.0, p[3], p[4]);
    let mut k = Mat6::zeros();
    k.fixed_view_mut::<3, 3>(0, 0).copy_from(&leg);
    k.fixed_view_mut::<3, 3>(3, 3).copy_from(&leg);
    k
}

fn dk_dp(j: usize) -> Mat6 {
    let mut e = [0.0; 5];
    e[j] = 1.0;
    joint_stiffness(&e)
}

/// `K_c = (J K^-1 J^T)^-1` (25) of the joint parameters `p` and its
/// derivatives `dK_c/dp_q`; `None` when `K(p)` is not positive definite or
/// the task is singular.
pub fn projected_with_gradient(j: &Mat3x6, p: &[f64]) -> Option<(Matrix3<f64>, [Matrix3<f64>; 5])> {
    let k_inv = joint_stiffness(p).cholesky()?.inverse();
    let kc = projected_stiffness(j, &k_inv).ok()?;
    let a = kc * j * k_inv;
    Some((kc, std::array::from_fn(|q| a * dk_dp(q) * a.transpose())))
}

/// Smallest eigenvalue of the per-leg `K_var` and its unit eigenvector.
pub fn leg_min_eigen(p: &[f64]) -> (f64, Vector3<f64>) {
    let leg = joint_stiffness(p).fixed_view::<3, 3>(0, 0).into_owned();
    let e = leg.symmetric_eigen();
    let i = e.eigenvalues.imin();
    (e.eigenvalues[i], e.eigenvectors.column(i).into_owned())
}

/// Fit over `postures` (each with its stance foot), starting from the
/// bundled-like diagonal `p0` (5 joint parameters).
pub fn fit_stiffness(
    model: &Model,
    postures: &[(Vec9, Foot)],
    target: CartesianTarget,
    bounds: &FitBounds,
    p0: &[f64; 5],
) -> Result<StiffnessFit, ControlError> {
    if postures.is_empty() {
        return Err(ControlError::WrongSize {
            field: "postures",
            expected: 1,
            got: 0,
        });
    }
    let mut jacs: Vec<Mat3x6> = Vec::with_capacity(postures.len());
    for (y, f) in postures {
        check_finite("posture", y.as_slice())?;
        jacs.push(task_jacobian(model, y) * stance_map(&model.sole_jacobian(*f, y))?);
    }
    let free_cart = matches!(target, CartesianTarget::Var { .. });
    let np = if free_cart { 8 } else { 5 };
    let mut lo = bounds.joint_lo.to_vec();
    let mut hi = bounds.joint_hi.to_vec();
    let mut start = p0.to_vec();
    if free_cart {
        lo.extend_from_slice(&bounds.cart_lo);
        hi.extend_from_slice(&bounds.cart_hi);
        start.extend((0..3).map(|i| 0.5 * (bounds.cart_lo[i] + bounds.cart_hi[i])));
    }
    let target_of = |p: &[f64]| match target {
        CartesianTarget::Var { k_x } => {
            Matrix3::new(k_x, 0.0, 0.0, 0.0, p[5], p[7], 0.0, p[7], p[6])
        }
        CartesianTarget::Fixed(k) => k,
    };
    let n_res = 9 * jacs.len();
    let rj = |p: &[f64], r: &mut [f64], jm: &mut [f64]| -> bool {
        let tgt = target_of(p);
        for (s, j) in jacs.iter().enumerate() {
            let Some((kc, grad)) = projected_with_gradient(j, p) else {
                return false;
            };
            for e in 0..9 {
                let (row, col) = (e % 3, e / 3);
                r[9 * s + e] = kc[(row, col)] - tgt[(row, col)];
            }
            for (q, d) in grad.iter().enumerate() {
                for e in 0..9 {
                    jm[(9 * s + e) * np + q] = d[(e % 3, e / 3)];
                }
            }
            if free_cart {
                for e in 0..9 {
                    let (row, col) = (e % 3, e / 3);
                    let base = (9 * s + e) * np;
                    jm[base + 5] = -f64::from(u8::from(row == 1 && col == 1));
                    jm[base + 6] = -f64::from(u8::from(row == 2 && col == 2));
                    jm[base + 7] =
                        -f64::from(u8::from((row, col) == (1, 2) || (row, col) == (2, 1)));
                }
            }
        }
        true
    };
    let floor = bounds.min_eigenvalue;
    let con = |p: &[f64]| -> (f64, [f64; MAX_PARAMS]) {
        let (lam, v) = leg_min_eigen(p);
        let mut g = [0.0; MAX_PARAMS];
        // d lambda / dp = v^T (dK_leg/dp) v.
        g[0] = v[0] * v[0];
        g[1] = 2.0 * v[0] * v[1];
        g[2] = v[1] * v[1];
        g[3] = 2.0 * v[1] * v[2];
        g[4] = v[2] * v[2];
        (lam - floor, g)
    };
    let res = bounded_lsq(rj, &start, &lo, &hi, n_res, 300, Some(&con))?;
    let k_joint = joint_stiffness(&res.p);
    let k_inv = k_joint
        .cholesky()
        .ok_or_else(|| ControlError::NotPositiveDefinite {
            what: "fitted joint stiffness",
            min_eigenvalue: k_joint.symmetric_eigenvalues().min(),
        })?
        .inverse();
    let k_com_first = projected_stiffness(&jacs[0], &k_inv)?;
    Ok(StiffnessFit {
        k_leg: k_joint.fixed_view::<3, 3>(0, 0).into_owned(),
        k_joint,
        k_com_var: target_of(&res.p),
        k_com_first,
        rms_frobenius: (2.0 * res.cost / jacs.len() as f64).sqrt(),
        solver: res,
    })
}

/// Move the base so that `foot`'s sole is flat at height 0 with its x at
/// `x_sole` (joint angles unchanged); Newton on the sole pose.
pub fn seat_on_sole(
    model: &Model,
    y: &Vec9,
    foot: Foot,
    x_sole: f64,
) -> Result<Vec9, ControlError> {
    let mut y = *y;
    for _ in 0..30 {
        let s = model.sole_pose(foot, &y) - Vector3::new(x_sole, 0.0, 0.0);
        if s.amax() < 1e-13 {
            return Ok(y);
        }
        let jb = model
            .sole_jacobian(foot, &y)
            .fixed_view::<3, 3>(0, 0)
            .into_owned();
        let d = jb.try_inverse().ok_or(ControlError::Singular {
            what: "sole Jacobian (base columns)",
            rcond: 0.0,
        })? * s;
        for r in 0..3 {
            y[r] -= d[r];
        }
    }
    check_finite("seated posture", y.as_slice())?;
    Ok(y)
}

/// A posture set for the fit when no motion primitives exist: left-stance
/// postures with the stance knee at 0.45/0.6/0.75 rad (walking range; a
/// nearly straight knee makes `K_z` explode and would dominate the sum),
/// the stance hip leaning -0.1/0/0.1 rad, the trunk upright, the swing leg forward or
/// behind, each seated flat on the left sole.
pub fn default_posture_set(model: &Model) -> Result<Vec<(Vec9, Foot)>, ControlError> {
    let nominal = model.nominal_posture();
    let mut out = vec![(nominal, Foot::Left)];
    for knee in [0.45, 0.6, 0.75] {
        for lean in [-0.1, 0.0, 0.1] {
            for swing in [-0.3, 0.3] {
                let mut y = nominal;
                let hip = -0.5 * knee + lean;
                y[2] = 0.0;
                y[3] = hip;
                y[4] = knee;
                // Sole flat with the trunk upright: hip + knee + ankle = 0.
                y[5] = -(hip + knee);
                y[6] = swing - 0.3;
                y[7] = 0.6;
                y[8] = -0.3 - swing;
                out.push((seat_on_sole(model, &y, Foot::Left, 0.0)?, Foot::Left));
            }
        }
    }
    Ok(out)
}

/// CoM height above the stance sole at `y` [m].
pub fn com_height(model: &Model, y: &Vec9, foot: Foot) -> f64 {
    task_position(model, y)[1] - model.sole_pose(foot, y)[1]
}
