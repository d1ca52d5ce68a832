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
            labelled_lines(
                &mut chart,
                data.iter()
                    .map(|(name, v)| (name.as_str(), t.iter().copied().zip(v.iter().copied()))),
                &COLORS,
                1,
            )?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}
