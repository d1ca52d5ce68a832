//! `seawalk demo`: the main job on the bundled robot.
use super::{load_model, CliError, SeaArg};
use crate::demo::{run as run_demo, DemoSettings, DemoSummary, StageProgress};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Arguments of `seawalk demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// URDF the generated kernels are checked against (must exist).
    #[arg(long, default_value = "urdf/c_runner.urdf")]
    pub urdf: PathBuf,
    /// Directory of the demo's scene files.
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
    /// Cache of the primitive libraries (built on the first run, reused after).
    #[arg(long, default_value = "out/cache")]
    pub cache: PathBuf,
    /// SEA data.
    #[command(flatten)]
    pub sea: SeaArg,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// A shortened demo (coarse primitives, short walks, no push table or
    /// mismatch; the browser check of scripts/checks uses it).
    #[arg(long)]
    pub quick: bool,
}

/// The demo's stages as indicatif bars on stderr, one after the other.
#[derive(Default)]
struct StageBars {
    current: Mutex<Option<(&'static str, ProgressBar)>>,
}

impl StageBars {
    fn show(&self, p: StageProgress) {
        let mut cur = self.current.lock().unwrap_or_else(|e| e.into_inner());
        if cur.as_ref().map(|(stage, _)| *stage) != Some(p.stage) {
            if let Some((_, b)) = cur.take() {
                b.finish();
            }
            let b = ProgressBar::new(p.total);
            b.set_style(
                ProgressStyle::with_template("{msg:>22} [{bar:30}] {pos}/{len} {elapsed}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b.set_message(p.stage);
            *cur = Some((p.stage, b));
        }
        if let Some((_, b)) = cur.as_ref() {
            b.set_position(p.done);
        }
    }

    fn finish(&self) {
        let mut cur = self.current.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, b)) = cur.take() {
            b.finish();
        }
    }
}

fn fmt3(m: &[Vec<f64>]) -> String {
    m.iter()
        .map(|r| {
            r.iter()
                .map(|v| format!("{v:8.0}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Run `seawalk demo`.
pub fn run(a: DemoArgs) -> Result<(), CliError> {
    let model = load_model(&a.sea)?;
    let mut s = DemoSettings {
        out: a.out.clone(),
        urdf: a.urdf,
        scenes: a.scenes,
        cache: a.cache,
        ..DemoSettings::default()
    };
    if a.quick {
        s = s.quick();
    }
    let bars = StageBars::default();
    let show = !a.quiet && std::io::stderr().is_terminal();
    let r = run_demo(&s, &model, &|p| {
        if show {
            bars.show(p)
        }
    });
    bars.finish();
    let r = r?;
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    print_foundations(&r, &a.out);
    print_push(&r, &a.out);
    print_walking(&r, &a.out);
    println!(
        "report    {0}/report.html (self-contained), {0}/report.md",
        a.out.display()
    );
    println!("done in {:.1} s", r.wall_s);
    Ok(())
}

/// The model, stiffness, SQP and scene lines of the summary.
fn print_foundations(r: &DemoSummary, out: &Path) {
    println!("seawalk demo: bundled robot, results in {}", out.display());
    println!("model     kernels vs URDF: {}", r.model_check);
    println!(
        "          {} kg, CoM height {:.3} m, hip inertia {:.2} kg m^2, {} kernel instructions",
        r.mass_kg, r.com_height_m, r.hip_inertia_kgm2, r.kernel_instructions
    );
    println!("stiffness K_CoM,SSP (25): {}", fmt3(&r.k_com_ssp));
    println!("          paper (32):     {}", fmt3(&r.k_com_ssp_paper));
    println!(
        "          K_x,opt = {:.1} N/m (paper ~700); K_opt per leg: {}",
        r.k_x_opt,
        fmt3(&r.k_opt)
    );
    println!(
        "sqp       Hock-Schittkowski: {}/{} at the published optimum in {:.2} s",
        r.nlp_solved[0], r.nlp_solved[1], r.nlp_time_s
    );
    println!("scenes    name             controller  status     CoM excursion  slip      motor work  x real time");
    for sc in &r.scenes {
        println!(
            "          {:16} {:11} {:10} {:8.1} mm  {:6.2} mm  {:8.1} J  {:8.0}",
            sc.name,
            sc.controller,
            sc.status.label(),
            1e3 * sc.max_com_excursion_m,
            1e3 * sc.max_foot_slip_m,
            sc.motor_work_j,
            sc.realtime_factor
        );
    }
}

/// The push-sweep lines.
fn print_push(r: &DemoSummary, out: &Path) {
    let fell: Vec<String> = r
        .push_sweep
        .iter()
        .filter(|p| p.fell)
        .map(|p| format!("{}", p.impulse_ns))
        .collect();
    let ab = &r.ankle_bound;
    println!(
        "push      balancing controller recovers forward up to {:.1} N s, backward up to {:.1} N s \
         (ankle-strategy bound m omega d h / H: {:.1} / {:.1} N s; fell at: {} N s)",
        r.max_impulse_survived_ns,
        r.max_backward_impulse_survived_ns,
        ab.forward_ns,
        ab.backward_ns,
        if fell.is_empty() {
            "none".into()
        } else {
            fell.join(", ")
        }
    );
    println!(
        "          {}/push_sweep/push_sweep.svg, summary.json, stiffness.json",
        out.display()
    );
    println!(
        "          SEA data {} (sha256 {}), scenes from {}",
        r.provenance.sea.file,
        &r.provenance.sea.sha256[..12],
        r.scenes_from
    );
}

/// The library and walking lines.
fn print_walking(r: &DemoSummary, out: &Path) {
    println!("library   {}", r.library);
    let w = &r.walking;
    for name in ["flat", "seesaw", "push", "speed", "mismatch"] {
        let m = &w[name];
        if m.is_null() {
            continue;
        }
        println!(
            "walking   {name:<7} {:<10} {:.2} m in {:.1} s{}   ({}/walk/{name}/)",
            m["status"].as_str().unwrap_or("?"),
            m["distance_m"].as_f64().unwrap_or(f64::NAN),
            m["duration_s"].as_f64().unwrap_or(f64::NAN),
            match name {
                "flat" => format!(
                    ", CoT link/mech/elec {:.3}/{:.3}/{:.2} (paper 0.13/1.21/3.16)",
                    m["cot_link"].as_f64().unwrap_or(f64::NAN),
                    m["cot_mech"].as_f64().unwrap_or(f64::NAN),
                    m["cot_elec"].as_f64().unwrap_or(f64::NAN)
                ),
                "seesaw" => format!(", crossed {}", m["crossed"]),
                "speed" => format!(
                    ", fastest 10 s walk: SEA-optimal {}, rigid-optimal {} (paper: rigid fails above 0.1)",
                    speed_or_none(&m["fastest_sea_m_s"]),
                    speed_or_none(&m["fastest_rigid_m_s"])
                ),
                _ => String::new(),
            },
            out.display()
        );
    }
}

/// A fastest speed of the speed experiment, or `none` when no run walked.
fn speed_or_none(v: &serde_json::Value) -> String {
    v.as_f64().map_or("none".into(), |x| format!("{x} m/s"))
}
