//! Benchmark plumbing shared by `seawalk bench ...`: timing loops and the
//! external baselines (Pinocchio C++, Ipopt through CasADi) built or called
//! in the same run.
pub mod external;
pub mod model;

/// Median over `repeats` of the mean time per call [ns] of `f` called `n`
/// times per repeat (one warm-up repeat first).
pub fn time_per_call_ns(repeats: usize, n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut per = Vec::with_capacity(repeats);
    for r in 0..=repeats {
        let t0 = std::time::Instant::now();
        for k in 0..n {
            f(k);
        }
        let dt = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
        if r > 0 {
            per.push(dt);
        }
    }
    per.sort_by(|a, b| a.total_cmp(b));
    per[per.len() / 2]
}
