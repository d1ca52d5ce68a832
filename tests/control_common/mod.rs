//! The standing state the balancing-controller tests start from (shared by
//! `control_balance.rs` and `control_closed_loop.rs`).
use nalgebra::Vector3;
use seawalk::control::balance::{DesiredSample, SensedState};
use seawalk::model::{Model, Vec6, Vec9};

/// At rest in the nominal posture, motors at the joints, both feet in
/// contact, each carrying half the weight.
pub fn standing(model: &Model) -> (SensedState, DesiredSample) {
    let y = model.nominal_posture();
    let q = y.fixed_rows::<6>(3).into_owned();
    let mg = model.total_mass() * model.gravity_accel();
    (
        SensedState {
            y,
            yd: Vec9::zeros(),
            theta: q,
            thetad: Vec6::zeros(),
        },
        DesiredSample {
            y,
            yd: Vec9::zeros(),
            ydd: Vec9::zeros(),
            wrench: [Vector3::new(0.0, 0.5 * mg, 0.0); 2],
            contact: [true, true],
        },
    )
}
