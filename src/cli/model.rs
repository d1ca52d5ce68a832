//! `seawalk model check|eval|info` and `seawalk bench model`.
use super::bench::BenchOpts;
use super::CliError;
use crate::model::{stamp, Foot, Mat3x9, Model, ModelError, SeaParams, Vec9, JOINT_NAMES};
use crate::util::{matrix_rows, Rng};
use clap::{Args, Subcommand};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Model commands.
#[derive(Debug, Subcommand)]
pub enum ModelCmd {
    /// Compare the kernels compiled into this binary, generated/ on disk and
    /// what it is generated from (URDF, codegen/*.py); validate the SEA file.
    Check(CheckArgs),
    /// Evaluate the kernels at random or given states; JSON to stdout.
    Eval(EvalArgs),
    /// Mass, CoM height, hip inertia and kernel sizes of the bundled robot.
    Info,
}

/// Arguments of `model check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// URDF the kernels must come from (missing or unreadable: an error).
    #[arg(long, default_value = stamp::DEFAULT_URDF)]
    pub urdf: PathBuf,
    /// Checkout whose generated/ and codegen/ are compared.
    #[arg(long, default_value = ".")]
    pub root: PathBuf,
    /// SEA data to validate.
    #[arg(long, default_value = "urdf/c_runner.toml")]
    pub sea: PathBuf,
}

/// Arguments of `model eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Number of random states (joints within limits).
    #[arg(long, conflicts_with = "state")]
    pub random: Option<usize>,
    /// RNG seed for --random.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// JSON file `{"samples": [{"y": [9], "yd": [9], "ydd": [9]}, ...]}` (yd, ydd default 0).
    #[arg(long)]
    pub state: Option<PathBuf>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    samples: Vec<StateIn>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateIn {
    y: Vec<f64>,
    #[serde(default)]
    yd: Option<Vec<f64>>,
    #[serde(default)]
    ydd: Option<Vec<f64>>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Sample {
    y: Vec<f64>,
    yd: Vec<f64>,
    ydd: Vec<f64>,
    M: Vec<Vec<f64>>,
    h: Vec<f64>,
    g: Vec<f64>,
    O: Vec<f64>,
    com: Vec<f64>,
    J_com: Vec<Vec<f64>>,
    J_l: Vec<Vec<f64>>,
    J_r: Vec<Vec<f64>>,
    sole_l: Vec<f64>,
    sole_r: Vec<f64>,
}

fn sample(model: &Model, y: Vec9, yd: Vec9, ydd: Vec9) -> Sample {
    let j: [Mat3x9; 2] = [
        model.sole_jacobian(Foot::Left, &y),
        model.sole_jacobian(Foot::Right, &y),
    ];
    Sample {
        y: y.as_slice().to_vec(),
        yd: yd.as_slice().to_vec(),
        ydd: ydd.as_slice().to_vec(),
        M: matrix_rows(&model.mass_matrix(&y)),
        h: model.bias(&y, &yd).as_slice().to_vec(),
        g: model.gravity(&y).as_slice().to_vec(),
        O: model.inverse_dynamics(&y, &yd, &ydd).as_slice().to_vec(),
        com: model.com(&y).as_slice().to_vec(),
        J_com: matrix_rows(&model.com_jacobian(&y)),
        J_l: matrix_rows(&j[0]),
        J_r: matrix_rows(&j[1]),
        sole_l: model.sole_pose(Foot::Left, &y).as_slice().to_vec(),
        sole_r: model.sole_pose(Foot::Right, &y).as_slice().to_vec(),
    }
}

fn vec9(v: &[f64], file: &Path, field: String) -> Result<Vec9, ModelError> {
    let bad = |reason: String| ModelError::State {
        file: file.display().to_string(),
        field: field.clone(),
        reason,
    };
    if v.len() != 9 {
        return Err(bad(format!("needs 9 numbers, got {}", v.len())));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(bad("not finite".into()));
    }
    Ok(Vec9::from_column_slice(v))
}

fn read_states(path: &Path) -> Result<Vec<(Vec9, Vec9, Vec9)>, ModelError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    let sf: StateFile = serde_json::from_str(&text).map_err(|e| ModelError::State {
        file: file.clone(),
        field: "json".into(),
        reason: e.to_string(),
    })?;
    sf.samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let zero = vec![0.0; 9];
            Ok((
                vec9(&s.y, path, format!("samples[{i}].y"))?,
                vec9(
                    s.yd.as_ref().unwrap_or(&zero),
                    path,
                    format!("samples[{i}].yd"),
                )?,
                vec9(
                    s.ydd.as_ref().unwrap_or(&zero),
                    path,
                    format!("samples[{i}].ydd"),
                )?,
            ))
        })
        .collect()
}

impl Sample {
    /// The first non-finite output, by name (an overflow is an error, never
    /// a `null` in the JSON).
    fn non_finite(&self) -> Option<String> {
        let vecs: [(&str, &[f64]); 9] = [
            ("y", &self.y),
            ("yd", &self.yd),
            ("ydd", &self.ydd),
            ("h", &self.h),
            ("g", &self.g),
            ("O", &self.O),
            ("com", &self.com),
            ("sole_l", &self.sole_l),
            ("sole_r", &self.sole_r),
        ];
        let mats: [(&str, &Vec<Vec<f64>>); 4] = [
            ("M", &self.M),
            ("J_com", &self.J_com),
            ("J_l", &self.J_l),
            ("J_r", &self.J_r),
        ];
        vecs.iter()
            .find_map(|(n, v)| {
                v.iter()
                    .position(|x| !x.is_finite())
                    .map(|i| format!("{n}[{i}]"))
            })
            .or_else(|| {
                mats.iter().find_map(|(n, m)| {
                    m.iter().enumerate().find_map(|(i, r)| {
                        r.iter()
                            .position(|x| !x.is_finite())
                            .map(|j| format!("{n}[{i}][{j}]"))
                    })
                })
            })
    }
}

/// `model eval`: samples are computed and written one at a time, so
/// `--random N` needs memory independent of N.
fn eval(a: EvalArgs) -> Result<(), CliError> {
    use std::io::Write as _;
    let model = Model::bundled();
    let given = match (&a.state, a.random) {
        (Some(p), _) => Some(read_states(p)?),
        (None, Some(_)) => None,
        (None, None) => return Err("model eval: give --random N or --state FILE".into()),
    };
    let n = given.as_ref().map_or(a.random.unwrap_or(0), |g| g.len());
    let mut rng = Rng::new(a.seed);
    let stdout = std::io::stdout();
    let mut w = std::io::BufWriter::new(stdout.lock());
    // A closed pipe ends the output quietly (SIGPIPE is restored in main).
    let _ = w.write_all(b"{\"samples\":[");
    for i in 0..n {
        let (y, yd, ydd) = match &given {
            Some(g) => g[i],
            None => {
                let y = model.random_configuration(&mut rng);
                let yd = Vec9::from_fn(|_, _| rng.range(-2.0, 2.0));
                let ydd = Vec9::from_fn(|_, _| rng.range(-5.0, 5.0));
                (y, yd, ydd)
            }
        };
        let smp = sample(&model, y, yd, ydd);
        if let Some(field) = smp.non_finite() {
            let _ = w.flush();
            let src = a
                .state
                .as_ref()
                .map_or("--random".to_string(), |p| p.display().to_string());
            return Err(format!(
                "{src}: samples[{i}]: the output {field} is not finite (the state overflows the model)"
            )
            .into());
        }
        if i > 0 {
            let _ = w.write_all(b",");
        }
        serde_json::to_writer(&mut w, &smp)?;
    }
    let _ = w.write_all(b"]}\n");
    let _ = w.flush();
    Ok(())
}

/// Run a model command.
pub fn run(cmd: ModelCmd) -> Result<(), CliError> {
    match cmd {
        ModelCmd::Check(a) => {
            let compared = stamp::check(&stamp::CheckPaths {
                urdf: a.urdf.clone(),
                root: a.root.clone(),
            })?;
            SeaParams::from_toml_file(&a.sea)?;
            println!(
                "ok: kernels compiled into this binary: URDF SHA-256 {}, generator {} ({})",
                stamp::generated_sha256(),
                stamp::Stamp::compiled().generator_sha256,
                stamp::generator_version(),
            );
            for c in compared {
                println!("  {c}");
            }
            println!("  SEA file {}: valid", a.sea.display());
            Ok(())
        }
        ModelCmd::Eval(a) => eval(a),
        ModelCmd::Info => {
            let m = Model::bundled();
            let y = m.nominal_posture();
            let mm = m.mass_matrix(&y);
            println!(
                "robot: {} kg, CoM height {:.3} m in the nominal posture",
                m.total_mass(),
                m.com(&y)[1]
            );
            println!(
                "hip link-side inertia (nominal posture): {:.3} kg m^2",
                mm[(3, 3)]
            );
            println!("joints: {}", JOINT_NAMES.join(", "));
            let f = m.foot();
            println!(
                "foot: heel {:.3} m, toe {:.3} m from the sole frame",
                f.heel, f.toe
            );
            println!("kernels (CasADi instructions after CSE):");
            let mut total = 0;
            for (n, c) in seawalk_generated::model::KERNEL_INSTRUCTIONS {
                println!("  {n:32} {c:7}");
                total += c;
            }
            println!("  {:32} {total:7}", "total");
            Ok(())
        }
    }
}

/// `seawalk bench model`.
pub fn bench(o: BenchOpts) -> Result<(), CliError> {
    let r = crate::bench::model::run(200_000)?;
    if o.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "M + h + J_l + J_r per evaluation (median of 7 x {} evals, one thread)",
            r.evals
        );
        println!("  ours (fused kernel)       {:9.1} ns", r.ours_ns);
        println!("  ours (separate kernels)   {:9.1} ns", r.ours_separate_ns);
        println!(
            "  Pinocchio (C++)           {:9.1} ns   (faster root joint: {}; composite {:.1} ns, chain {:.1} ns)",
            r.pinocchio_ns, r.pinocchio_root_joint, r.pinocchio_composite_ns, r.pinocchio_chain_ns
        );
        println!(
            "  ratio ours / Pinocchio    {:9.3}   (goal <= 1.0, stretch <= 0.5)",
            r.ratio_ours_over_pinocchio
        );
    }
    Ok(())
}
