//! The attempts of one task, shared by the library build and
//! `compare-actuation`: warm starts from the solved neighbours (nearest
//! first: the secant or the shift, then the next neighbour's shift), the
//! default guess, a continuation of a clean stall, the exact-curvature
//! retry of a Gauss-Newton stall, and for a task still unsolved the phase-1
//! feasibility solve ([`super::feasibility`]) that either certifies it
//! locally infeasible or gives a feasible start for one last attempt. On
//! request (`compare-actuation --fastest`) a task still short of the
//! tolerance is then pressed for a verdict ([`decide_stage`]).
use super::feasibility::{phase1, Feasibility};
use super::index::Attempt;
use super::warm::{carry, optimize_carried, shift, Carry, Solved};
use super::{LibraryError, Task};
use crate::gait::{Curves, GaitError, GaitSettings, HessianModel, Primitive, PrimitiveStatus};
use crate::model::Model;
use std::time::Instant;

/// Where the warm starts of a task come from.
pub struct Neighbours<'a> {
    /// The solved tasks nearest first, as they are when an attempt starts.
    pub solved: &'a dyn Fn() -> Vec<Task>,
    /// A solved task's free vector in the new task's curves (None: unreadable).
    pub load: &'a dyn Fn(&Task, &Curves) -> Option<Vec<f64>>,
}

/// What the attempts of one task gave.
pub struct Outcome {
    /// The best attempt ([`is_better`]); None when none could start.
    pub best: Option<Solved>,
    /// Every attempt, in order.
    pub attempts: Vec<Attempt>,
    /// The phase-1 solve of a task no attempt solved.
    pub feasibility: Option<Feasibility>,
    /// The error of the last attempt that gave no primitive.
    pub last_err: Option<String>,
    /// The last attempt's primitive (a continuation's start: `best`
    /// prefers the first of two clean ends, not the nearer optimal).
    last: Option<Primitive>,
}

/// The attempts of `task` (settings `s`, the base settings with the task's
/// length and height) until one is solved or `max_attempts` (plus the
/// default guess when no attempt gave a primitive) are spent; then the
/// exact-curvature retry and the phase-1 solve where they apply.
/// `with_tangent`: compute the stored tangent of a solved primitive.
/// `decide`: then the deciding stage ([`decide_stage`]).
pub fn solve_attempts(
    model: &Model,
    s: &GaitSettings,
    task: Task,
    max_attempts: usize,
    nb: &Neighbours,
    with_tangent: bool,
    decide: bool,
) -> Result<Outcome, LibraryError> {
    let curves = Curves::new(s)?;
    let mut o = Outcome {
        best: None,
        attempts: Vec::new(),
        feasibility: None,
        last_err: None,
        last: None,
    };
    let mut tried: Vec<Option<Task>> = Vec::new();
    let mut resume: Option<Vec<f64>> = None;
    // A warm start that cannot be evaluated (a neighbour carried out of
    // the legs' reach) is pulled toward the default guess until it can
    // (`warm::optimize_carried`); when no pull evaluates either it gives no
    // primitive, and the default guess gets a last try.
    while tried.len() < max_attempts || (o.best.is_none() && !tried.contains(&None)) {
        let cold_now = o.best.is_none() && !tried.is_empty() && tried.len() + 1 >= max_attempts;
        // An attempt that ran out of iterations with a clean fine grid is
        // at the optimum but not yet certified (the Gauss-Newton SQP
        // converges linearly: 0.20 m needs ~200 iterations from any start):
        // the next attempt continues from its iterate.
        let (from, init) = match resume.take() {
            Some(z) => (Some(itself(task)), Some(z)),
            None if cold_now && !tried.contains(&None) => (None, None),
            None => match next_start(s, &task, &curves, nb, &tried)? {
                Some(x) => x,
                None => break,
            },
        };
        tried.push(from.map(|c| c.from));
        let (status, end) = attempt(model, s, init, from, false, with_tangent, &mut o)?;
        let stalled = end.filter(|p| p.status == PrimitiveStatus::MaxIterations && short(p, s));
        if !tried.contains(&Some(task)) {
            resume = stalled.and_then(|p| p.free_vector(&curves).ok());
        }
        if status.is_solved() {
            break;
        }
    }
    let converged = o
        .best
        .as_ref()
        .is_some_and(|b| b.prim.status.is_converged());
    if s.hessian == HessianModel::GaussNewton && !converged {
        exact_retry(model, s, task, &curves, with_tangent, &mut o)?;
    }
    if !o.best.as_ref().is_some_and(|b| b.prim.status.is_solved()) {
        feasibility_stage(model, s, task, &curves, with_tangent, &mut o)?;
    }
    if decide {
        decide_stage(model, s, task, &curves, with_tangent, &mut o)?;
    }
    Ok(o)
}

/// Rounds of the deciding stage at most.
const DECIDE_ROUNDS: usize = 3;

/// Whether the attempts decided the task: solved to the tolerance,
/// certified `locally_infeasible` by phase 1, or no primitive at all (no
/// start within the legs' reach).
fn decided(o: &Outcome) -> bool {
    o.best.as_ref().map_or(true, |b| {
        b.prim.status.is_converged() || b.prim.status == PrimitiveStatus::LocallyInfeasible
    })
}

/// A task the attempts left neither solved to the tolerance nor certified
/// infeasible (`max_iterations`, `solved_acceptable`, a stall) is pressed
/// for a verdict: up to [`DECIDE_ROUNDS`] exact-curvature continuations
/// (the exact retry's), each from the lowest-KKT clean end so far; after
/// the first that gains less than a decade of KKT error, phase 1 once more
/// from the best end (a verdict, or a feasible start for one more
/// attempt). Still undecided after that, the task keeps its status and the
/// caller reports it undecided, not infeasible.
fn decide_stage(
    model: &Model,
    s: &GaitSettings,
    task: Task,
    curves: &Curves,
    with_tangent: bool,
    o: &mut Outcome,
) -> Result<(), LibraryError> {
    let sx = s.with_exact_curvature();
    let mut phase1_again = true;
    for _ in 0..DECIDE_ROUNDS {
        if decided(o) {
            break;
        }
        let Some((z, kkt0)) = continuation_start(o, s, curves) else {
            break;
        };
        let (_, end) = attempt(
            model,
            &sx,
            Some(z),
            Some(itself(task)),
            true,
            with_tangent,
            o,
        )?;
        let gained = end.as_ref().is_some_and(|e| e.kkt < 0.1 * kkt0);
        if !decided(o) && !gained && phase1_again {
            phase1_again = false;
            feasibility_stage(model, s, task, curves, with_tangent, o)?;
        }
    }
    Ok(())
}

/// The start of a continuation and its KKT error: of the best and the
/// last attempt's ends, the lower-KKT one holding the 1 ms grid, else the best.
fn continuation_start(o: &Outcome, s: &GaitSettings, curves: &Curves) -> Option<(Vec<f64>, f64)> {
    let best = o.best.as_ref().map(|b| &b.prim);
    let clean = [best, o.last.as_ref()]
        .into_iter()
        .flatten()
        .filter(|p| short(p, s));
    let p = clean.min_by(|a, b| a.kkt.total_cmp(&b.kkt)).or(best)?;
    Some((p.free_vector(curves).ok()?, p.kkt))
}

/// Whether `p` stopped short of the tolerance (`max_iterations`,
/// `solved_acceptable`, `solved_to_noise_floor`) with every constraint
/// holding on the 1 ms grid: worth continuing.
fn short(p: &Primitive, s: &GaitSettings) -> bool {
    let stopped = matches!(
        p.status,
        PrimitiveStatus::MaxIterations
            | PrimitiveStatus::SolvedAcceptable
            | PrimitiveStatus::SolvedToNoiseFloor
    );
    stopped && p.max_violation_fine_grid <= s.tol
}

/// Gauss-Newton left the task short of the tolerance: an attempt from the
/// default guess with the exact curvature (measured: rigid 0.20, 0.24,
/// 0.26 m solved in 20, 31, 38 iterations where every Gauss-Newton start
/// ended `max_iterations`), and when that ends short of the tolerance on a
/// clean 1 ms grid, one continuation from its end. The acceptable stop
/// (KKT <= 10 tol for 15 iterations) can end the exact solve while the cost
/// still falls: rigid 0.30 m stopped at KKT 1.6e-6 with every step needing
/// an inertia shift of 3e-3 to 4e-2 (negative curvature on the predicted
/// active face, not the active set: the QP's working set no longer changed,
/// nor the objective noise: the cost kept falling); continued from there
/// it solved to KKT 8.6e-7 at a cost 6e-5 lower (54 iterations).
fn exact_retry(
    model: &Model,
    s: &GaitSettings,
    task: Task,
    curves: &Curves,
    with_tangent: bool,
    o: &mut Outcome,
) -> Result<(), LibraryError> {
    let sx = s.with_exact_curvature();
    let (_, end) = attempt(model, &sx, None, None, true, with_tangent, o)?;
    let end = end.filter(|p| short(p, &sx));
    if let Some(z) = end.and_then(|p| p.free_vector(curves).ok()) {
        attempt(
            model,
            &sx,
            Some(z),
            Some(itself(task)),
            true,
            with_tangent,
            o,
        )?;
    }
    Ok(())
}

/// The carry marking a continuation of the task's own iterate.
fn itself(task: Task) -> Carry {
    Carry {
        from: task,
        with: None,
    }
}

/// One attempt from `init` (None: the default guess), recorded in `o`; its
/// status and its primitive (None: it gave none).
fn attempt(
    model: &Model,
    s: &GaitSettings,
    init: Option<Vec<f64>>,
    from: Option<Carry>,
    exact_curvature: bool,
    with_tangent: bool,
    o: &mut Outcome,
) -> Result<(PrimitiveStatus, Option<Primitive>), LibraryError> {
    let t0 = Instant::now();
    let (solved, carried_share) = optimize_carried(model, s, init, with_tangent)?;
    let end = solved.as_ref().ok().map(|x| x.prim.clone());
    let (status, iterations) = keep_better(solved, &mut o.best, &mut o.last_err);
    o.attempts.push(Attempt {
        warm_start_from: from.map(|c| c.from),
        secant_with: from.and_then(|c| c.with),
        carried_share,
        exact_curvature,
        status,
        iterations,
        solve_time_s: t0.elapsed().as_secs_f64(),
    });
    o.last = end.clone();
    Ok((status, end))
}

/// Phase 1 for a task no attempt solved: a locally infeasible verdict
/// marks the best attempt `locally_infeasible` with the group phase 1
/// could not satisfy; a feasible phase-1 point starts one last attempt.
fn feasibility_stage(
    model: &Model,
    s: &GaitSettings,
    task: Task,
    curves: &Curves,
    with_tangent: bool,
    o: &mut Outcome,
) -> Result<(), LibraryError> {
    let start = o
        .best
        .as_ref()
        .and_then(|b| b.prim.free_vector(curves).ok());
    let f = match phase1(model, s, start) {
        Ok(f) => f,
        // No start to measure from (none evaluable: beyond the legs' reach).
        Err(LibraryError::Gait(e @ GaitError::Unreachable { .. })) => {
            o.last_err = Some(e.to_string());
            return Ok(());
        }
        Err(e) => return Err(e),
    };
    let feasible_start = f.feasible.then(|| f.z.clone());
    let infeasible = f.sqp_status.is_infeasible();
    let group = f.binding_group.clone();
    o.feasibility = Some(f);
    if let Some(z) = feasible_start {
        attempt(
            model,
            s,
            Some(z),
            Some(itself(task)),
            false,
            with_tangent,
            o,
        )?;
    } else if infeasible {
        if let Some(b) = o.best.as_mut() {
            b.prim.status = PrimitiveStatus::LocallyInfeasible;
            b.prim.binding_group = group.or(b.prim.binding_group.take());
        }
    }
    Ok(())
}

/// The warm start of the next attempt: from the nearest solved task not
/// tried yet (the first attempt by the secant with a second task in line
/// when there is one, a retry by the shift: a start as different from the
/// first as possible), else the default guess once; None when every start
/// was tried.
#[allow(clippy::type_complexity)]
fn next_start(
    s: &GaitSettings,
    task: &Task,
    curves: &Curves,
    nb: &Neighbours,
    tried: &[Option<Task>],
) -> Result<Option<(Option<Carry>, Option<Vec<f64>>)>, LibraryError> {
    let untried: Vec<Task> = (nb.solved)()
        .into_iter()
        .filter(|n| !tried.contains(&Some(*n)))
        .collect();
    let mut load = |n: &Task| (nb.load)(n, curves);
    let found = if tried.is_empty() {
        carry(s, &untried, &mut load, task)?
    } else {
        match untried.iter().find_map(|n| load(n).map(|z| (*n, z))) {
            Some((n, z)) => {
                let c = Carry {
                    from: n,
                    with: None,
                };
                Some((c, shift(s, &n, &z, task)?))
            }
            None => None,
        }
    };
    Ok(match found {
        Some((c, z)) => Some((Some(c), Some(z))),
        None if tried.contains(&None) => None,
        None => Some((None, None)),
    })
}

/// Whether `p` beats the best attempt so far: solved over unsolved, to the
/// tolerance over short of it, else the smaller fine-grid violation.
fn is_better(p: &Solved, best: &Option<Solved>) -> bool {
    let p = &p.prim;
    match best.as_ref().map(|b| &b.prim) {
        None => true,
        Some(b) => {
            (p.status.is_solved() && !b.status.is_solved())
                || (p.status.is_converged() && !b.status.is_converged())
                || (!b.status.is_solved() && p.max_violation_fine_grid < b.max_violation_fine_grid)
        }
    }
}

/// One attempt's outcome: kept in `best` if [`is_better`], its error in
/// `last_err`; its status and iterations for the attempt's record.
fn keep_better(
    solved: Result<Solved, GaitError>,
    best: &mut Option<Solved>,
    last_err: &mut Option<String>,
) -> (PrimitiveStatus, usize) {
    match solved {
        Ok(p) => {
            let r = (p.prim.status, p.prim.iterations);
            if is_better(&p, best) {
                *best = Some(p);
            }
            r
        }
        Err(e) => {
            *last_err = Some(e.to_string());
            (PrimitiveStatus::Failed, 0)
        }
    }
}
