//! The l1 merit function `phi(x) = f(x) + nu |viol(g(x))|_1`, its model
//! along a QP step, and the adaptive penalty `nu`.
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

/// Armijo test `phi_t <= phi_0 + eta alpha D`, with a rounding allowance
/// so a converged iterate can still move.
pub fn armijo(phi_t: f64, phi_0: f64, eta: f64, alpha: f64, dd: f64) -> bool {
    phi_t.is_finite() && phi_t <= phi_0 + eta * alpha * dd + ARMIJO_ROUNDING * phi_0.abs()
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
    fn penalty_covers_multipliers_and_relaxes_slowly() {
        let nu = update_penalty(1.0, penalty_needed(5.0, 0.0, 0.0, 0.0), 1e8);
        assert!(nu >= 5.0);
        assert_eq!(update_penalty(nu, 1.0, 1e8), nu);
        assert_eq!(update_penalty(1.0, 1e12, 1e8), 1e8);
        let down = update_penalty(1000.0, 1.0, 1e8);
        assert!(down < 1000.0 && down > 1.5);
    }
}
