//! The SQP iteration loop allocates nothing after setup. A counting global
//! allocator records every heap allocation during a whole `solve`; each one
//! is attributed by its backtrace, and only clarabel's own (its timer map,
//! outside our control) are tolerated.
use seawalk::sqp::{find_generated, GeneratedProblem, HessianMode, Solver, SqpSettings, SqpStatus};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static ARMED: AtomicBool = AtomicBool::new(false);
static OURS: AtomicUsize = AtomicUsize::new(0);
static CLARABEL: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static INSIDE: Cell<bool> = const { Cell::new(false) };
}

fn record() {
    if !ARMED.load(Ordering::Relaxed) {
        return;
    }
    INSIDE.with(|inside| {
        if inside.replace(true) {
            return; // allocation made while attributing another one
        }
        let bt = std::backtrace::Backtrace::force_capture().to_string();
        if bt.contains("clarabel::") {
            CLARABEL.fetch_add(1, Ordering::Relaxed);
        } else {
            OURS.fetch_add(1, Ordering::Relaxed);
            eprintln!("allocation outside clarabel:\n{bt}");
        }
        inside.set(false);
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        record();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        record();
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn solve_allocates_nothing_after_setup() {
    let cases = [
        ("hs071", HessianMode::Exact),
        ("hs071", HessianMode::Bfgs),
        ("hs043", HessianMode::Exact),
        ("hs020", HessianMode::Bfgs),
    ];
    for (name, mode) in cases {
        let d = find_generated(name).expect("generated problem");
        let set = SqpSettings::default().hessian(mode).record_history(true);
        let mut s = Solver::new(GeneratedProblem::new(d), set).unwrap();
        assert!(s.solve().status.is_solved());
        OURS.store(0, Ordering::Relaxed);
        ARMED.store(true, Ordering::Relaxed);
        let st = s.solve().status;
        ARMED.store(false, Ordering::Relaxed);
        assert!(st.is_solved() && st != SqpStatus::Unsolved);
        let n = OURS.load(Ordering::Relaxed);
        assert_eq!(
            n, 0,
            "{name} {mode:?}: {n} allocations outside clarabel inside solve()"
        );
    }
    println!(
        "clarabel allocations tolerated: {}",
        CLARABEL.load(Ordering::Relaxed)
    );
}
