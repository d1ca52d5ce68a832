//! `seawalk compare-actuation`: SEA-optimal vs rigid-optimal primitives over speed.
use super::library::{bar, settings_of};
use super::optimize::ActuationArg;
use super::{load_model, CliError, SeaArg};
use crate::library::{
    compare_actuation_with, comparison_csv, comparison_svg, parse_range, CompareRow, Comparison,
    Fastest, Verdict,
};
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
    /// After the sweep, bisect for the fastest feasible speed of each
    /// actuation (solved to the tolerance and tracked by the SEA robot).
    #[arg(long)]
    pub fastest: bool,
    /// Width the `--fastest` bracket is halved to [m/s].
    #[arg(long, default_value_t = 0.01, requires = "fastest")]
    pub resolution: f64,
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
    let fastest = a.fastest.then_some(a.resolution);
    let c = compare_actuation_with(&model, &base, &speeds, fastest, &|| {
        // The search's probes come after the sweep's 2 x speeds.
        if pb.position() >= pb.length().unwrap_or(0) {
            pb.inc_length(1);
        }
        pb.inc(1)
    })?;
    pb.finish_and_clear();
    print_table(&c);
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

fn print_table(c: &Comparison) {
    println!(
        "SEA data {}; K diag {:?} Nm/rad; motor speed limit {:.2} rad/s",
        c.sea, c.stiffness_diagonal, c.motor_speed_limit
    );
    println!("  speed  L      SEA-opt feasible (peak thetad, status, KKT)   rigid-opt feasible on SEA (peak thetad, status, KKT, breaks)");
    let side = |ok: bool, speed: Option<f64>, st: Option<&str>, kkt: Option<f64>| match speed {
        Some(v) => format!(
            "{ok:5} ({v:5.2} rad/s, {} KKT {:.1e})",
            st.unwrap_or("-"),
            kkt.unwrap_or(f64::NAN)
        ),
        None => format!("{ok:5} (no primitive)"),
    };
    for r in &c.rows {
        let CompareRow {
            sea_status: ss,
            rigid_status: rs,
            ..
        } = r;
        println!(
            "  {:.3}  {:.3}  {}   {} {}",
            r.speed,
            r.step_length,
            side(
                r.sea_feasible,
                r.sea_peak_motor_speed,
                ss.map(|s| s.as_str()),
                r.sea_kkt
            ),
            side(
                r.rigid_feasible,
                r.rigid_peak_motor_speed,
                rs.map(|s| s.as_str()),
                r.rigid_kkt
            ),
            r.rigid_breaks.join(" ")
        );
        for (who, why) in [("SEA-opt", &r.sea_reason), ("rigid-opt", &r.rigid_reason)] {
            if let (Some(why), false) = (why, who == "rigid-opt" && !r.rigid_breaks.is_empty()) {
                println!("         {who}: {why}");
            }
        }
    }
    println!(
        "fastest feasible in the sweep: SEA-optimal {:?} m/s, rigid-optimal {:?} m/s",
        c.fastest_sea_feasible, c.fastest_rigid_feasible
    );
    if let Some(f) = &c.fastest_feasible_speed {
        print_fastest("SEA-optimal", &f.sea);
        print_fastest("rigid-optimal on the SEA robot", &f.rigid);
    }
}

fn print_fastest(who: &str, f: &Fastest) {
    let v = |x: Option<f64>| x.map_or("none".into(), |x| format!("{x:.4} m/s"));
    println!(
        "fastest feasible speed, {who} (to the tolerance, resolution {} m/s): {}; infeasible at {}: {}",
        f.resolution,
        v(f.fastest_feasible_speed),
        v(f.first_infeasible_speed),
        f.reason.as_deref().unwrap_or("-")
    );
    if !f.undecided_between.is_empty() {
        println!(
            "  undecided between them (neither solved to the tolerance nor certified infeasible): {:?} m/s",
            f.undecided_between
        );
    }
    for p in f.probes.iter().filter(|p| !p.from_sweep) {
        println!(
            "  probe {:.4} m/s (L {:.4} m): {} {}",
            p.speed,
            p.step_length,
            match p.verdict {
                Verdict::Feasible => "feasible",
                Verdict::Infeasible => "infeasible",
                Verdict::Undecided => "undecided",
            },
            p.reason.as_deref().unwrap_or("")
        );
    }
}
