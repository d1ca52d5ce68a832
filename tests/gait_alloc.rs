//! The gait NLP's callbacks (values, cost, gradient, both Jacobians) allocate
//! nothing after construction: counted on the calling thread, after one
//! warm-up pass, at iterates that miss the caches; on rayon's pool, where
//! the grid sweeps run in parallel, on none of the pool's threads either.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::bench::gait::OcpEval;
use seawalk::gait::{GaitOcp, GaitSettings};
use seawalk::model::Model;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// A small OCP (40 grid points: enough for the parallel sweep's two parts).
fn small() -> GaitSettings {
    GaitSettings {
        trunk_coeffs: 12,
        swing_coeffs: 12,
        grid_dt: 0.02,
        ..GaitSettings::default()
    }
}

#[test]
fn callbacks_allocate_nothing_after_construction() {
    let model = Model::bundled();
    let mut ocp = GaitOcp::new(&model, small(), None).unwrap();
    let mut e = OcpEval::new(&mut ocp);
    let pass = |ocp: &mut GaitOcp, e: &mut OcpEval| {
        let mut acc = 0.0;
        for k in 0..3 {
            e.z[k] += 1e-6;
            acc += e.eval(ocp);
            acc += e.g[0] + e.grad[0] + e.jac[0] + e.jr[0];
        }
        std::hint::black_box(acc);
    };
    pass(&mut ocp, &mut e);
    let before = thread_allocations();
    pass(&mut ocp, &mut e);
    assert_eq!(thread_allocations() - before, 0);
    assert!(e.jac.iter().any(|v| *v != 0.0) && e.jr.iter().all(|v| v.is_finite()));
}

/// On rayon's pool the sweeps split the grid over the pool's threads
/// (`optimize` runs the SQP there): the same values and Jacobians as on
/// one thread, bit for bit, and no thread of the pool allocates either.
#[test]
fn parallel_sweeps_match_one_thread_and_allocate_nothing() {
    let model = Model::bundled();
    let mut ocp = GaitOcp::new(&model, small(), None).unwrap();
    let mut serial = OcpEval::new(&mut ocp);
    serial.z[1] += 1e-6;
    let f = serial.eval(&mut ocp);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut par = OcpEval::new(&mut ocp);
    par.z.copy_from_slice(&serial.z);
    par.z[2] += 1e-6;
    // Fill the caches elsewhere first, so the next call sweeps again.
    pool.install(|| par.eval(&mut ocp));
    par.z.copy_from_slice(&serial.z);
    let pool_allocations = || pool.broadcast(|_| thread_allocations()).iter().sum::<u64>();
    let before = pool_allocations();
    let f_par = pool.install(|| par.eval(&mut ocp));
    assert_eq!(pool_allocations() - before, 0);
    assert_eq!(f.to_bits(), f_par.to_bits());
    for (a, b) in [
        (&serial.g, &par.g),
        (&serial.grad, &par.grad),
        (&serial.jac, &par.jac),
        (&serial.jr, &par.jr),
    ] {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

/// The exact-curvature Hessian (the compiled per-phase second-order
/// kernels, `HessianModel::Exact`) allocates nothing after its first call,
/// and it is the curvature, not Gauss-Newton, that was evaluated.
#[test]
fn the_exact_curvature_hessian_allocates_nothing() {
    use seawalk::gait::HessianModel;
    use seawalk::sqp::Problem;
    let model = Model::bundled();
    let at = |hessian| {
        let ocp = GaitOcp::new(&model, GaitSettings { hessian, ..small() }, None).unwrap();
        let mut z = vec![0.0; ocp.n()];
        ocp.initial_point(&mut z);
        let lambda: Vec<f64> = (0..ocp.m()).map(|i| 1e-3 * (i % 7) as f64).collect();
        let h = vec![0.0; ocp.hessian_pattern().nnz()];
        (ocp, z, lambda, h)
    };
    let (mut ocp, mut z, lambda, mut h) = at(HessianModel::Exact);
    ocp.hessian(&z, 1.0, &lambda, &mut h);
    z[0] += 1e-6;
    let before = thread_allocations();
    ocp.hessian(&z, 1.0, &lambda, &mut h);
    assert_eq!(thread_allocations() - before, 0);
    let (mut gn, _, _, mut h_gn) = at(HessianModel::GaussNewton);
    gn.hessian(&z, 1.0, &lambda, &mut h_gn);
    let diff = h
        .iter()
        .zip(&h_gn)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(diff > 0.0 && h.iter().all(|v| v.is_finite()), "{diff}");
}

/// A whole exact-curvature solve of the SQP allocates nothing the second
/// time: the iterations after setup, on the calling thread. The default
/// OCP, not the small one: with n = 165 it takes the SQP's sparse path
/// (inertia correction, repeated second-order corrections) and the dense
/// active-set QP, as `seawalk optimize` does; the small OCP has fewer than
/// the sparse path's 40 variables, and on the dense path its QPs go to
/// clarabel (whose timer map allocates once per QP, `tests/sqp_alloc.rs`).
#[test]
fn an_exact_curvature_solve_allocates_nothing_after_setup() {
    use seawalk::gait::sqp_settings;
    use seawalk::sqp::{QpMethod, Solver};
    let model = Model::bundled();
    let s = GaitSettings::default().with_exact_curvature();
    let ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
    let mut solver = Solver::new(ocp, sqp_settings(&s, false)).unwrap();
    let first = solver.solve().clone();
    assert!(first.status.is_solved(), "{:?}", first.status);
    // Gauss-Newton again until the step is small, as in the first solve
    // (what `StepSolver` does before each solve).
    solver.problem_mut().reset_curvature();
    let before = thread_allocations();
    let r = solver.solve();
    let allocations = thread_allocations() - before;
    assert!(
        r.status.is_solved(),
        "{:?}, {allocations} allocations",
        r.status
    );
    // The curvature came on (the step fell to 1e-2), so exact iterations ran.
    assert!(r.iterations > 3, "{} iterations", r.iterations);
    assert_eq!(r.qp.method, QpMethod::DenseActiveSet);
    assert_eq!(allocations, 0, "over {} iterations", r.iterations);
}
