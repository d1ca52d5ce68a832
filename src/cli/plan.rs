//! `seawalk plan`: one MPC step-planner call on a state file.
use super::bench::BenchOpts;
use super::{CliError, NotSucceeded};
use crate::planner::report::{plan_csv, plan_json, plan_svg};
use crate::planner::{
    Planner, PlannerSettings, PlannerState, VerticalPlanner, VerticalSettings, VerticalState,
    WarmStart,
};
use clap::Args;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `seawalk plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// State file (JSON): {"phase": "ssp"|"dsp", "t_in_phase", "com": [x, xd, xdd],
    /// "stance_x", "previous_x", "v_des"[, "com_z"][, "vertical": {"com_z": [z, zd, zdd],
    /// "previous_z", "step_heights": [...]}]} (heights relative to the stance sole).
    #[arg(long)]
    pub state: PathBuf,
    /// Plan the CoM height too (a second spline; bilinear rows solved by the
    /// SQP). On by itself when the state has a "vertical" object.
    #[arg(long)]
    pub height_spline: bool,
    /// Print the plan as one JSON object (samples every 10 ms).
    #[arg(long)]
    pub json: bool,
    /// Also write plan.json, plan.csv and plan.svg into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `seawalk plan`. Exit code 0 for a valid plan, 1 when no plan is
/// valid (an infeasible request: the fallback is printed), 2 for bad input.
pub fn run(a: PlanArgs) -> Result<(), CliError> {
    let file = a.state.display().to_string();
    let text = std::fs::read_to_string(&a.state).map_err(|e| format!("{file}: {e}"))?;
    let settings = PlannerSettings::default();
    let (state, vertical) = read_state(&text, &file)?;
    state.validate(settings.t_ssp, settings.t_dsp, &file)?;
    let vertical = match vertical {
        Some(v) => Some(v),
        None if a.height_spline => Some(VerticalState::default()),
        None => None,
    };
    let mut planner = Planner::new(settings)?;
    let mut vplanner;
    let t0 = Instant::now();
    let plan = match &vertical {
        Some(v) => {
            v.validate(&state, &file)?;
            vplanner = VerticalPlanner::new(settings, VerticalSettings::default())?;
            vplanner.solve(&state, v, WarmStart::Cold)
        }
        None => planner.solve(&state, WarmStart::Cold),
    };
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let js = plan_json(plan, &settings, ms, settings.grid_dt);
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let write = |name: &str, body: &[u8]| {
            let p = dir.join(name);
            crate::util::write_atomic(&p, body).map_err(|e| format!("{}: {e}", p.display()))
        };
        write("plan.json", serde_json::to_string_pretty(&js)?.as_bytes())?;
        write(
            "plan.csv",
            plan_csv(plan, &settings, settings.grid_dt).as_bytes(),
        )?;
        write("plan.svg", plan_svg(plan, &settings)?.as_bytes())?;
    }
    let mut so = std::io::stdout().lock();
    if a.json {
        let _ = writeln!(so, "{js}");
    } else {
        let f: Vec<String> = plan.footholds().map(|x| format!("{x:.4}")).collect();
        let _ = writeln!(
            so,
            "{file}: {} in {ms:.3} ms ({} active-set changes); footholds [{}] m; next step {} m; max violation {:.2e} m; cost (15) {:.4e}",
            plan.status().as_str(),
            plan.iterations(),
            f.join(", "),
            plan.next_step_length().map_or("-".into(), |l| format!("{l:.4}")),
            plan.max_violation(),
            plan.cost(),
        );
    }
    if !plan.status().is_valid() {
        let what = if plan.status().is_infeasible() {
            "no plan satisfies (6); the output is the least-violating fallback"
        } else {
            "no usable plan"
        };
        return Err(NotSucceeded(format!(
            "{file}: planner ended `{}`: {what}",
            plan.status().as_str()
        ))
        .into());
    }
    Ok(())
}

/// The planner state and its optional `"vertical"` object from a state file.
fn read_state(text: &str, file: &str) -> Result<(PlannerState, Option<VerticalState>), CliError> {
    let has_vertical = matches!(
        serde_json::from_str::<serde_json::Value>(text),
        Ok(serde_json::Value::Object(ref o)) if o.contains_key("vertical")
    );
    if !has_vertical {
        return Ok((PlannerState::from_json(text, file)?, None));
    }
    let mut v: serde_json::Value = serde_json::from_str(text)?;
    let vert = v
        .as_object_mut()
        .and_then(|o| o.remove("vertical"))
        .unwrap_or_default();
    let vertical: VerticalState =
        serde_json::from_value(vert).map_err(|e| format!("{file}: field `vertical`: {e}"))?;
    let state = PlannerState::from_json(&v.to_string(), file)?;
    Ok((state, Some(vertical)))
}

/// `seawalk bench planner`.
pub fn bench(o: BenchOpts) -> Result<(), CliError> {
    let bar = indicatif::ProgressBar::new_spinner();
    let b = crate::bench::planner::run(12, 21, |msg| bar.set_message(msg.to_string()))
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    if o.json {
        println!("{}", serde_json::to_string_pretty(&b)?);
        return Ok(());
    }
    println!("step planner at touchdown ({} cases: a walk's touchdowns, pushed states; median of 21 solves each):", b.cases.len());
    println!(
        "  {:<28} {:>9} {:>9} {:>9} {:>10}",
        "case", "cold ms", "warm ms", "ipopt ms", "|diff|"
    );
    for c in &b.cases {
        println!(
            "  {:<28} {:>9.3} {:>9.3} {:>9.3} {:>10.2e}",
            c.name, c.cold_ms, c.warm_ms, c.ipopt_ms, c.max_abs_diff
        );
    }
    println!(
        "  ours: median {:.3} ms, max {:.3} ms (cold median {:.3}, warm median {:.3}); goal max <= {} ms: {}",
        b.median_ms,
        b.max_ms,
        b.cold_median_ms,
        b.warm_median_ms,
        b.goal_max_ms,
        if b.max_ms <= b.goal_max_ms { "met" } else { "missed" }
    );
    println!(
        "  Ipopt (same NLP, built in CasADi): median {:.3} ms, max {:.3} ms; ours/Ipopt median ratio {:.3}; max |diff| {:.2e} m",
        b.ipopt_median_ms, b.ipopt_max_ms, b.ratio_median, b.max_abs_diff_vs_ipopt
    );
    println!(
        "  fallback (unsurvivable push): median {:.3} ms",
        b.fallback_median_ms
    );
    let h = &b.height_spline;
    println!(
        "  height spline (SQP on the bilinear rows; {} cases: flat pushes, steps up/down): median {:.3} ms, max {:.3} ms; constant-height QP on the same states {:.3} ms (ratio {:.1})",
        h.cases.len(), h.median_ms, h.max_ms, h.constant_height_median_ms, h.ratio_median
    );
    for c in &h.cases {
        println!(
            "    {:<26} {:>8.3} ms  ({} SQP iterations, {})",
            c.name, c.ms, c.sqp_iterations, c.sqp_status
        );
    }
    match b.allocations_per_solve {
        Some(a) => println!("  heap allocations per solve: {a}"),
        None => println!(
            "  heap allocations per solve: not measured (counting allocator not installed)"
        ),
    }
    Ok(())
}
