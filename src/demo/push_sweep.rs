//! Push-recovery sweep: the balancing controller standing on flat ground,
//! pushed forward and backward at the trunk (hip axis) for 0.1 s with
//! growing impulses; which impulses it survives, how far the CoM travels,
//! and the ankle-strategy bound of each side beside it, for the height
//! at which the push acts (`m omega d h / H`, [`crate::control::capture`]).
//! Runs in parallel.
use super::DemoError;
use super::StageCounter;
use crate::control::balance::BalanceSettings;
use crate::control::capture::{ankle_strategy_bound, push_height, AnkleBound};
use crate::model::Model;
use crate::sim::scene::Scene;
use crate::sim::simulation::Simulation;
use crate::util::write_atomic;
use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Push duration [s].
const PUSH_S: f64 = 0.1;

/// Outcome of one push.
#[derive(Debug, Clone, Serialize)]
pub struct PushResult {
    /// Impulse [N s] (force x 0.1 s); negative = backward.
    pub impulse_ns: f64,
    /// The robot fell.
    pub fell: bool,
    /// Largest horizontal CoM excursion [m].
    pub max_com_excursion_m: f64,
    /// Largest sole slip [m].
    pub max_foot_slip_m: f64,
    /// Motor work [J].
    pub motor_work_j: f64,
}

fn scene_text(impulse: f64) -> String {
    format!(
        "[sim]\nduration_s = 3.0\n[controller]\nkind = \"balance\"\n\
         [[push]]\nstart_s = 0.5\nduration_s = {PUSH_S}\nforce_n = {}\noffset_m = {PUSH_OFFSET_M:?}\n\
         [log]\nanimation = false\nplot = false\n",
        impulse / PUSH_S
    )
}

/// Where the sweep pushes: `offset_m` up the trunk axis from the base
/// origin (the hip axis).
const PUSH_OFFSET_M: f64 = 0.0;

/// The ankle-strategy bound of the demo's robot: nominal posture, the
/// controller's contact margin, the model's mass, and the height the
/// sweep's push acts at (its angular impulse about the CoM counts).
pub fn sweep_bound(model: &Model) -> AnkleBound {
    let y = model.nominal_posture();
    ankle_strategy_bound(
        model,
        &y,
        &BalanceSettings::default().distribution.limits,
        model.total_mass(),
    )
    .for_push_height(push_height(model, &y, PUSH_OFFSET_M))
}

/// Run the sweep (each impulse magnitude forward and backward, `2 n`
/// runs), write `dir/push_sweep.csv`, `dir/push_sweep.svg` (with the
/// bound `bound` drawn on both sides) and `dir/push_sweep.json` (the same
/// results with the provenance, the bound and the scene template, so the
/// CSV can be traced to the robot data that produced it).
pub fn push_sweep(
    model: &Model,
    impulses: &[f64],
    bound: &AnkleBound,
    dir: &Path,
    bar: &StageCounter<'_>,
) -> Result<Vec<PushResult>, DemoError> {
    // Forward first, then backward, each in the given order.
    let signed: Vec<f64> = impulses
        .iter()
        .map(|&i| i.abs())
        .chain(impulses.iter().map(|&i| -i.abs()))
        .collect();
    let results: Result<Vec<PushResult>, DemoError> = signed
        .par_iter()
        .map(|&imp| {
            let name = format!("push {imp} N s");
            let scene =
                Scene::from_toml(&scene_text(imp), &name, model).map_err(|e| DemoError::Scene {
                    name: name.clone(),
                    reason: e.to_string(),
                })?;
            let mut sim = Simulation::new(&scene, model.clone()).map_err(|e| DemoError::Scene {
                name: name.clone(),
                reason: e.to_string(),
            })?;
            let out = sim.run();
            bar.inc();
            Ok(PushResult {
                impulse_ns: imp,
                fell: out.fell(),
                max_com_excursion_m: out.max_com_excursion_m,
                max_foot_slip_m: out.max_foot_slip_m,
                motor_work_j: out.motor_work_j,
            })
        })
        .collect();
    let results = results?;
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        write_atomic(&p, bytes).map_err(|e| DemoError::Write {
            file: p.display().to_string(),
            reason: e.to_string(),
        })
    };
    let mut csv =
        String::from("impulse_ns,fell,max_com_excursion_m,max_foot_slip_m,motor_work_j\n");
    for r in &results {
        csv += &format!(
            "{},{},{},{},{}\n",
            r.impulse_ns, r.fell as u8, r.max_com_excursion_m, r.max_foot_slip_m, r.motor_work_j
        );
    }
    write("push_sweep.csv", csv.as_bytes())?;
    write("push_sweep.svg", plot(&results, bound).as_bytes())?;
    let json = serde_json::json!({
        "provenance": model.provenance(),
        "push_duration_s": PUSH_S,
        "scene_template": scene_text(0.0),
        "ankle_strategy_bound": bound,
        "results": &results,
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| DemoError::Write {
        file: dir.join("push_sweep.json").display().to_string(),
        reason: e.to_string(),
    })?;
    write("push_sweep.json", text.as_bytes())?;
    Ok(results)
}

/// Largest impulse magnitude survived with the given sign (0 if none).
pub fn best(results: &[PushResult], forward: bool) -> f64 {
    results
        .iter()
        .filter(|r| !r.fell && (r.impulse_ns > 0.0) == forward)
        .map(|r| r.impulse_ns.abs())
        .fold(0.0, f64::max)
}

fn plot(results: &[PushResult], bound: &AnkleBound) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        let _ = root.fill(&WHITE);
        let xmax = results
            .iter()
            .map(|r| r.impulse_ns.abs())
            .fold(bound.forward_ns.max(bound.backward_ns), f64::max)
            * 1.05;
        let ymax = results
            .iter()
            .map(|r| r.max_com_excursion_m.min(0.5))
            .fold(0.01, f64::max)
            * 1.1;
        if let Ok(mut chart) = ChartBuilder::on(&root)
            .caption(
                "Push recovery, balancing controller (0.1 s at the trunk; dashed: ankle-strategy bound m omega d h / H)",
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-xmax..xmax, 0.0..ymax)
        {
            let _ = chart
                .configure_mesh()
                .x_desc("impulse [N s] (negative: backward)")
                .y_desc("max CoM excursion [m]")
                .draw();
            let ok: Vec<(f64, f64)> = results
                .iter()
                .filter(|r| !r.fell)
                .map(|r| (r.impulse_ns, r.max_com_excursion_m.min(ymax)))
                .collect();
            let bad: Vec<(f64, f64)> = results
                .iter()
                .filter(|r| r.fell)
                .map(|r| (r.impulse_ns, r.max_com_excursion_m.min(ymax)))
                .collect();
            let _ = chart
                .draw_series(ok.iter().map(|&p| Circle::new(p, 5, BLUE.filled())))
                .map(|s| {
                    s.label("recovered")
                        .legend(|(x, y)| Circle::new((x, y), 5, BLUE.filled()))
                });
            let _ = chart
                .draw_series(bad.iter().map(|&p| Cross::new(p, 6, RED.stroke_width(2))))
                .map(|s| {
                    s.label("fell")
                        .legend(|(x, y)| Cross::new((x, y), 6, RED.stroke_width(2)))
                });
            for x in [bound.forward_ns, -bound.backward_ns] {
                let _ = chart.draw_series(DashedLineSeries::new(
                    [(x, 0.0), (x, ymax)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ));
            }
            let _ = chart.configure_series_labels().border_style(BLACK).draw();
        }
        let _ = root.present();
    }
    svg
}
