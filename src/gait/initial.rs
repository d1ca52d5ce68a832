//! The default initial guess: trunk moving at constant speed and height,
//! swing sole on a smooth arc.
use super::curves::{Coefficients, Curves};
use super::GaitSettings;
use crate::model::{Foot, Model};

/// Greville abscissae of a spline basis: coefficients at these times
/// reproduce linear functions exactly.
fn greville(s: &crate::spline::BSpline) -> Vec<f64> {
    let (p, u) = (s.degree(), s.knots());
    (0..s.n_coeffs())
        .map(|i| u[i + 1..=i + p].iter().sum::<f64>() / p as f64)
        .collect()
}

/// Trunk lowerings [m] tried in order when the legs cannot reach the soles
/// at the nominal height (long steps): 0 keeps every reachable step's guess
/// as it was.
const LOWERINGS: [f64; 16] = [
    0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16, 0.18, 0.20, 0.22, 0.24, 0.26, 0.28, 0.30,
];

/// Free vector of the default guess: trunk x linear in time (mid-SSP over
/// the stance foot), z 2 cm + |h|/2 below the nominal standing height there
/// (rising h per step), upright; the swing sole moves from (-L, -h) to (L, h) and
/// rises 5 cm + |h| on a smooth arc on top of that. When the kernel cannot
/// evaluate that guess (the legs do not reach the soles), the trunk is
/// lowered by the first of `LOWERINGS` whose guess evaluates everywhere;
/// if none does, the nominal guess is returned and the OCP reports the step
/// unreachable. [`crate::gait::GaitOcp`] gets the same guess without
/// evaluating the nominal one twice: it starts from `nominal_guess` and
/// asks for `lowered_guess` only when its own check finds it unreachable.
pub fn initial_guess(curves: &Curves, s: &GaitSettings) -> Vec<f64> {
    let nominal = nominal_guess(curves, s);
    if evaluable(curves, s, &nominal, false) {
        return nominal;
    }
    lowered_guess(curves, s).unwrap_or(nominal)
}

/// The default guess at the nominal trunk height, not checked.
pub(crate) fn nominal_guess(curves: &Curves, s: &GaitSettings) -> Vec<f64> {
    guess_lowered(curves, s, 0.0)
}

/// The default guess with the trunk lowered by the first of the lowerings
/// that evaluates on the grid and every millisecond (None: none does).
pub(crate) fn lowered_guess(curves: &Curves, s: &GaitSettings) -> Option<Vec<f64>> {
    LOWERINGS[1..]
        .iter()
        .map(|&dz| guess_lowered(curves, s, dz))
        .find(|z| evaluable(curves, s, z, true))
}

/// Whether the kernel's outputs are finite at every grid point of the
/// guess `z` (what [`crate::gait::GaitOcp`] checks) and, when `fine`, also
/// every millisecond (the fine-grid check; a lowered guess sits nearer the
/// reach limit than a grid point shows).
fn evaluable(curves: &Curves, s: &GaitSettings, z: &[f64], fine: bool) -> bool {
    let c = curves.expand(z);
    let ok = |t: f64| {
        super::point::eval(&curves.input(&c, t))
            .iter()
            .all(|v| v.is_finite())
    };
    let tf = s.duration();
    let grid = (0..=s.n_grid()).all(|j| ok((j as f64 * s.grid_dt).min(tf)));
    grid && (!fine || (0..=(tf * 1000.0).round() as usize).all(|k| ok((k as f64 * 1e-3).min(tf))))
}

/// The default guess with the trunk a further `dz` [m] below it.
fn guess_lowered(curves: &Curves, s: &GaitSettings, dz: f64) -> Vec<f64> {
    let model = Model::bundled();
    let ny = model.nominal_posture();
    let z_trunk = ny[1] - model.sole_pose(Foot::Left, &ny)[1] - 0.02 - dz;
    let (l, h, tf) = (s.step_length, s.step_height, s.duration());
    let x0 = -l * (0.5 * s.t_ssp) / tf;
    // Lowered by |h| / 2 so that both legs reach their stairs at lift-off.
    let z0 = z_trunk - 0.5 * h.abs() - h * (0.5 * s.t_ssp) / tf;
    let gt = greville(curves.trunk());
    let gs = greville(curves.swing());
    let smooth = |v: f64| v * v * (3.0 - 2.0 * v);
    let c = Coefficients {
        trunk: [
            gt.iter().map(|g| x0 + l * g / tf).collect(),
            gt.iter().map(|g| z0 + h * g / tf).collect(),
            vec![0.0; gt.len()],
        ],
        swing: [
            gs.iter()
                .map(|g| -l + 2.0 * l * smooth(g / s.t_ssp))
                .collect(),
            gs.iter()
                .map(|g| {
                    let arc = (std::f64::consts::PI * g / s.t_ssp).sin().powi(2);
                    -h + 2.0 * h * smooth(g / s.t_ssp) + (0.05 + h.abs()) * arc
                })
                .collect(),
            vec![0.0; gs.len()],
        ],
    };
    curves.free_of(&c)
}
