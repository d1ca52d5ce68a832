//! `seawalk optimize`: one optimal cyclic step primitive (Sec. IV).
use super::{CliError, NotSucceeded, SeaArg};
use crate::bench::gait::GaitBench;
use crate::gait::{
    fig5_svg, fig6_svg, optimize_with_tangent, trajectory_csv, Actuation, GaitError, GaitOcp,
    GaitSettings, PowerModel, Primitive, StoredTangent, Verification,
};
use crate::util::write_atomic;
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `seawalk optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Step length L [m]: the right foot lifts off L behind the left and lands L ahead
    /// (negative: a backward step).
    #[arg(long, allow_negative_numbers = true)]
    pub step_length: f64,
    /// Step height h [m]: the right foot lifts off h below and lands h above
    /// the left (a staircase; negative steps down).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub step_height: f64,
    /// Actuator model: `sea` (cost ∫ tau_m^2, motor limits) or `rigid` (cost ∫ tau^2).
    #[arg(long, value_enum, default_value = "sea")]
    pub actuation: ActuationArg,
    /// TOML file overriding any GaitSettings field (timing, grid, limits, ...).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A previous primitive.json as the initial guess (warm start).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Output directory (primitive.json, trajectory.csv, fig5.svg, fig6.svg,
    /// and tangent.json: the solution's derivative in L for online warm starts).
    #[arg(long)]
    pub out: PathBuf,
    /// Print one line per SQP iteration.
    #[arg(long)]
    pub verbose: bool,
    /// SEA data.
    #[command(flatten)]
    pub sea: SeaArg,
}

/// `--actuation`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ActuationArg {
    /// Series-elastic.
    Sea,
    /// Rigid.
    Rigid,
}

fn read(path: &PathBuf) -> Result<String, CliError> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()).into())
}

/// The gait settings of `a`: the `--config` file's overrides on the
/// defaults, then the command line's step and actuation, validated.
fn settings(a: &OptimizeArgs) -> Result<GaitSettings, CliError> {
    let mut s = match &a.config {
        // Its errors name the file, values out of range too.
        Some(p) => GaitSettings::from_toml_str(&read(p)?, &p.display().to_string())?,
        None => GaitSettings::default(),
    };
    s.step_length = a.step_length;
    s.step_height = a.step_height;
    s.actuation = match a.actuation {
        ActuationArg::Sea => Actuation::Sea,
        ActuationArg::Rigid => Actuation::Rigid,
    };
    s.validate()?;
    Ok(s)
}

/// The free vector of the `--init` primitive, if one is given.
fn initial(a: &OptimizeArgs, s: &GaitSettings) -> Result<Option<Vec<f64>>, CliError> {
    let Some(p) = &a.init else {
        return Ok(None);
    };
    let prim = Primitive::from_json_str(&read(p)?, &p.display().to_string())?;
    let curves = crate::gait::Curves::new(s)?;
    Ok(Some(prim.free_vector(&curves)?))
}

/// Writes every output file atomically; returns their names.
fn write_outputs(
    out: &Path,
    prim: &Primitive,
    ver: &Verification,
    tangent: &Result<StoredTangent, String>,
) -> Result<Vec<&'static str>, CliError> {
    let power = PowerModel::default();
    let mut files = vec![
        ("primitive.json", serde_json::to_string_pretty(prim)?),
        ("trajectory.csv", trajectory_csv(&ver.samples, &power)),
        ("fig5.svg", fig5_svg(&ver.samples)?),
        ("fig6.svg", fig6_svg(&ver.samples, &power)?),
    ];
    // The online warm start's predictor, stored with its source (docs/gait.md).
    match tangent {
        Ok(t) => files.push((crate::gait::TANGENT_FILE, serde_json::to_string(t)?)),
        Err(why) => {
            // An older run's tangent would be stale (its check says so; removing it is clearer).
            let _ = std::fs::remove_file(out.join(crate::gait::TANGENT_FILE));
            println!("  no {}: {why}", crate::gait::TANGENT_FILE);
        }
    }
    for (name, text) in &files {
        let p = out.join(name);
        write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    Ok(files.into_iter().map(|(name, _)| name).collect())
}

/// The summary line, and the SEA limits a rigid trajectory breaks.
fn print_summary(s: &GaitSettings, prim: &Primitive) {
    println!(
        "optimize L = {} m, h = {} m ({}): {:?} (sqp {}), cost {:.6e} Nm^2 s on the 1 ms grid ({:.6e} on the optimiser's), max relative violation {:.2e}, cyclic error {:.1e}, {} iterations, {:.2} s",
        s.step_length,
        s.step_height,
        s.actuation.as_str(),
        prim.status,
        prim.sqp_status,
        prim.cost,
        prim.cost_grid,
        prim.max_violation_fine_grid,
        prim.cyclic_error,
        prim.iterations,
        prim.solve_time_s
    );
    for g in prim.sea_limits_broken.iter().filter(|g| g.worst > 0.0) {
        println!(
            "  rigid trajectory on the SEA robot: {} exceeded by {:.3} {} at t = {:.3} s",
            g.group.name(),
            g.worst,
            g.unit,
            g.t
        );
    }
}

/// A gait error naming its source: limits contradicting the URDF name the
/// `--config` file, an initial guess the legs cannot reach names the
/// `--init` file (both arise where the solve builds its OCP).
fn named(e: GaitError, a: &OptimizeArgs) -> CliError {
    let from = match (&e, &a.init, &a.config) {
        (GaitError::Unreachable { .. }, Some(p), _) => Some(p),
        (GaitError::InvalidSetting { .. }, _, Some(p)) => Some(p),
        _ => None,
    };
    match from {
        Some(p) => CliError::from(format!("{}: {e}", p.display())),
        None => e.into(),
    }
}

/// Run `seawalk optimize`.
pub fn run(a: OptimizeArgs) -> Result<(), CliError> {
    let model = super::load_model(&a.sea)?;
    let s = settings(&a)?;
    let init = initial(&a, &s)?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    if a.verbose {
        let ocp = GaitOcp::new(&model, s.clone(), init.clone()).map_err(|e| named(e, &a))?;
        eprintln!(
            "gait OCP: {} free coefficients, {} constraints ({} Jacobian nonzeros), {} residuals",
            crate::sqp::Problem::n(&ocp),
            crate::sqp::Problem::m(&ocp),
            ocp.jacobian_nnz(),
            crate::sqp::Problem::n_residuals(&ocp)
        );
    }
    let (prim, ver, tangent) =
        optimize_with_tangent(&model, &s, init, a.verbose).map_err(|e| named(e, &a))?;
    let files = write_outputs(&a.out, &prim, &ver, &tangent)?;
    print_summary(&s, &prim);
    for name in files {
        println!("  wrote {}", a.out.join(name).display());
    }
    if !prim.status.is_solved() {
        return Err(NotSucceeded(format!(
            "optimize: ended {:?}{}",
            prim.status,
            prim.binding_group
                .as_deref()
                .map(|g| format!(", binding constraint group `{g}`"))
                .unwrap_or_default()
        ))
        .into());
    }
    Ok(())
}

/// `seawalk bench gait`.
pub fn bench(o: super::bench::GaitBenchArgs) -> Result<(), CliError> {
    let model = crate::model::Model::bundled();
    let b = crate::bench::gait::run(&model, !o.no_ipopt, |what| {
        eprintln!("bench gait: solving {what} ...")
    })?;
    if o.json {
        println!("{}", serde_json::to_string(&b)?);
        return Ok(());
    }
    println!(
        "gait 0.14 m: cold {:.3} s ({}, {} it., KKT {:.1e}), warm from 0.12 m {:.3} s ({}, {} it.); goals {} s / {} s",
        b.ours_cold_s,
        b.status[0],
        b.iterations[0],
        b.kkt[0],
        b.ours_warm_s,
        b.status[1],
        b.iterations[1],
        crate::bench::gait::GOAL_COLD_S,
        crate::bench::gait::GOAL_WARM_S
    );
    println!(
        "cost cold {:.6e}, warm {:.6e} Nm^2 s; one NLP evaluation (values + Jacobians) {:.2} ms ({:.2} ms CPU) on one thread, {:.2} ms ({:.2} ms CPU) on the pool; peak RSS {:.1} MB",
        b.cost_ours,
        b.cost_ours_warm,
        b.eval_ms,
        b.eval_cpu_ms,
        b.eval_par_ms,
        b.eval_par_cpu_ms,
        b.peak_rss_mb
    );
    print_online(&b);
    print_ipopt(&b);
    Ok(())
}

/// `bench gait`'s online warm-path rows and the stored tangent.
fn print_online(b: &GaitBench) {
    let w = &b.warm_online;
    println!(
        "online warm path (NLP + solver built once: {:.1} + {:.1} ms; re-target + reload {:.2} + {:.2} ms):",
        1e3 * w.construction_s[0],
        1e3 * w.construction_s[1],
        1e3 * w.retarget_s[0],
        1e3 * w.retarget_s[1]
    );
    for r in &w.runs {
        println!(
            "  {:<32} {:>7.1} ms online ({:>7.1} predictor + solve; predictor {:>5.1}; callbacks {:>5.1}, QP {:>5.1})  {:>3} it.  {}  start inf_pr {:.1e} inf_du {:.1e} |z - z*| {:.1e}  cost (1 ms) rel. diff {:.1e}",
            r.start,
            1e3 * r.online_s,
            1e3 * r.total_s,
            1e3 * r.predictor_s,
            1e3 * r.sqp.eval_s,
            1e3 * r.sqp.qp_s,
            r.iterations,
            r.status,
            r.start_inf_pr,
            r.start_inf_du,
            r.start_error,
            r.cost_rel_diff
        );
    }
    match &w.stored_tangent {
        Ok(t) => println!(
            "  stored tangent: computed with the 0.12 m primitive in {:.1} ms (Hessian {:.1}), {} bytes, reloaded exactly: {}, start {}; online warm (re-target, reload, prediction, iterations; curvature every 2nd Hessian) {:.1} ms, with the tangent's computation {:.1} ms",
            1e3 * t.tangent_s,
            1e3 * t.hessian_s,
            t.file_bytes,
            t.reload_exact,
            t.start,
            1e3 * b.ours_warm_online_s,
            1e3 * b.ours_warm_online_with_tangent_s
        ),
        Err(why) => println!("  no stored tangent: {why}"),
    }
}

/// `bench gait`'s Ipopt rows on the identical NLP.
fn print_ipopt(b: &GaitBench) {
    match &b.ipopt {
        Ok(r) => {
            println!(
                "Ipopt on the identical NLP (f, g agree to {:.1e}, {:.1e} at {} points):",
                r.agreement.f, r.agreement.g, r.agreement.points
            );
            for s in &r.solves {
                println!(
                    "  {:<14} {:>8.2} s  {:>5} it.  {}  f {:.6e}  max violation {:.1e}",
                    s.hessian, s.time_s, s.iterations, s.status, s.f, s.max_violation
                );
            }
            match (b.ipopt_s, b.ratio_ipopt_over_ours) {
                (Some(t), Some(q)) => println!(
                    "  better: {t:.2} s, cost (1 ms) {:.6e}; Ipopt / ours cold = {q:.1}; same optimum (KKT 1e-6, cost 1e-4): {}",
                    b.cost_ipopt.unwrap_or(f64::NAN),
                    b.same_optimum.unwrap_or(false)
                ),
                _ => println!("  no Ipopt run succeeded"),
            }
        }
        Err(e) => println!("Ipopt on the identical NLP: not run ({e})"),
    }
}
