//! `kind = "walk"` in a scene file, through `seawalk simulate`: the robot
//! walks the primitive named relative to the scene file, and bad walk
//! tables fail before the run, naming the file, the field and the reason.
use std::path::Path;
use std::process::{Command, Output};

mod walk_common;

fn simulate(scene: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(["simulate", "--quiet", "--scene"])
        .arg(scene)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_walk_scene_walks_its_primitive_and_bad_tables_are_named() {
    let model = seawalk::model::Model::bundled();
    let p = walk_common::coarse_primitive(&model);
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("prim")).unwrap();
    std::fs::write(
        d.path().join("prim/step.json"),
        serde_json::to_string(&p).unwrap(),
    )
    .unwrap();
    // hold 0.3 + start/stop 0.8 + 4 steps x 0.8 + rest 0.5 = 4.8 s.
    let scene = |controller: &str, duration: f64| {
        format!("[sim]\nduration_s = {duration}\n[log]\nanimation = false\n[controller]\nkind = \"walk\"\n{controller}\n")
    };
    let write = |name: &str, text: String| {
        let f = d.path().join(name);
        std::fs::write(&f, text).unwrap();
        f
    };
    let good = write(
        "walk.toml",
        scene("primitive = \"prim/step.json\"\nsteps = 4", 5.5),
    );
    let out = d.path().join("out");
    let o = simulate(&good, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "completed", "{s:#}");
    assert_eq!(s["controller"], "walk");
    assert_eq!(s["controller_spec"]["steps"], 4);
    // Four steps of 0.14 m: the hip moved about 0.56 m forward.
    let dx = s["hip_displacement_m"][0].as_f64().unwrap();
    assert!((0.4..0.75).contains(&dx), "hip moved {dx} m");

    // Without `steps`, as many as fit in the duration: 8 s -> 8 steps.
    let fill = write("fill.toml", scene("primitive = \"prim/step.json\"", 8.0));
    let o = simulate(&fill, &d.path().join("fill"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("fill/summary.json")).unwrap())
            .unwrap();
    let dx = s["hip_displacement_m"][0].as_f64().unwrap();
    assert!(dx > 0.9, "8 steps moved the hip {dx} m");

    // Bad tables: the message names the scene file, the field and why.
    for (name, text, field, why) in [
        (
            "missing.toml",
            scene("primitive = \"nowhere.json\"", 5.5),
            "primitive",
            "cannot read",
        ),
        (
            "long.toml",
            scene("primitive = \"prim/step.json\"\nsteps = 40", 5.5),
            "steps",
            "40 steps need",
        ),
        (
            "nolength.toml",
            scene("library = \"lib\"", 5.5),
            "controller.step_length",
            "needed with `library`",
        ),
        (
            "both.toml",
            scene("primitive = \"a.json\"\nlibrary = \"lib\"", 5.5),
            "controller.primitive",
            "either",
        ),
        (
            "unknown.toml",
            scene("primitive = \"prim/step.json\"\nspeed = 2", 5.5),
            "speed",
            "unknown field",
        ),
    ] {
        let f = write(name, text);
        let o = simulate(&f, &d.path().join("bad"));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        for w in [name, field, why] {
            assert!(err.contains(w), "{name}: '{w}' not in: {err}");
        }
    }
}
