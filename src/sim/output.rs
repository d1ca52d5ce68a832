//! Result files of a run: `log.csv`, `extra.csv` (streamed during the run,
//! or written from memory), `summary.json`, and optionally `animation.html`
//! and `summary.svg`. The command line writes them into a staging
//! directory that replaces `--out` only at the end
//! ([`crate::util::out_dir::OutDir`]).
use super::simulation::{Outcome, Recording, Simulation};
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
    std::fs::write(&path, bytes).map_err(|e| OutputError {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    out.push(path);
    Ok(())
}

/// The first non-finite number among the summary's numbers, by name: an
/// overflow is an error, never a `null` in the JSON.
fn non_finite(o: &Outcome, wall_s: f64) -> Option<String> {
    let scalars = [
        ("duration_s", o.duration_s),
        ("wall_time_s", wall_s),
        ("max_penetration_m", o.max_penetration_m),
        ("max_joint_limit_excess_rad", o.max_joint_limit_excess_rad),
        ("min_hip_height_m", o.min_hip_height_m),
        ("max_foot_slip_m", o.max_foot_slip_m),
        ("max_com_excursion_m", o.max_com_excursion_m),
        ("motor_work_j", o.motor_work_j),
        ("link_positive_work_j", o.link_positive_work_j),
    ];
    let vectors: [(&str, &[f64]); 4] = [
        ("hip_displacement_m", &o.hip_displacement_m),
        ("energy_start_end_j", &o.energy_j),
        ("seesaw_angles_rad", &o.seesaw_angles_rad),
        ("final_y", &o.final_y),
    ];
    scalars
        .iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(n, v)| format!("{n} = {v}"))
        .or_else(|| {
            vectors.iter().find_map(|(n, v)| {
                v.iter()
                    .position(|x| !x.is_finite())
                    .map(|i| format!("{n}[{i}] = {}", v[i]))
            })
        })
}

/// `summary.json` of a run.
pub fn summary_json(
    sim: &Simulation,
    outcome: &Outcome,
    wall_s: f64,
) -> Result<serde_json::Value, OutputError> {
    if let Some(what) = non_finite(outcome, wall_s) {
        return Err(OutputError {
            file: "summary.json".into(),
            reason: format!("non-finite result {what} (the run overflowed)"),
        });
    }
    let realtime = outcome.duration_s / wall_s.max(1e-9);
    Ok(serde_json::json!({
        "status": outcome.status.label(),
        "fell": outcome.fell(),
        "reason": outcome.status.reason(),
        "end": outcome.status,
        "duration_s": outcome.duration_s,
        "requested_duration_s": outcome.requested_duration_s,
        "scene": sim.scene().file,
        "provenance": sim.model().provenance(),
        "controller": outcome.controller,
        "controller_spec": sim.scene().controller,
        "sim": sim.scene().sim,
        "contact": sim.scene().contact,
        "steps": outcome.steps,
        "controller_ticks": outcome.ticks,
        "wall_time_s": wall_s,
        "realtime_factor": realtime,
        "max_penetration_m": outcome.max_penetration_m,
        "max_joint_limit_excess_rad": outcome.max_joint_limit_excess_rad,
        "min_hip_height_m": outcome.min_hip_height_m,
        "hip_displacement_m": outcome.hip_displacement_m,
        "max_foot_slip_m": outcome.max_foot_slip_m,
        "max_com_excursion_m": outcome.max_com_excursion_m,
        "motor_work_j": outcome.motor_work_j,
        "link_positive_work_j": outcome.link_positive_work_j,
        "energy_start_end_j": outcome.energy_j,
        "seesaw_angles_rad": outcome.seesaw_angles_rad,
        "final_y": outcome.final_y,
        "log_rows": outcome.log_rows,
    }))
}

/// Writes every result of `sim` (after [`Simulation::run`]) into `dir`:
/// flushes streamed logs or writes the in-memory ones, then the summary,
/// plot and animation. Returns the files written.
pub fn write_outputs(
    sim: &mut Simulation,
    outcome: &Outcome,
    wall_s: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError {
        file: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut files = Vec::new();
    match sim.recording() {
        Recording::Memory => {
            let digits = sim.log_digits();
            let log = sim.log.to_csv_with(digits);
            write(dir.join("log.csv"), log.as_bytes(), &mut files)?;
            let extra = sim.extra.to_csv_with(digits);
            write(dir.join("extra.csv"), extra.as_bytes(), &mut files)?;
        }
        Recording::Stream(_) => {
            files.extend(sim.finish_streams().map_err(|e| OutputError {
                file: dir.display().to_string(),
                reason: e.to_string(),
            })?);
        }
        Recording::Off => {}
    }
    let summary = summary_json(sim, outcome, wall_s)?;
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
