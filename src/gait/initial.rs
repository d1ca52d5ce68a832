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

/// Free vector of the default guess: trunk x linear in time (mid-SSP over
/// the stance foot), z 2 cm + |h|/2 below the nominal standing height there
/// (rising h per step), upright; the swing sole moves from (-L, -h) to (L, h) and
/// rises 5 cm + |h| on a smooth arc on top of that.
pub fn initial_guess(curves: &Curves, s: &GaitSettings) -> Vec<f64> {
    let model = Model::bundled();
    let ny = model.nominal_posture();
    let z_trunk = ny[1] - model.sole_pose(Foot::Left, &ny)[1] - 0.02;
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
