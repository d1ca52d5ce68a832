//! Bounded nonlinear least squares for the stiffness fits (35)-(36):
//! `min_p 1/2 |r(p)|^2` s.t. `lo <= p <= hi`, by Levenberg-Marquardt steps
//! whose box-constrained subproblem is solved exactly by the dense QP.
//! Setup-time code (allocates); not for the control tick.
// Index loops mirror the matrix formulas; iterator chains would hide them.
#![allow(clippy::needless_range_loop)]
use super::error::{check_finite, ControlError};
use super::qp::{DenseQp, QpProblem, QpSettings, QpStatus};

/// Largest number of parameters.
pub const MAX_PARAMS: usize = 8;

/// Result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// Optimal parameters.
    pub p: Vec<f64>,
    /// `1/2 |r|^2` at `p`.
    pub cost: f64,
    /// Largest projected-gradient entry at `p` (0 at a KKT point).
    pub proj_grad: f64,
    /// LM iterations.
    pub iterations: usize,
    /// Indices of parameters at a bound.
    pub at_bound: Vec<usize>,
}

/// One smooth inequality `c(p) >= 0` with its gradient (e.g. a minimum
/// eigenvalue), linearised in every step.
pub type Constraint<'a> = &'a dyn Fn(&[f64]) -> (f64, [f64; MAX_PARAMS]);

/// Minimise `1/2 |r(p)|^2` in the box (and `con(p) >= 0` if given).
/// `rj(p, r, J)` fills the residual and its Jacobian (row-major,
/// `r.len() x p.len()`) and returns false when `p` is not admissible (e.g.
/// a stiffness that is not positive definite).
pub fn bounded_lsq<F>(
    mut rj: F,
    p0: &[f64],
    lo: &[f64],
    hi: &[f64],
    n_res: usize,
    max_iter: usize,
    con: Option<Constraint<'_>>,
) -> Result<FitResult, ControlError>
where
    F: FnMut(&[f64], &mut [f64], &mut [f64]) -> bool,
{
    let np = check_inputs(p0, lo, hi)?;
    let mut p: Vec<f64> = (0..np).map(|i| p0[i].clamp(lo[i], hi[i])).collect();
    let mut r = vec![0.0; n_res];
    let mut jac = vec![0.0; n_res * np];
    if !rj(&p, &mut r, &mut jac) {
        return Err(ControlError::BadSetting {
            field: "p0",
            value: p[0],
            reason: "start point not admissible",
        });
    }
    let cost_of = |r: &[f64]| 0.5 * r.iter().map(|v| v * v).sum::<f64>();
    let mut cost = cost_of(&r);
    let n_in = 2 * np + usize::from(con.is_some());
    let mut qp = DenseQp::<MAX_PARAMS, { 2 * MAX_PARAMS + 1 }>::new(QpSettings::default())?;
    let mut prob = QpProblem::<MAX_PARAMS, { 2 * MAX_PARAMS + 1 }>::new(np, 0, n_in)?;
    let feasible = |p: &[f64]| con.map_or(true, |c| c(p).0 >= -1e-9);
    let mut mu = 1e-3;
    let (mut rt, mut jt) = (r.clone(), jac.clone());
    let mut iterations = 0;
    let mut grad = vec![0.0; np];
    for it in 0..max_iter {
        iterations = it + 1;
        // Normal equations of the linearised problem.
        let jtj = normal_equations(&jac, &r, np, &mut grad);
        if con.is_none() && proj_grad(&p, &grad, lo, hi) <= 1e-10 * (1.0 + cost) {
            break;
        }
        let scale: f64 = (0..np).map(|a| jtj[a][a]).fold(0.0, f64::max).max(1e-300);
        let mut accepted = false;
        for _ in 0..30 {
            step_qp(&mut prob, &jtj, &grad, mu, scale, (&p, lo, hi), con, n_in);
            if qp.solve(&prob) != QpStatus::Solved {
                mu *= 10.0;
                continue;
            }
            let mut pt: Vec<f64> = (0..np)
                .map(|a| (p[a] + qp.x()[a]).clamp(lo[a], hi[a]))
                .collect();
            if let Some(c) = &con {
                back_onto_constraint(c, &mut pt, lo, hi);
            }
            if feasible(&pt) && rj(&pt, &mut rt, &mut jt) && cost_of(&rt) < cost {
                let step: f64 = (0..np).map(|a| (pt[a] - p[a]).abs()).fold(0.0, f64::max);
                p = pt;
                std::mem::swap(&mut r, &mut rt);
                std::mem::swap(&mut jac, &mut jt);
                let new_cost = cost_of(&r);
                let small = cost - new_cost <= 1e-14 * cost.max(1e-300) || step == 0.0;
                cost = new_cost;
                mu = (mu / 3.0).max(1e-12);
                accepted = !small;
                break;
            }
            mu *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    for a in 0..np {
        grad[a] = (0..n_res).map(|k| jac[k * np + a] * r[k]).sum();
    }
    let at_bound = (0..np)
        .filter(|&a| p[a] <= lo[a] || p[a] >= hi[a])
        .collect();
    Ok(FitResult {
        proj_grad: proj_grad(&p, &grad, lo, hi),
        p,
        cost,
        iterations,
        at_bound,
    })
}

/// The parameter count, after checking the sizes and finiteness of the
/// start and the box.
fn check_inputs(p0: &[f64], lo: &[f64], hi: &[f64]) -> Result<usize, ControlError> {
    let np = p0.len();
    if np == 0 || np > MAX_PARAMS {
        return Err(ControlError::WrongSize {
            field: "parameters",
            expected: MAX_PARAMS,
            got: np,
        });
    }
    for (field, v) in [("lo", lo), ("hi", hi)] {
        if v.len() != np {
            return Err(ControlError::WrongSize {
                field,
                expected: np,
                got: v.len(),
            });
        }
        check_finite(field, v)?;
    }
    check_finite("p0", p0)?;
    Ok(np)
}

/// `J^T J` and the gradient `J^T r` (into `grad`) of the linearised problem.
fn normal_equations(
    jac: &[f64],
    r: &[f64],
    np: usize,
    grad: &mut [f64],
) -> [[f64; MAX_PARAMS]; MAX_PARAMS] {
    let n_res = r.len();
    let mut jtj = [[0.0; MAX_PARAMS]; MAX_PARAMS];
    for a in 0..np {
        grad[a] = (0..n_res).map(|k| jac[k * np + a] * r[k]).sum();
        for bb in 0..np {
            jtj[a][bb] = (0..n_res).map(|k| jac[k * np + a] * jac[k * np + bb]).sum();
        }
    }
    jtj
}

/// The damped step's QP: `J^T J` plus `mu` times its diagonal, the box
/// as rows around `p`, and the linearised constraint when given.
#[allow(clippy::too_many_arguments)]
fn step_qp(
    prob: &mut QpProblem<MAX_PARAMS, { 2 * MAX_PARAMS + 1 }>,
    jtj: &[[f64; MAX_PARAMS]; MAX_PARAMS],
    grad: &[f64],
    mu: f64,
    scale: f64,
    (p, lo, hi): (&[f64], &[f64], &[f64]),
    con: Option<Constraint<'_>>,
    n_in: usize,
) {
    let np = p.len();
    let _ = prob.resize(np, 0, n_in);
    for a in 0..np {
        for bb in 0..np {
            prob.h[a][bb] = jtj[a][bb];
        }
        prob.h[a][a] += mu * (jtj[a][a] + 1e-12 * scale);
        prob.c[a] = grad[a];
        prob.a[2 * a][a] = 1.0;
        prob.b[2 * a] = lo[a] - p[a];
        prob.a[2 * a + 1][a] = -1.0;
        prob.b[2 * a + 1] = p[a] - hi[a];
    }
    if let Some(c) = &con {
        // Linearised c(p) + grad c . dp >= 0.
        let (cv, cg) = c(p);
        prob.a[2 * np][..np].copy_from_slice(&cg[..np]);
        prob.b[2 * np] = -cv;
    }
}

/// The constraint may curve away from its linearisation: Newton steps
/// back onto `c = 0` along its gradient, within the box.
fn back_onto_constraint(c: Constraint<'_>, pt: &mut [f64], lo: &[f64], hi: &[f64]) {
    let np = pt.len();
    for _ in 0..3 {
        let (cv, cg) = c(pt);
        if cv >= 0.0 {
            break;
        }
        let g2: f64 = (0..np).map(|a| cg[a] * cg[a]).sum();
        if g2 <= 0.0 {
            break;
        }
        for a in 0..np {
            pt[a] = (pt[a] - 1.000001 * cv / g2 * cg[a]).clamp(lo[a], hi[a]);
        }
    }
}

/// Largest entry of the gradient projected on the box's tangent cone.
fn proj_grad(p: &[f64], g: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    (0..p.len())
        .map(|a| {
            if (p[a] <= lo[a] && g[a] > 0.0) || (p[a] >= hi[a] && g[a] < 0.0) {
                0.0
            } else {
                g[a].abs()
            }
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock_in_a_box() {
        // min (1-a)^2 + 100 (b - a^2)^2 with a <= 0.5: optimum on the bound,
        // a = 0.5, b = 0.25.
        let rj = |p: &[f64], r: &mut [f64], j: &mut [f64]| {
            r[0] = 1.0 - p[0];
            r[1] = 10.0 * (p[1] - p[0] * p[0]);
            j.copy_from_slice(&[-1.0, 0.0, -20.0 * p[0], 10.0]);
            true
        };
        let f = bounded_lsq(rj, &[-1.2, 1.0], &[-2.0, -2.0], &[0.5, 2.0], 2, 200, None).unwrap();
        assert!(
            (f.p[0] - 0.5).abs() < 1e-9 && (f.p[1] - 0.25).abs() < 1e-9,
            "{:?}",
            f.p
        );
        assert_eq!(f.at_bound, vec![0]);
        // Unbounded: the global optimum (1, 1).
        let f = bounded_lsq(rj, &[-1.2, 1.0], &[-2.0, -2.0], &[2.0, 2.0], 2, 200, None).unwrap();
        assert!(
            (f.p[0] - 1.0).abs() < 1e-8 && (f.p[1] - 1.0).abs() < 1e-8,
            "{:?}",
            f.p
        );
        // With the cut a + b <= 1 the optimum lies on the line.
        let cut = |p: &[f64]| {
            let mut g = [0.0; MAX_PARAMS];
            g[0] = -1.0;
            g[1] = -1.0;
            (1.0 - p[0] - p[1], g)
        };
        let f = bounded_lsq(
            rj,
            &[-1.2, 1.0],
            &[-2.0, -2.0],
            &[2.0, 2.0],
            2,
            500,
            Some(&cut),
        )
        .unwrap();
        assert!((f.p[0] + f.p[1] - 1.0).abs() < 1e-7, "{:?}", f.p);
        // Stationary on the line: the gradient is parallel to (1, 1).
        let (a, b) = (f.p[0], f.p[1]);
        let ga = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
        let gb = 200.0 * (b - a * a);
        assert!((ga - gb).abs() < 1e-5 * (1.0 + ga.abs()), "{ga} {gb}");
        assert!(bounded_lsq(rj, &[0.0], &[0.0, 0.0], &[1.0, 1.0], 2, 10, None).is_err());
    }
}
