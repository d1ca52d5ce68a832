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
