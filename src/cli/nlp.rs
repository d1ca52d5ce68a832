//! `seawalk nlp list|solve` and `seawalk bench nlp`: the generated NLPs
//! (Hock-Schittkowski set) solved by our SQP, timed against Ipopt.
use super::bench::BenchOpts;
use super::CliError;
use crate::sqp::{
    find_generated, generated_problems, solve_generated, GeneratedProblem, HessianMode, QpMethod,
    Solver, SqpResult, SqpSettings,
};
use clap::{Args, Subcommand, ValueEnum};
use std::time::Instant;

/// NLP commands.
#[derive(Debug, Subcommand)]
pub enum NlpCmd {
    /// List the generated problems.
    List,
    /// Solve one generated problem from its standard starting point.
    Solve(SolveArgs),
}

/// Hessian choice on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum HessianArg {
    /// Exact Lagrangian Hessian (convexified).
    Exact,
    /// Damped BFGS.
    Bfgs,
    /// Gauss-Newton (problems that define residuals `r`).
    GaussNewton,
    /// Limited-memory damped BFGS (no n x n matrix).
    Lbfgs,
}

/// QP method on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum QpArg {
    /// By problem size (see docs/sqp.md).
    Auto,
    /// clarabel's interior point only.
    Clarabel,
    /// Goldfarb-Idnani dual active set (dense Hessian), clarabel as fallback.
    DenseActiveSet,
    /// Sparse primal-dual active set (fixed-pattern KKT), clarabel as fallback.
    SparseActiveSet,
}

impl From<QpArg> for QpMethod {
    fn from(a: QpArg) -> Self {
        match a {
            QpArg::Auto => QpMethod::Auto,
            QpArg::Clarabel => QpMethod::Clarabel,
            QpArg::DenseActiveSet => QpMethod::DenseActiveSet,
            QpArg::SparseActiveSet => QpMethod::SparseActiveSet,
        }
    }
}

/// Arguments of `nlp solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Problem name (see `seawalk nlp list`).
    pub name: String,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Print the iteration log.
    #[arg(long)]
    pub verbose: bool,
    /// Solve this many times and report the median time (warm caches).
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Hessian model; default: BFGS, then exact if BFGS does not solve it.
    #[arg(long, value_enum)]
    pub hessian: Option<HessianArg>,
    /// QP subproblem method.
    #[arg(long, value_enum, default_value_t = QpArg::Auto)]
    pub qp: QpArg,
}

fn solve_one(
    name: &str,
    settings: SqpSettings,
    mode: Option<HessianMode>,
) -> Result<(SqpResult, f64), CliError> {
    let desc = find_generated(name)
        .ok_or_else(|| format!("nlp: no generated problem `{name}` (see `seawalk nlp list`)"))?;
    let t = Instant::now();
    let r = match mode {
        Some(m) => Solver::new(GeneratedProblem::new(desc), settings.hessian(m))?
            .solve()
            .clone(),
        None => solve_generated(desc, settings)?.0,
    };
    Ok((r, t.elapsed().as_secs_f64()))
}

/// Run an NLP command.
pub fn run(cmd: NlpCmd) -> Result<(), CliError> {
    match cmd {
        NlpCmd::List => {
            for d in generated_problems() {
                let fo = d.f_opt.map(|v| format!("{v:.10e}")).unwrap_or("-".into());
                println!(
                    "{:8} n={:<3} m={:<3} f_opt={:<18} {}",
                    d.name, d.n, d.m, fo, d.doc
                );
            }
            Ok(())
        }
        NlpCmd::Solve(a) => {
            let mode = a.hessian.map(|h| match h {
                HessianArg::Exact => HessianMode::Exact,
                HessianArg::Bfgs => HessianMode::Bfgs,
                HessianArg::GaussNewton => HessianMode::GaussNewton,
                HessianArg::Lbfgs => HessianMode::Lbfgs,
            });
            let s = SqpSettings::default()
                .verbose(a.verbose && !a.json)
                .qp_method(a.qp.into());
            let (r, t0) = solve_one(&a.name, s.clone(), mode)?;
            let mut times = vec![t0];
            for _ in 1..a.repeat.max(1) {
                times.push(solve_one(&a.name, s.clone().verbose(false), mode)?.1);
            }
            let t = crate::bench::stats::Stats::of(&mut times).map_or(f64::NAN, |s| s.median);
            let f_opt = find_generated(&a.name).and_then(|d| d.f_opt);
            if a.json {
                let v = serde_json::json!({
                    "name": a.name,
                    "status": r.status.as_str(),
                    "f": r.f,
                    "f_opt": f_opt,
                    "x": r.x,
                    "iterations": r.iterations,
                    "solve_time_s": t,
                    "timings": {"total_s": r.timings.total_s, "qp_s": r.timings.qp_s,
                        "qp_solves": r.timings.qp_solves, "qp_max_s": r.timings.qp_max_s,
                        "hessian_s": r.timings.hessian_s, "eval_s": r.timings.eval_s},
                    "qp": {"method": format!("{:?}", r.qp.method), "solves": r.qp.solves,
                        "active_set_solves": r.qp.active_set_solves, "fallbacks": r.qp.fallbacks,
                        "warm_hits": r.qp.warm_hits, "mean_active": r.qp.mean_active,
                        "time_s": r.qp.time_s},
                    "kkt": {"primal": r.kkt.primal, "dual": r.kkt.dual, "compl": r.kkt.compl},
                });
                println!("{v}");
            } else {
                println!("problem     {}", a.name);
                println!("status      {}", r.status);
                println!("f           {:.12e}", r.f);
                if let Some(fo) = f_opt {
                    println!("f_opt       {fo:.12e} (published)");
                }
                println!(
                    "kkt         primal {:.2e}  dual {:.2e}  compl {:.2e}",
                    r.kkt.primal, r.kkt.dual, r.kkt.compl
                );
                println!(
                    "iterations  {} (QP iterations {})",
                    r.iterations, r.qp_iterations
                );
                let tm = &r.timings;
                println!(
                    "time        {:.3} ms (last solve: QP {:.3} ms in {} solves, mean {:.3} ms, max {:.3} ms; Hessian {:.3} ms; callbacks {:.3} ms)",
                    1e3 * t,
                    1e3 * tm.qp_s,
                    tm.qp_solves,
                    1e3 * tm.qp_mean_s(),
                    1e3 * tm.qp_max_s,
                    1e3 * tm.hessian_s,
                    1e3 * tm.eval_s
                );
                let q = &r.qp;
                println!(
                    "qp          {:?}: {} solves, {} active set ({} warm hits, mean working set {:.1}), {} fallbacks to clarabel",
                    q.method, q.solves, q.active_set_solves, q.warm_hits, q.mean_active, q.fallbacks
                );
            }
            if !r.status.is_solved() {
                // Ran, but did not succeed: exit code 1 (see cli::exit_code).
                return Err(super::NotSucceeded(format!(
                    "nlp solve {}: ended `{}`, not solved",
                    a.name,
                    r.status.as_str()
                ))
                .into());
            }
            Ok(())
        }
    }
}

/// `seawalk bench nlp [--scaling]`.
pub fn bench(a: NlpBenchArgs) -> Result<(), CliError> {
    if a.scaling {
        let cap = crate::bench::nlp::IpoptCap {
            cpu_s: a.ipopt_max_cpu,
            iterations: a.ipopt_max_iter,
        };
        Ok(crate::bench::nlp::scaling(
            a.opts.json,
            a.max_grid,
            cap,
            a.lbfgs,
        )?)
    } else {
        Ok(crate::bench::nlp::hock_schittkowski(a.opts.json)?)
    }
}

/// Arguments of `bench nlp`.
#[derive(Debug, Args)]
pub struct NlpBenchArgs {
    #[command(flatten)]
    /// Output options.
    pub opts: BenchOpts,
    /// The scaling families (double integrator, hanging chain at N = 30,
    /// 100, 300, 1000) instead of the Hock-Schittkowski set.
    #[arg(long)]
    pub scaling: bool,
    /// With `--scaling`: only grid sizes up to this N (default: all, up to 1000).
    #[arg(long)]
    pub max_grid: Option<usize>,
    /// With `--scaling`: Ipopt's CPU-time limit per call [s]; a capped row
    /// says so (`ipopt_status`) and its ratio is an upper bound.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    pub ipopt_max_cpu: f64,
    /// With `--scaling`: Ipopt's iteration limit per call.
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(1..))]
    pub ipopt_max_iter: u32,
    /// With `--scaling`: also solve each instance up to N = 300 with
    /// limited-memory BFGS (`--hessian lbfgs`, one run each) and print its
    /// columns next to the default (exact) ones.
    #[arg(long)]
    pub lbfgs: bool,
}

/// A finite, positive number of seconds.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}
