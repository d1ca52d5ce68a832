//! The planner's plan matches Ipopt's on the same NLP, built independently
//! in CasADi (scripts/planner_ipopt.py: CasADi's B-spline, its own contact
//! sequence and quadrature), to 1e-6 in every foothold and coefficient.
use seawalk::bench::planner::{ipopt_plans, max_abs_diff, state_at_touchdown};
use seawalk::planner::{Planner, PlannerSettings, PlannerState, WarmStart};

#[test]
fn plans_match_ipopt_on_the_same_nlp() {
    let s = PlannerSettings::default();
    let mut pl = Planner::new(s).unwrap();
    let mut states = Vec::new();
    for (t, dv) in [
        (0.3, 0.0),
        (0.3, 0.3),
        (0.3, -0.35),
        (0.1, 0.2),
        (0.7, 0.2),
        (0.65, -0.15),
    ] {
        let mut st = PlannerState::nominal(&s, 0.175, t);
        st.com[1] += dv;
        states.push(st);
    }
    let mut st = states[1];
    for _ in 0..2 {
        pl.solve(&st, WarmStart::Cold);
        st = state_at_touchdown(pl.plan(), &st).unwrap().0;
        states.push(st);
    }
    let ip = ipopt_plans(&s, &states, 1).expect("Ipopt through SEAWALK_PYTHON with casadi");
    for (st, r) in states.iter().zip(&ip) {
        let p = pl.solve(st, WarmStart::Cold);
        assert!(
            p.status().is_valid() && r.success,
            "{st:?}: ours {:?}, Ipopt {}",
            p.status(),
            r.status
        );
        let d = max_abs_diff(p, r);
        let f = p.cost() + p.tie_break();
        eprintln!(
            "{:?} t {} : diff {d:.2e}, f ours {f:.12e} ipopt {:.12e} it {}",
            st.phase, st.t_in_phase, r.f, r.iterations
        );
        assert!(d < 1e-6, "{st:?}: max |ours - Ipopt| = {d:e}");
        assert!(
            (f - r.f).abs() < 1e-8 * f.abs().max(1e-3),
            "objective {f} vs {}",
            r.f
        );
    }
}
