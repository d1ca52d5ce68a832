//! The gait NLP's callbacks (values, cost, gradient, both Jacobians) allocate
//! nothing after construction: counted on the calling thread, after one
//! warm-up pass, at iterates that miss the caches.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::gait::{GaitOcp, GaitSettings};
use seawalk::model::Model;
use seawalk::sqp::Problem;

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
    let (n, m) = (ocp.n(), ocp.m());
    let (jp, rp) = (ocp.jacobian_pattern(), ocp.residual_jacobian_pattern());
    let mut z = vec![0.0; n];
    ocp.initial_point(&mut z);
    let (mut g, mut grad) = (vec![0.0; m], vec![0.0; n]);
    let (mut jac, mut jr) = (vec![0.0; jp.nnz()], vec![0.0; rp.nnz()]);
    let mut pass = |ocp: &mut GaitOcp, z: &mut [f64]| {
        let mut acc = 0.0;
        for k in 0..3 {
            z[k] += 1e-6;
            acc += ocp.objective(z);
            ocp.constraints(z, &mut g);
            ocp.gradient(z, &mut grad);
            ocp.jacobian(z, &mut jac);
            ocp.residual_jacobian(z, &mut jr);
            acc += g[0] + grad[0] + jac[0] + jr[0];
        }
        std::hint::black_box(acc);
    };
    pass(&mut ocp, &mut z);
    let before = thread_allocations();
    pass(&mut ocp, &mut z);
    assert_eq!(thread_allocations() - before, 0);
    assert!(jac.iter().any(|v| *v != 0.0) && jr.iter().all(|v| v.is_finite()));
}
