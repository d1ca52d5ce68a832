//! Foot-placement heuristic (17): the target follows the CoM error with
//! gains b0 (position) and b1 (velocity), inside the step bounds.
use seawalk::planner::{FootPlacement, PlannerSettings};

#[test]
fn target_follows_the_com_error_within_the_step_bounds() {
    let s = PlannerSettings::default();
    let h = FootPlacement::new(&s);
    h.validate().unwrap();
    assert!((h.b1 - (s.com_height / s.gravity).sqrt()).abs() < 1e-12);
    let (stance, planned) = (1.0, 1.14);
    assert_eq!(h.target(planned, stance, [0.0, 0.0]), planned);
    // Linear in the errors with slopes b0 and b1 while inside the bounds.
    let e = 1e-3;
    let dx = h.target(planned, stance, [e, 0.0]) - planned;
    let dv = h.target(planned, stance, [0.0, e]) - planned;
    assert!((dx - h.b0 * e).abs() < 1e-12 && (dv - h.b1 * e).abs() < 1e-12);
    // Forward error moves the foot forward, backward error backward.
    assert!(h.target(planned, stance, [0.02, 0.1]) > planned);
    assert!(h.target(planned, stance, [-0.02, -0.1]) < planned);
    // Bounded by the step limits relative to the stance sole.
    assert_eq!(h.target(planned, stance, [0.0, 10.0]), stance + s.step_max);
    assert_eq!(h.target(planned, stance, [0.0, -10.0]), stance + s.step_min);
    // A non-finite error leaves the planned target.
    assert_eq!(h.target(planned, stance, [f64::NAN, 0.0]), planned);
}

#[test]
fn bad_gains_name_the_field() {
    let mut h = FootPlacement::new(&PlannerSettings::default());
    h.b1 = -1.0;
    assert!(h.validate().unwrap_err().to_string().contains("b1"));
}
