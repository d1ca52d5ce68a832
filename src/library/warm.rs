//! Warm starts carried from solved tasks to a new task, consistent with it.
//!
//! A primitive's spline coefficients are affine in its free vector `z` and
//! its task `T = (L, H)`: `c = A z + T b` (the swing sole's fixed end
//! coefficients and the trunk's cyclic tail follow the task). A solved
//! neighbour's `z` used as it is for another task therefore keeps its
//! curves' middle but moves their ends: between 0.10 and 0.08 m the swing
//! sole jumps 2 cm within a knot interval, the torques explode, the first
//! QP is inconsistent and the SQP spends 18 elastic iterations (clarabel,
//! 4 878 rows: 203 s) getting back. Two consistent carries instead:
//!
//! - **shift**: `z_n + z_0(T) - z_0(T_n)`, with `z_0` the default initial
//!   guess. By the affinity its coefficients are `c_n + c_0(T) - c_0(T_n)`:
//!   the neighbour plus the default guesses' difference, smooth and with
//!   exactly the new task's ends.
//! - **secant**: with a second solved task `T_m` on the line through `T_n`
//!   and `T` (`T = w T_n + (1 - w) T_m`), `w z_n + (1 - w) z_m`, whose
//!   coefficients are `w c_n + (1 - w) c_m`: linear inter- or extrapolation
//!   of the two primitives, again with the new task's ends exactly.
//!
//! Measured (default settings, 0.08 m from 0.10 m): shift 23 SQP
//! iterations, secant with 0.12 m 20, the raw neighbour 42 of which 18
//! elastic.
//!
//! A carry can still ask the legs for more than they reach: the rigid
//! optima stand on nearly straight knees (`knee_min` plus the margin), so
//! 2 cm longer ends leave the leg IK without a solution and the objective
//! is not finite at the start. Such a start is **pulled** toward the new
//! task's default guess `z_0`: `z_0 + s (z - z_0)`, halving `s` until the
//! OCP evaluates it ([`pull_to_default`]). Both `z` and `z_0` have the new
//! task's ends, and the coefficients are affine in `z`, so every pulled
//! start is a convex combination of two curve sets with exactly those
//! ends.
use super::build::task_settings as settings_of;
use super::{LibraryError, Task};
use crate::gait::{
    initial_guess, optimize, optimize_with_tangent, Curves, GaitError, GaitOcp, GaitSettings,
    Primitive, StoredTangent, Verification,
};
use crate::model::Model;
use crate::sqp::Problem;

/// Largest |extrapolation weight| of a secant (beyond it: the shift).
const MAX_SECANT_WEIGHT: f64 = 2.0;
/// Longest chord of a secant relative to the distance to the nearest task.
const MAX_SECANT_CHORD: f64 = 2.5;

/// How a warm start was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Carry {
    /// The nearest task it comes from.
    pub from: Task,
    /// The second task of a secant (None: the shift of `from`).
    pub with: Option<Task>,
}

/// Default initial guess of `task` as a free vector.
fn default_free(base: &GaitSettings, task: &Task) -> Result<Vec<f64>, LibraryError> {
    let s = settings_of(base, task);
    let curves = Curves::new(&s)?;
    Ok(initial_guess(&curves, &s))
}

/// The shift carry: `z_from + z_0(to) - z_0(from)`.
pub fn shift(
    base: &GaitSettings,
    from: &Task,
    z_from: &[f64],
    to: &Task,
) -> Result<Vec<f64>, LibraryError> {
    let (a, b) = (default_free(base, to)?, default_free(base, from)?);
    Ok(z_from
        .iter()
        .zip(a.iter().zip(&b))
        .map(|(z, (a, b))| z + a - b)
        .collect())
}

/// The weight `w` with `to = w n + (1 - w) m`, if `to` lies on the line
/// through `n` and `m` (to 1e-9 m), `|w|` is at most 2 and `m` is near:
/// `|n - m|` at most 2.5 `|to - n|` (a secant over a long chord misses
/// the curvature between: 0.12 m from 0.14 and 0.28 m took 49 iterations,
/// the shift of 0.14 m 35).
pub fn secant_weight(n: &Task, m: &Task, to: &Task) -> Option<f64> {
    if n.distance(m) > MAX_SECANT_CHORD * to.distance(n) + 1e-9 {
        return None;
    }
    let d = [n.step_length - m.step_length, n.step_height - m.step_height];
    let e = [
        to.step_length - m.step_length,
        to.step_height - m.step_height,
    ];
    let dd = d[0] * d[0] + d[1] * d[1];
    if dd < 1e-18 {
        return None;
    }
    let w = (e[0] * d[0] + e[1] * d[1]) / dd;
    let off = (e[0] - w * d[0]).hypot(e[1] - w * d[1]);
    (off < 1e-9 && w.abs() <= MAX_SECANT_WEIGHT + 1e-9).then_some(w)
}

/// The secant carry `w z_n + (1 - w) z_m`.
pub fn secant(w: f64, z_n: &[f64], z_m: &[f64]) -> Vec<f64> {
    z_n.iter()
        .zip(z_m)
        .map(|(a, b)| w * a + (1.0 - w) * b)
        .collect()
}

/// The best carry to `to` from the solved tasks `solved` (nearest first;
/// `load` reads a task's free vector, None when unreadable): the secant of
/// the nearest readable task and the nearest one in line with it, else the
/// shift of the nearest. None when no task is readable.
pub fn carry(
    base: &GaitSettings,
    solved: &[Task],
    load: &mut dyn FnMut(&Task) -> Option<Vec<f64>>,
    to: &Task,
) -> Result<Option<(Carry, Vec<f64>)>, LibraryError> {
    let Some((k, zn)) = solved
        .iter()
        .enumerate()
        .find_map(|(k, n)| load(n).map(|z| (k, z)))
    else {
        return Ok(None);
    };
    let n = solved[k];
    for m in &solved[k + 1..] {
        if let Some(w) = secant_weight(&n, m, to) {
            if let Some(zm) = load(m) {
                let c = Carry {
                    from: n,
                    with: Some(*m),
                };
                return Ok(Some((c, secant(w, &zn, &zm))));
            }
        }
    }
    let c = Carry {
        from: n,
        with: None,
    };
    Ok(Some((c, shift(base, &n, &zn, to)?)))
}

/// Halvings of the pull before a carried start is dropped (at s = 1/64
/// it is all but the default guess, which the caller tries anyway).
const MAX_PULLS: u32 = 6;

/// Whether the OCP's objective and constraints are finite at `z`.
fn evaluates(ocp: &mut GaitOcp, z: &[f64], g: &mut [f64]) -> bool {
    if !ocp.objective(z).is_finite() {
        return false;
    }
    ocp.constraints(z, g);
    g.iter().all(|v| v.is_finite())
}

/// The start `z0 + s (z - z0)` of task settings `s_task`, with `z0` its
/// default guess, for the largest `s` of 1, 1/2, .., 1/64 at which the OCP
/// evaluates; with that `s` (1: `z` as it is). None when none evaluates.
pub fn pull_to_default(
    model: &Model,
    s_task: &GaitSettings,
    z: &[f64],
) -> Result<Option<(Vec<f64>, f64)>, LibraryError> {
    let mut ocp = GaitOcp::new(model, s_task.clone(), None)?;
    let z0 = initial_guess(ocp.curves(), s_task);
    if z.len() != z0.len() {
        return Ok(None);
    }
    let mut g = vec![0.0; ocp.m()];
    for k in 0..=MAX_PULLS {
        let share = 0.5f64.powi(k as i32);
        let zs: Vec<f64> = z0.iter().zip(z).map(|(a, b)| a + share * (b - a)).collect();
        if evaluates(&mut ocp, &zs, &mut g) {
            return Ok(Some((zs, share)));
        }
    }
    Ok(None)
}

/// A solved attempt: the primitive, its 1 ms verification and its stored
/// tangent (or why there is none).
#[derive(Debug, Clone)]
pub struct Solved {
    /// The primitive.
    pub prim: Primitive,
    /// Its verification on the 1 ms grid.
    pub ver: Verification,
    /// Its tangent in the step length (`tangent.json`), or why there is none.
    pub tangent: Result<StoredTangent, String>,
}

/// One solve from `init`; the tangent of a solved primitive when asked for.
fn solve(
    model: &Model,
    s: &GaitSettings,
    init: Option<Vec<f64>>,
    with_tangent: bool,
) -> Result<Solved, GaitError> {
    if with_tangent {
        let (prim, ver, tangent) = optimize_with_tangent(model, s, init, false)?;
        return Ok(Solved { prim, ver, tangent });
    }
    let (prim, ver) = optimize(model, s, init, false)?;
    Ok(Solved {
        prim,
        ver,
        tangent: Err("not computed".into()),
    })
}

/// `optimize` from the carried start `init`; a start it cannot begin from
/// (not evaluable, see [`pull_to_default`]) is pulled toward the default
/// guess and solved again. Returns the share `s` of the carry kept when it
/// was pulled (None: as carried, or no start). `with_tangent`: also the
/// stored tangent of a solved primitive (`optimize_with_tangent`).
#[allow(clippy::type_complexity)]
pub fn optimize_carried(
    model: &Model,
    s_task: &GaitSettings,
    init: Option<Vec<f64>>,
    with_tangent: bool,
) -> Result<(Result<Solved, GaitError>, Option<f64>), LibraryError> {
    let Some(z) = init else {
        return Ok((solve(model, s_task, None, with_tangent), None));
    };
    let r = solve(model, s_task, Some(z.clone()), with_tangent);
    if r.is_ok() {
        return Ok((r, None));
    }
    Ok(match pull_to_default(model, s_task, &z)? {
        // Evaluable as it is: the failure has another cause.
        Some((_, 1.0)) => (r, None),
        Some((zp, share)) => (solve(model, s_task, Some(zp), with_tangent), Some(share)),
        None => (r, None),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secant_weight_on_and_off_the_line() {
        let t = |l| Task::new(l, 0.0);
        let w = secant_weight(&t(0.10), &t(0.12), &t(0.08)).unwrap();
        assert!((w - 2.0).abs() < 1e-12);
        let w = secant_weight(&t(0.12), &t(0.16), &t(0.14)).unwrap();
        assert!((w - 0.5).abs() < 1e-12);
        // Too far an extrapolation, and off the line.
        assert!(secant_weight(&t(0.10), &t(0.12), &t(0.04)).is_none());
        assert!(secant_weight(&t(0.10), &t(0.12), &Task::new(0.08, 0.02)).is_none());
        // A long chord.
        assert!(secant_weight(&t(0.14), &t(0.28), &t(0.12)).is_none());
    }

    #[test]
    fn carries_keep_the_new_tasks_ends_exactly() {
        let base = GaitSettings {
            trunk_coeffs: 20,
            swing_coeffs: 16,
            grid_dt: 0.01,
            ..GaitSettings::default()
        };
        let (a, b, to) = (
            Task::new(0.10, 0.0),
            Task::new(0.12, 0.0),
            Task::new(0.08, 0.0),
        );
        // Two "primitives": perturbed default guesses of a and b.
        let za: Vec<f64> = default_free(&base, &a)
            .unwrap()
            .iter()
            .enumerate()
            .map(|(k, v)| v + 1e-3 * (k as f64).sin())
            .collect();
        let zb: Vec<f64> = default_free(&base, &b)
            .unwrap()
            .iter()
            .enumerate()
            .map(|(k, v)| v + 1e-3 * (k as f64).cos())
            .collect();
        let s = settings_of(&base, &to);
        let curves = Curves::new(&s).unwrap();
        let ca = Curves::new(&settings_of(&base, &a)).unwrap().expand(&za);
        let cb = Curves::new(&settings_of(&base, &b)).unwrap().expand(&zb);
        let c0 = |t: &Task| {
            let s = settings_of(&base, t);
            let cv = Curves::new(&s).unwrap();
            cv.expand(&initial_guess(&cv, &s))
        };
        let (c0a, c0t) = (c0(&a), c0(&to));
        let zs = shift(&base, &a, &za, &to).unwrap();
        let cs = curves.expand(&zs);
        let w = secant_weight(&a, &b, &to).unwrap();
        let cw = curves.expand(&secant(w, &za, &zb));
        for c in 0..3 {
            for (k, v) in cs.trunk[c].iter().enumerate() {
                let want = ca.trunk[c][k] + c0t.trunk[c][k] - c0a.trunk[c][k];
                assert!((v - want).abs() < 1e-12, "shift trunk {c} {k}");
                let want = w * ca.trunk[c][k] + (1.0 - w) * cb.trunk[c][k];
                assert!(
                    (cw.trunk[c][k] - want).abs() < 1e-12,
                    "secant trunk {c} {k}"
                );
            }
            for (k, v) in cs.swing[c].iter().enumerate() {
                let want = ca.swing[c][k] + c0t.swing[c][k] - c0a.swing[c][k];
                assert!((v - want).abs() < 1e-12, "shift swing {c} {k}");
            }
            // Lift-off and touchdown where the new task says.
            let (s0, s1) = curves.swing_ends(c);
            for sw in [&cs.swing[c], &cw.swing[c]] {
                assert!((sw[0] - s0).abs() < 1e-12 && (sw[sw.len() - 1] - s1).abs() < 1e-12);
            }
        }
    }
}
