//! The stiffness report of `seawalk stiffness`: intrinsic stiffness
//! (25)-(29) at a named posture beside the paper's (32), and the stiffness
//! design (33)-(37) beside the paper's (37).
use super::damping::{damping_design, XI_DEFAULT};
use super::design::PushModel;
use super::error::ControlError;
use super::intrinsic::{double_support_stiffness, stance_stiffness, task_position};
use super::stiffness_fit::{
    com_height, default_posture_set, fit_stiffness, leg_min_eigen, CartesianTarget, FitBounds,
};
use crate::model::{Foot, Model, Posture, Vec9};
use crate::util::matrix_rows;
use serde::Serialize;

/// The paper's (32): C-Runner's intrinsic CoM stiffness in SSP.
pub const PAPER_K_COM_SSP: [[f64; 3]; 3] = [
    [2220.0, -2925.0, -794.0],
    [-2925.0, 34205.0, -890.0],
    [-794.0, -890.0, 565.0],
];
/// The paper's (37): designed per-leg joint stiffness `K_opt`.
pub const PAPER_K_OPT: [[f64; 3]; 3] = [
    [200.0, 141.0, 0.0],
    [141.0, 200.0, 133.0],
    [0.0, 133.0, 234.0],
];
/// The paper's (37): `K_CoM,opt,SSP`.
pub const PAPER_K_COM_OPT_SSP: [[f64; 3]; 3] = [
    [837.0, 45.0, -404.0],
    [45.0, 1097.0, 237.0],
    [-404.0, 237.0, 282.0],
];
/// The paper's `K_x,opt` [N/m].
pub const PAPER_K_X_OPT: f64 = 700.0;

/// The report (serialised as the `--json` object).
#[derive(Debug, Clone, Serialize)]
pub struct StiffnessReport {
    /// Posture name.
    pub posture: Posture,
    /// Configuration `y` (9).
    pub y: Vec<f64>,
    /// Stance foot of the SSP values.
    pub stance: String,
    /// Joint stiffness `K` (6x6) [Nm/rad].
    #[serde(rename = "K_joint")]
    pub k_joint: Vec<Vec<f64>>,
    /// (25) in SSP [N/m, N/rad, Nm/rad].
    #[serde(rename = "K_com_ssp")]
    pub k_com_ssp: Vec<Vec<f64>>,
    /// Paper's (32).
    #[serde(rename = "K_com_ssp_paper")]
    pub k_com_ssp_paper: Vec<Vec<f64>>,
    /// (26) sum in DSP.
    #[serde(rename = "K_com_dsp_sum")]
    pub k_com_dsp_sum: Vec<Vec<f64>>,
    /// Exact closed-chain DSP stiffness.
    #[serde(rename = "K_com_dsp_closed_chain")]
    pub k_com_dsp_closed_chain: Vec<Vec<f64>>,
    /// (28): swing sole relative to the stance sole.
    #[serde(rename = "K_swing")]
    pub k_swing: Vec<Vec<f64>>,
    /// (29): CoM Cartesian mass in SSP.
    #[serde(rename = "M_cart_com")]
    pub m_cart_com: Vec<Vec<f64>>,
    /// CoM damping for `xi = 0.3` (generalized eigenvalues).
    #[serde(rename = "D_com")]
    pub d_com: Vec<Vec<f64>>,
    /// CoM height above the stance sole [m].
    pub com_height: f64,
    /// Remaining support in front of the CoM [m] (forward push).
    pub s_rem: f64,
    /// (33) [N].
    pub f_x_max: f64,
    /// `K_x,opt = m g / h` (33)-(34) [N/m].
    #[serde(rename = "K_x_opt")]
    pub k_x_opt: f64,
    /// `K_x,opt` by maximising (34) numerically.
    #[serde(rename = "K_x_opt_numeric")]
    pub k_x_opt_numeric: f64,
    /// (34) at `K_x,opt` [J].
    pub w_max: f64,
    /// Paper's `K_x,opt`.
    #[serde(rename = "K_x_opt_paper")]
    pub k_x_opt_paper: f64,
    /// Fitted per-leg `K_opt` (36).
    #[serde(rename = "K_opt")]
    pub k_opt: Vec<Vec<f64>>,
    /// Paper's (37) `K_opt`.
    #[serde(rename = "K_opt_paper")]
    pub k_opt_paper: Vec<Vec<f64>>,
    /// Fitted `K_CoM,var` (35).
    #[serde(rename = "K_com_var")]
    pub k_com_var: Vec<Vec<f64>>,
    /// (25) of `K_opt` at this posture: `K_CoM,opt,SSP`.
    #[serde(rename = "K_com_opt_ssp")]
    pub k_com_opt_ssp: Vec<Vec<f64>>,
    /// Paper's (37) `K_CoM,opt,SSP`.
    #[serde(rename = "K_com_opt_ssp_paper")]
    pub k_com_opt_ssp_paper: Vec<Vec<f64>>,
    /// Postures in the fit.
    pub fit_postures: usize,
    /// RMS Frobenius misfit of the fit.
    pub fit_rms_frobenius: f64,
    /// Minimum eigenvalue imposed on `K_opt` (and reached).
    pub fit_min_eigenvalue: [f64; 2],
    /// Indices of fit parameters at a bound (`K11, K12, K22, K23, K33, K_z,
    /// K_phi, K_zphi`).
    pub fit_at_bound: Vec<usize>,
}

fn arr3(a: &[[f64; 3]; 3]) -> Vec<Vec<f64>> {
    a.iter().map(|r| r.to_vec()).collect()
}

/// Configuration of a named posture, both soles flat, left sole at x = 0.
pub fn named_posture(model: &Model, posture: Posture) -> Vec9 {
    posture.configuration(model)
}

/// Build the report for `posture` (left stance).
pub fn stiffness_report(model: &Model, posture: Posture) -> Result<StiffnessReport, ControlError> {
    let y = named_posture(model, posture);
    let stance = Foot::Left;
    let k = model.sea().K;
    let k_inv = super::sea::spd_inverse("joint stiffness K", &k)?;
    let ss = stance_stiffness(model, &y, stance, &k_inv)?;
    let ds = double_support_stiffness(model, &y, &k, &k_inv)?;
    let d_com = damping_design(&ss.k_com, &ss.m_com, XI_DEFAULT)?;
    let h = com_height(model, &y, stance);
    let sole_x = model.sole_pose(stance, &y)[0];
    let s_rem = (sole_x + model.foot_of(stance).toe - task_position(model, &y)[0]).max(0.0);
    let push = PushModel {
        mass: model.total_mass(),
        gravity: model.gravity_accel(),
        com_height: h,
        s_rem,
    };
    let k_x = push.k_x_opt();
    let set = default_posture_set(model)?;
    let bounds = FitBounds::default();
    let d = k.diagonal();
    let fit = fit_stiffness(
        model,
        &set,
        CartesianTarget::Var { k_x },
        &bounds,
        &[d[0], 0.0, d[1], 0.0, d[2]],
    )?;
    let fit_inv = super::sea::spd_inverse("fitted K", &fit.k_joint)?;
    let k_com_opt = stance_stiffness(model, &y, stance, &fit_inv)?.k_com;
    Ok(StiffnessReport {
        posture,
        y: y.iter().copied().collect(),
        stance: "left".into(),
        k_joint: matrix_rows(&k),
        k_com_ssp: matrix_rows(&ss.k_com),
        k_com_ssp_paper: arr3(&PAPER_K_COM_SSP),
        k_com_dsp_sum: matrix_rows(&ds.k_sum),
        k_com_dsp_closed_chain: matrix_rows(&ds.k_closed_chain),
        k_swing: matrix_rows(&ss.k_swing),
        m_cart_com: matrix_rows(&ss.m_com),
        d_com: matrix_rows(&d_com),
        com_height: h,
        s_rem,
        f_x_max: push.f_x_max(),
        k_x_opt: k_x,
        k_x_opt_numeric: if s_rem > 0.0 {
            push.k_x_opt_numeric(1e-10)?
        } else {
            f64::NAN
        },
        w_max: push.w_max(k_x),
        k_x_opt_paper: PAPER_K_X_OPT,
        k_opt: matrix_rows(&fit.k_leg),
        k_opt_paper: arr3(&PAPER_K_OPT),
        k_com_var: matrix_rows(&fit.k_com_var),
        k_com_opt_ssp: matrix_rows(&k_com_opt),
        k_com_opt_ssp_paper: arr3(&PAPER_K_COM_OPT_SSP),
        fit_postures: set.len(),
        fit_rms_frobenius: fit.rms_frobenius,
        fit_min_eigenvalue: [bounds.min_eigenvalue, leg_min_eigen(&fit.solver.p).0],
        fit_at_bound: fit.solver.at_bound.clone(),
    })
}
