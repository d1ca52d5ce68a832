//! A plan as JSON, CSV and an SVG figure, so anyone can check it without
//! the planner's code.
use super::{Plan, PlannerSettings, Sample};
use plotters::prelude::*;
use serde_json::{json, Value};

/// The plan as the `seawalk plan --json` object: status, timing, footholds
/// and samples every `dt` [s] with the wrench of each loaded foot.
pub fn plan_json(p: &Plan, s: &PlannerSettings, solve_time_ms: f64, dt: f64) -> Value {
    json!({
        "status": p.status().as_str(),
        "valid": p.status().is_valid(),
        "solve_time_ms": solve_time_ms,
        "iterations": p.iterations(),
        "footholds": p.footholds().collect::<Vec<_>>(),
        "touchdowns": p.touchdowns(),
        "next_step_length": p.next_step_length(),
        "max_violation": p.max_violation(),
        "cost": p.cost(),
        "height_spline": p.has_height_spline(),
        "tie_break": p.tie_break(),
        "mass": s.mass,
        "gravity": s.gravity,
        "mu": s.contact.mu,
        "cop_range": [s.foot.heel, s.foot.toe],
        "cop_margin_range": s.cop_bounds(s.horizon),
        "samples": p.samples(dt),
    })
}

/// The load-weighted CoP of a sample's feet (each foot's CoP in its sole
/// frame, weighted by its normal force) [m]: the ZMP on flat ground.
fn zmp_x(smp: &Sample) -> f64 {
    let fz: f64 = smp.feet.iter().map(|f| f.w[1]).sum();
    smp.feet
        .iter()
        .map(|f| f.w[1] * (f.x - f.w[2] / f.w[1]))
        .sum::<f64>()
        / fz
}

/// Samples as CSV: t, CoM, ZMP and per foot x, f_x, f_z, tau_y, CoP
/// (empty cells for an unloaded second foot).
pub fn plan_csv(p: &Plan, _s: &PlannerSettings, dt: f64) -> String {
    let mut out = String::from("t,com_x,com_z,com_xdd,com_zdd,zmp_x,foot1_x,foot1_z,foot1_fx,foot1_fz,foot1_tau,foot1_cop,foot2_x,foot2_z,foot2_fx,foot2_fz,foot2_tau,foot2_cop\n");
    for smp in p.samples(dt) {
        let zmp = zmp_x(&smp);
        out += &format!(
            "{},{},{},{},{},{}",
            smp.t, smp.com_x, smp.com_z, smp.com_xdd, smp.com_zdd, zmp
        );
        for k in 0..2 {
            match smp.feet.get(k) {
                Some(f) => {
                    out += &format!(
                        ",{},{},{},{},{},{}",
                        f.x,
                        f.z,
                        f.w[0],
                        f.w[1],
                        f.w[2],
                        -f.w[2] / f.w[1]
                    )
                }
                None => out += ",,,,,,",
            }
        }
        out.push('\n');
    }
    out
}

/// Figure: CoM and ZMP over the support soles (top), CoP of each loaded
/// foot in its sole frame against the planning bounds (bottom).
pub fn plan_svg(p: &Plan, s: &PlannerSettings) -> Result<String, String> {
    let samples = p.samples(0.005);
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let (top, bottom) = root.split_vertically(400);
        let t1 = s.horizon;
        let xs = samples.iter().flat_map(|m| {
            [m.com_x, zmp_x(m)].into_iter().chain(
                m.feet
                    .iter()
                    .flat_map(|f| [f.x + s.foot.heel, f.x + s.foot.toe]),
            )
        });
        let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let mut c = ChartBuilder::on(&top)
            .caption(
                format!("step plan ({}): CoM, ZMP and soles", p.status().as_str()),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t1, (lo - 0.05)..(hi + 0.05))
            .map_err(e)?;
        c.configure_mesh()
            .x_desc("t [s]")
            .y_desc("x [m]")
            .draw()
            .map_err(e)?;
        for m in &samples {
            for f in &m.feet {
                c.draw_series(std::iter::once(Rectangle::new(
                    [(m.t, f.x + s.foot.heel), (m.t + 0.005, f.x + s.foot.toe)],
                    RGBColor(200, 200, 200).filled(),
                )))
                .map_err(e)?;
            }
        }
        c.draw_series(LineSeries::new(
            samples.iter().map(|m| (m.t, m.com_x)),
            &BLUE,
        ))
        .map_err(e)?
        .label("CoM x");
        c.draw_series(LineSeries::new(
            samples.iter().map(|m| (m.t, zmp_x(m))),
            &RED,
        ))
        .map_err(e)?
        .label("ZMP x");
        c.configure_series_labels()
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        let mut c = ChartBuilder::on(&bottom)
            .caption("CoP in the sole frame, planning bounds", ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..t1, (s.foot.heel - 0.02)..(s.foot.toe + 0.02))
            .map_err(e)?;
        c.configure_mesh()
            .x_desc("t [s]")
            .y_desc("p [m]")
            .draw()
            .map_err(e)?;
        for (k, col) in [(0, BLACK), (1, BLACK)] {
            c.draw_series(LineSeries::new(
                samples.iter().map(|m| {
                    let b = s.cop_bounds(m.t);
                    (m.t, if k == 0 { b.0 } else { b.1 })
                }),
                col.stroke_width(1),
            ))
            .map_err(e)?;
        }
        c.draw_series(samples.iter().flat_map(|m| {
            m.feet
                .iter()
                .map(|f| Circle::new((m.t, -f.w[2] / f.w[1]), 1, RED.filled()))
        }))
        .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(out)
}
