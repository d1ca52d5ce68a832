//! The gait NLP's callbacks (values, cost, gradient, both Jacobians) allocate
//! nothing after construction: counted on the calling thread, after one
//! warm-up pass, at iterates that miss the caches.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::bench::gait::OcpEval;
use seawalk::gait::{GaitOcp, GaitSettings};
use seawalk::model::Model;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn callbacks_allocate_nothing_after_construction() {
    let model = Model::bundled();
    let s = GaitSettings {
        trunk_coeffs: 12,
        swing_coeffs: 12,
        grid_dt: 0.02,
        ..GaitSettings::default()
    };
    let mut ocp = GaitOcp::new(&model, s, None).unwrap();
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
