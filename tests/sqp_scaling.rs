//! The scaling families of `codegen/scaling` (transcriptions with n in the
//! hundreds) on the sparse exact path: every instance up to N = 300 ends
//! solved, without the iteration limit, at the optimum known independently
//! of any solver (the double integrator's exact bang-coast-bang time 2.5,
//! the hanging chain's force-balance equilibrium). N = 1000 runs in
//! `seawalk bench nlp --scaling`, against Ipopt.
use seawalk::sqp::{
    find_generated, generated_problems, matches_optimum, solve_generated, GeneratedProblem,
    HessianMode, QpMethod, Solver, SqpSettings,
};

#[test]
fn every_family_instance_up_to_300_converges_to_its_optimum() {
    let fams: Vec<_> = generated_problems()
        .iter()
        .filter(|d| d.source.starts_with("codegen/scaling/") && d.n <= 1000)
        .collect();
    assert_eq!(fams.len(), 6, "two families at N = 30, 100, 300");
    for d in fams {
        let (r, mode) = solve_generated(d, SqpSettings::default()).unwrap();
        assert_eq!(mode, HessianMode::Exact, "{}: chosen by structure", d.name);
        assert!(
            r.status.is_solved(),
            "{}: {} after {}",
            d.name,
            r.status,
            r.iterations
        );
        assert!(r.iterations < 50, "{}: {} iterations", d.name, r.iterations);
        if d.name.starts_with("double_integrator") {
            // 7/8/8 now; 16 at N = 300 while a wrong-signed folded
            // multiplier sent one QP across the speed range (docs/sqp.md).
            assert!(
                r.iterations <= 10,
                "{}: {} iterations",
                d.name,
                r.iterations
            );
        }
        assert!(
            matches_optimum(r.f, d.f_opt),
            "{}: f = {} vs {:?}",
            d.name,
            r.f,
            d.f_opt
        );
        assert!(r.timings.qp_solves > 0 && r.timings.qp_mean_s() > 0.0);
        assert_eq!(r.qp.fallbacks, 0, "{}: clarabel fallbacks", d.name);
    }
}

/// N = 1000 of both families: the exact mode converges without the
/// iteration limit, every QP answered by the sparse active set or its
/// repair (no clarabel fallback), and the hanging chain's equality QPs (rows of norm
/// ~4e-3 against a Hessian of ~1e5) are all answered by the sparse active
/// set (row equilibration of its KKT matrix; without it every QP went to
/// clarabel's iteration limit and the SQP did not converge in 300
/// iterations).
#[test]
fn both_families_converge_at_n1000() {
    for name in ["hanging_chain_n1000", "double_integrator_n1000"] {
        let d = seawalk::sqp::find_generated(name).expect("generated family instance");
        let (r, mode) = solve_generated(d, SqpSettings::default()).unwrap();
        assert_eq!(mode, HessianMode::Exact);
        assert!(r.status.is_solved(), "{name}: {}", r.status);
        assert!(r.iterations < 30, "{name}: {} iterations", r.iterations);
        assert!(matches_optimum(r.f, d.f_opt), "{name}: f = {}", r.f);
        // Every QP answered by the sparse method: the double integrator's
        // vertex QPs (no curvature on the states) that the active-set
        // iteration cannot finish go to its augmented Lagrangian repair
        // (3 of 15 went to clarabel before it).
        assert_eq!(r.qp.fallbacks, 0, "{name}: clarabel fallbacks");
        assert_eq!(r.qp.active_set_solves, r.qp.solves);
        if name.starts_with("double_integrator") {
            // The speed-limited arcs moving one stage per active-set
            // iteration took 235 QP iterations; with the interior-point
            // stage after a stall or 10 iterations, 73.
            assert!(
                r.qp_iterations <= 110,
                "{name}: {} QP iterations",
                r.qp_iterations
            );
        }
    }
}

/// Limited-memory BFGS on the sparse path (no n x n matrix; the low-rank
/// part as KKT slots of the sparse active set) reaches the families'
/// known optima at N = 30 and 100 (measured: double integrator 14 and 50
/// iterations, hanging chain 43 and 197), every QP answered by the sparse
/// active set.
#[test]
fn lbfgs_reaches_the_family_optima() {
    for name in [
        "double_integrator_n30",
        "hanging_chain_n30",
        "double_integrator_n100",
        "hanging_chain_n100",
    ] {
        let d = find_generated(name).expect("generated family instance");
        let set = SqpSettings::default().hessian(HessianMode::Lbfgs);
        let mut s = Solver::new(GeneratedProblem::new(d), set).unwrap();
        let r = s.solve();
        assert!(r.status.is_solved(), "{name}: {}", r.status);
        assert!(r.iterations < 300, "{name}: {} iterations", r.iterations);
        assert!(matches_optimum(r.f, d.f_opt), "{name}: f = {}", r.f);
        assert_eq!(r.qp.method, QpMethod::SparseActiveSet, "{name}");
        println!(
            "{name}: {} iterations, {} QP fallbacks",
            r.iterations, r.qp.fallbacks
        );
    }
}
