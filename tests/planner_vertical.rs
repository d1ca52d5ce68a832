//! The planner's optional CoM height spline (bilinear contact rows, solved
//! by the SQP): the NLP's first and second derivatives against finite
//! differences; agreement with the constant-height QP when the height
//! spline is flat (pinned, and free on flat ground); stepping up and down,
//! each plan checked from its samples alone (Newton-Euler of the point
//! mass with the sole heights, (6) per loaded foot on the 10 ms grid).
mod planner_common;

use planner_common::check;
use seawalk::planner::{
    Plan, PlanStatus, Planner, PlannerSettings, PlannerState, VerticalNlp, VerticalPlanner,
    VerticalSettings, VerticalState, WarmStart,
};
use seawalk::sqp::Problem;

const V: f64 = 0.175;

fn settings() -> PlannerSettings {
    PlannerSettings::default()
}

fn nominal(t: f64) -> PlannerState {
    PlannerState::nominal(&settings(), V, t)
}

fn pushed(t: f64, dv: f64) -> PlannerState {
    let mut s = nominal(t);
    s.com[1] += dv;
    s
}

fn vertical(pinned: bool) -> VerticalPlanner {
    let vs = VerticalSettings {
        pinned,
        ..Default::default()
    };
    VerticalPlanner::new(settings(), vs).expect("default settings are valid")
}

fn assert_valid(p: &Plan, s: &PlannerSettings, what: &str) {
    assert_eq!(p.status(), PlanStatus::Solved, "{what}");
    let c = check(&p.samples(s.grid_dt), s);
    let (newton, moment, friction, cop) = (c.newton, c.moment, c.friction, c.cop);
    assert!(c.fz_min > 0.0, "{what}: f_z {c:?}");
    assert!(
        newton < 1e-9 && moment < 1e-9,
        "{what}: Newton-Euler {newton:e} N, {moment:e} N m"
    );
    assert!(
        friction < 1e-6,
        "{what}: friction exceeded by {friction:e} N"
    );
    assert!(cop < 1e-6, "{what}: CoP outside the margin by {cop:e} m");
}

/// Central differences of the NLP's constraints and Lagrangian gradient
/// at `u` against its Jacobian and Hessian.
fn fd_check(nlp: &VerticalNlp, u: &[f64], lambda: &[f64]) {
    let mut p = nlp.clone();
    let (n, m) = (p.n(), p.m());
    let jp = p.jacobian_pattern();
    let mut jac = vec![0.0; jp.nnz()];
    p.jacobian(u, &mut jac);
    let hp = p.hessian_pattern();
    let mut hes = vec![0.0; hp.nnz()];
    let sigma = 0.7;
    p.hessian(u, sigma, lambda, &mut hes);
    // Lagrangian gradient sigma grad f + J^T lambda.
    let lag_grad = |p: &mut VerticalNlp, u: &[f64]| {
        let mut g = vec![0.0; n];
        p.gradient(u, &mut g);
        g.iter_mut().for_each(|v| *v *= sigma);
        let mut j = vec![0.0; jp.nnz()];
        p.jacobian(u, &mut j);
        for (i, c, k) in jp.entries() {
            g[c] += lambda[i] * j[k];
        }
        g
    };
    let h = 1e-6;
    let (mut worst_j, mut worst_h, mut worst_g) = (0.0f64, 0.0f64, 0.0f64);
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    for c in 0..n {
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        up[c] += h;
        um[c] -= h;
        p.constraints(&up, &mut gp);
        p.constraints(&um, &mut gm);
        let mut dense = vec![0.0; m];
        for k in jp.col(c) {
            dense[jp.rowval()[k]] = jac[k];
        }
        for i in 0..m {
            worst_j = worst_j.max(((gp[i] - gm[i]) / (2.0 * h) - dense[i]).abs());
        }
        let (lp, lm) = (lag_grad(&mut p, &up), lag_grad(&mut p, &um));
        for i in c..n {
            let fd = (lp[i] - lm[i]) / (2.0 * h);
            let an = hp.find(i, c).map_or(0.0, |k| hes[k]);
            worst_h = worst_h.max((fd - an).abs());
        }
        let fd_f = (p.objective(&up) - p.objective(&um)) / (2.0 * h);
        let mut g = vec![0.0; n];
        p.gradient(u, &mut g);
        worst_g = worst_g.max((fd_f - g[c]).abs() / (1.0 + g[c].abs()));
    }
    assert!(worst_j < 1e-6, "Jacobian vs FD: {worst_j:e}");
    assert!(worst_h < 1e-4, "Hessian vs FD: {worst_h:e}");
    assert!(worst_g < 1e-5, "gradient vs FD: {worst_g:e}");
}

#[test]
fn bilinear_rows_have_exact_first_and_second_derivatives() {
    let mut vp = vertical(false);
    // A DSP state (two footholds in the rows) on uneven ground.
    let up = VerticalState {
        com_z: Some([0.95, 0.05, -0.3]),
        previous_z: -0.05,
        step_heights: vec![0.08, 0.12],
    };
    vp.solve(&pushed(0.65, 0.1), &up, WarmStart::Cold);
    let nlp = vp.nlp().expect("an NLP was built").clone();
    let (n, m) = (nlp.n(), nlp.m());
    let mut rng = seawalk::util::Rng::new(3);
    for _ in 0..3 {
        let mut u = vec![0.0; n];
        nlp.initial_point(&mut u);
        u.iter_mut().for_each(|v| *v += rng.range(-0.05, 0.05));
        let lambda: Vec<f64> = (0..m).map(|_| rng.range(-2.0, 2.0)).collect();
        fd_check(&nlp, &u, &lambda);
    }
}

#[test]
fn a_pinned_height_spline_reproduces_the_constant_height_plan() {
    // Pinned, the bilinear rows reduce to the QP's affine ones: the SQP
    // must land on the QP's optimum, also where (6) is active (pushes).
    let s = settings();
    let mut qp = Planner::new(s).unwrap();
    let mut vp = vertical(true);
    for (t, dv) in [
        (0.3, 0.0),
        (0.3, 0.25),
        (0.1, -0.3),
        (0.7, 0.2),
        (0.45, -0.15),
    ] {
        let st = pushed(t, dv);
        let a = qp.solve(&st, WarmStart::Cold).clone();
        let b = vp.solve(&st, &VerticalState::default(), WarmStart::Cold);
        let what = format!("t = {t}, dv = {dv}");
        assert_eq!(a.status(), PlanStatus::Solved, "{what}");
        assert_valid(b, &s, &what);
        let df = a
            .footholds()
            .zip(b.footholds())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let dc = a
            .coefficients()
            .iter()
            .zip(b.coefficients())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            df < 1e-6 && dc < 1e-6,
            "{what}: footholds {df:e} m, coefficients {dc:e} m"
        );
        let z = b.z_coefficients();
        assert!(
            z.iter().all(|c| (c - z[0]).abs() < 1e-12),
            "{what}: z stays flat"
        );
    }
}

#[test]
fn a_free_height_spline_on_flat_ground_agrees_where_the_rows_are_slack() {
    // From the nominal state no row is active and the height cost is zero
    // at z = h: the joint optimum is the constant-height plan with flat z.
    let s = settings();
    let mut qp = Planner::new(s).unwrap();
    let mut vp = vertical(false);
    for t in [0.0, 0.3, 0.65] {
        let st = nominal(t);
        let a = qp.solve(&st, WarmStart::Cold).clone();
        let b = vp.solve(&st, &VerticalState::default(), WarmStart::Cold);
        assert_valid(b, &s, &format!("nominal t = {t}"));
        let df = a
            .footholds()
            .zip(b.footholds())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(df < 1e-6, "t = {t}: footholds differ by {df:e} m");
        for k in 0..=20 {
            let [z, _, zdd] = b.com_z(0.1 * k as f64);
            assert!(
                (z - s.com_height).abs() < 1e-6 && zdd.abs() < 1e-5,
                "t = {t}: z {z}, zdd {zdd}"
            );
        }
    }
}

#[test]
fn stepping_up_and_down_moves_the_com_with_the_ground() {
    let s = settings();
    let mut vp = vertical(false);
    for rise in [0.1, -0.1] {
        let terrain = VerticalState {
            step_heights: vec![rise],
            ..Default::default()
        };
        let st = nominal(0.3);
        let plan = vp.solve(&st, &terrain, WarmStart::Cold);
        let what = format!("step of {rise} m");
        assert_valid(plan, &s, &what);
        // Starts at h above the stance sole, ends at h above the new level.
        let [z0, zd0, _] = plan.com_z(0.0);
        assert!(
            (z0 - s.com_height).abs() < 1e-9 && zd0.abs() < 1e-9,
            "{what}"
        );
        let [z_end, _, _] = plan.com_z(s.horizon);
        assert!(
            (z_end - (s.com_height + rise)).abs() < 0.01,
            "{what}: CoM ends at {z_end} m"
        );
        // The CoM moves the way the ground does, and no further than it.
        let zs: Vec<f64> = (0..=200)
            .map(|k| plan.com_z(0.01 * k as f64)[0] - s.com_height)
            .collect();
        assert!(
            zs.iter()
                .all(|z| z * rise.signum() > -0.005 && z.abs() < rise.abs() + 0.01),
            "{what}"
        );
        // The samples carry the sole heights: the stance sole at 0, the
        // new ones at the step height.
        let smp = plan.samples(s.grid_dt);
        assert!(smp
            .iter()
            .flat_map(|m| &m.feet)
            .any(|f| (f.z - rise).abs() < 1e-12));
        assert!(smp[0].feet.iter().all(|f| f.z == 0.0));
    }
}

#[test]
fn bad_vertical_input_is_rejected_by_name() {
    let st = nominal(0.3);
    let bad = VerticalState {
        step_heights: vec![f64::NAN],
        ..Default::default()
    };
    let e = bad.validate(&st, "s.json").unwrap_err().to_string();
    assert!(
        e.contains("s.json") && e.contains("vertical.step_heights"),
        "{e}"
    );
    let mut vp = vertical(false);
    assert_eq!(
        vp.solve(&st, &bad, WarmStart::Cold).status(),
        PlanStatus::InvalidInput
    );
    let e = VerticalPlanner::new(
        settings(),
        VerticalSettings {
            w_track: 0.0,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("vertical.w_track"), "{e}");
}
