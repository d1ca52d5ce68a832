//! The SQP iteration loop allocates nothing after setup. A counting global
//! allocator records every heap allocation during a whole `solve`; each one
//! is attributed by its backtrace, and only clarabel's own (its timer map,
//! outside our control) are tolerated. Only the armed thread counts: the
//! solve is single-threaded, and the test harness's main thread allocates
//! concurrently (its map of running tests), which made a global switch
//! fail about one run in two.
use seawalk::sqp::{find_generated, GeneratedProblem, HessianMode, Solver, SqpSettings, SqpStatus};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static OURS: AtomicUsize = AtomicUsize::new(0);
static CLARABEL: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static INSIDE: Cell<bool> = const { Cell::new(false) };
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

/// Count this thread's allocations from now on (`true`) or stop (`false`).
fn arm(on: bool) {
    ARMED.with(|a| a.set(on));
}

fn record() {
    // `try_with`: an allocation during thread teardown is not ours.
    if !ARMED.try_with(Cell::get).unwrap_or(false) {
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

/// Allowed clarabel allocations per QP solve (measured: 1, its timer map).
const CLARABEL_PER_QP: usize = 2;

/// The bound can fail: setting up one clarabel solver for a 4-variable QP
/// (what a solver rebuilt every iteration would cost per QP) exceeds it.
/// Called from the one test of this file (the counters are global).
fn a_rebuilt_clarabel_solver_exceeds_the_bound() {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
    let p = CscMatrix::new(4, 4, vec![0, 1, 2, 3, 4], vec![0, 1, 2, 3], vec![1.0; 4]);
    let a = CscMatrix::new(1, 4, vec![0, 1, 2, 3, 4], vec![0; 4], vec![1.0; 4]);
    let cones = [SupportedConeT::NonnegativeConeT(1)];
    let set = DefaultSettings::<f64> {
        verbose: false,
        ..DefaultSettings::default()
    };
    CLARABEL.store(0, Ordering::Relaxed);
    arm(true);
    let mut s = DefaultSolver::new(&p, &[1.0; 4], &a, &[1.0], &cones, set).unwrap();
    s.solve();
    arm(false);
    let c = CLARABEL.load(Ordering::Relaxed);
    assert!(
        c > CLARABEL_PER_QP,
        "setup + solve allocated only {c} times"
    );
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
        ("hs071", HessianMode::Lbfgs),
        // The sparse L-BFGS path: low-rank KKT slots of the sparse active set.
        ("hanging_chain_n30", HessianMode::Lbfgs),
    ];
    for (name, mode) in cases {
        let d = find_generated(name).expect("generated problem");
        let set = SqpSettings::default().hessian(mode).record_history(true);
        let mut s = Solver::new(GeneratedProblem::new(d), set).unwrap();
        assert!(s.solve().status.is_solved());
        OURS.store(0, Ordering::Relaxed);
        CLARABEL.store(0, Ordering::Relaxed);
        arm(true);
        let st = s.solve().status;
        arm(false);
        // clarabel's solve allocates a few timer-map entries; a clarabel
        // solver rebuilt per QP (setup: matrices, KKT, factorisation)
        // allocates hundreds of times per QP and fails this bound.
        let qps = s.result().timings.qp_solves.max(1) as usize;
        let c = CLARABEL.load(Ordering::Relaxed);
        println!("{name} {mode:?}: clarabel allocations {c} over {qps} QP solves");
        assert!(
            c <= CLARABEL_PER_QP * qps,
            "{name} {mode:?}: clarabel allocated {c} times over {qps} QP solves"
        );
        assert!(st.is_solved() && st != SqpStatus::Unsolved);
        let n = OURS.load(Ordering::Relaxed);
        assert_eq!(
            n, 0,
            "{name} {mode:?}: {n} allocations outside clarabel inside solve()"
        );
    }
    a_rebuilt_clarabel_solver_exceeds_the_bound();
}
