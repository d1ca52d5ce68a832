//! `seawalk compare-actuation`: SEA-optimal vs rigid-optimal primitives over speed.
use super::library::{bar, settings_of};
use super::optimize::ActuationArg;
use super::{load_model, CliError, SeaArg};
use crate::library::{compare_actuation, comparison_csv, comparison_svg, parse_range};
use crate::util::write_atomic;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `seawalk compare-actuation`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Walking speeds `A:B:STEP` [m/s] (step length = speed x step duration).
    #[arg(long, default_value = "0.05:0.35:0.05")]
    pub speeds: String,
    /// TOML file overriding GaitSettings fields (timing, grid, limits).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output directory (comparison.json, comparison.csv, comparison.svg).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// SEA data (e.g. a designed stiffness K_opt).
    #[command(flatten)]
    pub sea: SeaArg,
}

/// Run `seawalk compare-actuation`.
pub fn run(a: CompareArgs) -> Result<(), CliError> {
    let model = load_model(&a.sea)?;
    let speeds = parse_range("--speeds", &a.speeds)?;
    let base = settings_of(&a.config, ActuationArg::Sea)?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let pb = bar(2 * speeds.len() as u64, a.quiet);
    pb.set_prefix("compare-actuation");
    let c = compare_actuation(&model, &base, &speeds, &|| pb.inc(1))?;
    pb.finish_and_clear();
    println!(
        "SEA data {}; K diag {:?} Nm/rad; motor speed limit {:.2} rad/s",
        c.sea, c.stiffness_diagonal, c.motor_speed_limit
    );
    println!("  speed  L      SEA-opt feasible (peak thetad)   rigid-opt feasible on SEA (peak thetad, breaks)");
    for r in &c.rows {
        println!(
            "  {:.3}  {:.3}  {:5} ({:5.2} rad/s, {} KKT {:.1e})   {:5} ({:5.2} rad/s, {} KKT {:.1e} {})",
            r.speed,
            r.step_length,
            r.sea_feasible,
            r.sea_peak_motor_speed,
            r.sea_status.as_str(),
            r.sea_kkt,
            r.rigid_feasible,
            r.rigid_peak_motor_speed,
            r.rigid_status.as_str(),
            r.rigid_kkt,
            r.rigid_breaks.join(" ")
        );
    }
    println!(
        "fastest feasible: SEA-optimal {:?} m/s, rigid-optimal {:?} m/s",
        c.fastest_sea_feasible, c.fastest_rigid_feasible
    );
    for (name, text) in [
        ("comparison.json", serde_json::to_string_pretty(&c)?),
        ("comparison.csv", comparison_csv(&c)),
        ("comparison.svg", comparison_svg(&c)?),
    ] {
        let p = a.out.join(name);
        write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
        println!("  wrote {}", p.display());
    }
    Ok(())
}
