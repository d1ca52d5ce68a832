//! The exact-curvature mode on a task Gauss-Newton does not solve: rigid
//! 0.20 m, whose curved joint-limit rows reject every full exact step
//! (Maratos) unless the second-order correction is repeated (docs/gait.md).
use seawalk::gait::{optimize, Actuation, GaitSettings, PrimitiveStatus};
use seawalk::model::Model;

#[test]
fn rigid_020_solves_with_the_exact_curvature() {
    let model = Model::bundled();
    let base = GaitSettings {
        actuation: Actuation::Rigid,
        step_length: 0.20,
        ..GaitSettings::default()
    };
    let (p, _) = optimize(&model, &base.with_exact_curvature(), None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "{:?} after {} iterations, {:?}",
        p.sqp_status,
        p.iterations,
        p.violations_fine_grid
    );
    for g in &p.violations_fine_grid {
        assert!(g.worst <= 1e-9, "{g:?}");
    }
    assert!(p.iterations <= 40, "{} iterations", p.iterations);
}
