//! `seawalk bench gait`'s online warm solves: one NLP and SQP solver per
//! settings re-targeted from 0.12 to 0.14 m ([`StepSolver`]), from several
//! starts, each checked on the 1 ms grid against the cold 0.14 m solve.
//! The online path proper is the last run: the tangent computed when the
//! 0.12 m primitive was solved and stored with it (`tangent.json`, here a
//! JSON round trip), so online only the prediction and the iterations,
//! with the online settings ([`GaitSettings::for_online_warm`]); the run
//! before it is the same with the curvature evaluated every time.
use crate::gait::{
    verify, Curves, GaitError, GaitSettings, Primitive, StartKind, StepSolver, StoredTangent,
    WarmSolve,
};
use crate::model::Model;
use serde::Serialize;
use std::time::Instant;

/// The online warm solves ([`StepSolver`]): construction once, then each
/// start re-targeted from the same 0.12 m solution.
#[derive(Debug, Clone, Serialize)]
pub struct WarmBench {
    /// Building the NLP, then the SQP solver (what `optimize` pays per
    /// call, outside `solve_time_s`) [s].
    pub construction_s: [f64; 2],
    /// Re-targeting the built NLP to 0.14 m, then reloading the solver
    /// (scaling at the default guess, first evaluation): what the online
    /// path pays instead [s].
    pub retarget_s: [f64; 2],
    /// One run per start: `x` (the 0.12 m solution), `x_lambda` (with its
    /// multipliers), `tangent_x`, `tangent_x_lambda` (the first-order
    /// predictor computed in the run, without and with the predicted
    /// multipliers), `tangent_x_lambda_exact_curvature` (that start, solved
    /// with the compiled exact curvature after the first small step),
    /// `stored_tangent_exact_curvature` (the same, from the tangent stored
    /// with the 0.12 m primitive), and `stored_tangent_online` (that, with
    /// the online settings [`GaitSettings::for_online_warm`]: the curvature
    /// at every second Hessian; the online path).
    pub runs: Vec<WarmRun>,
    /// The stored tangent of the last run, or why there is none.
    pub stored_tangent: Result<StoredBench, String>,
}

/// The stored tangent: what it costs where it is computed, and its file.
#[derive(Debug, Clone, Serialize)]
pub struct StoredBench {
    /// Computing it when the 0.12 m primitive was solved (not online) [s].
    pub tangent_s: f64,
    /// Of which the exact Hessian [s].
    pub hessian_s: f64,
    /// Size of its `tangent.json` [bytes].
    pub file_bytes: usize,
    /// The reloaded file equals the computed tangent bit for bit.
    pub reload_exact: bool,
    /// How the online solve started (`predicted`, or the fallback's reason).
    pub start: String,
}

/// The SQP's own time split of one solve [s].
#[derive(Debug, Clone, Copy, Serialize)]
pub struct SqpSplit {
    /// Inside the NLP's callbacks (values, Jacobians, the exact curvature).
    pub eval_s: f64,
    /// Forming and convexifying the QP Hessian.
    pub hessian_s: f64,
    /// Inside the QP solver.
    pub qp_s: f64,
    /// QP solves.
    pub qp_solves: u64,
}

/// One warm solve of 0.14 m.
#[derive(Debug, Clone, Serialize)]
pub struct WarmRun {
    /// Which start (see [`WarmBench::runs`]).
    pub start: &'static str,
    /// Predictor (tangent and prediction, 0 without) plus SQP solve [s].
    pub total_s: f64,
    /// Everything the online path pays: predictor, re-target and reload,
    /// the start's evaluation and the solve [s].
    pub online_s: f64,
    /// The predictor's part [s].
    pub predictor_s: f64,
    /// Of which the exact Hessian at the source solution [s].
    pub predictor_hessian_s: f64,
    /// Active rows at the source solution (the tangent's constraints).
    pub active_rows: usize,
    /// SQP status.
    pub status: String,
    /// SQP iterations.
    pub iterations: usize,
    /// Sweeps of the compiled curvature kernels.
    pub curvature_sweeps: usize,
    /// Where the solve's time went.
    pub sqp: SqpSplit,
    /// Scaled KKT error at the end.
    pub kkt: f64,
    /// Primal and dual infeasibility at the start (the SQP's scaled measures).
    pub start_inf_pr: f64,
    /// See `start_inf_pr`.
    pub start_inf_du: f64,
    /// Largest distance of the start from the cold 0.14 m solution (free coefficients).
    pub start_error: f64,
    /// Cost on the 1 ms grid [Nm^2 s] and its relative difference to the cold solve's.
    pub cost: f64,
    /// See `cost`.
    pub cost_rel_diff: f64,
    /// Largest violation on the 1 ms grid, relative to each group's limit.
    pub max_violation_fine_grid: f64,
}

fn at(l: f64) -> GaitSettings {
    GaitSettings {
        step_length: l,
        ..GaitSettings::default()
    }
}

/// The cold 0.14 m solve every run is compared with.
struct Reference<'a> {
    model: &'a Model,
    cold: &'a Primitive,
    curves: Curves,
    z_cold: Vec<f64>,
}

impl Reference<'_> {
    /// The record of one solve from `z` (`times`: total, online, predictor
    /// and its Hessian [s]; `active` rows).
    fn run(
        &self,
        start: &'static str,
        z: &[f64],
        w: &WarmSolve,
        times: [f64; 4],
        active: usize,
    ) -> WarmRun {
        let v = verify(
            self.model,
            &at(0.14),
            &self.curves,
            &self.curves.expand(&w.result.x),
        );
        let start_error =
            (z.iter().zip(&self.z_cold)).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        let t = &w.result.timings;
        WarmRun {
            start,
            total_s: times[0],
            online_s: times[1],
            predictor_s: times[2],
            predictor_hessian_s: times[3],
            active_rows: active,
            status: format!("{:?}", w.result.status),
            iterations: w.result.iterations,
            curvature_sweeps: w.curvature_sweeps,
            sqp: SqpSplit {
                eval_s: t.eval_s,
                hessian_s: t.hessian_s,
                qp_s: t.qp_s,
                qp_solves: t.qp_solves,
            },
            kkt: w.result.kkt.scaled,
            start_inf_pr: w.start.primal,
            start_inf_du: w.start.dual,
            start_error,
            cost: v.cost,
            cost_rel_diff: (v.cost - self.cold.cost).abs() / self.cold.cost.abs().max(1e-300),
            max_violation_fine_grid: v.max_relative(),
        }
    }
}

/// [`WarmBench`]: the 0.12 m source solved by a [`StepSolver`], then 0.14 m
/// from each start, every result checked on the 1 ms grid against `cold`.
/// The exact-curvature runs use `curvature_after_step` 1e-2, at most 40
/// iterations: what Newton's rate does with the predicted start. The last
/// two runs start from `p012`'s stored tangent `tan012`, the curvature
/// evaluated every time, then every second time (the online settings).
pub fn warm_online(
    model: &Model,
    cold: &Primitive,
    p012: &Primitive,
    tan012: &Result<StoredTangent, String>,
) -> Result<WarmBench, GaitError> {
    let mut ss = StepSolver::new(model, &at(0.12), false)?;
    let online = GaitSettings {
        max_iter: 40,
        ..at(0.14).for_online_warm()
    };
    let mut se = StepSolver::new(model, &online, false)?;
    // The runs before the online one evaluate the curvature every time.
    se.set_curvature_every(1)?;
    let src = ss.solve(None)?.result;
    let curves = Curves::new(&at(0.14))?;
    let z_cold = cold.free_vector(&curves)?;
    let rf = Reference {
        model,
        cold,
        curves,
        z_cold,
    };
    let mut runs = Vec::new();
    let mut retarget_s = [0.0; 2];
    for start in [
        "x",
        "x_lambda",
        "tangent_x",
        "tangent_x_lambda",
        "tangent_x_lambda_exact_curvature",
    ] {
        let t = Instant::now();
        let (mut hessian_s, mut active_rows) = (0.0, 0);
        let tangent = start.starts_with("tangent");
        let (z, l) = if tangent {
            ss.retarget(0.12)?;
            let tan = ss.tangent(&src.x, &src.lambda_g)?;
            (hessian_s, active_rows) = (tan.hessian_s, tan.active);
            tan.predict(&src.x, &src.lambda_g, 0.14)
        } else {
            (src.x.clone(), src.lambda_g.clone())
        };
        let predictor_s = if tangent {
            t.elapsed().as_secs_f64()
        } else {
            0.0
        };
        let exact = start.ends_with("exact_curvature");
        let solver = if exact { &mut se } else { &mut ss };
        let r = solver.retarget(0.14)?;
        if !exact {
            retarget_s = r;
        }
        let with_l = start.contains("lambda").then_some(&l[..]);
        let w = solver.solve(Some((&z, with_l)))?;
        let times = [
            predictor_s + w.solve_s,
            t.elapsed().as_secs_f64(),
            predictor_s,
            hessian_s,
        ];
        runs.push(rf.run(start, &z, &w, times, active_rows));
    }
    let every_1 = stored_run(&mut se, &rf, p012, tan012, "stored_tangent_exact_curvature")?;
    runs.push(every_1.0);
    se.set_curvature_every(online.curvature_every)?;
    let stored = stored_run(&mut se, &rf, p012, tan012, "stored_tangent_online")?;
    runs.push(stored.0);
    Ok(WarmBench {
        construction_s: ss.construction_s,
        retarget_s,
        runs,
        stored_tangent: stored.1,
    })
}

/// The online path: `tan012` written and read back as `tangent.json`,
/// then [`StepSolver::solve_online`] from `p012` to 0.14 m.
fn stored_run(
    se: &mut StepSolver,
    rf: &Reference,
    p012: &Primitive,
    tan012: &Result<StoredTangent, String>,
    name: &'static str,
) -> Result<(WarmRun, Result<StoredBench, String>), GaitError> {
    let file = tan012.as_ref().map_err(Clone::clone).and_then(|t| {
        let text = serde_json::to_string(t).map_err(|e| e.to_string())?;
        let back =
            StoredTangent::from_json_str(&text, "tangent.json").map_err(|e| e.to_string())?;
        Ok((text.len(), back))
    });
    let o = se.solve_online(
        p012,
        file.as_ref().map(|f| &f.1).map_err(Clone::clone),
        0.14,
    )?;
    let start = match &o.start_kind {
        StartKind::Predicted => "predicted".to_string(),
        StartKind::Plain(why) => format!("plain: {why}"),
    };
    let (z, _) = match (&o.start_kind, &file) {
        (StartKind::Predicted, Ok((_, t))) => t.predict(0.14),
        _ => (p012.free_vector(&rf.curves)?, vec![]),
    };
    let active = file.as_ref().map_or(0, |f| f.1.active.len());
    let times = [o.predict_s + o.solve.solve_s, o.total_s, o.predict_s, 0.0];
    let run = rf.run(name, &z, &o.solve, times, active);
    let info = file.map(|(bytes, back)| {
        let t = tan012.as_ref().expect("the file came from it");
        StoredBench {
            tangent_s: t.tangent_s,
            hessian_s: t.hessian_s,
            file_bytes: bytes,
            reload_exact: bits_equal(t, &back),
            start,
        }
    });
    Ok((run, info))
}

/// Every number of the two tangents has the same bits.
fn bits_equal(a: &StoredTangent, b: &StoredTangent) -> bool {
    let same = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
    };
    let rows = |t: &StoredTangent| -> Vec<f64> {
        t.active
            .iter()
            .flat_map(|r| [r.row as f64, r.lambda, r.dlambda])
            .collect()
    };
    same(&a.z, &b.z)
        && same(&a.dz, &b.dz)
        && same(&rows(a), &rows(b))
        && a.step_length.to_bits() == b.step_length.to_bits()
        && a.settings == b.settings
}
