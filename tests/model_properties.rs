//! Property tests (proptest) of the planar model: invariances that hold for
//! every state, so a wrong kernel is found by shrinking to a small example.
use proptest::prelude::*;
use seawalk::model::{Foot, Model, Vec9};

fn state() -> impl Strategy<Value = (Vec9, Vec9)> {
    (
        proptest::collection::vec(-1.5f64..1.5, 9),
        proptest::collection::vec(-3.0f64..3.0, 9),
    )
        .prop_map(|(y, yd)| (Vec9::from_vec(y), Vec9::from_vec(yd)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Translating the whole robot changes neither M nor h; the sole poses move with it.
    #[test]
    fn translation_invariance((y, yd) in state(), dx in -5.0f64..5.0, dz in -5.0f64..5.0) {
        let m = Model::bundled();
        let mut y2 = y;
        y2[0] += dx;
        y2[1] += dz;
        prop_assert!((m.mass_matrix(&y) - m.mass_matrix(&y2)).amax() < 1e-9);
        prop_assert!((m.bias(&y, &yd) - m.bias(&y2, &yd)).amax() < 1e-9);
        for f in Foot::ALL {
            let (a, b) = (m.sole_pose(f, &y), m.sole_pose(f, &y2));
            prop_assert!((b[0] - a[0] - dx).abs() < 1e-9 && (b[1] - a[1] - dz).abs() < 1e-9);
            prop_assert!((b[2] - a[2]).abs() < 1e-12);
        }
    }

    /// Kinetic energy is positive for any nonzero velocity, and gravity never
    /// pushes horizontally.
    #[test]
    fn kinetic_energy_positive_and_gravity_vertical((y, yd) in state()) {
        let m = Model::bundled();
        let t = 0.5 * (yd.transpose() * m.mass_matrix(&y) * yd)[0];
        prop_assert!(t > 0.0 || yd.norm() == 0.0);
        let g = m.gravity(&y);
        prop_assert!(g[0].abs() < 1e-12);
        prop_assert!((g[1] - m.total_mass() * m.gravity_accel()).abs() < 1e-9);
    }

    /// The sole's angle is the sum of the base and leg joint angles (all about +y).
    #[test]
    fn sole_angle_is_the_joint_sum((y, _yd) in state()) {
        let m = Model::bundled();
        let l = m.sole_pose(Foot::Left, &y)[2];
        let r = m.sole_pose(Foot::Right, &y)[2];
        prop_assert!((l - (y[2] + y[3] + y[4] + y[5])).abs() < 1e-12);
        prop_assert!((r - (y[2] + y[6] + y[7] + y[8])).abs() < 1e-12);
    }
}
