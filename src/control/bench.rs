//! `seawalk bench control`: one full control tick (kinematics and dynamics
//! kernels, intrinsic impedance and damping design, force-distribution QP,
//! torque mapping, SEA cascade) on a walking-like contact schedule, plus the
//! force-distribution QP alone against clarabel and a dense KKT solve.
use super::alloc_counter;
use super::balance::{BalanceController, BalanceSettings, DesiredSample, SensedState};
use super::distribution::{NC, NV};
use super::error::ControlError;
use super::qp::{solve_clarabel, DenseQp, QpProblem, QpSettings};
use crate::bench::stats::Stats;
use crate::model::{Model, Vec6, Vec9};
use crate::util::Rng;
use nalgebra::{SMatrix, SVector, Vector3};
use serde::Serialize;
use std::time::Instant;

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
    /// Our dense active-set QP on the double-support QPs of the run [us].
    pub qp_active_set_median_us: f64,
    /// clarabel (setup + solve, as the data change every tick) [us].
    pub qp_clarabel_median_us: f64,
    /// Dense LU solve of the equality-only KKT system (no contact rows:
    /// a lower bound, not a solution of the same QP) [us].
    pub qp_dense_kkt_median_us: f64,
    /// clarabel / active set.
    pub clarabel_over_active_set: f64,
    /// Largest |x_ours - x_clarabel| over the timed QPs [N, Nm].
    pub qp_max_abs_diff: f64,
    /// Tick budget of a 10 kHz loop [us] and whether the median meets it.
    pub goal_us: f64,
}

fn median_p99(v: &mut [f64]) -> (f64, f64) {
    Stats::of(v).map_or((f64::NAN, f64::NAN), |s| (s.median, s.p99))
}

/// Run the benchmark for `ticks` ticks (after 500 warm-up ticks).
pub fn run(ticks: usize) -> Result<ControlBench, ControlError> {
    let model = Model::bundled();
    let mut c = BalanceController::new(&model, BalanceSettings::default())?;
    let y0 = model.nominal_posture();
    let mg = model.total_mass() * model.gravity_accel();
    let mut rng = Rng::new(42);
    // Pre-generated noise so the timed loop does no work of its own.
    let total = ticks + 500;
    let noise: Vec<[f64; 18]> = (0..total)
        .map(|_| std::array::from_fn(|_| rng.normal()))
        .collect();
    let mut times = Vec::with_capacity(total);
    let mut qps: Vec<QpProblem<NV, NC>> = Vec::with_capacity(64);
    let counting = alloc_counter::installed();
    let mut allocs = 0u64;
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
            times.push(dt);
            allocs += a1 - a0;
            if left && right && qps.len() < 64 && k % 7 == 0 {
                qps.push(c.distribution().last_problem().clone());
            }
        }
    }
    let (tick_median_us, tick_p99_us) = median_p99(&mut times);

    // The QP alone.
    let mut solver = DenseQp::<NV, NC>::new(QpSettings::default())?;
    let reps = 200;
    let (mut t_as, mut t_cl, mut t_kkt) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_diff: f64 = 0.0;
    for p in &qps {
        let t0 = Instant::now();
        for _ in 0..reps {
            std::hint::black_box(solver.solve(std::hint::black_box(p)));
        }
        t_as.push(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
        let t0 = Instant::now();
        let r = solve_clarabel(p);
        t_cl.push(t0.elapsed().as_secs_f64() * 1e6);
        solver.solve(p);
        for i in 0..p.n() {
            max_diff = max_diff.max((solver.x()[i] - r.x[i]).abs());
        }
        let t0 = Instant::now();
        for _ in 0..reps {
            std::hint::black_box(kkt_solve(std::hint::black_box(p)));
        }
        t_kkt.push(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
    }
    let qp_active_set_median_us = median_p99(&mut t_as).0;
    let qp_clarabel_median_us = median_p99(&mut t_cl).0;
    Ok(ControlBench {
        ticks,
        tick_median_us,
        tick_p99_us,
        allocations_per_tick: counting.then(|| allocs as f64 / ticks as f64),
        qp_active_set_median_us,
        qp_clarabel_median_us,
        qp_dense_kkt_median_us: median_p99(&mut t_kkt).0,
        clarabel_over_active_set: qp_clarabel_median_us / qp_active_set_median_us,
        qp_max_abs_diff: max_diff,
        goal_us: 20.0,
    })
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
