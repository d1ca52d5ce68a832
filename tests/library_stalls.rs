//! Tasks of the library's task space whose SQP used to stall at the optimum
//! (`max_iterations`, KKT error ~2e-5 with line-search steps of 1e-10): the
//! merit function's violation term was rounding noise (~1e-13) larger than
//! the predicted decrease, so no step length passed the Armijo test. With
//! violations within their rounding noise counted as feasible
//! (`sqp::line_search::violation_noise`), and the Armijo test tolerating
//! the objective's rounding (`objective_noise`), each solves from the
//! default guess and holds on the 1 ms grid.
use seawalk::gait::{optimize, Actuation, GaitSettings, PrimitiveStatus};
use seawalk::model::{Model, SeaParams};

/// Solves `s` from the default guess and checks that it ended with
/// `status` (`solved`, or `solved_acceptable` where the SQP stops at its
/// acceptable level) within `max_iterations` (all refinement rounds) and
/// holds on the fine grid.
fn assert_solves(model: &Model, s: &GaitSettings, status: PrimitiveStatus, max_iterations: usize) {
    let (p, v) = optimize(model, s, None, false).unwrap();
    let what = format!("{} m ({:?})", s.step_length, s.actuation);
    assert_eq!(p.status, status, "{what}: {p:?}");
    assert!(p.sqp_status.is_solved(), "{what}: {:?}", p.sqp_status);
    assert_eq!(
        p.status.is_converged(),
        p.kkt <= s.tol,
        "{what}: kkt {}",
        p.kkt
    );
    assert!(
        p.iterations <= max_iterations,
        "{what}: {} iterations",
        p.iterations
    );
    for g in &p.violations_fine_grid {
        assert!(g.relative <= s.tol, "{what}: {g:?}");
    }
    assert!(v.violated_at.is_empty(), "{what}: {:?}", v.violated_at);
}

#[test]
fn rigid_tasks_that_stalled_solve() {
    let model = Model::bundled();
    // Measured (release, all refinement rounds): 0.12 m 31 iterations,
    // 0.18 m 139 (stopped at the acceptable level, KKT 1.6e-6 against the
    // tolerance 1e-6), 0.22 m 312 (not run here: 12 s).
    for (l, status, max_it) in [
        (0.12, PrimitiveStatus::Solved, 60),
        (0.18, PrimitiveStatus::SolvedAcceptable, 170),
    ] {
        let s = GaitSettings {
            step_length: l,
            actuation: Actuation::Rigid,
            ..GaitSettings::default()
        };
        assert_solves(&model, &s, status, max_it);
    }
}

/// The bundled robot with K_opt of (36) per leg as `seawalk stiffness`
/// prints it (hip, knee, ankle).
fn k_opt_model() -> Model {
    let leg = [
        [200.0, 53.0, 0.0],
        [53.0, 200.0, 149.0],
        [0.0, 149.0, 410.0],
    ];
    let mut sea = SeaParams::bundled();
    for b in [0, 3] {
        for (i, row) in leg.iter().enumerate() {
            for (j, &k) in row.iter().enumerate() {
                sea.K[(b + i, b + j)] = k;
            }
        }
    }
    Model::with_sea(sea).unwrap()
}

#[test]
fn sea_task_with_the_designed_stiffness_that_stalled_solves() {
    let model = k_opt_model();
    // Measured (release): 44 iterations to the tolerance. Main 6a1d18f (no
    // semidefinite P for the dense active set, also on Gauss-Newton) made it
    // 82, stopped at the acceptable level (KKT 6.9e-6); the definite P is
    // now kept to the exact mode, and Gauss-Newton solves it in 44 again.
    let s = GaitSettings {
        step_length: 0.16,
        ..GaitSettings::default()
    };
    assert_solves(&model, &s, PrimitiveStatus::Solved, 80);
}

/// K_opt 0.08 m stalled at KKT 7.6e-6 (line-search steps of 1e-8): the
/// objective's measured noise (6.0e-15 scaled, 1.9e-11 relative) is far
/// above the line search's rounding model, while the dual residual is 80
/// times its own noise, so the point is not stationary to the noise. The
/// continuation with the measured noise in the Armijo test reaches the
/// tolerance (measured: 37 + 3 iterations, KKT 9.6e-7).
#[test]
fn a_stall_below_the_objective_noise_is_continued_to_the_tolerance() {
    let model = k_opt_model();
    let s = GaitSettings {
        step_length: 0.08,
        ..GaitSettings::default()
    };
    assert_solves(&model, &s, PrimitiveStatus::Solved, 60);
}

/// Rigid 0.20 m ends `max_iterations` under Gauss-Newton from the default
/// guess (the clearance stall, docs/library.md); the build's exact-curvature
/// retry solves it to the tolerance (measured: 20 iterations).
#[test]
fn the_build_retries_a_gauss_newton_stall_with_the_exact_curvature() {
    let e = rigid_one_task_library(0.20);
    let kinds: Vec<_> = e
        .attempts
        .iter()
        .map(|a| (a.status, a.exact_curvature))
        .collect();
    assert_eq!(
        kinds,
        [
            (PrimitiveStatus::MaxIterations, false),
            (PrimitiveStatus::Solved, true)
        ],
        "{:?}",
        e.attempts
    );
    assert_eq!(e.status, PrimitiveStatus::Solved);
    assert!(e.kkt <= 1e-6, "{}", e.kkt);
}

/// Rigid 0.30 m: the exact retry from the default guess stopped at the
/// acceptable level (KKT 1.6e-6) while the cost still fell, every step
/// needing an inertia shift; the build continues it from its end, which
/// reaches the tolerance (measured: KKT 8.6e-7, cost 6e-5 lower, 54
/// iterations with two grid refinements).
#[test]
fn the_exact_retry_is_continued_from_an_acceptable_end_to_the_tolerance() {
    use seawalk::library::Task;
    let e = rigid_one_task_library(0.30);
    assert_eq!(e.status, PrimitiveStatus::Solved, "{:?}", e.attempts);
    assert!(e.kkt <= 1e-6, "{}", e.kkt);
    let exact: Vec<_> = e.attempts.iter().filter(|a| a.exact_curvature).collect();
    // The first exact attempt from the default guess; a continuation of the
    // task's own iterate exactly when that one ended short of the tolerance.
    assert_eq!(exact[0].warm_start_from, None);
    if exact[0].status != PrimitiveStatus::Solved {
        assert_eq!(exact.len(), 2, "{:?}", e.attempts);
        assert_eq!(exact[1].warm_start_from, Some(Task::new(0.30, 0.0)));
        assert_eq!(exact[1].status, PrimitiveStatus::Solved);
    }
}

/// The build's entry for one rigid task of `step_length` (one Gauss-Newton
/// attempt, then the build's retries), in a scratch library.
fn rigid_one_task_library(step_length: f64) -> seawalk::library::Entry {
    use seawalk::library::{build, BuildSpec, Library, Task};
    let tmp = tempfile::tempdir().unwrap();
    let s = GaitSettings {
        actuation: Actuation::Rigid,
        ..GaitSettings::default()
    };
    let mut spec = BuildSpec::new(
        s,
        vec![Task::new(step_length, 0.0)],
        seawalk::model::BUNDLED_SEA_TOML.to_string(),
        "<bundled>".into(),
    );
    spec.max_attempts = 1;
    let dir = tmp.path().join("lib");
    build(&dir, &spec, &|_| {}).unwrap();
    Library::open(&dir).unwrap().entries()[0].clone()
}
