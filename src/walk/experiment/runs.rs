//! What the experiments with several runs share: one run's row of figures,
//! its files in a subdirectory (logs at a lower rate), SVG files and a bar
//! chart.
use super::base_metrics;
use crate::gait::Primitive;
use crate::model::Model;
use crate::sim::simulation::{Progress, Recording};
use crate::walk::error::WalkError;
use crate::walk::output::write_walk;
use crate::walk::run::{run_walk, WalkResult, WalkSpec};
use serde_json::{json, Value};
use std::path::Path;

/// Scene text for the runs written into subdirectories: `log.csv` at
/// 100 Hz (a tenth of the main run's), so that tens of runs stay small.
pub const SUBRUN_LOG: &str = "\n[log]\nrate_hz = 100.0\n";

/// The figures of one run, for a table row: `base_metrics` and the CoT,
/// touchdowns, tracking error and pitch.
pub fn run_row(r: &WalkResult) -> Value {
    let m = &r.metrics;
    let cot = m.cot;
    let mut row = base_metrics(r);
    if let Some(o) = row.as_object_mut() {
        o.insert("touchdowns".into(), json!(m.touchdowns));
        o.insert("com_error_rms_m".into(), json!(m.com_error_rms_m));
        o.insert("max_pitch_rad".into(), json!(m.max_pitch_rad));
        // No CoT (a fall before the first step) is an absent field, not a
        // null: a null marks a non-finite number (`mark_non_finite`).
        if let Some(c) = cot {
            o.insert("cot_link".into(), json!(c.cot_link));
            o.insert("cot_mech".into(), json!(c.cot_mech));
            o.insert("cot_elec".into(), json!(c.cot_elec));
        }
    }
    row
}

/// The run-and-write sequence every experiment's main run shares: `spec`
/// with step adaptation on or off, walked with the log in memory, its files
/// written to `dir`.
pub fn walk_into(
    model: &Model,
    p: &Primitive,
    mut spec: WalkSpec,
    adaptation: bool,
    dir: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<WalkResult, WalkError> {
    spec.walk.set_adaptation(adaptation);
    let mut r = run_walk(model, p, &spec, Recording::Memory, progress)?;
    write_walk(&mut r, dir)?;
    Ok(r)
}

/// [`walk_into`] for a run of several: its files and `metrics.json` in
/// `dir/sub` (logs at [`SUBRUN_LOG`]'s rate); returns the run and its row.
pub fn walk_into_sub(
    model: &Model,
    p: &Primitive,
    mut spec: WalkSpec,
    adaptation: bool,
    dir: &Path,
    sub: &str,
) -> Result<(WalkResult, Value), WalkError> {
    spec.scene_toml.push_str(SUBRUN_LOG);
    spec.walk.set_adaptation(adaptation);
    let mut r = run_walk(model, p, &spec, Recording::Memory, &mut |_| {})?;
    let row = write_run(&mut r, dir, sub)?;
    Ok((r, row))
}

/// Writes `svg` (or the plotting error) to `dir/name`.
pub fn write_svg(dir: &Path, name: &str, svg: Result<String, String>) -> Result<(), WalkError> {
    let p = dir.join(name);
    let err = |reason: String| WalkError::File {
        file: p.display().to_string(),
        reason,
    };
    let svg = svg.map_err(err)?;
    std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    crate::util::write_atomic(&p, svg.as_bytes()).map_err(|e| err(e.to_string()))
}

/// Writes a run's files into `dir/sub` and its `metrics.json` there; returns its row.
pub fn write_run(r: &mut WalkResult, dir: &Path, sub: &str) -> Result<Value, WalkError> {
    let d = dir.join(sub);
    write_walk(r, &d)?;
    let row = run_row(r);
    let p = d.join("metrics.json");
    let text = serde_json::to_string_pretty(&row).map_err(|e| WalkError::File {
        file: p.display().to_string(),
        reason: e.to_string(),
    })?;
    crate::util::write_atomic(&p, text.as_bytes()).map_err(|e| WalkError::File {
        file: p.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(row)
}

/// One bar of [`bars_svg`]: label, value, and which of two colours.
pub type Bar = (String, f64, bool);

/// A bar chart (blue bars for `true`, red for `false`), value written above each.
pub fn bars_svg(title: &str, bars: &[Bar]) -> Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 360)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let top = bars
            .iter()
            .map(|b| b.1)
            .filter(|v| v.is_finite())
            .fold(1e-9_f64, f64::max);
        let n = bars.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n as f64, 0.0..top * 1.15)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (label, v, blue)) in bars.iter().enumerate() {
            let v = if v.is_finite() { *v } else { 0.0 };
            let c = if *blue { BLUE } else { RED };
            let x = i as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x + 0.15, 0.0), (x + 0.85, v)],
                    c.filled(),
                )))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{label}: {v:.3}"),
                    (x + 0.1, v + top * 0.04),
                    ("sans-serif", 11),
                )))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
