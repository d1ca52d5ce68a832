//! `seawalk plan`: one MPC step-planner call on a state file.
use super::CliError;
use crate::planner::report::{plan_csv, plan_json, plan_svg};
use crate::planner::{Planner, PlannerSettings, PlannerState, WarmStart};
use clap::Args;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `seawalk plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// State file (JSON): {"phase": "ssp"|"dsp", "t_in_phase", "com": [x, xd, xdd],
    /// "stance_x", "previous_x", "v_des"[, "com_z"]}.
    #[arg(long)]
    pub state: PathBuf,
    /// Print the plan as one JSON object (samples every 10 ms).
    #[arg(long)]
    pub json: bool,
    /// Also write plan.json, plan.csv and plan.svg into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `seawalk plan`. Exit code 0 for a valid plan, 3 for an infeasible
/// request (the fallback is printed), 2 for bad input.
pub fn run(a: PlanArgs) -> Result<(), CliError> {
    let file = a.state.display().to_string();
    let text = std::fs::read_to_string(&a.state).map_err(|e| format!("{file}: {e}"))?;
    let settings = PlannerSettings::default();
    let state = PlannerState::from_json(&text, &file)?;
    state.validate(settings.t_ssp, settings.t_dsp, &file)?;
    let mut planner = Planner::new(settings)?;
    let t0 = Instant::now();
    let plan = planner.solve(&state, WarmStart::Cold);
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
    let _ = so.flush();
    if plan.status().is_infeasible() {
        std::process::exit(3);
    }
    if !plan.status().is_valid() {
        return Err(format!(
            "{file}: planner ended with status {}",
            plan.status().as_str()
        )
        .into());
    }
    Ok(())
}
