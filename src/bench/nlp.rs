//! `seawalk bench nlp [--scaling]`: our SQP against Ipopt (CasADi
//! `nlpsol`, through `scripts/nlp_compare.py`) in the same run, on the
//! Hock-Schittkowski set or on the scaling families of `codegen/scaling`
//! (N = 30, 100, 300, 1000): iterations, time, ratio, same optimum, and how
//! time grows with N.
use super::stats::median;
use crate::sqp::{
    find_generated, matches_optimum, solve_generated, GeneratedProblem, HessianMode, Solver,
    SqpError, SqpSettings,
};
use std::time::Instant;

/// Why the NLP benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum NlpBenchError {
    /// The Ipopt baseline (Python, casadi, the script) failed.
    #[error("{0}")]
    Baseline(String),
    /// A generated problem was rejected by the solver.
    #[error(transparent)]
    Sqp(#[from] SqpError),
}

/// Ipopt's results from `scripts/nlp_compare.py --ipopt-only --stdout`.
fn ipopt_times(args: &[&str]) -> Result<serde_json::Value, NlpBenchError> {
    let py = crate::bench::external::python();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/nlp_compare.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .args(["--ipopt-only", "--stdout"])
        .args(args)
        .output()
        .map_err(|e| {
            NlpBenchError::Baseline(format!(
                "bench nlp: cannot run `{py}` (set SEAWALK_PYTHON to a Python with casadi): {e}"
            ))
        })?;
    if !out.status.success() {
        return Err(NlpBenchError::Baseline(format!(
            "bench nlp: `{py} {}` failed (is casadi installed? set SEAWALK_PYTHON): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .trim()
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| NlpBenchError::Baseline(e.to_string()))
}

/// `seawalk bench nlp`: per problem, our solve time (setup + solve, median
/// of repeated runs) over Ipopt's measured in the same run.
pub fn hock_schittkowski(json: bool) -> Result<(), NlpBenchError> {
    let ip = ipopt_times(&[])?;
    let rows = ip["problems"]
        .as_array()
        .ok_or(NlpBenchError::Baseline("bad JSON from the script".into()))?;
    let mut table = Vec::new();
    let mut ratios = Vec::new();
    let (mut ours_ok, mut ipopt_ok, mut t_ours, mut t_ipopt) = (0, 0, 0.0, 0.0);
    if !json {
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
        let r = last.expect("seven runs");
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
        if !json {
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
    if json {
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

/// One row of `bench nlp --scaling`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ScalingRow {
    /// Family (file stem).
    pub family: String,
    /// Instance name.
    pub name: String,
    /// Grid size N.
    pub grid: usize,
    /// Variables.
    pub n: usize,
    /// Constraints.
    pub m: usize,
    /// Our setup + solve, median [s].
    pub ours_s: f64,
    /// Ipopt's solver call, median [s].
    pub ipopt_s: f64,
    /// `ours_s / ipopt_s`; an upper bound when Ipopt was capped.
    pub ratio: f64,
    /// Our SQP iterations.
    pub ours_iterations: usize,
    /// Ipopt's iterations.
    pub ipopt_iterations: i64,
    /// Ipopt's return status (`Solve_Succeeded`, `Maximum_CpuTime_Exceeded`, ...).
    pub ipopt_status: String,
    /// Ipopt stopped at the CPU-time or iteration cap: `ipopt_s` is a lower
    /// bound on its time and `ratio` an upper bound on ours over it.
    pub ipopt_capped: bool,
    /// Both solved and the objectives agree to 1e-6 relative.
    pub same_optimum: bool,
    /// Our status.
    pub ours_status: String,
    /// Our mean time per QP [s].
    pub qp_mean_s: f64,
    /// Our QP solves.
    pub qp_solves: u64,
    /// With `--lbfgs`: the same instance with `--hessian lbfgs` (one run).
    pub lbfgs: Option<LbfgsColumns>,
}

/// The L-BFGS columns of a scaling row.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LbfgsColumns {
    /// Setup + solve, one run [s].
    pub s: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Status.
    pub status: String,
    /// Solved at Ipopt's optimum (1e-6 relative).
    pub same_optimum: bool,
    /// `s / ipopt_s`.
    pub ratio: f64,
    /// QP fallbacks to clarabel.
    pub qp_fallbacks: u64,
}

/// Largest N of the `--lbfgs` columns: the double integrator at N = 1000
/// ran beyond 300 s with L-BFGS (a quasi-Newton model needs many more
/// iterations than the exact one), too long for one benchmark run.
const LBFGS_MAX_GRID: usize = 300;

/// One L-BFGS solve of `name` against Ipopt's `fi` and time `ti`.
fn lbfgs_columns(name: &str, fi: f64, ti: f64) -> Result<Option<LbfgsColumns>, NlpBenchError> {
    let Some(desc) = find_generated(name) else {
        return Ok(None);
    };
    let t = Instant::now();
    let set = SqpSettings::default().hessian(HessianMode::Lbfgs);
    let mut sv = Solver::new(GeneratedProblem::new(desc), set)?;
    let r = sv.solve();
    let s = t.elapsed().as_secs_f64();
    Ok(Some(LbfgsColumns {
        s,
        iterations: r.iterations,
        status: r.status.as_str().to_string(),
        same_optimum: r.status.is_solved() && matches_optimum(r.f, Some(fi)),
        ratio: s / ti,
        qp_fallbacks: r.qp.fallbacks,
    }))
}

/// `log(t2 / t1) / log(N2 / N1)`: the exponent of the time's growth.
fn growth(
    rows: &[ScalingRow],
    family: &str,
    n1: usize,
    n2: usize,
    t: fn(&ScalingRow) -> f64,
) -> f64 {
    let at = |g| {
        rows.iter()
            .find(|r| r.family == family && r.grid == g)
            .map(t)
    };
    match (at(n1), at(n2)) {
        (Some(a), Some(b)) => (b / a).ln() / (n2 as f64 / n1 as f64).ln(),
        _ => f64::NAN,
    }
}

/// Limits of each Ipopt call in `bench nlp --scaling`, so that one run
/// gives the whole table (Ipopt on the hanging chain at N = 1000 ran for
/// over 1500 s without finishing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IpoptCap {
    /// Ipopt's `max_cpu_time` [s].
    pub cpu_s: f64,
    /// Ipopt's `max_iter`.
    pub iterations: u32,
}

impl Default for IpoptCap {
    fn default() -> Self {
        IpoptCap {
            cpu_s: 60.0,
            iterations: 3000,
        }
    }
}

/// `seawalk bench nlp --scaling`: every family instance, ours (median of
/// 3 setup + solve) against Ipopt (median of 3 solver calls, one if it hit
/// `cap`) in the same run; `progress` hears of each instance.
pub fn scaling_rows(
    max_grid: Option<usize>,
    cap: IpoptCap,
    lbfgs: bool,
    mut progress: impl FnMut(&str),
) -> Result<Vec<ScalingRow>, NlpBenchError> {
    let g = max_grid.unwrap_or(usize::MAX).to_string();
    let (cpu, it) = (cap.cpu_s.to_string(), cap.iterations.to_string());
    let ip = ipopt_times(&[
        "--scaling",
        "--repeat",
        "3",
        "--max-grid",
        &g,
        "--ipopt-max-cpu",
        &cpu,
        "--ipopt-max-iter",
        &it,
    ])?;
    let rows = ip["problems"]
        .as_array()
        .ok_or(NlpBenchError::Baseline("bad JSON from the script".into()))?;
    let mut out = Vec::new();
    for row in rows {
        let name = row["name"].as_str().unwrap_or("");
        let Some(desc) = find_generated(name) else {
            continue;
        };
        progress(name);
        let (family, grid) = match name.rsplit_once("_n") {
            Some((f, g)) => (f.to_string(), g.parse().unwrap_or(0)),
            None => (name.to_string(), 0),
        };
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..3 {
            let t = Instant::now();
            let (r, _) = solve_generated(desc, SqpSettings::default())?;
            times.push(t.elapsed().as_secs_f64());
            last = Some(r);
        }
        let r = last.expect("three runs");
        let ours = median(&mut times);
        let ti = row["ipopt"]["solve_time_s"].as_f64().unwrap_or(f64::NAN);
        let fi = row["ipopt"]["f"].as_f64().unwrap_or(f64::NAN);
        let ok_i = row["ipopt"]["success"].as_bool().unwrap_or(false);
        let lb = if lbfgs && grid <= LBFGS_MAX_GRID {
            lbfgs_columns(name, fi, ti)?
        } else {
            None
        };
        out.push(ScalingRow {
            family,
            name: name.to_string(),
            grid,
            n: desc.n,
            m: desc.m,
            ours_s: ours,
            ipopt_s: ti,
            ratio: ours / ti,
            ours_iterations: r.iterations,
            ipopt_iterations: row["ipopt"]["iterations"].as_i64().unwrap_or(-1),
            ipopt_status: row["ipopt"]["status"].as_str().unwrap_or("?").to_string(),
            ipopt_capped: row["ipopt"]["capped"].as_bool().unwrap_or(false),
            same_optimum: ok_i && r.status.is_solved() && matches_optimum(r.f, Some(fi)),
            ours_status: r.status.as_str().to_string(),
            qp_mean_s: r.timings.qp_mean_s(),
            qp_solves: r.timings.qp_solves,
            lbfgs: lb,
        });
    }
    Ok(out)
}

/// Print the scaling table (or its JSON) with the growth exponents from
/// N = 100 to 1000 (to the largest N run) for ours and Ipopt.
pub fn scaling(
    json: bool,
    max_grid: Option<usize>,
    cap: IpoptCap,
    lbfgs: bool,
) -> Result<(), NlpBenchError> {
    let rows = scaling_rows(max_grid, cap, lbfgs, |name| {
        eprintln!("bench nlp --scaling: {name}")
    })?;
    let mut families: Vec<&str> = rows.iter().map(|r| r.family.as_str()).collect();
    families.dedup();
    let top = rows.iter().map(|r| r.grid).max().unwrap_or(1000);
    let growth_rows: Vec<serde_json::Value> = families
        .iter()
        .map(|f| {
            serde_json::json!({"family": f,
                "ours_exponent_100_1000": growth(&rows, f, 100, top, |r| r.ours_s),
                "ipopt_exponent_100_1000": growth(&rows, f, 100, top, |r| r.ipopt_s)})
        })
        .collect();
    if json {
        let v = serde_json::json!({"rows": rows, "growth": growth_rows,
            "baseline": "Ipopt (CasADi nlpsol, same machine, same run)",
            "ipopt_cap": {"max_cpu_time_s": cap.cpu_s, "max_iter": cap.iterations}});
        println!("{v}");
        return Ok(());
    }
    println!(
        "Ipopt capped at {} s CPU and {} iterations per call; a capped row's ratio is an upper bound (<=)",
        cap.cpu_s, cap.iterations
    );
    println!(
        "{:26} {:>5} {:>5} | {:>9} {:>4} {:>8} | {:>9} {:>4} | {:>8} same optimum",
        "problem", "n", "m", "ours ms", "it", "QP ms", "ipopt ms", "it", "ratio"
    );
    for r in &rows {
        let bound = if r.ipopt_capped { "<=" } else { "" };
        println!(
            "{:26} {:>5} {:>5} | {:>9.2} {:>4} {:>8.3} | {:>9.2} {:>4} | {:>2}{:>6.3} {}{}{}",
            r.name,
            r.n,
            r.m,
            1e3 * r.ours_s,
            r.ours_iterations,
            1e3 * r.qp_mean_s,
            1e3 * r.ipopt_s,
            r.ipopt_iterations,
            bound,
            r.ratio,
            r.same_optimum,
            if r.ours_status == "solved" {
                String::new()
            } else {
                format!(" (ours {})", r.ours_status)
            },
            if r.ipopt_capped {
                format!(" (ipopt {})", r.ipopt_status)
            } else {
                String::new()
            }
        );
        if let Some(l) = &r.lbfgs {
            println!(
                "{:26} L-BFGS: {:.2} ms, {} it, ratio {:.3}, {}, same optimum {}, {} QP fallbacks",
                "",
                1e3 * l.s,
                l.iterations,
                l.ratio,
                l.status,
                l.same_optimum,
                l.qp_fallbacks
            );
        }
    }
    for g in &growth_rows {
        println!(
            "{}: time ~ N^{:.2} (ours) vs N^{:.2} (Ipopt) from N = 100 to {top}",
            g["family"].as_str().unwrap_or(""),
            g["ours_exponent_100_1000"].as_f64().unwrap_or(f64::NAN),
            g["ipopt_exponent_100_1000"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
