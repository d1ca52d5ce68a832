//! `seawalk stiffness` and `seawalk bench control` (the control work).
use super::bench::BenchOpts;
use super::{load_model, CliError, SeaArg};
use crate::bench::control as bench;
use crate::control::report::{stiffness_report, StiffnessReport};
use crate::model::Posture;
use crate::model::{Mat6, Model};
use crate::util::write_atomic;
use clap::Args;
use std::path::{Path, PathBuf};

/// Arguments of `seawalk stiffness`.
#[derive(Debug, Args)]
pub struct StiffnessArgs {
    /// Named posture: nominal, crouched (knees 0.9 rad) or extended (0.3 rad).
    #[arg(long, value_enum, default_value_t = Posture::Nominal)]
    pub posture: Posture,
    /// SEA data (the K that (25)-(37) use).
    #[command(flatten)]
    pub sea: SeaArg,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write the designed stiffness as a SEA file for `--sea`: the SEA data
    /// given (or the default) with K replaced by K_opt (36) on each leg.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
}

/// Run `seawalk stiffness`.
pub fn run(a: StiffnessArgs) -> Result<(), CliError> {
    let model = load_model(&a.sea)?;
    let r = stiffness_report(&model, a.posture).map_err(|e| format!("stiffness: {e}"))?;
    if let Some(p) = &a.out {
        write_design(&model, &r.k_opt, p)?;
    }
    if a.json {
        let mut v = serde_json::to_value(&r)?;
        v["provenance"] = serde_json::to_value(model.provenance())?;
        if let Some(p) = &a.out {
            v["sea_file_written"] = p.display().to_string().into();
        }
        // K_x_opt_numeric is undefined (null) when no sole length remains ahead.
        super::check_json_finite(&v, "stiffness", &["K_x_opt_numeric"])?;
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        let s = &model.sea().source;
        println!("SEA data: {} (sha256 {})", s.file, &s.sha256[..12]);
        print_report(&r);
        if let Some(p) = &a.out {
            println!("wrote {} (K_opt on each leg; use it as --sea)", p.display());
        }
    }
    Ok(())
}

/// Writes the SEA data of `model` with K = K_opt (`leg`, hip/knee/ankle)
/// on each leg's block and no coupling between the legs.
fn write_design(model: &Model, leg: &[Vec<f64>], p: &Path) -> Result<(), CliError> {
    let mut sea = model.sea().clone();
    sea.K = Mat6::zeros();
    for b in [0, 3] {
        for (i, row) in leg.iter().enumerate() {
            for (j, &k) in row.iter().enumerate() {
                sea.K[(b + i, b + j)] = k;
            }
        }
    }
    let src = &model.sea().source;
    let header = format!(
        "# Designed stiffness K_opt of (36) on each leg (`seawalk stiffness --out`),\n\
         # the other data from {} (sha256 {}).\n",
        src.file,
        &src.sha256[..12.min(src.sha256.len())]
    );
    let text = sea.to_toml(&header);
    // Refuse to write what `--sea` would not read (K_opt not positive definite).
    crate::model::SeaParams::from_toml_str(&text, &p.display().to_string())?;
    write_atomic(p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
    Ok(())
}

fn side_by_side(title: &str, ours: &[Vec<f64>], paper: &[Vec<f64>]) {
    println!("{title}");
    println!("  {:<36} paper", "ours");
    for (a, b) in ours.iter().zip(paper) {
        let f = |r: &[f64]| r.iter().map(|v| format!("{v:>10.0}")).collect::<String>();
        println!("  {:<36} {}", f(a), f(b));
    }
}

fn matrix(title: &str, m: &[Vec<f64>]) {
    println!("{title}");
    for r in m {
        println!(
            "  {}",
            r.iter().map(|v| format!("{v:>10.1}")).collect::<String>()
        );
    }
}

fn print_report(r: &StiffnessReport) {
    let y: Vec<String> = r.y.iter().map(|v| format!("{v:.3}")).collect();
    println!(
        "posture {} (stance {}): y = [{}]",
        r.posture,
        r.stance,
        y.join(", ")
    );
    let kd: Vec<String> = (0..6).map(|i| format!("{:.0}", r.k_joint[i][i])).collect();
    println!("joint stiffness diag K = [{}] Nm/rad", kd.join(", "));
    println!();
    side_by_side(
        "K_CoM, SSP (25) [N/m, N/rad; rows x, z, phi]",
        &r.k_com_ssp,
        &r.k_com_ssp_paper,
    );
    matrix("K_CoM, DSP (26) = K_L + K_R", &r.k_com_dsp_sum);
    matrix(
        "K_CoM, DSP exact closed chain (both soles fixed)",
        &r.k_com_dsp_closed_chain,
    );
    matrix("K_SF, swing sole w.r.t. stance sole (28)", &r.k_swing);
    matrix("M_cart, CoM (29) [kg, kg m, kg m^2]", &r.m_cart_com);
    matrix("D_CoM for xi = 0.3 (generalized eigenvalues)", &r.d_com);
    println!();
    println!(
        "(33)-(34): h = {:.3} m, s_rem = {:.3} m, F_x,max = {:.1} N, W_max(K_x,opt) = {:.3} J",
        r.com_height, r.s_rem, r.f_x_max, r.w_max
    );
    println!(
        "K_x,opt = m g / h = {:.1} N/m (numeric maximum of (34): {:.1}; paper about {:.0})",
        r.k_x_opt, r.k_x_opt_numeric, r.k_x_opt_paper
    );
    println!();
    side_by_side(
        "K_opt per leg (36) [Nm/rad; hip, knee, ankle]",
        &r.k_opt,
        &r.k_opt_paper,
    );
    matrix("K_CoM,var fitted (35)", &r.k_com_var);
    side_by_side(
        "K_CoM,opt,SSP (37)",
        &r.k_com_opt_ssp,
        &r.k_com_opt_ssp_paper,
    );
    println!(
        "fit over {} postures: rms |K_CoM - K_CoM,var|_F = {:.0}; parameters at a bound: {:?}; \
         min eigenvalue of K_opt {:.1} (floor {:.0})",
        r.fit_postures,
        r.fit_rms_frobenius,
        r.fit_at_bound,
        r.fit_min_eigenvalue[1],
        r.fit_min_eigenvalue[0]
    );
    println!();
    println!("Why ours differs from the paper:");
    println!(
        "- Geometry and posture: our URDF is not C-Runner's (link lengths, masses, the \
         knee bend of the posture). (25) maps joint springs through the constrained CoM \
         Jacobian, so K_zz grows roughly with 1/sin^2 of the knee angle and the x-z \
         coupling changes sign with where the CoM sits relative to the ankle."
    );
    println!(
        "- (25) has no gravity (geometric) stiffness and no contact compliance; the \
         paper notes (b) that contact stiffness lowers K_CoM on the real robot."
    );
    println!(
        "- (36): the paper's bounds are garbled; we use 200..800 on the diagonal, \
         |K12|, |K23| <= 1000, and require eigenvalues >= the floor (otherwise the fit \
         drives K_opt to singular). Our posture set is synthetic (no primitives yet); \
         K11 = K22 = 200 on their lower bound, as in the paper."
    );
    println!(
        "- (26) treats the legs as parallel springs; the exact closed chain is stiffer \
         because the CoM depends on both legs' joints."
    );
}

/// `seawalk bench control`.
pub fn bench(o: BenchOpts) -> Result<(), CliError> {
    let b = bench::run(20_000).map_err(|e| format!("bench control: {e}"))?;
    if o.json {
        println!("{}", serde_json::to_string_pretty(&b)?);
        return Ok(());
    }
    println!(
        "control tick ({} ticks, walking-like contact schedule):",
        b.ticks
    );
    println!(
        "  median {:.2} us, p99 {:.2} us (goal <= {:.0} us median: {})",
        b.tick_median_us,
        b.tick_p99_us,
        b.goal_us,
        if b.tick_median_us <= b.goal_us {
            "met"
        } else {
            "missed"
        }
    );
    println!(
        "  baseline in the same run, without the torque-rate rows: median {:.2} us, p99 {:.2} us \
         (ratio {:.2})",
        b.tick_no_rate_rows_median_us, b.tick_no_rate_rows_p99_us, b.tick_over_no_rate_rows
    );
    match b.allocations_per_tick {
        Some(a) => println!("  heap allocations per tick: {a}"),
        None => {
            println!("  heap allocations per tick: not measured (counting allocator not installed)")
        }
    }
    println!(
        "force-distribution QP alone ({} double-support QPs, 6 variables, 15 rows; \
         each solver timed alike: warm-up, 5 x 20 solves, median):",
        b.qps
    );
    println!(
        "  dense active set (ours)  {:>9.2} us",
        b.qp_active_set_median_us
    );
    println!(
        "  clarabel (built once, updated in place, default tolerances) {:>9.2} us   ({:.1}x ours)",
        b.qp_clarabel_median_us, b.clarabel_over_active_set
    );
    println!(
        "  dense KKT, equalities only (lower bound) {:>6.2} us",
        b.qp_dense_kkt_median_us
    );
    println!(
        "  max |x_ours - x_clarabel| = {:.2e} (clarabel at 1e-11), {:.2e} (at its defaults, as timed)",
        b.qp_max_abs_diff, b.qp_max_abs_diff_clarabel_default
    );
    Ok(())
}
