//! The control tick allocates nothing: this test binary installs the
//! counting allocator and runs the benchmark loop (one test only, so no
//! other test thread allocates meanwhile).
use seawalk::bench::alloc_counter::{installed, CountingAlloc};
use seawalk::bench::control as bench;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn control_tick_does_not_allocate() {
    assert!(installed());
    let b = bench::run(2000).unwrap();
    assert_eq!(b.allocations_per_tick, Some(0.0));
    assert!(b.tick_median_us > 0.0 && b.tick_p99_us >= b.tick_median_us);
    assert!(b.qp_max_abs_diff < 1e-5, "{}", b.qp_max_abs_diff);
}
