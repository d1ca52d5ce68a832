//! Output directories that a rerun replaces as a whole.
//!
//! A command checks its `--out DIR` before any work ([`OutDir::prepare`]:
//! not a regular file, writable, not someone else's directory), writes
//! everything into a staging directory beside it, and only at the end
//! ([`OutDir::commit`]) swaps the staging directory in. A rerun therefore
//! never leaves an earlier run's files beside the new ones, and a run that
//! fails half-way leaves the previous results untouched.
use std::path::{Path, PathBuf};
use thiserror::Error;

/// `--out` cannot be used.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("--out {dir}: {reason}")]
pub struct OutDirError {
    /// The directory given.
    pub dir: String,
    /// Why.
    pub reason: String,
}

/// A result directory being written (see the module docs).
#[derive(Debug)]
pub struct OutDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl OutDir {
    /// Checks `target` and creates the staging directory beside it.
    ///
    /// An existing `target` must be a directory that is empty or was written
    /// by seawalk (it holds `marker`, e.g. `summary.json`): a rerun replaces
    /// it; any other directory is refused rather than deleted.
    pub fn prepare(target: &Path, marker: &str) -> Result<OutDir, OutDirError> {
        let bad = |reason: String| OutDirError {
            dir: target.display().to_string(),
            reason,
        };
        let name = target
            .file_name()
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .ok_or_else(|| bad("needs a directory name (not `.`, `..` or `/`)".into()))?
            .to_string_lossy()
            .into_owned();
        match std::fs::metadata(target) {
            Ok(m) if !m.is_dir() => return Err(bad("exists and is not a directory".into())),
            Ok(_) => {
                let mut entries =
                    std::fs::read_dir(target).map_err(|e| bad(format!("cannot read: {e}")))?;
                let empty = entries.next().is_none();
                if !empty && !target.join(marker).exists() {
                    return Err(bad(format!(
                        "exists and was not written by seawalk (no {marker}): choose a new or empty directory"
                    )));
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(bad(format!("cannot use: {e}"))),
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if parent.exists() && !parent.is_dir() {
            return Err(bad(format!("{} is not a directory", parent.display())));
        }
        std::fs::create_dir_all(&parent)
            .map_err(|e| bad(format!("cannot create {}: {e}", parent.display())))?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            let _ = std::fs::remove_dir_all(&staging);
        }
        std::fs::create_dir(&staging).map_err(|e| bad(format!("not writable: {e}")))?;
        Ok(OutDir {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where to write now (the staging directory).
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where a file written under [`OutDir::path`] ends up after `commit`.
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(&self.staging) {
            Ok(rel) => self.target.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Replaces the target directory by what was written.
    pub fn commit(mut self) -> Result<PathBuf, OutDirError> {
        let bad = |reason: String| OutDirError {
            dir: self.target.display().to_string(),
            reason,
        };
        if self.target.exists() {
            let old = self.staging.with_extension("old");
            std::fs::rename(&self.target, &old)
                .map_err(|e| bad(format!("cannot replace the previous results: {e}")))?;
            std::fs::rename(&self.staging, &self.target)
                .map_err(|e| bad(format!("cannot move the new results in: {e}")))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&self.staging, &self.target)
                .map_err(|e| bad(format!("cannot move the results in: {e}")))?;
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rerun_replaces_and_foreign_dirs_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("run");
        let a = OutDir::prepare(&out, "summary.json").unwrap();
        std::fs::write(a.path().join("summary.json"), "{}").unwrap();
        std::fs::write(a.path().join("old_only.csv"), "x").unwrap();
        a.commit().unwrap();
        let b = OutDir::prepare(&out, "summary.json").unwrap();
        std::fs::write(b.path().join("summary.json"), "{}").unwrap();
        b.commit().unwrap();
        assert!(out.join("summary.json").exists());
        assert!(!out.join("old_only.csv").exists(), "no stale files");
        // A failed run (dropped without commit) leaves the last results.
        let c = OutDir::prepare(&out, "summary.json").unwrap();
        std::fs::write(c.path().join("summary.json"), "partial").unwrap();
        drop(c);
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{}"
        );
        let foreign = d.path().join("home");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
        let e = OutDir::prepare(&foreign, "summary.json").unwrap_err();
        assert!(e.to_string().contains("not written by seawalk"), "{e}");
        let file = d.path().join("f");
        std::fs::write(&file, "x").unwrap();
        let e = OutDir::prepare(&file, "summary.json").unwrap_err();
        assert!(e.to_string().contains("not a directory"), "{e}");
        let left: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
        assert_eq!(left.len(), 3, "no staging directories left behind");
    }
}
