//! Blending (14) between library entries: C^2 (and, with the default
//! quintic beta, C^4 so that tau_m is continuous) at the seams, the
//! Leibniz derivatives agree with finite differences, the stance sole stays
//! put, limits hold for every pair of neighbouring entries; and the
//! generalisation reproduces the stored primitives at the training tasks
//! and its hold-out prediction is bounded (error, cost, violation, warm start).
use seawalk::gait::{verify, Sample, YD, YDD};
use seawalk::library::{check_limits, BlendSettings, Library, Task, Trajectory};

mod library_common;
use library_common::{shared, LENGTHS};

fn lib() -> Library {
    Library::open(shared().0).unwrap()
}

fn t(l: f64) -> Task {
    Task::new(l, 0.0)
}

/// Largest difference of y, yd, ydd (and tau_m when `with_motor`) between two samples.
fn state_diff(a: &Sample, b: &Sample, with_motor: bool) -> f64 {
    let mut d = (0..27)
        .map(|i| (a.out[i] - b.out[i]).abs())
        .fold(0.0, f64::max);
    if with_motor {
        d = (0..6)
            .map(|i| (a.tau_m[i] - b.tau_m[i]).abs() / 400.0)
            .fold(d, f64::max);
    }
    d
}

#[test]
fn blend_matches_both_primitives_at_the_seams_to_1e9() {
    let lib = lib();
    let b = lib
        .blend(t(0.12), t(0.16), BlendSettings::fixed(5, 0.0, 1.0))
        .unwrap();
    let (t0, t1) = b.beta().window();
    assert_eq!((t0, t1), (0.0, 0.6));
    let (from, to) = (b.from(), b.to());
    assert!(state_diff(&b.sample(t0), &from.sample(t0), true) < 1e-9);
    assert!(state_diff(&b.sample(t1), &to.sample(t1), true) < 1e-9);
    for &tt in &[0.6, 0.65, 0.7, 0.8] {
        assert!(
            state_diff(&b.sample(tt), &to.sample(tt), true) < 1e-12,
            "t {tt}"
        );
    }
    // A window inside the SSP: seams inside the swing, both sides checked.
    let s = BlendSettings::fixed(5, 0.25, 0.75);
    let b = lib.blend(t(0.12), t(0.16), s).unwrap();
    let (t0, t1) = b.beta().window();
    let h = 1e-7;
    for (tt, other) in [(t0, b.from()), (t1, b.to())] {
        assert!(state_diff(&b.sample(tt), &other.sample(tt), true) < 1e-9);
        // Across the seam: the second difference of y, yd, ydd is O(h^2)
        // for a C^2 (here C^4) join; a jump in any of them or in its slope
        // would leave O(1) or O(h).
        let (l, c, r) = (b.sample(tt - h), b.sample(tt), b.sample(tt + h));
        let d2 = (0..27)
            .map(|i| (l.out[i] - 2.0 * c.out[i] + r.out[i]).abs())
            .fold(0.0, f64::max);
        assert!(d2 < 1e-7, "y..ydd not smooth at {tt}: {d2}");
    }
    // The blended step lifts off like primitive 1 and lands like primitive 2.
    assert_eq!((b.step_from(), b.step_to()), (0.12, 0.16));
}

#[test]
fn blended_derivatives_agree_with_finite_differences_and_the_stance_sole_stays() {
    let lib = lib();
    let b = lib
        .blend(t(0.16), t(0.12), BlendSettings::default())
        .unwrap();
    let h = 1e-5;
    for &tt in &[0.05, 0.17, 0.3, 0.41, 0.55] {
        let (m, p, c) = (b.sample(tt - h), b.sample(tt + h), b.sample(tt));
        for i in 0..9 {
            let fd = (p.out[i] - m.out[i]) / (2.0 * h);
            assert!(
                (fd - c.out[YD + i]).abs() < 1e-5 * (1.0 + fd.abs()),
                "yd {i} at {tt}"
            );
            let fd = (p.out[YD + i] - m.out[YD + i]) / (2.0 * h);
            assert!(
                (fd - c.out[YDD + i]).abs() < 1e-4 * (1.0 + fd.abs()),
                "ydd {i} at {tt}"
            );
        }
    }
    let check = check_limits(b.model(), &lib.settings_for(t(0.12)), &b.samples(0.001));
    assert!(check.stance_error < 1e-9, "stance {}", check.stance_error);
}

/// Largest jump of tau_m across the knots of beta (relative to 400 Nm),
/// measured as the difference over +-eps.
fn tau_m_jump(lib: &Library, degree: usize) -> f64 {
    let s = BlendSettings::fixed(degree, 0.0, 1.0);
    let b = lib.blend(t(0.12), t(0.16), s).unwrap();
    let knots: Vec<f64> = {
        let (t0, t1) = b.beta().window();
        let n = degree; // 2 degree coefficients: degree intervals
        (0..=n)
            .map(|k| t0 + (t1 - t0) * k as f64 / n as f64)
            .collect()
    };
    let eps = 1e-7;
    knots
        .iter()
        .map(|&k| {
            let (l, r) = (b.sample((k - eps).max(0.0)), b.sample(k + eps));
            (0..6)
                .map(|i| (l.tau_m[i] - r.tau_m[i]).abs() / 400.0)
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn motor_torque_is_continuous_with_the_quintic_beta_and_jumps_with_the_cubic() {
    let lib = lib();
    let quintic = tau_m_jump(&lib, 5);
    let cubic = tau_m_jump(&lib, 3);
    assert!(quintic < 1e-4, "quintic beta: tau_m jump {quintic}");
    // tau_m contains y'''': the paper's C^2 cubic leaves beta''' discontinuous.
    assert!(
        cubic > 100.0 * quintic.max(1e-9),
        "cubic {cubic} vs quintic {quintic}"
    );
}

#[test]
fn limits_hold_for_every_pair_of_neighbouring_entries() {
    let lib = lib();
    for w in LENGTHS.windows(2) {
        for (a, b) in [(w[0], w[1]), (w[1], w[0])] {
            // The window is chosen for the largest margin (BlendSettings::auto_window).
            let bl = lib.blend(t(a), t(b), BlendSettings::default()).unwrap();
            let c = check_limits(bl.model(), &lib.settings_for(t(b)), &bl.samples(0.001));
            assert!(c.within_limits, "{a} -> {b}: {:?}", c.worst());
            let (t0, t1) = bl.beta().window();
            assert!(t0 >= 0.0 && t1 <= 0.6 + 1e-12, "inside the SSP");
        }
    }
}

#[test]
fn the_regression_reproduces_the_training_tasks_and_predicts_cyclic_steps() {
    let lib = lib();
    for &l in &LENGTHS {
        let stored = lib.trajectory(t(l)).unwrap().free_vector();
        let pred = lib.predict(l, 0.0).unwrap().free_vector();
        let err = stored
            .iter()
            .zip(&pred)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "L {l}: {err}");
    }
    let p = lib.predict(0.13, 0.0).unwrap();
    let v = verify(p.model(), p.settings(), p.curves(), p.coefficients());
    assert!(v.cyclic_error < 1e-8 && v.stance_error < 1e-10);
    assert!(lib.predict(0.30, 0.0).is_err(), "no extrapolation");
}

/// Hold-out bound on the small library: refit without 0.14 m (from 0.12
/// and 0.16 m), predict it, and bound the prediction against the stored
/// optimum; re-optimising from the prediction must be about as quick as
/// from the build's own warm start (before the SQP's scaling was fixed at
/// the default guess, a near-optimal prediction took 192 iterations where
/// the neighbour took 35).
#[test]
fn holdout_prediction_error_cost_increase_and_warm_start_are_bounded() {
    let lib = lib();
    let r = seawalk::library::holdout_eval(&lib, 2, &|_, _| {}).unwrap();
    assert_eq!(r.n_train, 2);
    assert_eq!(r.rows.len(), 1);
    let row = &r.rows[0];
    eprintln!("{row:?}");
    assert!((row.step_length - 0.14).abs() < 1e-12);
    assert!(
        row.param_error < 5e-3,
        "parameter error {}",
        row.param_error
    );
    assert!(
        row.cost_increase.abs() < 5e-3,
        "cost increase {}",
        row.cost_increase
    );
    assert!(row.max_violation < 0.02, "violation {}", row.max_violation);
    assert!(row.reoptimized_status.is_solved() && row.neighbour_status.is_solved());
    assert!(
        row.sqp_iterations <= 2 * row.sqp_iterations_from_neighbour + 5,
        "{} iterations from the prediction, {} from the neighbour",
        row.sqp_iterations,
        row.sqp_iterations_from_neighbour
    );
}

/// The worst group of a limit check is the one nearest its limit relative
/// to the limit's size, not the smallest margin in its own unit (a 0 m
/// clearance at touchdown, where the sole is on the ground by construction,
/// was reported as the worst margin of every blend).
#[test]
fn the_worst_margin_is_relative_to_the_limit() {
    let lib = lib();
    let bl = lib
        .blend(t(LENGTHS[0]), t(LENGTHS[1]), BlendSettings::default())
        .unwrap();
    let c = check_limits(
        bl.model(),
        &lib.settings_for(t(LENGTHS[1])),
        &bl.samples(0.001),
    );
    let w = c.worst().unwrap();
    assert!(w.relative.is_finite(), "{w:?}");
    assert_eq!(w.relative, c.min_relative_margin);
    assert!(c.groups.iter().all(|g| g.relative >= w.relative));
}
