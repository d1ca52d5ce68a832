//! Result files of a run, each written atomically: `log.csv`,
//! `extra.csv`, `summary.json`, and optionally `animation.html` and
//! `summary.svg`.
use super::simulation::{Outcome, Simulation};
use crate::util::write_atomic;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A result file could not be written.
#[derive(Debug, Error)]
#[error("{file}: {reason}")]
pub struct OutputError {
    /// The file.
    pub file: String,
    /// Why.
    pub reason: String,
}

fn write(path: PathBuf, bytes: &[u8], out: &mut Vec<PathBuf>) -> Result<(), OutputError> {
    write_atomic(&path, bytes).map_err(|e| OutputError {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    out.push(path);
    Ok(())
}

/// Writes every result of `sim` (after [`Simulation::run`]) into `dir`;
/// returns the files written.
pub fn write_outputs(
    sim: &Simulation,
    outcome: &Outcome,
    wall_s: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    let mut files = Vec::new();
    write(dir.join("log.csv"), sim.log.to_csv().as_bytes(), &mut files)?;
    write(
        dir.join("extra.csv"),
        sim.extra.to_csv().as_bytes(),
        &mut files,
    )?;
    let summary = serde_json::json!({
        "status": outcome.status,
        "fell": outcome.fell,
        "duration_s": outcome.duration_s,
        "reason": outcome.reason,
        "requested_duration_s": outcome.requested_duration_s,
        "scene": sim.scene().file,
        "controller": outcome.controller,
        "sim": sim.scene().sim,
        "contact": sim.scene().contact,
        "steps": outcome.steps,
        "controller_ticks": outcome.ticks,
        "wall_time_s": wall_s,
        "realtime_factor": if wall_s > 0.0 { outcome.duration_s / wall_s } else { f64::INFINITY },
        "max_penetration_m": outcome.max_penetration_m,
        "min_hip_height_m": outcome.min_hip_height_m,
        "hip_displacement_m": outcome.hip_displacement_m,
        "max_foot_slip_m": outcome.max_foot_slip_m,
        "motor_work_j": outcome.motor_work_j,
        "link_positive_work_j": outcome.link_positive_work_j,
        "energy_start_end_j": outcome.energy_j,
        "seesaw_angles_rad": outcome.seesaw_angles_rad,
        "final_y": outcome.final_y,
        "log_rows": sim.log.rows(),
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| OutputError {
        file: "summary.json".into(),
        reason: e.to_string(),
    })?;
    write(dir.join("summary.json"), text.as_bytes(), &mut files)?;
    if sim.scene().log.animation {
        let html = super::anim::animation_html(sim);
        write(dir.join("animation.html"), html.as_bytes(), &mut files)?;
    }
    if sim.scene().log.plot {
        let svg = super::plot::summary_svg(sim).map_err(|reason| OutputError {
            file: "summary.svg".into(),
            reason,
        })?;
        write(dir.join("summary.svg"), svg.as_bytes(), &mut files)?;
    }
    Ok(files)
}
