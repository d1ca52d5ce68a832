//! The tangent stored with its source primitive (`tangent.json`): computed
//! when the primitive is solved, reloaded bit for bit, its prediction the
//! start of the online solve (which reaches the cold solve's optimum in a
//! few Newton iterations), and every reason not to use it (missing, other
//! format version, other settings, a re-solved primitive) a plain start
//! that says why.
use seawalk::gait::{
    optimize_with_tangent, GaitSettings, HessianModel, StartKind, StepSolver, StoredTangent,
    TANGENT_FILE,
};
use seawalk::model::Model;

fn at(l: f64) -> GaitSettings {
    GaitSettings {
        step_length: l,
        ..GaitSettings::default()
    }
}

#[test]
fn a_stored_tangent_reloads_exactly_and_starts_the_online_solve() {
    let model = Model::bundled();
    let (p012, _, tangent) = optimize_with_tangent(&model, &at(0.12), None, false).unwrap();
    assert!(p012.status.is_solved(), "{:?}", p012.status);
    let t = tangent.unwrap();
    assert!(
        !t.active.is_empty() && t.active.len() < t.m,
        "{}",
        t.active.len()
    );
    assert!(t.dz.iter().any(|v| *v != 0.0));

    // Written and read back: every number the same.
    let dir = std::env::temp_dir().join(format!("seawalk-tangent-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(TANGENT_FILE);
    std::fs::write(&path, serde_json::to_string(&t).unwrap()).unwrap();
    let back = StoredTangent::read(&path).unwrap();
    assert_eq!(back, t);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back.z), bits(&t.z));
    assert_eq!(bits(&back.dz), bits(&t.dz));
    assert_eq!(back.predict(0.14), t.predict(0.14));

    // The online solve: exact curvature after the first small step, at
    // every second Hessian (the online settings).
    let exact = GaitSettings {
        max_iter: 40,
        ..at(0.14).for_online_warm()
    };
    let mut se = StepSolver::new(&model, &exact, false).unwrap();
    let o = se.solve_online(&p012, Ok(&back), 0.14).unwrap();
    assert_eq!(o.start_kind, StartKind::Predicted);
    let r = &o.solve.result;
    eprintln!(
        "online 0.14 m from the stored tangent: {:?}, {} iterations, KKT {:.1e}, start inf_du {:.1e}, {:.1} ms online ({:.1} ms re-target, {:.2} ms prediction)",
        r.status,
        r.iterations,
        r.kkt.scaled,
        o.solve.start.dual,
        1e3 * o.total_s,
        1e3 * (o.retarget_s[0] + o.retarget_s[1]),
        1e3 * o.predict_s
    );
    assert!(r.status.is_solved(), "{:?}", r.status);
    assert!(r.iterations <= 8, "{} iterations", r.iterations);
    let (cold, _, _) = optimize_with_tangent(&model, &at(0.14), None, false).unwrap();
    let rel = (r.f - cold.cost_grid).abs() / cold.cost_grid;
    assert!(rel <= 1e-6, "cost {} vs cold {}", r.f, cold.cost_grid);

    let e = se.set_curvature_every(0).unwrap_err().to_string();
    assert!(e.contains("curvature_every"), "{e}");

    // The plain start, from the primitive itself, when the tangent is unusable.
    let absent = StoredTangent::read(&dir.join("absent.json"));
    let o = se
        .solve_online(&p012, absent.as_ref().map_err(Clone::clone), 0.14)
        .unwrap();
    match &o.start_kind {
        StartKind::Plain(why) => assert!(why.contains("absent.json"), "{why}"),
        k => panic!("{k:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unusable_tangent_is_refused_with_its_reason() {
    let model = Model::bundled();
    let (p012, _, tangent) = optimize_with_tangent(&model, &at(0.12), None, false).unwrap();
    let t = tangent.unwrap();
    let ss = StepSolver::new(&model, &at(0.14), false).unwrap();
    t.check(&p012, ss.ocp()).unwrap();

    // Another format version: the file is not read.
    let dir = std::env::temp_dir().join(format!("seawalk-tangent-old-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(TANGENT_FILE);
    let mut v: serde_json::Value = serde_json::to_value(&t).unwrap();
    v["version"] = 99.into();
    std::fs::write(&path, v.to_string()).unwrap();
    let why = StoredTangent::read(&path).unwrap_err();
    assert!(why.contains("version 99"), "{why}");
    std::fs::write(&path, "{\"format\": \"other\"}").unwrap();
    let why = StoredTangent::read(&path).unwrap_err();
    assert!(why.contains("not a"), "{why}");
    let _ = std::fs::remove_dir_all(&dir);

    // A re-solved (here: perturbed) primitive: stale.
    let mut moved = p012.clone();
    moved.splines.trunk[0][3] += 1e-6;
    let why = t.check(&moved, ss.ocp()).unwrap_err();
    assert!(why.contains("stale"), "{why}");
    // A primitive of another step length.
    let mut other = p012.clone();
    other.step_length = 0.1;
    let why = t.check(&other, ss.ocp()).unwrap_err();
    assert!(why.contains("L = 0.1"), "{why}");
    // A solver for other settings (the solver's own fields do not count).
    let rough = GaitSettings {
        friction: 0.6,
        ..at(0.14)
    };
    let sr = StepSolver::new(&model, &rough, false).unwrap();
    let why = t.check(&p012, sr.ocp()).unwrap_err();
    assert!(why.contains("other gait settings"), "{why}");
    let exact = GaitSettings {
        hessian: HessianModel::Exact,
        max_iter: 7,
        ..at(0.14)
    };
    let se = StepSolver::new(&model, &exact, false).unwrap();
    t.check(&p012, se.ocp()).unwrap();
}
