//! The one statistics helper of every benchmark: median, 99th percentile and
//! minimum of a set of timings, and the timing loop that produces them.
//!
//! Every `seawalk bench ...` reports the median (robust against the noise of
//! a shared host) and, where the tail matters (a control tick), the p99.
use serde::Serialize;
use std::time::Instant;

/// Order statistics of a sample (same unit as the input).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Number of values.
    pub n: usize,
    /// Median: the middle value, or the mean of the two middle values.
    pub median: f64,
    /// 99th percentile, nearest rank (`ceil(0.99 n)`-th smallest value).
    pub p99: f64,
    /// Smallest value.
    pub min: f64,
}

impl Stats {
    /// Statistics of `values` (sorted in place). `None` when empty or when
    /// a value is not finite (a timing that failed must not average away).
    pub fn of(values: &mut [f64]) -> Option<Stats> {
        if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            0.5 * (values[n / 2 - 1] + values[n / 2])
        };
        Some(Stats {
            n,
            median,
            p99: percentile_sorted(values, 0.99),
            min: values[0],
        })
    }
}

/// Median of `values` (sorted in place); NaN when empty or when a value is
/// not finite, so a failed timing shows in the output instead of vanishing.
pub fn median(values: &mut [f64]) -> f64 {
    Stats::of(values).map_or(f64::NAN, |s| s.median)
}

/// Nearest-rank percentile `q` in (0, 1] of sorted, non-empty `sorted`.
fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Time `f` by repeats: `warmup` untimed repeats, then `repeats` timed ones,
/// each calling `f(k)` for `k in 0..calls`; returns the statistics of the
/// mean time per call of each timed repeat [ns]. Every benchmark that times
/// two implementations against each other uses this for both, so they are
/// warmed up and repeated alike.
pub fn time_per_call_ns(
    warmup: usize,
    repeats: usize,
    calls: usize,
    mut f: impl FnMut(usize),
) -> Stats {
    let calls = calls.max(1);
    let mut per = Vec::with_capacity(repeats.max(1));
    for r in 0..warmup + repeats.max(1) {
        let t0 = Instant::now();
        for k in 0..calls {
            f(k);
        }
        let dt = t0.elapsed().as_secs_f64() * 1e9 / calls as f64;
        if r >= warmup {
            per.push(dt);
        }
    }
    Stats::of(&mut per).expect("at least one finite timing")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odd_even_and_percentile() {
        let mut odd = [5.0, 1.0, 3.0];
        let s = Stats::of(&mut odd).unwrap();
        assert_eq!((s.n, s.median, s.min, s.p99), (3, 3.0, 1.0, 5.0));
        let mut even = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(Stats::of(&mut even).unwrap().median, 2.5);
        // 1..=200: the 198th value is the nearest-rank p99.
        let mut v: Vec<f64> = (1..=200).rev().map(f64::from).collect();
        let s = Stats::of(&mut v).unwrap();
        assert_eq!((s.p99, s.min, s.median), (198.0, 1.0, 100.5));
    }

    #[test]
    fn empty_or_non_finite_is_none() {
        assert!(Stats::of(&mut []).is_none());
        assert!(Stats::of(&mut [1.0, f64::NAN]).is_none());
    }

    #[test]
    fn timing_loop_calls_every_index_of_every_repeat() {
        let mut seen = vec![0usize; 4];
        let s = time_per_call_ns(2, 3, 4, |k| seen[k] += 1);
        assert_eq!(seen, vec![5; 4]);
        assert_eq!(s.n, 3);
        assert!(s.min <= s.median && s.median <= s.p99);
    }
}
