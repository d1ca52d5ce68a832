//! CPU-time clocks for benchmarks and per-phase timing: the work done,
//! whatever the load on the machine did to the wall time.

/// Which CPU time to read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CpuClock {
    /// The calling thread only.
    Thread,
    /// The whole process: every thread, user + system.
    Process,
}

impl CpuClock {
    /// CPU time consumed so far [s] (NaN where the clock is unavailable, so
    /// a difference of two readings is NaN rather than a made-up number).
    pub fn now_s(self) -> f64 {
        let id = match self {
            CpuClock::Thread => libc::CLOCK_THREAD_CPUTIME_ID,
            CpuClock::Process => libc::CLOCK_PROCESS_CPUTIME_ID,
        };
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        let rc = unsafe { libc::clock_gettime(id, &mut ts) };
        if rc == 0 {
            ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
        } else {
            f64::NAN
        }
    }
}
