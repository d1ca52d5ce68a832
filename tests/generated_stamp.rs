//! The NLP registry is stamped with its generator's sources like the model
//! kernels: a changed `codegen/*.py` that was not regenerated fails here
//! (the model kernels are checked by `seawalk model check`, tests/model_cli.rs).
use seawalk::model::stamp::changed_sources;
use std::path::Path;

#[test]
fn nlp_registry_generator_sources_are_unchanged() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let stamped = seawalk_generated::nlp::GENERATOR_SOURCES;
    assert!(stamped.iter().any(|(p, _)| *p == "codegen/nlp.py"));
    let changed = changed_sources(root, stamped);
    assert!(
        changed.is_empty(),
        "generated/nlp is stale: {}; regenerate with `python3 -m codegen nlp` and commit",
        changed.join(", ")
    );
}

#[test]
fn a_changed_source_is_reported_by_name() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.path().join("codegen")).unwrap();
    std::fs::write(d.path().join("codegen/nlp.py"), "changed").unwrap();
    let stamped = seawalk_generated::nlp::GENERATOR_SOURCES;
    let changed = changed_sources(d.path(), stamped);
    assert!(
        changed.contains(&"codegen/nlp.py changed".to_string()),
        "{changed:?}"
    );
    assert!(
        changed.contains(&"codegen/emit_rust.py is missing".to_string()),
        "{changed:?}"
    );
}
