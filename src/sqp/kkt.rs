//! Ipopt-style termination measures at `(x, lambda)`.
use super::info::Kkt;
use super::pattern::CscPattern;
use super::qp::Bounds;

/// Ipopt's `s_max` (scaling of dual and complementarity errors).
const S_MAX: f64 = 100.0;

/// Compute the residuals; `jac` holds the Jacobian values on `jp`, `r` is
/// scratch of length n.
#[allow(clippy::too_many_arguments)]
pub fn kkt(
    x: &[f64],
    grad: &[f64],
    g: &[f64],
    jp: &CscPattern,
    jac: &[f64],
    lam_g: &[f64],
    lam_x: &[f64],
    bd: &Bounds,
    r: &mut [f64],
) -> Kkt {
    let n = x.len();
    let m = g.len();
    r.copy_from_slice(grad);
    jp.tmul_add(jac, lam_g, r);
    for j in 0..n {
        r[j] += lam_x[j];
    }
    let dual = super::dense::norm_inf(r);
    let mut primal = 0.0f64;
    let mut compl = 0.0f64;
    let side = |l: f64, v: f64, lo: f64, hi: f64| {
        // |lambda| times the distance to the side it pushes on.
        if l > 0.0 {
            l * if hi.is_finite() { (hi - v).abs() } else { 1.0 }
        } else if l < 0.0 {
            -l * if lo.is_finite() { (v - lo).abs() } else { 1.0 }
        } else {
            0.0
        }
    };
    for i in 0..m {
        primal = primal.max(bd.viol(i, g[i]));
        if !bd.is_eq(i) {
            compl = compl.max(side(lam_g[i], g[i], bd.gl[i], bd.gu[i]));
        }
    }
    for j in 0..n {
        primal = primal.max(bd.xl[j] - x[j]).max(x[j] - bd.xu[j]);
        compl = compl.max(side(lam_x[j], x[j], bd.xl[j], bd.xu[j]));
    }
    let (sd, sc) = multiplier_scales(lam_g, lam_x, bd);
    Kkt {
        primal,
        dual,
        compl,
        scaled: primal.max(dual / sd).max(compl / sc),
    }
}

/// Ipopt's `(s_d, s_c)`: the mean multiplier size (all multipliers, and
/// those of inequalities and bounds) over `s_max`, at least 1.
pub fn multiplier_scales(lam_g: &[f64], lam_x: &[f64], bd: &Bounds) -> (f64, f64) {
    let (mut l1, mut l1_ineq, mut n_ineq) = (0.0, 0.0, 0usize);
    for (i, l) in lam_g.iter().enumerate() {
        l1 += l.abs();
        if !bd.is_eq(i) {
            l1_ineq += l.abs();
            n_ineq += 1;
        }
    }
    for l in lam_x {
        l1 += l.abs();
        l1_ineq += l.abs();
    }
    n_ineq += lam_x.len();
    let sd = (l1 / (lam_g.len() + lam_x.len()).max(1) as f64).max(S_MAX) / S_MAX;
    let sc = (l1_ineq / n_ineq.max(1) as f64).max(S_MAX) / S_MAX;
    (sd, sc)
}
