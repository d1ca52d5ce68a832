//! Generalized-eigenvalue damping design: every mode of `M xdd + D xd + K x`
//! gets the requested damping ratio, checked on the eigenvalues of the
//! first-order system (independent of how `D` was built).
use nalgebra::{Matrix3, Matrix6};
use seawalk::control::damping::{damping_design, modes, XI_DEFAULT};
use seawalk::control::ControlError;
use seawalk::util::Rng;

fn random_spd(rng: &mut Rng, scale: f64) -> Matrix3<f64> {
    let a = Matrix3::from_fn(|_, _| rng.normal());
    (a * a.transpose() + Matrix3::identity() * 0.2) * scale
}

/// Damping ratios `-Re(l)/|l|` and `|l|` of the first-order system, sorted
/// by `|l|` (each pair appears twice).
fn ratios(k: &Matrix3<f64>, d: &Matrix3<f64>, m: &Matrix3<f64>) -> Vec<(f64, f64)> {
    let mi = m.try_inverse().unwrap();
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    a.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-mi * k));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-mi * d));
    let mut v: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| (-l.re / l.norm(), l.norm()))
        .collect();
    v.sort_by(|x, y| x.1.total_cmp(&y.1));
    v
}

#[test]
fn each_mode_gets_the_requested_ratio() {
    let mut rng = Rng::new(3);
    for case in 0..300 {
        let ks = 10f64.powf(rng.range(1.0, 4.5));
        let k = random_spd(&mut rng, ks);
        let ms = 10f64.powf(rng.range(-0.5, 2.0));
        let m = random_spd(&mut rng, ms);
        for xi in [XI_DEFAULT, 0.05, 0.7] {
            let d = damping_design(&k, &m, xi).unwrap();
            let md = modes(&k, &m).unwrap();
            let r = ratios(&k, &d, &m);
            for (i, (z, w)) in r.iter().enumerate() {
                assert!(
                    (z - xi).abs() < 1e-7,
                    "case {case} xi {xi}: mode {i} has {z}"
                );
                let wi = md.omega[i / 2];
                assert!(
                    (w / wi - 1.0).abs() < 1e-7,
                    "case {case}: |l| {w} vs omega {wi}"
                );
            }
            // D symmetric positive definite, diagonal in the modes.
            let pd = md.phi.transpose() * d * md.phi;
            for i in 0..3 {
                for j in 0..3 {
                    let want = if i == j { 2.0 * xi * md.omega[i] } else { 0.0 };
                    assert!((pd[(i, j)] - want).abs() < 1e-8 * md.omega.max());
                }
            }
        }
    }
}

#[test]
fn singular_inputs_are_typed_errors() {
    let m = Matrix3::identity();
    let mut k = Matrix3::identity() * 100.0;
    k[(2, 2)] = 0.0;
    assert!(matches!(
        damping_design(&k, &m, 0.3),
        Err(ControlError::NotPositiveDefinite { .. })
    ));
    let k = Matrix3::identity() * 100.0;
    assert!(damping_design(&k, &Matrix3::zeros(), 0.3).is_err());
    assert!(matches!(
        damping_design(&k, &m, f64::NAN),
        Err(ControlError::BadSetting { field: "xi", .. })
    ));
    let mut kn = k;
    kn[(0, 1)] = f64::INFINITY;
    assert!(matches!(
        damping_design(&kn, &m, 0.3),
        Err(ControlError::NonFinite { .. })
    ));
}
