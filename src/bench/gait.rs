//! `seawalk bench gait`: the 0.14 m primitive (0.175 m/s) solved cold (from
//! the default guess) and warm (from the 0.12 m solution), with the peak
//! resident memory of the process.
//!
//! Not yet measured here: Ipopt on the identical NLP (the baseline);
//! `ipopt_s` is reported as absent rather than invented.
use crate::gait::{optimize, GaitError, GaitSettings};
use crate::model::Model;
use serde::Serialize;

/// Goal for the cold solve [s].
pub const GOAL_COLD_S: f64 = 1.0;
/// Goal for the warm solve [s].
pub const GOAL_WARM_S: f64 = 0.1;

/// Result of the benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct GaitBench {
    /// Cold solve of the 0.14 m step [s].
    pub ours_cold_s: f64,
    /// Warm solve of the 0.14 m step from the 0.12 m solution [s].
    pub ours_warm_s: f64,
    /// Cold solve of the 0.12 m step (the warm start's source) [s].
    pub ours_012_s: f64,
    /// Cost of the cold and the warm 0.14 m solutions on the 1 ms grid [Nm^2 s].
    pub cost_ours: f64,
    /// Cost of the warm solution [Nm^2 s].
    pub cost_ours_warm: f64,
    /// Status of the cold and the warm solve.
    pub status: [String; 2],
    /// SQP iterations of the cold and the warm solve.
    pub iterations: [usize; 2],
    /// Scaled KKT error of the cold and the warm solve.
    pub kkt: [f64; 2],
    /// Ipopt on the identical NLP: not measured yet.
    pub ipopt_s: Option<f64>,
    /// Ipopt's cost: not measured yet.
    pub cost_ipopt: Option<f64>,
    /// `ipopt_s / ours_cold_s`: not available without Ipopt.
    pub ratio_ipopt_over_ours: Option<f64>,
    /// Peak resident set size of this process [MB].
    pub peak_rss_mb: f64,
}

/// Peak resident set size of this process [MB] (Linux `VmHWM`; 0 elsewhere).
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(0.0)
}

/// Runs the benchmark; `progress` is told what is being solved.
pub fn run(model: &Model, mut progress: impl FnMut(&str)) -> Result<GaitBench, GaitError> {
    let at = |l: f64| GaitSettings {
        step_length: l,
        ..GaitSettings::default()
    };
    progress("0.14 m cold");
    let (cold, _) = optimize(model, &at(0.14), None, false)?;
    progress("0.12 m cold (warm-start source)");
    let (p012, _) = optimize(model, &at(0.12), None, false)?;
    let curves = crate::gait::Curves::new(&at(0.14))?;
    let z = p012.free_vector(&curves)?;
    progress("0.14 m warm");
    let (warm, _) = optimize(model, &at(0.14), Some(z), false)?;
    Ok(GaitBench {
        ours_cold_s: cold.solve_time_s,
        ours_warm_s: warm.solve_time_s,
        ours_012_s: p012.solve_time_s,
        cost_ours: cold.cost,
        cost_ours_warm: warm.cost,
        status: [format!("{:?}", cold.status), format!("{:?}", warm.status)],
        iterations: [cold.iterations, warm.iterations],
        kkt: [cold.kkt, warm.kkt],
        ipopt_s: None,
        cost_ipopt: None,
        ratio_ipopt_over_ours: None,
        peak_rss_mb: peak_rss_mb(),
    })
}
