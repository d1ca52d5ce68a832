//! The step's task parameters beyond the default forward step: a cyclic
//! step up (and down) a staircase of rise h solves, lands the swing sole at
//! (L, h), raises the trunk by h per step, and clears the highest stair
//! mid-swing; a backward step (L < 0) lifts off |L| ahead of the stance foot,
//! lands |L| behind it and moves the trunk back by |L| per step.
use seawalk::gait::{optimize, GaitSettings, PrimitiveStatus, FOOT_Z, Y};
use seawalk::model::{Foot, Model, Vec9};

fn coarse(l: f64, h: f64) -> GaitSettings {
    GaitSettings {
        step_length: l,
        step_height: h,
        // Coarser than the default, finer than gait_solve's: with 2 free
        // coefficients per swing curve the swing foot cannot rise 7 cm
        // in the first quarter of the SSP.
        trunk_coeffs: 16,
        swing_coeffs: 16,
        grid_dt: 0.01,
        margin: 0.03,
        ..GaitSettings::default()
    }
}

fn check(l: f64, h: f64) {
    let model = Model::bundled();
    let s = coarse(l, h);
    let (p, v) = optimize(&model, &s, None, false).unwrap();
    assert_eq!(
        p.status,
        PrimitiveStatus::Solved,
        "h {h}: {:?} {:?}",
        p.sqp_status,
        p.violations_fine_grid
    );
    assert_eq!((p.step_length, p.step_height), (l, h));
    for g in &p.violations_fine_grid {
        assert_eq!(g.worst, 0.0, "h {h}: {g:?}");
    }
    // Cyclic with the shift (L, h, 0) of the trunk, contact exact (right sole at (L, h) in the DSP).
    assert!(p.cyclic_error < 1e-8, "cyclic error {}", p.cyclic_error);
    assert!(p.stance_error < 1e-10, "stance error {}", p.stance_error);
    let (first, last) = (&v.samples[0].out, &v.samples[v.samples.len() - 1].out);
    assert!((last[Y + 1] - first[Y + 1] - h).abs() < 1e-9);
    assert!((last[Y] - first[Y] - s.step_length).abs() < 1e-9);
    // Lift-off from (-L, -h), touchdown at (L, h): the model's own sole kernel.
    let y = |o: &[f64]| Vec9::from_fn(|i, _| o[Y + i]);
    let lift = model.sole_pose(Foot::Right, &y(first));
    let td = model.sole_pose(Foot::Right, &y(&v.samples[(s.t_ssp / 0.001) as usize].out));
    assert!((lift[0] + s.step_length).abs() < 1e-9 && (lift[1] + h).abs() < 1e-9);
    assert!((td[0] - s.step_length).abs() < 1e-9 && (td[1] - h).abs() < 1e-9);
    // Mid-swing the heel and toe clear the stance and the landing stair.
    let mid = &v.samples[(0.5 * s.t_ssp / 0.001) as usize].out;
    for o in [FOOT_Z, FOOT_Z + 1] {
        assert!(
            mid[o] >= h.max(0.0) + s.clearance - 1e-9,
            "h {h}: foot z {}",
            mid[o]
        );
    }
}

#[test]
fn step_up_solves_and_lands_at_the_step_height() {
    check(0.14, 0.05);
}

#[test]
fn step_down_solves_and_lands_at_the_step_height() {
    check(0.14, -0.05);
}

#[test]
fn backward_step_solves_lifting_off_ahead_and_landing_behind() {
    check(-0.06, 0.0);
}
