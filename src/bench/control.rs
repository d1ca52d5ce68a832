//! `seawalk bench control`: one full control tick (kinematics and dynamics
//! kernels, intrinsic impedance and damping design, force-distribution QP,
//! torque mapping, SEA cascade) on a walking-like contact schedule, plus the
//! force-distribution QP alone against clarabel and a dense KKT solve.
//!
//! The QP comparison times every solver the same way (`stats::time_per_call_ns`:
//! one warm-up repeat, the same repeats and calls, median): our active set
//! from the problem struct; clarabel built once (untimed, like the SQP's QP
//! solver) and per solve updated in place (`update_P/q/A/b`) at its default
//! tolerances; the dense KKT solve of the equality rows as a lower bound.
use super::alloc_counter;
use super::stats::{time_per_call_ns, Stats};
use crate::control::balance::{BalanceController, BalanceSettings, DesiredSample, SensedState};
use crate::control::distribution::{DistributionStatus, NC, NV};
use crate::control::error::ControlError;
use crate::control::qp::{solve_clarabel, DenseQp, QpProblem, QpSettings};
use crate::model::{Model, Vec6, Vec9};
use crate::util::Rng;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{SMatrix, SVector, Vector3};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Why the control benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum ControlBenchError {
    /// The controller or our QP solver rejected its setup.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// clarabel rejected the QP.
    #[error("clarabel: {0}")]
    Clarabel(String),
    /// The run produced no double-support QP to time.
    #[error("no double-support QP to time (too few ticks)")]
    NoQp,
}

/// Timing repeats (after one warm-up) and calls per repeat of each QP.
const QP_REPEATS: usize = 5;
const QP_CALLS: usize = 20;

/// Measured numbers.
#[derive(Debug, Clone, Serialize)]
pub struct ControlBench {
    /// Ticks timed.
    pub ticks: usize,
    /// Median tick [us].
    pub tick_median_us: f64,
    /// 99th percentile tick [us].
    pub tick_p99_us: f64,
    /// Heap allocations per tick (`None` without the counting allocator).
    pub allocations_per_tick: Option<f64>,
    /// Baseline in the same run: the same ticks without the torque-rate
    /// rows (`torque_rate_speed_fraction = 0`), median [us].
    pub tick_no_rate_rows_median_us: f64,
    /// Its 99th percentile [us].
    pub tick_no_rate_rows_p99_us: f64,
    /// `tick_median_us / tick_no_rate_rows_median_us`.
    pub tick_over_no_rate_rows: f64,
    /// Double-support QPs of the run timed alone.
    pub qps: usize,
    /// Our dense active-set QP, median over the QPs [us].
    pub qp_active_set_median_us: f64,
    /// clarabel, built once and updated in place per solve, default
    /// tolerances, median over the QPs [us].
    pub qp_clarabel_median_us: f64,
    /// Dense LU solve of the equality-only KKT system (no contact rows:
    /// a lower bound, not a solution of the same QP) [us].
    pub qp_dense_kkt_median_us: f64,
    /// clarabel / active set.
    pub clarabel_over_active_set: f64,
    /// Largest |x_ours - x_clarabel| over the timed QPs [N, Nm], clarabel
    /// at tight tolerances (1e-11, untimed reference).
    pub qp_max_abs_diff: f64,
    /// The same against the timed clarabel at its default tolerances (1e-8
    /// on the gap, so about 1e-4 N on forces of some 300 N).
    pub qp_max_abs_diff_clarabel_default: f64,
    /// Goal for the median tick [us] (issue 15: 10 us with the SEA rows).
    pub goal_us: f64,
}

fn median_p99(v: &mut [f64]) -> (f64, f64) {
    Stats::of(v).map_or((f64::NAN, f64::NAN), |s| (s.median, s.p99))
}

/// Ticks of one controller on the schedule: times [us], allocations, and
/// up to 64 solved double-support QPs.
struct TickRun {
    times: Vec<f64>,
    allocs: u64,
    qps: Vec<QpProblem<NV, NC>>,
}

/// Time `noise.len() - 500` ticks (after 500 warm-up ticks) of a controller
/// with `settings` on a 0.8 s walking-like contact schedule around the
/// nominal posture, the sensed state perturbed by the pre-generated `noise`.
fn time_ticks(
    model: &Model,
    settings: BalanceSettings,
    noise: &[[f64; 18]],
) -> Result<TickRun, ControlBenchError> {
    let mut c = BalanceController::new(model, settings)?;
    let y0 = model.nominal_posture();
    let mg = model.total_mass() * model.gravity_accel();
    let mut run = TickRun {
        times: Vec::with_capacity(noise.len()),
        allocs: 0,
        qps: Vec::with_capacity(64),
    };
    for (k, nz) in noise.iter().enumerate() {
        // 0.8 s step cycle: 0.6 s single support, 0.2 s double support.
        let phase = (k % 1600) as f64 / 800.0;
        let left = phase < 1.0 || (phase % 1.0) >= 0.75;
        let right = phase >= 1.0 || (phase % 1.0) >= 0.75;
        let mut y = y0;
        let mut yd = Vec9::zeros();
        for i in 0..9 {
            y[i] += 1e-3 * nz[i];
            yd[i] = 1e-2 * nz[9 + i];
        }
        let s = SensedState {
            y,
            yd,
            theta: y.fixed_rows::<6>(3).into_owned() + Vec6::repeat(1e-3),
            thetad: Vec6::zeros(),
        };
        let share = |on: bool| {
            if on {
                mg / f64::from(u8::from(left) + u8::from(right))
            } else {
                0.0
            }
        };
        let d = DesiredSample {
            y: y0,
            yd: Vec9::zeros(),
            ydd: Vec9::zeros(),
            wrench: [
                Vector3::new(0.0, share(left), 0.0),
                Vector3::new(0.0, share(right), 0.0),
            ],
            contact: [left, right],
        };
        let a0 = alloc_counter::allocations();
        let t0 = Instant::now();
        let out = c.tick(&s, &d);
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        let a1 = alloc_counter::allocations();
        std::hint::black_box(&out);
        if k >= 500 {
            run.times.push(dt);
            run.allocs += a1 - a0;
            // Hard QPs that solved (the torque-rate rows make some of them
            // infeasible under the noise; clarabel and ours then agree on
            // infeasibility, not on an iterate).
            let hard = matches!(&out, Ok(o) if o.distribution == DistributionStatus::Optimal);
            if left && right && hard && run.qps.len() < 64 && k % 7 == 0 {
                run.qps.push(c.distribution().last_problem().clone());
            }
        }
    }
    Ok(run)
}

/// Run the benchmark for `ticks` ticks (after 500 warm-up ticks), with the
/// default settings and, as the baseline in the same run, without the
/// torque-rate rows.
pub fn run(ticks: usize) -> Result<ControlBench, ControlBenchError> {
    let model = Model::bundled();
    let mut rng = Rng::new(42);
    // Pre-generated noise so the timed loop does no work of its own.
    let noise: Vec<[f64; 18]> = (0..ticks + 500)
        .map(|_| std::array::from_fn(|_| rng.normal()))
        .collect();
    let counting = alloc_counter::installed();
    let base = time_ticks(
        &model,
        BalanceSettings {
            torque_rate_speed_fraction: 0.0,
            ..BalanceSettings::default()
        },
        &noise,
    )?;
    let TickRun {
        mut times,
        allocs,
        qps,
    } = time_ticks(&model, BalanceSettings::default(), &noise)?;
    let (tick_median_us, tick_p99_us) = median_p99(&mut times);
    let mut base_times = base.times;
    let (base_median, base_p99) = median_p99(&mut base_times);

    // The QP alone, every solver timed alike.
    let mut solver = DenseQp::<NV, NC>::new(QpSettings::default()).map_err(ControlError::from)?;
    let mut clarabel = WarmClarabel::new(qps.first().ok_or(ControlBenchError::NoQp)?)?;
    let (mut t_as, mut t_cl, mut t_kkt) = (Vec::new(), Vec::new(), Vec::new());
    let (mut max_diff, mut max_diff_default): (f64, f64) = (0.0, 0.0);
    // The double-support QPs share one shape; a QP of another shape would
    // need another clarabel solver, so it is left out of the comparison.
    let same_shape = |p: &QpProblem<NV, NC>| (p.n(), p.n_eq(), p.n_ineq()) == clarabel.shape;
    let timed: Vec<&QpProblem<NV, NC>> = qps.iter().filter(|p| same_shape(p)).collect();
    for p in &timed {
        let us = |ns: Stats| ns.median * 1e-3;
        t_as.push(us(time_per_call_ns(1, QP_REPEATS, QP_CALLS, |_| {
            black_box(solver.solve(black_box(p)));
        })));
        t_cl.push(us(time_per_call_ns(1, QP_REPEATS, QP_CALLS, |_| {
            black_box(clarabel.solve(black_box(p)));
        })));
        t_kkt.push(us(time_per_call_ns(1, QP_REPEATS, QP_CALLS, |_| {
            black_box(kkt_solve(black_box(p)));
        })));
        if clarabel.solve(p) != SolverStatus::Solved {
            return Err(ControlBenchError::Clarabel(format!(
                "QP not solved: {:?}",
                clarabel.solver.solution.status
            )));
        }
        solver.solve(p);
        let tight = solve_clarabel(p);
        for i in 0..p.n() {
            max_diff = max_diff.max((solver.x()[i] - tight.x[i]).abs());
            max_diff_default = max_diff_default.max((solver.x()[i] - clarabel.x()[i]).abs());
        }
    }
    let qp_active_set_median_us = median_p99(&mut t_as).0;
    let qp_clarabel_median_us = median_p99(&mut t_cl).0;
    Ok(ControlBench {
        ticks,
        tick_median_us,
        tick_p99_us,
        allocations_per_tick: counting.then(|| allocs as f64 / ticks as f64),
        tick_no_rate_rows_median_us: base_median,
        tick_no_rate_rows_p99_us: base_p99,
        tick_over_no_rate_rows: tick_median_us / base_median,
        qps: timed.len(),
        qp_active_set_median_us,
        qp_clarabel_median_us,
        qp_dense_kkt_median_us: median_p99(&mut t_kkt).0,
        clarabel_over_active_set: qp_clarabel_median_us / qp_active_set_median_us,
        qp_max_abs_diff: max_diff,
        qp_max_abs_diff_clarabel_default: max_diff_default,
        goal_us: 10.0,
    })
}

/// clarabel on the force-distribution QP as a real-time caller would run
/// it: built once for the problem's shape (dense patterns, presolve and
/// zero-dropping off so updates stay legal, default tolerances), then per
/// solve the data updated in place.
struct WarmClarabel {
    solver: DefaultSolver<f64>,
    /// (n, n_eq, n_ineq) it was built for.
    shape: (usize, usize, usize),
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
}

impl WarmClarabel {
    fn new(p: &QpProblem<NV, NC>) -> Result<Self, ControlBenchError> {
        let (n, m) = (p.n(), p.m());
        // Upper triangle of P and all of A, column by column.
        let (mut pc, mut pr, mut ac, mut ar) = (vec![0], Vec::new(), vec![0], Vec::new());
        for j in 0..n {
            pr.extend(0..=j);
            pc.push(pr.len());
            ar.extend(0..m);
            ac.push(ar.len());
        }
        let mut w = WarmClarabel {
            solver: DefaultSolver::new(
                &CscMatrix::new(n, n, pc, pr.clone(), vec![0.0; pr.len()]),
                &vec![0.0; n],
                &CscMatrix::new(m, n, ac, ar.clone(), vec![0.0; ar.len()]),
                &vec![0.0; m],
                &[
                    SupportedConeT::ZeroConeT(p.n_eq()),
                    SupportedConeT::NonnegativeConeT(p.n_ineq()),
                ],
                DefaultSettings {
                    verbose: false,
                    presolve_enable: false,
                    input_sparse_dropzeros: false,
                    ..DefaultSettings::default()
                },
            )
            .map_err(|e| ControlBenchError::Clarabel(e.to_string()))?,
            shape: (n, p.n_eq(), p.n_ineq()),
            p_nz: vec![0.0; pr.len()],
            a_nz: vec![0.0; ar.len()],
            q: vec![0.0; n],
            b: vec![0.0; m],
        };
        w.load(p);
        Ok(w)
    }

    /// Copy `p` into the solver's data (clarabel form `A x + s = b`:
    /// `a x >= b` becomes `-a x + s = -b`, `s >= 0`).
    fn load(&mut self, p: &QpProblem<NV, NC>) {
        let (n, m) = (p.n(), p.m());
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                self.p_nz[k] = p.h[i][j];
                k += 1;
            }
            self.q[j] = p.c[j];
        }
        for j in 0..n {
            for i in 0..m {
                let s = if i < p.n_eq() { 1.0 } else { -1.0 };
                self.a_nz[j * m + i] = s * p.a[i][j];
            }
        }
        for i in 0..m {
            self.b[i] = if i < p.n_eq() { p.b[i] } else { -p.b[i] };
        }
    }

    /// Update in place and solve; returns clarabel's status.
    fn solve(&mut self, p: &QpProblem<NV, NC>) -> SolverStatus {
        self.load(p);
        let s = &mut self.solver;
        // The shapes match by construction, so the updates cannot fail.
        let ok = s.update_P(&self.p_nz).is_ok()
            && s.update_A(&self.a_nz).is_ok()
            && s.update_q(&self.q).is_ok()
            && s.update_b(&self.b).is_ok();
        debug_assert!(ok, "clarabel data update");
        s.solve();
        s.solution.status
    }

    fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }
}

/// Equality-constrained part of the QP by a dense LU of its KKT matrix.
fn kkt_solve(p: &QpProblem<NV, NC>) -> SVector<f64, 9> {
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    let mut b = SVector::<f64, 9>::zeros();
    for i in 0..NV {
        for j in 0..NV {
            a[(i, j)] = p.h[i][j];
        }
        b[i] = -p.c[i];
    }
    for r in 0..p.n_eq().min(3) {
        for j in 0..NV {
            a[(NV + r, j)] = p.a[r][j];
            a[(j, NV + r)] = p.a[r][j];
        }
        b[NV + r] = p.b[r];
    }
    a.lu().solve(&b).unwrap_or_default()
}
