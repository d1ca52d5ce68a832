//! `seawalk blend`: a transition (14) between two library steps, its
//! trajectory and limit margins; `--changes`: the largest step-length
//! change within limits from every entry.
use super::{CliError, NotSucceeded};
use crate::gait::{trajectory_csv, PowerModel, FINE_DT};
use crate::library::{
    blend_report, largest_changes, line_chart, BlendSettings, Library, Task, Trajectory,
};
use crate::util::write_atomic;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `seawalk blend`.
#[derive(Debug, Args)]
pub struct BlendArgs {
    /// The library directory.
    #[arg(long)]
    pub library: PathBuf,
    /// Step length of primitive 1 (lift-off) [m].
    #[arg(long, allow_hyphen_values = true)]
    pub from: f64,
    /// Step length of primitive 2 (touchdown) [m].
    #[arg(long, allow_hyphen_values = true)]
    pub to: f64,
    /// Step height of both [m].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub height: f64,
    /// Degree of beta: 5 (default, tau_m continuous) or 3 (the paper's C^2 cubic).
    #[arg(long, default_value_t = 5)]
    pub degree: usize,
    /// Start of the transition, as a fraction of the SSP (with `--end`: a
    /// fixed window; without both the window is chosen for the largest margin).
    #[arg(long)]
    pub start: Option<f64>,
    /// End of the transition, as a fraction of the SSP.
    #[arg(long)]
    pub end: Option<f64>,
    /// Also write `changes.json`: the largest step-length change within limits from every entry.
    #[arg(long)]
    pub changes: bool,
    /// Output directory (trajectory.csv, blend.json, blend.svg).
    #[arg(long)]
    pub out: PathBuf,
}

fn write(p: PathBuf, text: &str) -> Result<(), CliError> {
    write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    println!("  wrote {}", p.display());
    Ok(())
}

/// Run `seawalk blend`.
pub fn run(a: BlendArgs) -> Result<(), CliError> {
    let lib = Library::open(&a.library)?;
    let s = match (a.start, a.end) {
        (None, None) => BlendSettings {
            degree: a.degree,
            ..BlendSettings::default()
        },
        (start, end) => BlendSettings::fixed(a.degree, start.unwrap_or(0.0), end.unwrap_or(1.0)),
    };
    let (from, to) = (Task::new(a.from, a.height), Task::new(a.to, a.height));
    let (b, r) = blend_report(&lib, from, to, s)?;
    let s = *b.settings();
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let samples = b.samples(FINE_DT);
    let hip = |t: &dyn Trajectory| -> Vec<(f64, f64)> {
        t.samples(0.005).iter().map(|s| (s.t, s.tau_m[0])).collect()
    };
    let svg = line_chart(
        &format!(
            "Blend (14) L = {} -> {} m: left hip motor torque",
            a.from, a.to
        ),
        "t [s]",
        "tau_m left hip [N m]",
        &[
            (format!("primitive L = {}", a.from), hip(b.from())),
            (format!("primitive L = {}", a.to), hip(b.to())),
            ("blend".into(), hip(&b)),
        ],
        &[],
    )?;
    println!(
        "blend L = {} -> {} m (beta degree {}, window {:.3}..{:.3} s): {} (worst margin {}), peak |tau_m| {:.1} Nm, peak |thetad| {:.2} rad/s",
        a.from,
        a.to,
        s.degree,
        b.beta().window().0,
        b.beta().window().1,
        if r.blend.within_limits { "within limits" } else { "LIMITS VIOLATED" },
        r.blend
            .worst()
            .map(|g| format!("{} {:.4} {} ({:.1} % of its limit) at t = {:.3} s", g.group.name(), g.margin, g.unit, 100.0 * g.relative, g.t))
            .unwrap_or_default(),
        r.blend.peak_motor_torque,
        r.blend.peak_motor_speed
    );
    write(
        a.out.join("trajectory.csv"),
        &trajectory_csv(&samples, &PowerModel::default()),
    )?;
    write(a.out.join("blend.json"), &serde_json::to_string_pretty(&r)?)?;
    write(a.out.join("blend.svg"), &svg)?;
    if a.changes {
        let rows = largest_changes(&lib, s)?;
        for row in &rows {
            println!(
                "  from L = {:.3} m: up to +{:.3} m{}, down to -{:.3} m{}",
                row.from.step_length,
                row.largest_increase,
                row.binding_up
                    .as_deref()
                    .map(|g| format!(" ({g} beyond)"))
                    .unwrap_or_default(),
                row.largest_decrease,
                row.binding_down
                    .as_deref()
                    .map(|g| format!(" ({g} beyond)"))
                    .unwrap_or_default()
            );
        }
        write(
            a.out.join("changes.json"),
            &serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?,
        )?;
    }
    if !r.blend.within_limits {
        return Err(NotSucceeded("blend: the blended trajectory violates a limit".into()).into());
    }
    Ok(())
}
