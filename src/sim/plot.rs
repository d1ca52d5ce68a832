//! Summary plot of a run (plotters, SVG backend): trunk height and pitch,
//! link torques `τ`, motor torques `τ_m`, and the normal contact forces.
use super::simulation::Simulation;
use plotters::prelude::*;

/// Named columns of the log.
type Series = Vec<(String, Vec<f64>)>;

const COLORS: [RGBColor; 6] = [
    RGBColor(21, 101, 192),
    RGBColor(46, 125, 50),
    RGBColor(106, 27, 154),
    RGBColor(198, 40, 40),
    RGBColor(239, 108, 0),
    RGBColor(0, 131, 143),
];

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
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (_, v) in data {
                for x in v.iter().filter(|x| x.is_finite()) {
                    lo = lo.min(*x);
                    hi = hi.max(*x);
                }
            }
            if !lo.is_finite() {
                (lo, hi) = (-1.0, 1.0);
            }
            let pad = ((hi - lo) * 0.05).max(1e-6);
            let mut chart = ChartBuilder::on(area)
                .caption(*title, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(24)
                .y_label_area_size(60)
                .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t [s]")
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, (name, v)) in data.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                chart
                    .draw_series(LineSeries::new(
                        t.iter().zip(v).map(|(a, b)| (*a, *b)),
                        c.stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], c));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
