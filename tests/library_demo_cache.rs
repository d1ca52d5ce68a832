//! The demo's library cache takes a library of a single step length: the
//! generalisation fitted on one task (no leave-one-out error) opens and
//! serves its task (the cache used to refuse fewer than two step lengths).
use seawalk::demo::{demo_libraries, StageCounter, StageProgress};
use seawalk::library::Library;
use seawalk::model::Model;

mod library_common;

#[test]
fn a_one_task_library_is_cached_opens_and_predicts() {
    let model = Model::bundled();
    let tmp = tempfile::tempdir().unwrap();
    let report = |_: StageProgress| {};
    let counter = StageCounter::start("library", 1, &report);
    let libs = demo_libraries(
        &model,
        tmp.path(),
        &library_common::coarse(),
        [&[0.14], &[]],
        &counter,
    )
    .unwrap();
    assert!(libs.rigid.is_none());
    assert_eq!(libs.solved_now, 1);
    let e = &libs.sea.entries()[0];
    assert!(e.is_solved(), "{e:?}");
    // The stored primitive is served; beside it, one task gives no
    // generalisation to extrapolate with: a clear error, not a NaN step.
    let stored = libs.sea.predict(0.14, 0.0).unwrap();
    assert_eq!(stored.task().step_length, 0.14);
    assert!(stored.free_vector().iter().all(|v| v.is_finite()));
    let e = libs.sea.predict(0.15, 0.0).unwrap_err().to_string();
    assert!(e.contains("outside the solved task space"), "{e}");
    let again = Library::open(libs.sea.dir()).unwrap();
    assert!(again.predict(0.14, 0.0).is_ok());
}
