//! Shared by the gait tests: a smooth, cyclic, non-special trajectory.
use seawalk::gait::GaitOcp;
use seawalk::sqp::Problem;
use std::f64::consts::PI;

/// The default initial guess plus smooth periodic perturbations of the trunk
/// height and pitch and of the swing sole's height and pitch (Greville
/// coefficients of cosines, so the cyclic tail stays smooth).
pub fn perturbed_guess(ocp: &GaitOcp) -> Vec<f64> {
    let mut z = vec![0.0; ocp.n()];
    ocp.initial_point(&mut z);
    let curves = ocp.curves();
    let mut c = curves.expand(&z);
    let tf = curves.trunk().domain().1;
    let ts = curves.swing().domain().1;
    let g = |s: &seawalk::spline::BSpline| -> Vec<f64> {
        let (p, u) = (s.degree(), s.knots());
        (0..s.n_coeffs())
            .map(|i| u[i + 1..=i + p].iter().sum::<f64>() / p as f64)
            .collect()
    };
    for (i, t) in g(curves.trunk()).iter().enumerate() {
        c.trunk[0][i] += 0.01 * (2.0 * PI * t / tf).sin();
        c.trunk[1][i] += 0.01 * (2.0 * PI * t / tf + 0.4).cos();
        c.trunk[2][i] += 0.03 * (2.0 * PI * t / tf).sin();
    }
    for (i, t) in g(curves.swing()).iter().enumerate() {
        let b = (PI * t / ts).sin().powi(2);
        c.swing[1][i] += 0.01 * b;
        c.swing[2][i] += 0.05 * b * (PI * t / ts).cos();
    }
    curves.free_of(&c)
}
