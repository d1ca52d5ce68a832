//! Issue 14: scenes place the robot by its feet (a posture and where the
//! soles stand), computing the base from the kinematics, so a scene survives
//! a URDF change; explicit coordinates that leave the soles off the surface
//! get a warning.
use seawalk::model::{Foot, Model, Posture};
use seawalk::sim::scene::Scene;

/// Lowest point of both soles (heel to toe) and the mid x of the sole frames.
fn soles(model: &Model, y: &seawalk::model::Vec9) -> (f64, f64, f64) {
    let mut low = f64::INFINITY;
    let mut xs = 0.0;
    for f in Foot::ALL {
        let p = model.sole_pose(f, y);
        let g = model.foot_of(f);
        for u in [g.heel, g.toe] {
            low = low.min(p.y - u * p.z.sin());
        }
        xs += 0.5 * p.x;
    }
    (low, xs, y[2])
}

fn scene(text: &str) -> Scene {
    Scene::from_toml(text, "s.toml", &Model::bundled()).unwrap()
}

#[test]
fn posture_and_feet_x_stand_the_robot_on_the_terrain() {
    let m = Model::bundled();
    for (posture, height, x) in [
        ("nominal", 0.0, 0.0),
        ("crouched", 0.2, 0.7),
        ("extended", -0.1, -1.3),
    ] {
        let s = scene(&format!(
            "[robot]\nposture = \"{posture}\"\nfeet_x = {x}\n[controller]\nkind = \"stand\"\n\
             [terrain]\nheight = {height}\n"
        ));
        let (low, mid, phi) = soles(&m, &s.y);
        assert!(
            (low - height).abs() < 1e-12,
            "{posture}: lowest sole point {low} vs {height}"
        );
        assert!((mid - x).abs() < 1e-12 && phi == 0.0);
        let want: Posture = match posture {
            "nominal" => Posture::Nominal,
            "crouched" => Posture::Crouched,
            _ => Posture::Extended,
        };
        assert_eq!(s.y.fixed_rows::<6>(3).into_owned(), want.joints());
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    }
}

#[test]
fn the_seesaw_scene_stands_on_the_plank_by_its_feet() {
    let m = Model::bundled();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/seesaw_tip.toml"
    ))
    .unwrap();
    assert!(
        !text.contains("\ny ="),
        "the shipped scene no longer fixes the base height"
    );
    let s = scene(&text);
    let (low, _, _) = soles(&m, &s.y);
    let sp = s.seesaws[0];
    assert!(
        (low - (sp.pivot[1] + sp.top)).abs() < 1e-12,
        "soles on the plank top: {low}"
    );
    // The kinematics give the base: the same posture on flat ground, 100 mm up.
    let flat = m.nominal_posture();
    assert!((s.y[1] - flat[1] - 0.10).abs() < 1e-12);
}

#[test]
fn a_step_under_the_heel_lifts_the_robot_onto_it() {
    let m = Model::bundled();
    // A 30 mm step at x = 0: the heel (behind the sole frame) stands low,
    // the toe on the step, so the robot rests on the step.
    let s = scene(
        "[robot]\nfeet_x = -0.05\n[controller]\nkind = \"stand\"\n\
         [terrain]\npoints = [[-5.0, 0.0], [0.0, 0.0], [0.0, 0.03], [5.0, 0.03]]\n",
    );
    let p = m.sole_pose(Foot::Left, &s.y);
    let toe = p.x + m.foot_of(Foot::Left).toe;
    assert!(toe > 0.0);
    assert!(
        (p.y - 0.03).abs() < 1e-12,
        "sole at the step height: {}",
        p.y
    );
}

#[test]
fn explicit_coordinates_off_the_surface_warn() {
    let m = Model::bundled();
    let mut y = m.nominal_posture();
    y[1] += 0.02;
    let list = |v: &seawalk::model::Vec9| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let s = scene(&format!(
        "[robot]\ny = [{}]\n[controller]\nkind = \"stand\"\n",
        list(&y)
    ));
    assert_eq!(s.warnings.len(), 1);
    assert!(s.warnings[0].contains("20.0 mm above"), "{}", s.warnings[0]);
    let exact = scene(&format!(
        "[robot]\ny = [{}]\n[controller]\nkind = \"stand\"\n",
        list(&m.nominal_posture())
    ));
    assert!(exact.warnings.is_empty());
    // The command line prints the warning and runs.
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("w.toml");
    std::fs::write(
        &f,
        format!(
            "[sim]\nduration_s = 0.01\n[robot]\ny = [{}]\n[controller]\nkind = \"stand\"\n",
            list(&y)
        ),
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--quiet", "--scene"])
        .arg(&f)
        .arg("--out")
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: robot.y leaves the soles"));
}
