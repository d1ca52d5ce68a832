//! Files of a walk: the simulator's outputs (`log.csv`, `extra.csv`,
//! `summary.json`, `summary.svg`, `animation.html`), the controller's trace
//! (`walk.csv`), the touchdowns (`footholds.csv`) and the walking plots
//! (`com.svg`: planned vs measured CoM and trunk pitch; `footholds.svg`:
//! planned, targeted and measured footholds, Fig. 7; `fig8.svg`: the
//! start from standing, Fig. 8).
use super::error::WalkError;
use super::run::WalkResult;
use crate::sim::output::write_outputs;
use crate::util::plot::{labelled_lines, padded_range};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

fn file_err(p: &Path, e: impl std::fmt::Display) -> WalkError {
    WalkError::File {
        file: p.display().to_string(),
        reason: e.to_string(),
    }
}

fn write(p: PathBuf, text: &str, files: &mut Vec<PathBuf>) -> Result<(), WalkError> {
    crate::util::write_atomic(&p, text.as_bytes()).map_err(|e| file_err(&p, e))?;
    files.push(p);
    Ok(())
}

/// Writes every file of `r` into `dir` (created if needed); returns them.
pub fn write_walk(r: &mut WalkResult, dir: &Path) -> Result<Vec<PathBuf>, WalkError> {
    std::fs::create_dir_all(dir).map_err(|e| file_err(dir, e))?;
    let mut files = write_outputs(&mut r.sim, &r.outcome, r.metrics.wall_s, dir).map_err(|e| {
        WalkError::File {
            file: dir.display().to_string(),
            reason: e.to_string(),
        }
    })?;
    let mut csv = String::from(
        "t,phase,step,com_x_desired,com_z_desired,com_x,com_z,com_vx,pitch_desired,pitch,adjust_x\n",
    );
    for t in &r.record.trace {
        let phase = serde_json::to_value(t.phase)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        csv += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            t.t,
            phase,
            t.step,
            t.com_desired[0],
            t.com_desired[1],
            t.com_measured[0],
            t.com_measured[1],
            t.com_vx,
            t.pitch[0],
            t.pitch[1],
            t.adjust_x
        );
    }
    write(dir.join("walk.csv"), &csv, &mut files)?;
    let mut fh = String::from("t,step,foot,planned_x,target_x,measured_x,com_x,com_vx\n");
    for d in &r.record.touchdowns {
        fh += &format!(
            "{},{},{},{},{},{},{},{}\n",
            d.t,
            d.step,
            if d.foot.index() == 0 { "left" } else { "right" },
            d.planned_x,
            d.target_x,
            d.measured_x,
            d.com[0],
            d.com[1]
        );
    }
    write(dir.join("footholds.csv"), &fh, &mut files)?;
    let svg = com_svg(r).map_err(|e| file_err(&dir.join("com.svg"), e))?;
    write(dir.join("com.svg"), &svg, &mut files)?;
    let svg = footholds_svg(r).map_err(|e| file_err(&dir.join("footholds.svg"), e))?;
    write(dir.join("footholds.svg"), &svg, &mut files)?;
    let svg = fig8_svg(r).map_err(|e| file_err(&dir.join("fig8.svg"), e))?;
    write(dir.join("fig8.svg"), &svg, &mut files)?;
    let m = serde_json::to_string_pretty(&r.metrics).map_err(|e| file_err(dir, e))?;
    write(dir.join("walk_metrics.json"), &m, &mut files)?;
    Ok(files)
}

type Curve = (String, Vec<(f64, f64)>);

const COLORS: &[RGBColor] = &[BLUE, RED, GREEN, MAGENTA, BLACK];

/// Planned vs measured CoM x (minus the nominal advance), CoM z and trunk pitch.
pub fn com_svg(r: &WalkResult) -> Result<String, String> {
    let tr = &r.record.trace;
    let x: Vec<Curve> = vec![
        (
            "CoM x planned".into(),
            tr.iter().map(|t| (t.t, t.com_desired[0])).collect(),
        ),
        (
            "CoM x measured".into(),
            tr.iter().map(|t| (t.t, t.com_measured[0])).collect(),
        ),
    ];
    let z: Vec<Curve> = vec![
        (
            "CoM z planned".into(),
            tr.iter().map(|t| (t.t, t.com_desired[1])).collect(),
        ),
        (
            "CoM z measured".into(),
            tr.iter().map(|t| (t.t, t.com_measured[1])).collect(),
        ),
    ];
    let p: Vec<Curve> = vec![
        (
            "pitch planned".into(),
            tr.iter().map(|t| (t.t, t.pitch[0])).collect(),
        ),
        (
            "pitch measured".into(),
            tr.iter().map(|t| (t.t, t.pitch[1])).collect(),
        ),
    ];
    panels(&[("CoM x [m]", x), ("CoM z [m]", z), ("trunk pitch [rad]", p)])
}

/// Fig. 7: footholds (planned, heuristic target, measured) and the CoM x
/// at each touchdown, against the step index.
pub fn footholds_svg(r: &WalkResult) -> Result<String, String> {
    let td = &r.record.touchdowns;
    let c = |f: &dyn Fn(&super::controller::Touchdown) -> f64| -> Vec<(f64, f64)> {
        td.iter().map(|d| (d.step as f64, f(d))).collect()
    };
    let a: Vec<Curve> = vec![
        ("planned".into(), c(&|d| d.planned_x)),
        ("target (17)".into(), c(&|d| d.target_x)),
        ("measured".into(), c(&|d| d.measured_x)),
        ("CoM at touchdown".into(), c(&|d| d.com[0])),
    ];
    let b: Vec<Curve> = vec![(
        "measured - planned".into(),
        c(&|d| d.measured_x - d.planned_x),
    )];
    panels(&[("foothold x [m] vs step", a), ("foothold error [m]", b)])
}

/// Fig. 8: the start from standing: planned and measured CoM x, the
/// planned and measured footholds of the first steps (at their touchdown
/// times), and the measured CoM velocity, until the fourth touchdown.
pub fn fig8_svg(r: &WalkResult) -> Result<String, String> {
    let td = &r.record.touchdowns;
    let t_end = td.get(3).or(td.last()).map_or(f64::INFINITY, |d| d.t + 0.4);
    let tr: Vec<_> = r.record.trace.iter().filter(|t| t.t <= t_end).collect();
    let first: Vec<_> = td.iter().filter(|d| d.t <= t_end).collect();
    let x: Vec<Curve> = vec![
        (
            "CoM x planned".into(),
            tr.iter().map(|t| (t.t, t.com_desired[0])).collect(),
        ),
        (
            "CoM x measured".into(),
            tr.iter().map(|t| (t.t, t.com_measured[0])).collect(),
        ),
        (
            "foothold planned (at touchdown)".into(),
            first.iter().map(|d| (d.t, d.planned_x)).collect(),
        ),
        (
            "foothold measured".into(),
            first.iter().map(|d| (d.t, d.measured_x)).collect(),
        ),
    ];
    let v: Vec<Curve> = vec![(
        "CoM x velocity measured".into(),
        tr.iter().map(|t| (t.t, t.com_vx)).collect(),
    )];
    panels(&[
        ("start of the walk: CoM and footholds x [m] vs t [s]", x),
        ("CoM velocity [m/s] vs t [s]", v),
    ])
}

fn panels(p: &[(&str, Vec<Curve>)]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let h = 260 * p.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (900, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((p.len(), 1));
        for (area, (title, curves)) in areas.iter().zip(p) {
            let xs = curves.iter().flat_map(|c| c.1.iter().map(|q| q.0));
            let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let (x0, x1) = if x0.is_finite() && x1 > x0 {
                (x0, x1)
            } else {
                (0.0, 1.0)
            };
            let (y0, y1) = padded_range(curves.iter().flat_map(|c| c.1.iter().map(|q| q.1)));
            let mut chart = ChartBuilder::on(area)
                .caption(*title, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart.configure_mesh().draw().map_err(|e| e.to_string())?;
            let named = curves.iter().map(|c| (c.0.as_str(), c.1.iter().copied()));
            labelled_lines(&mut chart, named, COLORS, 2)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
