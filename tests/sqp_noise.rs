//! The noise-floor stationarity test (`Solver::noise_floor`) on a problem
//! whose noise is known: a quadratic on a plane whose objective and
//! gradient carry deterministic uniform noise of set amplitudes.
use seawalk::sqp::{FnProblem, HessianMode, NoiseSettings, Solver, SqpSettings, SqpStatus};

/// Uniform noise in [-1, 1] from the bits of `x` and a salt (a hash, so any
/// change of x, however small, draws a new value).
fn hash_noise(x: &[f64], salt: u64) -> f64 {
    let mut z = salt.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for v in x {
        z ^= v.to_bits();
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
    }
    2.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 1.0
}

/// `min 1 + 0.5 sum w_j (x_j - c_j)^2 s.t. x0 + x1 + x2 = 1` (w = 1, 10,
/// 100, so one quasi-Newton step does not solve it), the objective with noise
/// of amplitude `af` and each gradient component with noise `ag`.
fn noisy(af: f64, ag: f64) -> FnProblem {
    let (c, w) = ([0.7, -0.2, 0.4], [1.0, 10.0, 100.0]);
    FnProblem::new(3, 1)
        .objective(move |x| {
            1.0 + 0.5 * (0..3).map(|j| w[j] * (x[j] - c[j]).powi(2)).sum::<f64>()
                + af * hash_noise(x, 7)
        })
        .gradient(move |x, g| {
            for j in 0..3 {
                g[j] = w[j] * (x[j] - c[j]) + ag * hash_noise(x, j as u64);
            }
        })
        .constraints(|x, g| g[0] = x[0] + x[1] + x[2])
        .jacobian(|_, j| j.fill(1.0))
        .constraint_bounds(vec![1.0], vec![1.0])
        .start(vec![3.0, -1.0, 2.0])
}

fn settings(max_iter: usize) -> SqpSettings {
    SqpSettings::default()
        .hessian(HessianMode::Bfgs)
        .tol(1e-13)
        .acceptable_tol(1e-13)
        .max_iter(max_iter)
        // No gradient scaling: the measured levels are then the injected ones.
        .scaling_max_gradient(1e6)
}

/// With gradient noise 1e-7 the dual residual cannot fall below ~1e-7, so
/// the KKT test at 1e-13 is never met; the measured dual noise is the
/// injected one (sigma = a / sqrt 3, within a factor 2), and the residual
/// is within kappa times it: stationary to the noise floor.
#[test]
fn a_point_stalled_on_known_gradient_noise_is_stationary_to_it() {
    let (af, ag) = (1e-12, 1e-7);
    let mut s = Solver::new(noisy(af, ag), settings(60)).unwrap();
    let r = s.solve().clone();
    assert_ne!(r.status, SqpStatus::Solved, "{:?}", r.kkt);
    assert!(r.kkt.scaled > 1e-9, "{:?}", r.kkt);
    let nf = s.noise_floor(&NoiseSettings::default());
    let truth = ag / 3f64.sqrt();
    assert!(nf.dual > truth / 2.0 && nf.dual < 2.0 * truth, "{nf:?}");
    let f_truth = af / 3f64.sqrt();
    assert!(
        nf.objective > f_truth / 2.0 && nf.objective < 2.0 * f_truth,
        "{nf:?}"
    );
    assert_eq!(nf.undetected, 0, "{nf:?}");
    assert!(nf.kkt_beyond_noise <= 1e-13, "{nf:?}");
}

/// The same problem without noise, stopped after one iteration far from
/// the optimum: the functions' noise is rounding only, and the residual is
/// not within it.
#[test]
fn a_point_far_from_stationary_is_not_within_the_noise() {
    let mut s = Solver::new(noisy(0.0, 0.0), settings(1)).unwrap();
    let r = s.solve().clone();
    assert_eq!(r.status, SqpStatus::MaxIterations);
    let nf = s.noise_floor(&NoiseSettings::default());
    assert!(nf.dual < 1e-12, "{nf:?}");
    assert!(nf.kkt > 1e-3, "{nf:?}");
    assert!(nf.kkt_beyond_noise > 0.9 * nf.kkt, "{nf:?}");
}

/// Objective noise 1e-9 with exact gradients: the Armijo test cannot see
/// decreases below the noise, so the solve stalls far above the tolerance
/// although the gradient is accurate (the residual is not within its
/// noise). Continued from there with the measured objective noise as the
/// test's floor, it reaches the tolerance itself.
#[test]
fn a_stall_on_objective_noise_is_crossed_with_the_measured_noise() {
    let af = 1e-9;
    let mut s = Solver::new(noisy(af, 0.0), settings(60)).unwrap();
    let r = s.solve().clone();
    assert_ne!(r.status, SqpStatus::Solved, "{:?}", r.kkt);
    let nf = s.noise_floor(&NoiseSettings::default());
    assert!(nf.kkt_beyond_noise > 1e-13, "{nf:?}");
    let truth = af / 3f64.sqrt();
    assert!(
        nf.objective > truth / 2.0 && nf.objective < 2.0 * truth,
        "{nf:?}"
    );
    assert!(nf.objective > 100.0 * nf.objective_model, "{nf:?}");
    // Without the floor, continuing does not help.
    let mut c0 = Solver::new(noisy(af, 0.0), settings(60)).unwrap();
    c0.warm_start(&r.x, Some(&r.lambda_g), None).unwrap();
    assert_ne!(c0.solve().status, SqpStatus::Solved);
    let mut c = Solver::new(noisy(af, 0.0), settings(60).objective_noise(nf.objective)).unwrap();
    c.warm_start(&r.x, Some(&r.lambda_g), None).unwrap();
    let rc = c.solve();
    assert_eq!(rc.status, SqpStatus::Solved, "{:?}", rc.kkt);
}
