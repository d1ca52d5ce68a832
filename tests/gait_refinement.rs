//! Grid refinement of the step-primitive OCP: the rigid-optimal primitive
//! rests its swing heel on the ground at grid points before touchdown and
//! dipped below it between them (`grid_violation` on the 1 ms grid); the
//! refinement adds those times as constraint points until the fine grid holds.
use seawalk::gait::{
    optimize_with_tangent, Actuation, GaitOcp, GaitSettings, PrimitiveStatus, StartKind, StepSolver,
};
use seawalk::model::Model;
use seawalk::sqp::Problem;

#[test]
fn rigid_primitive_at_0_14_m_is_solved_and_holds_on_the_fine_grid() {
    let model = Model::bundled();
    let s = GaitSettings {
        actuation: Actuation::Rigid,
        ..GaitSettings::default()
    };
    let (p, v, tangent) = optimize_with_tangent(&model, &s, None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "{:?}",
        p.violations_fine_grid
    );
    // The refinement was needed: points were added, none on the 5 ms grid.
    assert!(!p.refinement_points.is_empty());
    for t in &p.refinement_points {
        let k = t / s.grid_dt;
        assert!(
            (k - k.round()).abs() > 1e-6,
            "refinement point {t} on the grid"
        );
    }
    // Every group holds on the 1 ms grid to the SQP tolerance.
    for g in &p.violations_fine_grid {
        assert!(g.relative <= s.tol, "{g:?}");
    }
    assert!(v.violated_at.is_empty(), "{:?}", v.violated_at);
    assert!(p.cyclic_error < 1e-8);
    // The stated fallback for a refined primitive: no tangent (the online
    // NLP has no refinement points, so the KKT system it would be the
    // derivative of is not this one's), and the online solve starts from
    // the primitive's free vector, saying why.
    let why = tangent.unwrap_err();
    assert!(why.contains("grid refinement"), "{why}");
    let mut online = StepSolver::new(&model, &s, false).unwrap();
    let o = online.solve_online(&p, Err(why.clone()), 0.14).unwrap();
    assert_eq!(o.start_kind, StartKind::Plain(why));
    assert!(
        o.solve.result.status.is_solved(),
        "{:?}",
        o.solve.result.status
    );
}

#[test]
fn an_extra_point_on_a_grid_time_gives_that_grid_point_rows() {
    let model = Model::bundled();
    let s = GaitSettings::default();
    // 0.7 s is in the DSP (no clearance rows, so no padding differs).
    let j = (0.7 / s.grid_dt).round() as usize;
    let mut plain = GaitOcp::new(&model, s.clone(), None).unwrap();
    let mut refined = GaitOcp::with_extra_points(&model, s.clone(), None, &[0.7]).unwrap();
    let per_point = refined.m() - plain.m();
    assert!(per_point > 0);
    let mut z = vec![0.0; plain.n()];
    plain.initial_point(&mut z);
    let (mut g0, mut g1) = (vec![0.0; plain.m()], vec![0.0; refined.m()]);
    plain.constraints(&z, &mut g0);
    refined.constraints(&z, &mut g1);
    // The grid's rows are unchanged and come first; the cost is too.
    assert_eq!(&g1[..plain.m()], &g0[..]);
    assert_eq!(plain.objective(&z), refined.objective(&z));
    // The extra rows equal grid point j's rows (the points from j on are
    // all in the DSP, with as many rows each as the extra point).
    let start = g0.len() - (s.n_grid() - j) * per_point;
    // (to round-off: 140 x 0.005 is not 0.7 in floating point).
    for (a, b) in g1[plain.m()..].iter().zip(&g0[start..start + per_point]) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
    // Outside the step is refused, naming the field.
    let e = GaitOcp::with_extra_points(&model, s, None, &[0.9]).unwrap_err();
    assert!(e.to_string().contains("refinement point"), "{e}");
}
