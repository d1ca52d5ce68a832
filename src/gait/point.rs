//! One grid point of the chain: the generated kernel and the SEA relations on top.
//!
//! `seawalk_generated::gait::gait_point` maps the curves' derivatives at a
//! time point to y..ydd, tau..taudd, the total wrench W and the swing heel
//! and toe heights; K and B are runtime data, so theta, thetad and tau_m
//! follow here from (3), (4), (10): `theta = q + K^-1 tau`,
//! `thetad = qd + K^-1 taud`, `tau_m = B (qdd + K^-1 taudd) + tau`.
use super::curves::N_U;
use crate::model::{Model, Vec6};
use seawalk_generated::gait as k;

/// Number of kernel outputs.
pub const N_OUT: usize = k::N_OUT;
/// Structural nonzeros of the kernel Jacobian.
pub const JAC_NNZ: usize = k::JAC_NNZ;
/// Offset of y in the outputs (then yd at 9, ydd at 18).
pub const Y: usize = 0;
/// Offset of yd.
pub const YD: usize = 9;
/// Offset of ydd.
pub const YDD: usize = 18;
/// Offset of tau (then taud, taudd).
pub const TAU: usize = 27;
/// Offset of taud.
pub const TAUD: usize = 33;
/// Offset of taudd.
pub const TAUDD: usize = 39;
/// Offset of the total wrench W = [f_x, f_z, tau_y].
pub const W: usize = 45;
/// Offset of the swing heel and toe heights.
pub const FOOT_Z: usize = 48;

/// Kernel outputs at u.
pub fn eval(u: &[f64; N_U]) -> [f64; N_OUT] {
    let mut out = [0.0; N_OUT];
    k::gait_point(u, &mut out);
    out
}

/// Kernel outputs at u, into `out`.
pub fn eval_into(u: &[f64; N_U], out: &mut [f64; N_OUT]) {
    k::gait_point(u, out);
}

/// Kernel Jacobian nonzeros at u (pattern [`jac_pattern`]).
pub fn eval_jac(u: &[f64; N_U], jac: &mut [f64; JAC_NNZ]) {
    k::gait_point_jac(u, jac);
}

/// Nonzeros of the single-support curvature kernel (lower triangle).
pub const CURV_SSP_NNZ: usize = k::CURV_SSP_NNZ;
/// Nonzeros of the double-support curvature kernel (lower triangle).
pub const CURV_DSP_NNZ: usize = k::CURV_DSP_NNZ;
/// Scratch values either curvature kernel needs.
pub const CURV_SCRATCH: usize = if k::GAIT_CURV_SSP_SCRATCH > k::GAIT_CURV_DSP_SCRATCH {
    k::GAIT_CURV_SSP_SCRATCH
} else {
    k::GAIT_CURV_DSP_SCRATCH
};

/// The phase a curvature kernel is generated for: which inputs it
/// differentiates (u[0..30] with alpha = 1, or the trunk u[0..15] with the
/// swing sole standing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurvaturePhase {
    /// Single support: alpha = (1, 0, 0), trunk and swing sole move.
    Single,
    /// Double support: the swing sole's derivatives are 0, the trunk moves.
    Double,
}

/// Lower triangle of `sum_o w_o d^2 out_o / du^2` at u, as (row, column,
/// value) through `f`; `h` holds at least the phase's nonzeros and
/// `scratch` [`CURV_SCRATCH`] values.
pub fn eval_curvature(
    phase: CurvaturePhase,
    u: &[f64; N_U],
    w: &[f64; N_OUT],
    h: &mut [f64],
    scratch: &mut [f64],
    mut f: impl FnMut(usize, usize, f64),
) {
    let (rows, cols): (&[usize], &[usize]) = match phase {
        CurvaturePhase::Single => {
            run_curvature(k::gait_curv_ssp, u, w, h, scratch);
            (&k::GAIT_CURV_SSP_ROWS, &k::GAIT_CURV_SSP_COLS)
        }
        CurvaturePhase::Double => {
            run_curvature(k::gait_curv_dsp, u, w, h, scratch);
            (&k::GAIT_CURV_DSP_ROWS, &k::GAIT_CURV_DSP_COLS)
        }
    };
    for (e, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        f(r, c, h[e]);
    }
}

/// A generated curvature kernel: `(u, w, h, scratch)`.
type CurvatureKernel<const NNZ: usize, const S: usize> =
    fn(&[f64; N_U], &[f64; N_OUT], &mut [f64; NNZ], &mut [f64; S]);

/// One phase's compiled kernel on the leading `NNZ` / `S` values of `h` /
/// `scratch`.
fn run_curvature<const NNZ: usize, const S: usize>(
    kernel: CurvatureKernel<NNZ, S>,
    u: &[f64; N_U],
    w: &[f64; N_OUT],
    h: &mut [f64],
    scratch: &mut [f64],
) {
    kernel(
        u,
        w,
        (&mut h[..NNZ]).try_into().expect("nnz"),
        (&mut scratch[..S]).try_into().expect("scratch"),
    );
}

/// (output row, input column) of each Jacobian nonzero.
pub fn jac_pattern() -> impl Iterator<Item = (usize, usize)> {
    k::GAIT_POINT_JAC_JAC_ROWS
        .iter()
        .copied()
        .zip(k::GAIT_POINT_JAC_JAC_COLS.iter().copied())
}

/// The linear combination of outputs giving joint i's motor speed thetad_i.
pub fn motor_speed_terms(model: &Model, i: usize) -> Vec<(usize, f64)> {
    let ki = model.k_inv();
    let mut t = vec![(YD + 3 + i, 1.0)];
    t.extend((0..6).map(|m| (TAUD + m, ki[(i, m)])));
    t
}

/// The linear combination of outputs giving joint i's motor torque tau_m_i.
pub fn motor_torque_terms(model: &Model, i: usize) -> Vec<(usize, f64)> {
    let b = &model.sea().B;
    let bk = b * model.k_inv();
    let mut t = vec![(TAU + i, 1.0)];
    t.extend((0..6).map(|l| (YDD + 3 + l, b[(i, l)])));
    t.extend((0..6).map(|m| (TAUDD + m, bk[(i, m)])));
    t
}

/// Motor-side quantities of one sample: (theta, thetad, tau_m).
pub fn motor_side(model: &Model, out: &[f64; N_OUT]) -> (Vec6, Vec6, Vec6) {
    let v = |o: usize| Vec6::from_fn(|i, _| out[o + i]);
    let (q, qd, qdd) = (v(Y + 3), v(YD + 3), v(YDD + 3));
    let (tau, taud, taudd) = (v(TAU), v(TAUD), v(TAUDD));
    let ki = model.k_inv();
    let theta = q + ki * tau;
    let thetad = qd + ki * taud;
    let tau_m = model.sea().B * (qdd + ki * taudd) + tau;
    (theta, thetad, tau_m)
}
