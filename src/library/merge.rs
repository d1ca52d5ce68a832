//! `seawalk library merge`: shards (or any compatible libraries) into one.
use super::index::{scan_tasks, Entry, Index, INDEX_FILE, RESULT_FILE, SEA_FILE, TASKS_DIR};
use super::LibraryError;
use crate::util::write_atomic;
use std::path::{Path, PathBuf};

/// Whether `a` is a better result for the same task than `b`: solved
/// beats unsolved, then the lower cost, then the smaller violation.
fn better(a: &Entry, b: &Entry) -> bool {
    match (a.is_solved(), b.is_solved()) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => a.cost < b.cost,
        (false, false) => a.max_violation_fine_grid < b.max_violation_fine_grid,
    }
}

/// Copies one task directory (every regular file, `result.json` last, each atomically).
fn copy_task(from: &Path, to: &Path) -> Result<(), LibraryError> {
    std::fs::create_dir_all(to).map_err(|e| LibraryError::io(to, e))?;
    let mut names: Vec<PathBuf> = std::fs::read_dir(from)
        .map_err(|e| LibraryError::io(from, e))?
        .filter_map(|d| d.ok().map(|d| d.path()))
        .filter(|p| {
            p.is_file()
                && !p
                    .file_name()
                    .map(|n| n.to_string_lossy().starts_with('.'))
                    .unwrap_or(true)
        })
        .collect();
    names.sort_by_key(|p| p.file_name().map(|n| n == RESULT_FILE).unwrap_or(false));
    for p in names {
        let bytes = std::fs::read(&p).map_err(|e| LibraryError::io(&p, e))?;
        let q = to.join(p.file_name().expect("a file name"));
        write_atomic(&q, &bytes).map_err(|e| LibraryError::io(&q, e))?;
    }
    Ok(())
}

/// Merges the libraries `inputs` into `out` (created, or an existing
/// compatible library that is merged into). For a task present in several,
/// the better result is kept (solved, then lower cost). Returns the index.
pub fn merge(out: &Path, inputs: &[PathBuf]) -> Result<Index, LibraryError> {
    if inputs.is_empty() {
        return Err(LibraryError::BadOption {
            option: "library merge",
            text: "-".into(),
            reason: "give at least one library directory to merge".into(),
        });
    }
    let mut sources: Vec<(PathBuf, Index)> = Vec::new();
    for d in inputs {
        let mut idx = Index::read(d)?;
        idx.tasks = scan_tasks(d)?;
        sources.push((d.clone(), idx));
    }
    let (first_dir, first) = &sources[0];
    for (d, idx) in &sources[1..] {
        if let Some(why) = first.incompatibility(idx) {
            return Err(LibraryError::Mismatch {
                dir: d.display().to_string(),
                reason: format!("cannot merge with {}: {why}", first_dir.display()),
            });
        }
    }
    let mut index = Index {
        tasks: Vec::new(),
        ..first.clone()
    };
    if out.join(INDEX_FILE).exists() {
        let mut old = Index::read(out)?;
        if let Some(why) = old.incompatibility(first) {
            return Err(LibraryError::Mismatch {
                dir: out.display().to_string(),
                reason: format!("holds another kind of library: {why} (nothing was changed)"),
            });
        }
        old.tasks = scan_tasks(out)?;
        index.tasks = old.tasks;
    }
    std::fs::create_dir_all(out.join(TASKS_DIR)).map_err(|e| LibraryError::io(out, e))?;
    let sea_src = first_dir.join(SEA_FILE);
    let sea = std::fs::read(&sea_src).map_err(|e| LibraryError::io(&sea_src, e))?;
    let sea_dst = out.join(SEA_FILE);
    if !sea_dst.exists() {
        write_atomic(&sea_dst, &sea).map_err(|e| LibraryError::io(&sea_dst, e))?;
    }
    let same_dir = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    };
    for (d, idx) in &sources {
        if same_dir(d, out) {
            continue;
        }
        for e in &idx.tasks {
            let keep = match index.find(&e.task()) {
                Some(old) => better(e, old),
                None => true,
            };
            if keep {
                copy_task(&d.join(&e.dir), &out.join(&e.dir))?;
                index.upsert(e.clone());
            }
        }
    }
    super::finish(out, &index)?;
    Ok(index)
}
