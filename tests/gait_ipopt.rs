//! The CasADi rebuild of the gait NLP (scripts/gait_ipopt.py, used by
//! `seawalk bench gait` for Ipopt) is the identical NLP: f and g agree with
//! ours to 1e-9 at two points (the script refuses to solve otherwise), and
//! a solve on a coarse grid reaches our optimum.
use seawalk::bench::gait::ipopt;
use seawalk::gait::{optimize, GaitOcp, GaitSettings};
use seawalk::model::Model;

#[test]
fn casadi_nlp_agrees_with_ours_and_ipopt_finds_our_optimum() {
    let model = Model::bundled();
    let s = GaitSettings {
        trunk_coeffs: 12,
        swing_coeffs: 12,
        grid_dt: 0.02,
        margin: 0.05,
        ..GaitSettings::default()
    };
    let mut ocp = GaitOcp::new(&model, s.clone(), None).unwrap();
    let r = ipopt(&mut ocp, &[("exact", 120.0)], 500).expect("SEAWALK_PYTHON with casadi");
    assert!(
        r.agreement.f <= 1e-9 && r.agreement.g <= 1e-9,
        "{:?}",
        r.agreement
    );
    assert_eq!(r.agreement.points, 2);
    let ip = &r.solves[0];
    assert!(ip.success, "Ipopt: {}", ip.status);
    assert!(
        ip.max_violation < 1e-6,
        "Ipopt's point violates {}",
        ip.max_violation
    );
    let (p, _) = optimize(&model, &s, None, false).unwrap();
    assert!(
        (p.cost_grid - ip.f).abs() <= 1e-4 * p.cost_grid,
        "ours {} vs Ipopt {}",
        p.cost_grid,
        ip.f
    );
}
