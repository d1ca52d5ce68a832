//! `seawalk bench model`: M + h + both sole Jacobians per evaluation, ours
//! (generated kernels) against Pinocchio's `crba + rnea +
//! computeJointJacobians` (+ the two frame Jacobians) on the same URDF, at
//! its best: no redundant `updateFramePlacements`, and the faster of two
//! root-joint forms (one composite PX-PZ-RY joint, or a chain of three
//! 1-dof joints), both timed in the same run.
use super::external::{build_pinocchio_program, BaselineError};
use super::stats::time_per_call_ns;
use crate::model::{Foot, Model, Vec9};
use crate::util::Rng;
use serde::Serialize;
use std::hint::black_box;
use std::io::Write;
use std::process::{Command, Stdio};

const BASELINE_CPP: &str = include_str!("../../benches/pinocchio_baseline.cpp");
const URDF: &str = include_str!("../../urdf/c_runner.urdf");

/// Result of the model benchmark.
#[derive(Debug, Clone, Serialize)]
pub struct ModelBench {
    /// Ours, fused kernel (M, h, J_l, J_r in one pass) [ns/eval].
    pub ours_ns: f64,
    /// Ours, four separate kernel calls [ns/eval].
    pub ours_separate_ns: f64,
    /// Pinocchio C++, the faster root-joint form [ns/eval].
    pub pinocchio_ns: f64,
    /// That form: `composite` (PX-PZ-RY in one joint) or `chain` (three joints).
    pub pinocchio_root_joint: String,
    /// Pinocchio with the composite root joint [ns/eval].
    pub pinocchio_composite_ns: f64,
    /// Pinocchio with the chain of three root joints [ns/eval].
    pub pinocchio_chain_ns: f64,
    /// ours_ns / pinocchio_ns (goal <= 1, stretch <= 0.5).
    pub ratio_ours_over_pinocchio: f64,
    /// Evaluations per timed repeat.
    pub evals: usize,
}

/// Run the benchmark (single thread, median of 7 repeats each).
pub fn run(evals: usize) -> Result<ModelBench, BaselineError> {
    let model = Model::bundled();
    let mut rng = Rng::new(0);
    let states: Vec<(Vec9, Vec9)> = (0..128)
        .map(|_| {
            let y = model.random_configuration(&mut rng);
            (y, Vec9::from_fn(|_, _| rng.range(-2.0, 2.0)))
        })
        .collect();
    let fused = time_per_call_ns(1, 7, evals, |k| {
        let (y, yd) = &states[k % states.len()];
        black_box(model.mass_bias_sole_jacobians(black_box(y), black_box(yd)));
    })
    .median;
    let separate = time_per_call_ns(1, 7, evals, |k| {
        let (y, yd) = &states[k % states.len()];
        let y = black_box(y);
        black_box(model.mass_matrix(y));
        black_box(model.bias(y, black_box(yd)));
        black_box(model.sole_jacobian(Foot::Left, y));
        black_box(model.sole_jacobian(Foot::Right, y));
    })
    .median;

    let bin = build_pinocchio_program("pinocchio_baseline", BASELINE_CPP)?;
    let urdf = std::env::temp_dir().join(format!("seawalk-bench-{}.urdf", std::process::id()));
    std::fs::write(&urdf, URDF).map_err(|e| BaselineError::Build {
        what: "writing the URDF for the baseline".into(),
        reason: e.to_string(),
    })?;
    let mut input = String::new();
    for (y, yd) in &states {
        for v in y.iter().chain(yd.iter()) {
            input.push_str(&format!("{v:.17e} "));
        }
        input.push('\n');
    }
    let mut child = Command::new(&bin)
        .arg(&urdf)
        .arg(evals.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| BaselineError::Build {
            what: format!("running {}", bin.display()),
            reason: e.to_string(),
        })?;
    child
        .stdin
        .take()
        .expect("piped stdin")
        .write_all(input.as_bytes())
        .map_err(|e| BaselineError::Build {
            what: "feeding the baseline".into(),
            reason: e.to_string(),
        })?;
    let out = child.wait_with_output().map_err(|e| BaselineError::Build {
        what: "waiting for the baseline".into(),
        reason: e.to_string(),
    })?;
    let _ = std::fs::remove_file(&urdf);
    let text = String::from_utf8_lossy(&out.stdout);
    let bad = || BaselineError::Build {
        what: "the Pinocchio baseline".into(),
        reason: format!(
            "unexpected output '{}' {}",
            text.trim(),
            String::from_utf8_lossy(&out.stderr)
        ),
    };
    let tokens: Vec<&str> = text.split_whitespace().collect();
    if !out.status.success() || tokens.len() != 6 {
        return Err(bad());
    }
    let num = |i: usize| tokens[i].parse::<f64>().map_err(|_| bad());
    let (pin_ns, composite_ns, chain_ns, m_diff) = (num(0)?, num(2)?, num(3)?, num(5)?);
    // The two root-joint forms must be the same model.
    if m_diff.is_nan() || m_diff >= 1e-9 {
        return Err(BaselineError::Build {
            what: "the Pinocchio baseline".into(),
            reason: format!("the two root-joint forms disagree on M by {m_diff:e}"),
        });
    }
    Ok(ModelBench {
        ours_ns: fused,
        ours_separate_ns: separate,
        pinocchio_ns: pin_ns,
        pinocchio_root_joint: tokens[1].to_string(),
        pinocchio_composite_ns: composite_ns,
        pinocchio_chain_ns: chain_ns,
        ratio_ours_over_pinocchio: fused / pin_ns,
        evals,
    })
}
