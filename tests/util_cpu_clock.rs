//! The CPU-time clocks: the thread clock counts only the calling thread,
//! the process clock every thread.
use seawalk::util::cpu_clock::CpuClock;

/// Spins until this thread has used `s` seconds of CPU.
fn spin(s: f64) -> u64 {
    let t0 = CpuClock::Thread.now_s();
    let mut x = 1u64;
    while CpuClock::Thread.now_s() - t0 < s {
        for _ in 0..1000 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
    }
    x
}

#[test]
fn thread_clock_counts_this_thread_and_process_clock_all_threads() {
    let (th0, pr0) = (CpuClock::Thread.now_s(), CpuClock::Process.now_s());
    assert!(th0.is_finite() && pr0.is_finite());
    // Another thread does the work; this one only waits for it.
    let worker = std::thread::spawn(|| spin(0.05));
    std::hint::black_box(worker.join().unwrap());
    let (th1, pr1) = (CpuClock::Thread.now_s(), CpuClock::Process.now_s());
    assert!(
        pr1 - pr0 >= 0.05,
        "process clock missed the worker: {}",
        pr1 - pr0
    );
    assert!(th1 >= th0);
    assert!(
        th1 - th0 < 0.5 * (pr1 - pr0),
        "thread clock counted the worker"
    );
    // This thread's own work shows on both.
    std::hint::black_box(spin(0.02));
    assert!(CpuClock::Thread.now_s() - th1 >= 0.02);
    assert!(CpuClock::Process.now_s() - pr1 >= 0.02);
}
