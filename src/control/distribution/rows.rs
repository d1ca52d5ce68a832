//! Filling the hard (20)-(21) and the L1-penalised QP: cost, (21), contact
//! rows (6), torque rows, residual bounds.
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
use super::{DistributionSettings, FootInput, ForceDistribution};
use crate::control::contact::{foot_rows_capped, CONTACT_ROWS};
use crate::control::qp::{QpProblem, QpStatus};
use nalgebra::Vector3;

/// Quadratic weight on the residual variables relative to `rho` (keeps
/// the Hessian definite; the L1 part decides where the residual is zero).
const EPS_REL: f64 = 1e-4;

impl ForceDistribution {
    /// Fill and solve (20)-(21) with hard (21).
    pub(super) fn build_hard(
        &mut self,
        feet: &[FootInput; 2],
        act: &[usize],
        b: &Vector3<f64>,
    ) -> QpStatus {
        match fill(&mut self.prob, &self.settings, feet, act, b, false, true) {
            Some(span) => {
                self.torque_span = span;
                self.qp.solve(&self.prob)
            }
            None => QpStatus::NonConvex,
        }
    }

    /// Fill and solve the L1-penalised problem; returns the status and the
    /// span of its torque rows.
    pub(super) fn build_soft(
        &mut self,
        feet: &[FootInput; 2],
        act: &[usize],
        b: &Vector3<f64>,
        with_torque: bool,
    ) -> (QpStatus, (usize, usize)) {
        match fill(
            &mut self.soft_prob,
            &self.settings,
            feet,
            act,
            b,
            true,
            with_torque,
        ) {
            Some(span) => (self.soft_qp.solve(&self.soft_prob), span),
            None => (QpStatus::NonConvex, (0, 0)),
        }
    }
}

/// Write the problem for the feet `act` into `p`; `None` if it does not fit.
/// Returns `(first torque row, torque row count)`.
fn fill<const N: usize, const M: usize>(
    p: &mut QpProblem<N, M>,
    s: &DistributionSettings,
    feet: &[FootInput; 2],
    act: &[usize],
    b: &Vector3<f64>,
    soft: bool,
    with_torque: bool,
) -> Option<(usize, usize)> {
    let nw = 3 * act.len();
    let n = nw + if soft { 6 } else { 0 };
    let mut n_torque = 0;
    if with_torque {
        for &i in act {
            let t = &feet[i].torque;
            n_torque +=
                t.lo.iter()
                    .chain(t.hi.iter())
                    .filter(|v| v.is_finite())
                    .count();
        }
    }
    let n_in = CONTACT_ROWS * act.len() + n_torque + if soft { 6 } else { 0 };
    p.resize(n, 3, n_in).ok()?;
    let q = s.q_diag;
    for (k, &i) in act.iter().enumerate() {
        for r in 0..3 {
            p.h[3 * k + r][3 * k + r] = 2.0 * q[r];
            p.c[3 * k + r] = -2.0 * q[r] * feet[i].w_des[r];
        }
    }
    // (21), with residual r = r+ - r- when soft.
    for row in 0..3 {
        for (k, &i) in act.iter().enumerate() {
            for c in 0..3 {
                p.a[row][3 * k + c] = feet[i].g[(row, c)];
            }
        }
        p.b[row] = b[row];
    }
    let mut row = 3;
    for (k, &i) in act.iter().enumerate() {
        let f = &feet[i];
        let (g, h) = foot_rows_capped(&s.limits, f.heel, f.toe, f.weight, f.fz_cap);
        for r in 0..CONTACT_ROWS {
            for c in 0..3 {
                p.a[row][3 * k + c] = g[r][c];
            }
            p.b[row] = h[r];
            row += 1;
        }
    }
    let first_torque = row;
    if with_torque {
        for (k, &i) in act.iter().enumerate() {
            let t = &feet[i].torque;
            for j in 0..3 {
                // tau_j = tau0_j + a_j W >= lo_j  and  -(tau0_j + a_j W) >= -hi_j.
                for (bound, sign) in [(t.lo[j], 1.0), (t.hi[j], -1.0)] {
                    if !bound.is_finite() {
                        continue;
                    }
                    for c in 0..3 {
                        p.a[row][3 * k + c] = sign * t.a[(j, c)];
                    }
                    p.b[row] = sign * (bound - t.tau0[j]);
                    row += 1;
                }
            }
        }
    }
    if soft {
        for r in 0..6 {
            let rho = s.slack_weight * s.slack_scale[r % 3];
            let v = nw + r;
            p.h[v][v] = 2.0 * EPS_REL * rho;
            p.c[v] = rho;
            p.a[row][v] = 1.0;
            row += 1;
        }
        for r in 0..3 {
            p.a[r][nw + r] = -1.0;
            p.a[r][nw + 3 + r] = 1.0;
        }
    }
    Some((first_torque, n_torque))
}
