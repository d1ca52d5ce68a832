//! `seawalk nlp list|solve` and `seawalk bench nlp`: the generated NLPs
//! (Hock-Schittkowski set) solved by our SQP, timed against Ipopt.
use super::bench::BenchOpts;
use super::CliError;
use crate::sqp::{
    find_generated, generated_problems, matches_optimum, solve_generated, GeneratedProblem,
    HessianMode, Solver, SqpResult, SqpSettings,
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
            });
            let s = SqpSettings::default().verbose(a.verbose && !a.json);
            let (r, t0) = solve_one(&a.name, s.clone(), mode)?;
            let mut times = vec![t0];
            for _ in 1..a.repeat.max(1) {
                times.push(solve_one(&a.name, s.clone().verbose(false), mode)?.1);
            }
            let t = median(&mut times);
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

/// Ipopt's results from `scripts/nlp_compare.py --ipopt-only --stdout`.
fn ipopt_times() -> Result<serde_json::Value, CliError> {
    let py = crate::bench::external::python();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/nlp_compare.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args(["--ipopt-only", "--stdout"])
        .output()
        .map_err(|e| {
            format!(
                "bench nlp: cannot run `{py}` (set SEAWALK_PYTHON to a Python with casadi): {e}"
            )
        })?;
    if !out.status.success() {
        return Err(format!(
            "bench nlp: `{py} {}` failed (is casadi installed? set SEAWALK_PYTHON): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .trim()
        )
        .into());
    }
    Ok(serde_json::from_slice(&out.stdout)?)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let k = v.len();
    if k == 0 {
        f64::NAN
    } else if k % 2 == 1 {
        v[k / 2]
    } else {
        0.5 * (v[k / 2 - 1] + v[k / 2])
    }
}

/// `seawalk bench nlp`: per problem, our solve time (setup + solve, median
/// of repeated runs) over Ipopt's measured in the same run.
pub fn bench(o: BenchOpts) -> Result<(), CliError> {
    let ip = ipopt_times()?;
    let rows = ip["problems"]
        .as_array()
        .ok_or("bench nlp: bad JSON from the script")?;
    let mut table = Vec::new();
    let mut ratios = Vec::new();
    let (mut ours_ok, mut ipopt_ok, mut t_ours, mut t_ipopt) = (0, 0, 0.0, 0.0);
    if !o.json {
        println!(
            "{:8} {:>18} {:>4} {:>10} | {:>18} {:>4} {:>10} | {:>7}",
            "problem", "ours f", "it", "ours ms", "ipopt f", "it", "ipopt ms", "ratio"
        );
    }
    for row in rows {
        let name = row["name"].as_str().unwrap_or("");
        let Some(desc) = find_generated(name) else {
            continue;
        };
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..7 {
            let t = Instant::now();
            let (r, _) = solve_generated(desc, SqpSettings::default())?;
            times.push(t.elapsed().as_secs_f64());
            last = Some(r);
        }
        let r = last.ok_or("bench nlp: no run")?;
        let ours = median(&mut times);
        let ti = row["ipopt"]["solve_time_s"].as_f64().unwrap_or(f64::NAN);
        let fi = row["ipopt"]["f"].as_f64().unwrap_or(f64::NAN);
        let ok_o = r.status.is_solved() && matches_optimum(r.f, desc.f_opt);
        let ok_i =
            row["ipopt"]["success"].as_bool().unwrap_or(false) && matches_optimum(fi, desc.f_opt);
        ours_ok += ok_o as usize;
        ipopt_ok += ok_i as usize;
        t_ours += ours;
        t_ipopt += ti;
        let ratio = ours / ti;
        ratios.push(ratio);
        if !o.json {
            println!(
                "{:8} {:>18.10e} {:>4} {:>10.4} | {:>18.10e} {:>4} {:>10.4} | {:>7.4}{}{}",
                name,
                r.f,
                r.iterations,
                1e3 * ours,
                fi,
                row["ipopt"]["iterations"],
                1e3 * ti,
                ratio,
                if ok_o { "" } else { "  ours-miss" },
                if ok_i { "" } else { "  ipopt-miss" }
            );
        }
        table.push(
            serde_json::json!({"name": name, "ours_s": ours, "ipopt_s": ti, "ratio": ratio,
            "ours_ok": ok_o, "ipopt_ok": ok_i, "ours_status": r.status.as_str()}),
        );
    }
    let med = median(&mut ratios);
    let summary = serde_json::json!({
        "problems": table.len(), "ours_success": ours_ok, "ipopt_success": ipopt_ok,
        "median_time_ratio": med, "total_time_ratio": t_ours / t_ipopt,
        "baseline": "Ipopt (CasADi nlpsol, same machine, same run)",
    });
    if o.json {
        println!(
            "{}",
            serde_json::json!({"summary": summary, "problems": table})
        );
    } else {
        println!(
            "success: ours {ours_ok}/{n}, ipopt {ipopt_ok}/{n}; time ours/ipopt: median {med:.4}, total {:.4}",
            t_ours / t_ipopt,
            n = table.len()
        );
    }
    Ok(())
}
