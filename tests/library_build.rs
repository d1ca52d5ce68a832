//! The library build on a small task space: every task solved with warm
//! starts, resume after an interrupted run (nothing lost, finished tasks
//! not re-solved), a corrupt task file is an error naming the task and
//! destroys nothing, shard + merge give the same library as one run, and
//! bad input is refused before any solve.
use seawalk::library::{
    build, merge, parse_range, task_grid, Library, LibraryError, Shard, Task, RESULT_FILE,
};

mod library_common;
use library_common::{copy_dir, shared, spec, LENGTHS};

#[test]
fn every_task_solves_warm_started_with_index_and_cost_of_transport() {
    let (dir, report) = shared();
    assert_eq!(report.total, 3);
    assert_eq!(report.solved, 3, "{report:?}");
    assert!(report.failed.is_empty());
    let lib = Library::open(dir).unwrap();
    assert_eq!(lib.entries().len(), 3);
    let warm = lib
        .entries()
        .iter()
        .filter(|e| e.attempts[0].warm_start_from.is_some())
        .count();
    // Two workers: at most two cold starts, the rest from a finished neighbour.
    assert!(warm >= 1, "{:?}", lib.entries());
    for e in lib.entries() {
        assert!(e.is_solved() && e.cost > 0.0 && e.max_violation_fine_grid == 0.0);
        let c = e.cot.expect("cost of transport of a moving step");
        assert!((c.speed - e.step_length / 0.8).abs() < 1e-9);
        // Positive work <= absolute work; electrical >= mechanical / eta - copper >= 0.
        assert!(c.link_positive > 0.0 && c.link_positive <= c.link_absolute + 1e-12);
        assert!(c.mechanical > 0.0 && c.electrical > 0.0);
        for f in [
            "primitive.json",
            "trajectory.csv",
            "fig5.svg",
            "fig6.svg",
            RESULT_FILE,
        ] {
            assert!(dir.join(&e.dir).join(f).is_file(), "{} {f}", e.dir);
        }
    }
    let idx: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    for key in [
        "step_length",
        "step_height",
        "status",
        "cost",
        "max_violation_fine_grid",
        "dir",
    ] {
        assert!(idx["tasks"][0].get(key).is_some(), "index.json lacks {key}");
    }
    // The counts say how many reached the KKT tolerance and how many only
    // the acceptable level, each matching the task statuses.
    let tasks = idx["tasks"].as_array().unwrap();
    for (key, status) in [
        ("solved", "solved"),
        ("solved_acceptable", "solved_acceptable"),
    ] {
        let n = tasks.iter().filter(|t| t["status"] == status).count();
        assert_eq!(idx["counts"][key].as_u64(), Some(n as u64), "counts.{key}");
    }
    for f in ["generalisation.json", "cost.svg", "cot.svg", "sea.toml"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    // The stored primitive loads and matches its entry.
    let p = lib.primitive(Task::new(0.14, 0.0)).unwrap();
    assert_eq!(p.step_length, 0.14);
    assert!((p.cost - lib.entry(Task::new(0.14, 0.0)).unwrap().cost).abs() < 1e-12);
}

#[test]
fn resume_after_an_interrupted_run_solves_only_the_missing_task() {
    let (dir, _) = shared();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("lib");
    copy_dir(dir, &d);
    // A run killed while 0.16 m was in flight: no result.json, a stale temp file.
    let t16 = d.join("tasks").join(Task::new(0.16, 0.0).dir_name());
    std::fs::remove_file(t16.join(RESULT_FILE)).unwrap();
    std::fs::write(t16.join(".result.json.tmp999"), b"{\"half").unwrap();
    let kept = d
        .join("tasks")
        .join(Task::new(0.12, 0.0).dir_name())
        .join(RESULT_FILE);
    let before = std::fs::read(&kept).unwrap();
    let r = build(&d, &spec(&LENGTHS), &|_| {}).unwrap();
    assert_eq!((r.resumed, r.solved, r.total), (2, 1, 3), "{r:?}");
    assert_eq!(
        std::fs::read(&kept).unwrap(),
        before,
        "a finished task was rewritten"
    );
    // Its warm start came from a finished neighbour.
    let lib = Library::open(&d).unwrap();
    let e = lib.entry(Task::new(0.16, 0.0)).unwrap();
    assert!(e.is_solved());
    assert_eq!(
        e.attempts[0].warm_start_from.map(|t| t.key()),
        Some(Task::new(0.14, 0.0).key())
    );
    // A second restart solves nothing.
    let r = build(&d, &spec(&LENGTHS), &|_| {}).unwrap();
    assert_eq!((r.resumed, r.solved), (3, 0));
}

#[test]
fn a_corrupt_task_file_is_an_error_naming_the_task_and_nothing_is_destroyed() {
    let (dir, _) = shared();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("lib");
    copy_dir(dir, &d);
    let name = Task::new(0.14, 0.0).dir_name();
    let bad = d.join("tasks").join(&name).join(RESULT_FILE);
    std::fs::write(&bad, b"{\"step_length\": 0.14, oops").unwrap();
    let others: Vec<_> = [0.12, 0.16]
        .iter()
        .map(|&l| {
            let p = d
                .join("tasks")
                .join(Task::new(l, 0.0).dir_name())
                .join(RESULT_FILE);
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    let e = build(&d, &spec(&LENGTHS), &|_| {}).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, LibraryError::Task { .. }), "{msg}");
    assert!(msg.contains(&name), "{msg}");
    assert_eq!(
        std::fs::read(&bad).unwrap(),
        b"{\"step_length\": 0.14, oops"
    );
    for (p, b) in others {
        assert_eq!(std::fs::read(&p).unwrap(), b);
    }
}

#[test]
fn two_shards_merged_give_the_same_library_as_one_run() {
    let (dir, _) = shared();
    let tmp = tempfile::tempdir().unwrap();
    let tasks = task_grid(&LENGTHS, &[0.0]);
    let mut shard_dirs = Vec::new();
    for i in 1..=2 {
        let sh = Shard::parse(&format!("{i}/2")).unwrap();
        let mut s = spec(&[]);
        s.tasks = sh.select(&tasks);
        s.jobs = 1;
        let d = tmp.path().join(format!("shard{i}"));
        build(&d, &s, &|_| {}).unwrap();
        shard_dirs.push(d);
    }
    let out = tmp.path().join("merged");
    merge(&out, &shard_dirs).unwrap();
    let (a, b) = (Library::open(dir).unwrap(), Library::open(&out).unwrap());
    assert_eq!(a.entries().len(), b.entries().len());
    for (x, y) in a.entries().iter().zip(b.entries()) {
        assert!(x.task().same(&y.task()));
        // Warm starts differ between the runs: both solved (one may stop at
        // the acceptable level where the other reaches the tolerance), the
        // same optimum to the KKT tolerance.
        assert_eq!(
            x.is_solved(),
            y.is_solved(),
            "{:?} vs {:?}",
            x.status,
            y.status
        );
        assert!(
            (x.cost - y.cost).abs() < 1e-3 * x.cost,
            "{} vs {}",
            x.cost,
            y.cost
        );
    }
    assert!(out.join("generalisation.json").is_file());
}

#[test]
fn bad_input_is_refused_before_any_solve_with_the_task_named() {
    // Empty range, bad shard.
    assert!(parse_range("--step-lengths", "0.3:0.1:0.02")
        .unwrap_err()
        .to_string()
        .contains("empty range"));
    assert!(parse_range("--step-lengths", "0:0.3:0").is_err());
    assert!(Shard::parse("3/2").is_err());
    assert_eq!(
        parse_range("--step-lengths", "0:0.30:0.02").unwrap().len(),
        16
    );
    let tmp = tempfile::tempdir().unwrap();
    // A step beyond the legs' reach.
    let e = build(&tmp.path().join("far"), &spec(&[0.14, 1.5]), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("L = 1.500 m"), "{e}");
    assert!(
        !tmp.path().join("far").exists(),
        "nothing written for bad input"
    );
    // An output directory that cannot be created (its parent is a file).
    std::fs::write(tmp.path().join("file"), b"x").unwrap();
    let e = build(&tmp.path().join("file/lib"), &spec(&[0.14]), &|_| {}).unwrap_err();
    assert!(matches!(e, LibraryError::Io { .. }), "{e}");
    assert!(e.to_string().contains("file/lib"), "{e}");
    // Another library's settings in the same directory.
    let (dir, _) = shared();
    let d = tmp.path().join("lib");
    copy_dir(dir, &d);
    let mut s = spec(&LENGTHS);
    s.settings.clearance = 0.03;
    let e = build(&d, &s, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("clearance"), "{e}");
}

/// The task space step length x step height: every task of a 2 x 2 grid
/// solves warm-started, and the generalisation over both predicts a cyclic
/// step inside it that lifts off and lands where its task says.
#[test]
fn a_length_by_height_task_space_solves_and_generalises_over_both() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("lib2d");
    let mut s = spec(&[]);
    s.tasks = task_grid(&[0.12, 0.16], &[0.0, 0.03]);
    let r = build(&dir, &s, &|_| {}).unwrap();
    assert_eq!(r.solved, 4, "{r:?}");
    let lib = Library::open(&dir).unwrap();
    for e in lib.entries() {
        assert!(e.is_solved() && e.max_violation_fine_grid == 0.0, "{e:?}");
        let p = lib.primitive(e.task()).unwrap();
        assert_eq!(
            (p.step_length, p.step_height),
            (e.step_length, e.step_height)
        );
    }
    let reg = lib.regression().unwrap();
    assert!(
        reg.scale[1] > 0.029,
        "the height is a regression coordinate"
    );
    for e in lib.entries() {
        let stored = lib.trajectory(e.task()).unwrap().free_vector();
        let pred = lib
            .predict(e.step_length, e.step_height)
            .unwrap()
            .free_vector();
        let err = stored
            .iter()
            .zip(&pred)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-6, "{:?}: {err}", e.task());
    }
    let p = lib.predict(0.14, 0.015).unwrap();
    assert_eq!(p.settings().step_height, 0.015);
    let v = seawalk::gait::verify(lib.model(), p.settings(), p.curves(), p.coefficients());
    assert!(
        v.cyclic_error < 1e-8 && v.stance_error < 1e-10,
        "{} {}",
        v.cyclic_error,
        v.stance_error
    );
    let (s0, s1) = p.curves().swing_ends(1);
    assert!((s0 + 0.015).abs() < 1e-12 && (s1 - 0.015).abs() < 1e-12);
    assert!(
        lib.predict(0.14, 0.05).is_err(),
        "no extrapolation in height"
    );
}

/// Backward steps are ordinary tasks: a range through zero parses, and a
/// two-task library with one negative length solves both, storing the
/// backward primitive with its own step length and a positive speed.
#[test]
fn a_task_space_with_a_backward_step_solves() {
    let lengths = parse_range("--step-lengths", "-0.10:0.30:0.02").unwrap();
    assert_eq!(lengths.len(), 21);
    assert_eq!((lengths[0], lengths[5], lengths[20]), (-0.10, 0.0, 0.30));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("back");
    let r = build(&dir, &spec(&[-0.06, 0.06]), &|_| {}).unwrap();
    assert_eq!(r.solved, 2, "{r:?}");
    let lib = Library::open(&dir).unwrap();
    let e = lib.entry(Task::new(-0.06, 0.0)).unwrap();
    assert!(e.is_solved() && e.max_violation_fine_grid == 0.0, "{e:?}");
    let c = e.cot.expect("cost of transport of a moving step");
    assert!((c.speed - 0.06 / 0.8).abs() < 1e-9);
    assert_eq!(lib.primitive(e.task()).unwrap().step_length, -0.06);
}

/// Every solved task on the plain grid stores its tangent (`tangent.json`):
/// it reloads, is taken at exactly the stored primitive's solution, and the
/// online warm solve to a neighbouring length starts from its prediction.
#[test]
fn every_task_stores_a_tangent_that_seeds_the_online_warm_start() {
    use seawalk::gait::{StartKind, StepSolver};
    let (dir, _) = shared();
    let lib = Library::open(dir).unwrap();
    let mut with_tangent = 0;
    for e in lib.entries() {
        let t = e.task();
        let p = lib.primitive(t).unwrap();
        match lib.tangent(t) {
            Ok(tan) => {
                with_tangent += 1;
                assert_eq!(tan.step_length, t.step_length);
                let se = StepSolver::new(lib.model(), &lib.settings_for(t), false).unwrap();
                tan.check(&p, se.ocp()).unwrap();
            }
            // The online NLP has no refinement points: such a primitive has none.
            Err(why) => assert!(!p.refinement_points.is_empty(), "{}: {why}", e.dir),
        }
    }
    assert!(with_tangent >= 2, "{with_tangent} tangents");
    let t = lib
        .entries()
        .iter()
        .map(|e| e.task())
        .find(|t| lib.tangent(*t).is_ok())
        .unwrap();
    let (p, tan) = (lib.primitive(t).unwrap(), lib.tangent(t).unwrap());
    let mut se = StepSolver::new(lib.model(), &lib.settings_for(t), false).unwrap();
    let o = se.solve_online(&p, Ok(&tan), t.step_length + 0.01).unwrap();
    assert_eq!(o.start_kind, StartKind::Predicted);
    assert!(
        o.solve.result.status.is_solved(),
        "{:?}",
        o.solve.result.status
    );
}
