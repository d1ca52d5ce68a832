//! Step planner (15)-(16): behaviour from nominal, pushed and standing
//! states; every plan checked from its samples alone (Newton-Euler of the
//! point mass and (6) per loaded foot) on the 10 ms grid and on a 1 ms grid.
mod planner_common;

use planner_common::check;
use seawalk::planner::{
    Phase, Plan, PlanStatus, Planner, PlannerSettings, PlannerState, WarmStart,
};

fn planner() -> Planner {
    Planner::new(PlannerSettings::default()).expect("default settings are valid")
}

const V: f64 = 0.175;

fn nominal(t: f64) -> PlannerState {
    PlannerState::nominal(&PlannerSettings::default(), V, t)
}

fn pushed(t: f64, dv: f64) -> PlannerState {
    let mut s = nominal(t);
    s.com[1] += dv;
    s
}

fn standing() -> PlannerState {
    PlannerState {
        phase: Phase::Dsp,
        t_in_phase: 0.0,
        com: [0.04, 0.0, 0.0],
        stance_x: 0.0,
        previous_x: 0.0,
        v_des: V,
        com_z: None,
    }
}

fn assert_valid(p: &Plan, s: &PlannerSettings, what: &str) {
    assert_eq!(p.status(), PlanStatus::Solved, "{what}");
    let c = check(&p.samples(s.grid_dt), s);
    assert!(
        c.newton < 1e-8 && c.moment < 1e-8,
        "{what}: Newton-Euler {c:?}"
    );
    assert!(c.fz_min >= 0.0, "{what}: f_z {c:?}");
    assert!(c.friction < 1e-4, "{what}: friction [N] {c:?}");
    assert!(c.cop < 1e-7, "{what}: CoP on the 10 ms grid {c:?}");
    // Between grid points (1 ms): inside the physical foot, and within a
    // millimetre of the planning margin.
    let fine = check(&p.samples(1e-3), s);
    assert!(
        fine.cop_foot <= 0.0,
        "{what}: CoP leaves the foot between grid points {fine:?}"
    );
    assert!(
        fine.cop < 1e-3,
        "{what}: CoP beyond the margin between grid points {fine:?}"
    );
}

#[test]
fn nominal_mid_ssp_steps_the_nominal_step() {
    let s = PlannerSettings::default();
    let mut pl = planner();
    let p = pl.solve(&nominal(0.3), WarmStart::Cold);
    assert_valid(p, &s, "nominal");
    let l = p.next_step_length().expect("a step within the horizon");
    assert!((l - V * s.step_period()).abs() < 1e-6, "step {l}");
    // Walking at v_des exactly: (15) is zero.
    assert!(p.cost() < 1e-9, "cost {}", p.cost());
}

#[test]
fn forward_push_lengthens_and_backward_push_shortens_the_step() {
    let s = PlannerSettings::default();
    let mut pl = planner();
    let l_nom = V * s.step_period();
    for (t, big) in [(0.3, 0.4), (0.7, 0.25)] {
        let mut prev = f64::NEG_INFINITY;
        for dv in [-big, -0.2, -0.1, 0.0, 0.1, 0.2, big] {
            let p = pl.solve(&pushed(t, dv), WarmStart::Cold);
            assert_valid(p, &s, &format!("t {t} dv {dv}"));
            let l = p.next_step_length().unwrap();
            // At mid-SSP the next step grows with the push; in DSP two
            // steps share the correction, so only the sign is checked.
            if t < s.t_ssp {
                assert!(
                    l > prev,
                    "t {t}: dv {dv} gives step {l}, not longer than {prev}"
                );
            }
            if dv > 0.0 {
                assert!(l > l_nom + 0.01, "t {t} dv {dv}: step {l}");
            }
            if dv < 0.0 {
                assert!(l < l_nom - 0.01, "t {t} dv {dv}: step {l}");
            }
            prev = l;
        }
    }
    // A hard backward push at mid-SSP: a backward step.
    let p = pl.solve(&pushed(0.3, -0.4), WarmStart::Cold);
    assert!(p.next_step_length().unwrap() < 0.0);
}

#[test]
fn from_standing_it_starts_walking() {
    let s = PlannerSettings::default();
    let mut pl = planner();
    let p = pl.solve(&standing(), WarmStart::Cold);
    assert_valid(p, &s, "standing");
    let f: Vec<f64> = p.footholds().collect();
    assert_eq!(f.len(), 2);
    assert!(f[0] > 0.05 && f[1] > f[0] + 0.05, "footholds {f:?}");
    let [x, xd, _] = p.com(s.horizon);
    assert!(
        x > 0.2 && (xd - V).abs() < 0.05,
        "CoM at the horizon {x} {xd}"
    );
}

#[test]
fn every_plan_over_phases_and_pushes_is_valid() {
    let s = PlannerSettings::default();
    let mut pl = planner();
    for i in 0..16 {
        let t = i as f64 * 0.05;
        for dv in [-0.2, 0.0, 0.3] {
            let st = pushed(t, dv);
            let p = pl.solve(&st, WarmStart::Cold);
            assert_valid(p, &s, &format!("t {t} dv {dv}"));
            // Steps within the bounds.
            let mut prev = st.stance_x;
            for x in p.footholds() {
                assert!(x - prev >= s.step_min - 1e-9 && x - prev <= s.step_max + 1e-9);
                prev = x;
            }
        }
    }
}

#[test]
fn unsurvivable_push_is_infeasible_with_the_safest_step() {
    let s = PlannerSettings::default();
    let mut pl = planner();
    for (dv, step) in [(1.5, s.step_max), (-1.5, s.step_min)] {
        let p = pl.solve(&pushed(0.3, dv), WarmStart::Cold);
        assert_eq!(p.status(), PlanStatus::Infeasible, "dv {dv}");
        assert!(!p.status().is_valid());
        let l = p.next_step_length().unwrap();
        assert!((l - step).abs() < 1e-9, "dv {dv}: fallback step {l}");
        let v = p.max_violation();
        assert!(v > 0.0 && v.is_finite());
        // The fallback is still a point-mass motion with the split wrenches,
        // and it violates the CoP margin by the reported amount, no more.
        let c = check(&p.samples(s.grid_dt), &s);
        assert!(c.newton < 1e-8 && c.moment < 1e-8, "{c:?}");
        assert!(
            c.cop > 0.5 * v && c.cop < v + 1e-6,
            "violation {v} vs samples {c:?}"
        );
    }
    // A slightly smaller push than the infeasible one needs a smaller
    // violation: the fallback degrades gracefully.
    let v1 = pl.solve(&pushed(0.3, 1.2), WarmStart::Cold).max_violation();
    let v2 = pl.solve(&pushed(0.3, 1.5), WarmStart::Cold).max_violation();
    assert!(v1 < v2, "{v1} {v2}");
}

/// The state at the plan's next touchdown, as the robot would be if it
/// followed the plan.
fn at_touchdown(p: &Plan, st: &PlannerState) -> (PlannerState, f64) {
    let td = p.touchdowns()[0];
    let com = p.com(td);
    let f1 = p.footholds().next().unwrap();
    (
        PlannerState {
            phase: Phase::Dsp,
            t_in_phase: 0.0,
            com,
            stance_x: f1,
            previous_x: st.stance_x,
            v_des: st.v_des,
            com_z: st.com_z,
        },
        td,
    )
}

#[test]
fn warm_and_cold_starts_reach_the_same_plan_over_a_walk() {
    let s = PlannerSettings::default();
    let mut warm = planner();
    let mut cold = planner();
    let mut st = pushed(0.3, 0.25);
    warm.solve(&st, WarmStart::Cold);
    let (mut it_warm, mut it_cold) = (0, 0);
    for step in 0..10 {
        let (next, elapsed) = at_touchdown(warm.plan(), &st);
        st = next;
        let pw = warm.solve(&st, WarmStart::Shift { elapsed });
        let pc = cold.solve(&st, WarmStart::Cold);
        assert_valid(pw, &s, &format!("warm step {step}"));
        assert_eq!(pw.status(), pc.status());
        for (a, b) in pw.footholds().zip(pc.footholds()) {
            assert!((a - b).abs() < 1e-9, "step {step}: footholds {a} vs {b}");
        }
        for (a, b) in pw.coefficients().iter().zip(pc.coefficients()) {
            assert!((a - b).abs() < 1e-9, "step {step}: coefficients {a} vs {b}");
        }
        it_warm += pw.iterations();
        it_cold += pc.iterations();
    }
    eprintln!("active-set changes over 10 touchdowns: warm {it_warm}, cold {it_cold}");
    assert!(it_warm <= it_cold, "warm {it_warm} cold {it_cold}");
    // The walk settles: steps near the nominal one at the end.
    let l = warm.plan().next_step_length().unwrap();
    assert!(
        (l - V * s.step_period()).abs() < 0.02,
        "step after 10 touchdowns {l}"
    );
}

#[test]
fn a_custom_height_changes_the_plan_and_stays_valid() {
    let mut s = PlannerSettings::default();
    let mut pl = planner();
    let mut st = pushed(0.3, 0.3);
    st.com_z = Some(0.8);
    let p = pl.solve(&st, WarmStart::Cold);
    s.com_height = 0.8;
    assert_valid(p, &s, "h = 0.8");
    assert_eq!(p.height(), 0.8);
}

#[test]
fn bad_states_give_a_status_not_a_panic() {
    let mut pl = planner();
    let mut st = nominal(0.3);
    st.com[1] = f64::NAN;
    assert_eq!(
        pl.solve(&st, WarmStart::Cold).status(),
        PlanStatus::InvalidInput
    );
    let mut st = nominal(0.3);
    st.t_in_phase = 0.6;
    assert_eq!(
        pl.solve(&st, WarmStart::Cold).status(),
        PlanStatus::InvalidInput
    );
    // An acceleration no foot can produce at t = 0: infeasible, fallback given.
    let mut st = nominal(0.3);
    st.com[2] = 8.0;
    let p = pl.solve(&st, WarmStart::Cold);
    assert_eq!(p.status(), PlanStatus::Infeasible);
    assert!(p.max_violation() > 0.0);
}

#[test]
fn settings_and_state_errors_name_the_field() {
    let s = PlannerSettings {
        grid_dt: 0.03,
        ..Default::default()
    };
    let e = Planner::new(s).unwrap_err().to_string();
    assert!(e.contains("grid_dt"), "{e}");
    let s = PlannerSettings {
        w_tie_break: 0.0,
        ..Default::default()
    };
    assert!(Planner::new(s)
        .unwrap_err()
        .to_string()
        .contains("w_tie_break"));
    let e = PlannerState::from_json(r#"{"phase": "ssp", "t_in_phase": 0.1, "com": [0, 0, 0], "stance_x": 0, "previous_x": 0, "v_des": 0.1, "extra": 1}"#, "s.json")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.json:1:") && e.contains("extra"), "{e}");
    let st = PlannerState::from_json(r#"{"phase": "dsp", "t_in_phase": 0.3, "com": [0, 0, 0], "stance_x": 0, "previous_x": 0, "v_des": 0.1}"#, "s.json").unwrap();
    let e = st.validate(0.6, 0.2, "s.json").unwrap_err().to_string();
    assert!(e.contains("s.json") && e.contains("t_in_phase"), "{e}");
}
