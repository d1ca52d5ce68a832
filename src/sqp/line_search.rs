//! The l1 merit function `phi(x) = f(x) + nu |viol(g(x))|_1`, its model
//! along a QP step, the adaptive penalty `nu`, and the rounding noise of
//! the violation below which the merit counts a point as feasible.
use super::pattern::RowView;
use super::qp::Bounds;

/// Linear violation reductions at or below this are rounding, not progress:
/// the penalty is then not raised on their account.
const MIN_VIOLATION_REDUCTION: f64 = 1e-14;

/// Relative rounding allowance of the Armijo test (about 5 ulp of `phi_0`),
/// so a converged iterate whose merit only changes by rounding can move.
const ARMIJO_ROUNDING: f64 = 1e-15;

/// l1 constraint violation of the values `g` (bounds on x hold exactly).
pub fn viol1(g: &[f64], bd: &Bounds) -> f64 {
    g.iter().enumerate().map(|(i, &c)| bd.viol(i, c)).sum()
}

/// l1 violation of the linearisation `g + J d`, with `jd = J d`.
pub fn viol1_lin(g: &[f64], jd: &[f64], bd: &Bounds) -> f64 {
    g.iter()
        .zip(jd)
        .enumerate()
        .map(|(i, (&c, &e))| bd.viol(i, c + e))
        .sum()
}

/// Rounding noise of `viol1(g(x))`: the l1 sum, over the rows that sit on
/// a bound, of each row's first-order rounding error `eps sum_j |J_ij x_j|`
/// (how much `g_i` moves when every `x_j` moves by one ulp). A row sits on
/// a bound when it is an equality, predicted active (`wg`), violated, or
/// within its own noise of a finite bound; rows away from their bounds add
/// no violation whatever their rounding.
///
/// Why the merit needs it: near the optimum the noise, not the model,
/// decided the Armijo test. On the rigid 0.12 m gait step the violation at
/// the trial points scattered over 5e-15..1.3e-13 (this estimate: 1.8e-13
/// over 26 rows) while the predicted decrease was 1e-14, so every step
/// length failed and the SQP stalled at a KKT error of 2.6e-5.
pub fn violation_noise(
    rows: &RowView,
    jac: &[f64],
    x: &[f64],
    g: &[f64],
    wg: &[f64],
    bd: &Bounds,
) -> f64 {
    let mut noise = 0.0;
    for (i, &gi) in g.iter().enumerate() {
        let row: f64 = rows
            .row(i)
            .map(|e| (jac[rows.pos[e]] * x[rows.col[e]]).abs())
            .sum();
        let e_i = f64::EPSILON * row;
        let near = |b: f64| b.is_finite() && (gi - b).abs() <= e_i;
        let on_bound = bd.is_eq(i) || wg[i] != 0.0 || bd.viol(i, gi) > 0.0;
        if on_bound || near(bd.gl[i]) || near(bd.gu[i]) {
            noise += e_i;
        }
    }
    noise
}

/// The merit's violation term: the part of `viol` above the rounding
/// `noise` ([`violation_noise`]). Within the noise a point is feasible, so
/// the Armijo test compares objectives there, which carry far less
/// rounding (1e-15 relative against 1e-11 on the gait step).
pub fn beyond_noise(viol: f64, noise: f64) -> f64 {
    (viol - noise).max(0.0)
}

/// Penalty the step needs: at least the largest QP multiplier (exact
/// penalty), and large enough that the model predicts a decrease of at least
/// `(1 - 0.1)` of the linear violation reduction beyond the objective model
/// `grad^T d + 0.5 d^T P d` (Byrd-Nocedal). `red = viol - viol_lin`.
pub fn penalty_needed(lam_inf: f64, gd: f64, dpd: f64, red: f64) -> f64 {
    let mut nu = lam_inf;
    if red > MIN_VIOLATION_REDUCTION {
        nu = nu.max((gd + 0.5 * dpd.max(0.0)) / (0.9 * red));
    }
    nu
}

/// Update `nu`: to 1.5x the requirement when short of it (capped at
/// `nu_max`); when far above it (more than 10x), halfway down towards
/// 1.5x the requirement, in the spirit of Powell's update, so that one early
/// large multiplier estimate does not leave the line search crawling with an
/// oversized penalty for the rest of the solve.
pub fn update_penalty(nu: f64, needed: f64, nu_max: f64) -> f64 {
    if nu < needed {
        (1.5 * needed).min(nu_max)
    } else if nu > 10.0 * needed {
        0.5 * (nu + 1.5 * needed)
    } else {
        nu
    }
}

/// Rounding noise of the objective, by the same first-order model as
/// [`violation_noise`]: `eps (|f| + sum_j |grad_j x_j|)`. Once the
/// violation's noise was out of the merit, the objective's was the next
/// floor: SEA with K_opt at 0.04 m stalled at a KKT error of 9.5e-6 with
/// line-search steps of 2e-10 (f = 3.8e-4 scaled).
pub fn objective_noise(f: f64, grad: &[f64], x: &[f64]) -> f64 {
    let s: f64 = grad.iter().zip(x).map(|(g, x)| (g * x).abs()).sum();
    f64::EPSILON * (f.abs() + s)
}

/// Noise-tolerant Armijo test `phi_t <= phi_0 + eta alpha D + 2 noise_f`
/// (both merit values carry the objective's rounding `noise_f`, see
/// [`objective_noise`]), with a relative rounding allowance besides, so a
/// converged iterate can still move.
pub fn armijo(phi_t: f64, phi_0: f64, eta: f64, alpha: f64, dd: f64, noise_f: f64) -> bool {
    let rounding = (ARMIJO_ROUNDING * phi_0.abs()).max(2.0 * noise_f);
    phi_t.is_finite() && phi_t <= phi_0 + eta * alpha * dd + rounding
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bd() -> Bounds {
        Bounds {
            xl: vec![],
            xu: vec![],
            gl: vec![0.0, -1.0],
            gu: vec![0.0, f64::INFINITY],
        }
    }

    #[test]
    fn violation_counts_both_sides() {
        assert_eq!(viol1(&[2.0, -3.0], &bd()), 4.0);
        assert_eq!(viol1_lin(&[2.0, -3.0], &[-2.0, 2.0], &bd()), 0.0);
    }

    #[test]
    fn noise_counts_only_rows_on_a_bound() {
        // Rows: 2 x0 - x1 (equality), x0 + 3 x1 (>= -1, far from it).
        let p = super::super::pattern::CscPattern::dense(2, 2);
        let rows = RowView::new(&p);
        let jac = [2.0, 1.0, -1.0, 3.0]; // column-major
        let x = [1e3, -2e3];
        let g = [4e3, -5e3];
        let bd = bd();
        let eq_row = f64::EPSILON * (2e3 + 2e3);
        let noise = violation_noise(&rows, &jac, &x, &g, &[0.0, 0.0], &bd);
        // Row 1 is violated by 4999: it counts, so both rows do.
        assert_eq!(noise, eq_row + f64::EPSILON * (1e3 + 6e3));
        let g_in = [4e3, 7e3];
        let noise = violation_noise(&rows, &jac, &x, &g_in, &[0.0, 0.0], &bd);
        assert_eq!(noise, eq_row);
        let active = violation_noise(&rows, &jac, &x, &g_in, &[0.0, 1.0], &bd);
        assert!(active > eq_row);
        let near = [4e3, -1.0 + 0.5 * f64::EPSILON * 7e3];
        assert_eq!(
            violation_noise(&rows, &jac, &x, &near, &[0.0, 0.0], &bd),
            active
        );
    }

    #[test]
    fn armijo_tolerates_twice_the_objective_noise() {
        let noise = objective_noise(1.0, &[2.0, -1.0], &[1e3, 1e3]);
        assert_eq!(noise, f64::EPSILON * 3001.0);
        assert!(armijo(1.0 + 1.9 * noise, 1.0, 1e-4, 1.0, 0.0, noise));
        assert!(!armijo(1.0 + 2.1 * noise, 1.0, 1e-4, 1.0, 0.0, noise));
        assert!(!armijo(f64::NAN, 1.0, 1e-4, 1.0, 0.0, noise));
    }

    #[test]
    fn violation_within_the_noise_is_none() {
        assert_eq!(beyond_noise(1e-13, 2e-13), 0.0);
        assert_eq!(beyond_noise(0.75, 0.25), 0.5);
    }

    #[test]
    fn penalty_covers_multipliers_and_relaxes_slowly() {
        let nu = update_penalty(1.0, penalty_needed(5.0, 0.0, 0.0, 0.0), 1e8);
        assert!(nu >= 5.0);
        assert_eq!(update_penalty(nu, 1.0, 1e8), nu);
        assert_eq!(update_penalty(1.0, 1e12, 1e8), 1e8);
        let down = update_penalty(1000.0, 1.0, 1e8);
        assert!(down < 1000.0 && down > 1.5);
    }
}
