//! SVG figures of a library: cost and cost of transport over the task space.
use super::cot::{PAPER_COT, PAPER_COT_SPEED};
use super::index::Entry;
use crate::util::plot::{labelled_lines, padded_range};
use plotters::prelude::*;

const COLORS: [RGBColor; 4] = [
    RGBColor(21, 101, 192),
    RGBColor(198, 40, 40),
    RGBColor(46, 125, 50),
    RGBColor(106, 27, 154),
];

/// A named curve.
pub type Curve = (String, Vec<(f64, f64)>);

/// One chart of named curves (lines with point markers) and optional
/// reference points (drawn as crosses), as SVG text.
pub fn line_chart(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
    reference: &[(String, (f64, f64))],
) -> Result<String, String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let xs = curves
            .iter()
            .flat_map(|c| c.1.iter().map(|p| p.0))
            .chain(reference.iter().map(|r| r.1 .0));
        let ys = curves
            .iter()
            .flat_map(|c| c.1.iter().map(|p| p.1))
            .chain(reference.iter().map(|r| r.1 .1));
        let (x0, x1) = padded_range(xs);
        let (y0, y1) = padded_range(ys);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()
            .map_err(|e| e.to_string())?;
        for (k, c) in curves.iter().enumerate() {
            let col = COLORS[k % COLORS.len()];
            chart
                .draw_series(c.1.iter().map(|p| Circle::new(*p, 3, col.filled())))
                .map_err(|e| e.to_string())?;
        }
        for (k, (_, p)) in reference.iter().enumerate() {
            let col = COLORS[k % COLORS.len()];
            chart
                .draw_series(std::iter::once(Cross::new(*p, 7, col.stroke_width(2))))
                .map_err(|e| e.to_string())?;
        }
        labelled_lines(
            &mut chart,
            curves
                .iter()
                .map(|(n, pts)| (n.as_str(), pts.iter().copied())),
            &COLORS,
            2,
        )?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Heights present in the entries (sorted, distinct).
fn heights(entries: &[Entry]) -> Vec<f64> {
    let mut h: Vec<f64> = entries.iter().map(|e| e.step_height).collect();
    h.sort_by(f64::total_cmp);
    h.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    h
}

/// Cost (5) of the solved primitives over step length, one curve per step height.
pub fn cost_svg(entries: &[Entry]) -> Result<String, String> {
    let curves: Vec<Curve> = heights(entries)
        .into_iter()
        .map(|h| {
            (
                format!("H = {h:.3} m"),
                entries
                    .iter()
                    .filter(|e| e.is_solved() && (e.step_height - h).abs() < 1e-9)
                    .map(|e| (e.step_length, e.cost))
                    .collect(),
            )
        })
        .collect();
    line_chart(
        "Optimal cost over the task space",
        "step length L [m]",
        "cost [Nm^2 s]",
        &curves,
        &[],
    )
}

/// Cost of transport (link positive, mechanical, electrical) of the solved
/// flat-ground primitives over speed, with the paper's values at 0.175 m/s.
pub fn cot_svg(entries: &[Entry]) -> Result<String, String> {
    let flat: Vec<_> = entries
        .iter()
        .filter(|e| e.is_solved() && e.step_height.abs() < 1e-9)
        .filter_map(|e| e.cot)
        .collect();
    let curves: Vec<Curve> = [
        "link side, positive work",
        "mechanical |thetad^T tau_m|",
        "electrical",
    ]
    .iter()
    .enumerate()
    .map(|(k, name)| {
        (
            name.to_string(),
            flat.iter()
                .map(|c| (c.speed, [c.link_positive, c.mechanical, c.electrical][k]))
                .collect(),
        )
    })
    .collect();
    let reference: Vec<(String, (f64, f64))> = PAPER_COT
        .iter()
        .map(|v| ("paper".to_string(), (PAPER_COT_SPEED, *v)))
        .collect();
    line_chart(
        "Cost of transport over speed (crosses: the paper at 0.175 m/s)",
        "speed [m/s]",
        "cost of transport [-]",
        &curves,
        &reference,
    )
}
