//! Summary plot of a run (plotters, SVG backend): trunk height and pitch,
//! link torques `τ`, motor torques `τ_m`, and the normal contact forces.
use super::simulation::Simulation;
use crate::util::plot::{labelled_lines, padded_range};
use plotters::prelude::*;

/// Named columns of the log.
type Series = Vec<(String, Vec<f64>)>;

/// The line colours of the simulator's figures.
pub const COLORS: [RGBColor; 6] = [
    RGBColor(21, 101, 192),
    RGBColor(46, 125, 50),
    RGBColor(106, 27, 154),
    RGBColor(198, 40, 40),
    RGBColor(239, 108, 0),
    RGBColor(0, 131, 143),
];

/// The points of `(t, v)` that a line `columns` pixels wide can show: in
/// each pixel column, the lowest and the highest sample, in time order
/// (one when they coincide). The drawn line covers the same span in every
/// column as the full series (every extreme is kept; the joins between
/// columns lie within those spans), at half the SVG's size and time or
/// less (a 30 s run's preview has about four samples per pixel column).
fn envelope(t: &[f64], v: &[f64], t0: f64, t1: f64, columns: usize) -> Vec<(f64, f64)> {
    let scale = columns.max(1) as f64 / (t1 - t0);
    let column = |i: usize| ((t[i] - t0) * scale).floor() as i64;
    let mut out = Vec::with_capacity(2 * columns.min(t.len()) + 2);
    let mut start = 0;
    while start < t.len().min(v.len()) {
        let c = column(start);
        let mut end = start + 1;
        let (mut lo, mut hi) = (start, start);
        while end < t.len().min(v.len()) && column(end) == c {
            if v[end] < v[lo] {
                lo = end;
            }
            if v[end] > v[hi] {
                hi = end;
            }
            end += 1;
        }
        out.push((t[lo.min(hi)], v[lo.min(hi)]));
        if lo != hi {
            out.push((t[lo.max(hi)], v[lo.max(hi)]));
        }
        start = end;
    }
    out
}

/// The summary figure as SVG text.
pub fn summary_svg(sim: &Simulation) -> Result<String, String> {
    // The bounded preview: a plot of a one-hour run costs what a short one does.
    let log = sim.preview();
    let col = |n: &str| log.column(n).map_err(|e| e.to_string());
    let t = col("t")?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1000, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((4, 1));
        let series = |names: Vec<String>| -> Result<Series, String> {
            names
                .into_iter()
                .map(|n| Ok((n.clone(), col(&n)?)))
                .collect()
        };
        let idx = |p: &str, n: usize| (0..n).map(|i| format!("{p}_{i}")).collect::<Vec<_>>();
        let groups: [(&str, Series); 4] = [
            (
                "base: z [m], phi [rad]",
                series(vec!["y_1".into(), "y_2".into()])?,
            ),
            ("link torque tau [N m]", series(idx("tau", 6))?),
            ("motor torque tau_m [N m]", series(idx("tau_m", 6))?),
            (
                "normal contact force f_z [N] (left, right)",
                series(vec!["W_l_1".into(), "W_r_1".into()])?,
            ),
        ];
        let t0 = t.first().copied().unwrap_or(0.0);
        let t1 = t.last().copied().unwrap_or(1.0).max(t0 + 1e-3);
        for (area, (title, data)) in panels.iter().zip(groups.iter()) {
            let (lo, hi) = padded_range(data.iter().flat_map(|(_, v)| v.iter().copied()));
            let mut chart = ChartBuilder::on(area)
                .caption(*title, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(24)
                .y_label_area_size(60)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| e.to_string())?;
            let columns = chart.plotting_area().dim_in_pixel().0 as usize;
            labelled_lines(
                &mut chart,
                data.iter()
                    .map(|(name, v)| (name.as_str(), envelope(&t, v, t0, t1, columns))),
                &COLORS,
                1,
            )?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::envelope;

    #[test]
    fn envelope_keeps_every_columns_extremes_in_time_order() {
        let n = 10_007;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let v: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1013) as f64 - 500.0).collect();
        let (t0, t1, cols) = (0.0, t[n - 1], 300);
        let e = envelope(&t, &v, t0, t1, cols);
        assert!(e.len() <= 2 * (cols + 1), "{} points", e.len());
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        // Every pixel column keeps its lowest and highest sample.
        let col = |x: f64| ((x - t0) * cols as f64 / (t1 - t0)).floor() as i64;
        for c in 0..=cols as i64 {
            let full = (0..n).filter(|&i| col(t[i]) == c).map(|i| v[i]);
            let kept: Vec<f64> = e.iter().filter(|p| col(p.0) == c).map(|p| p.1).collect();
            let (lo, hi) = full.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
            if lo <= hi {
                assert!(kept.contains(&lo) && kept.contains(&hi), "column {c}");
            }
        }
        // Fewer samples than columns: every sample is kept.
        assert_eq!(envelope(&t[..50], &v[..50], t0, t[49], cols).len(), 50);
    }
}
