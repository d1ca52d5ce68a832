//! The planner allocates nothing per solve after setup: cold, warm,
//! fallback and rejected inputs alike, and the heuristic (17) neither.
use seawalk::bench::alloc_counter::{thread_allocations, CountingAlloc};
use seawalk::planner::{FootPlacement, Planner, PlannerSettings, PlannerState, WarmStart};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn solves_allocate_nothing_after_setup() {
    let s = PlannerSettings::default();
    let mut pl = Planner::new(s).unwrap();
    let heur = FootPlacement::new(&s);
    let mut states = Vec::new();
    for (t, dv) in [
        (0.3, 0.0),
        (0.3, 0.3),
        (0.3, -0.4),
        (0.7, 0.2),
        (0.0, 0.1),
        (0.3, 1.5),
    ] {
        let mut st = PlannerState::nominal(&s, 0.175, t);
        st.com[1] += dv;
        states.push(st);
    }
    let mut bad = states[0];
    bad.com[0] = f64::NAN;
    states.push(bad);
    let pass = |pl: &mut Planner| {
        let before = thread_allocations();
        let mut x = 0.0;
        for st in &states {
            for w in [WarmStart::Cold, WarmStart::Shift { elapsed: 0.8 }] {
                let p = pl.solve(st, w);
                x += p.next_step_length().unwrap_or(0.0);
                x += heur.target(x, 0.0, [0.01, 0.1]);
            }
        }
        std::hint::black_box(x);
        thread_allocations() - before
    };
    pass(&mut pl);
    assert_eq!(pass(&mut pl), 0, "heap allocations in solves after setup");
}
