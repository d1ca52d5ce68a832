//! Errors of the primitive library: every one names the file, task or
//! option it is about.
use crate::gait::GaitError;
use crate::model::ModelError;
use thiserror::Error;

/// Why a library could not be built, opened or queried.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LibraryError {
    /// A file or directory could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A library file is malformed (JSON syntax, missing field, wrong type).
    #[error("{file}: {field}: {reason}")]
    File {
        /// File path.
        file: String,
        /// Offending field or position (`-` for the whole file).
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// One task cannot be set up (e.g. the step is beyond the legs' reach),
    /// or its stored result is unusable.
    #[error("task {task}: {reason}")]
    Task {
        /// The task, as `L = 0.140 m, H = 0.000 m` (and its directory).
        task: String,
        /// Why.
        reason: String,
    },
    /// A command-line range or shard is malformed or empty.
    #[error("{option} `{text}`: {reason}")]
    BadOption {
        /// The option (`--step-lengths`, `--shard`, ...).
        option: &'static str,
        /// What was given.
        text: String,
        /// What is required.
        reason: String,
    },
    /// The directory holds a library built otherwise (settings, actuation,
    /// SEA data): resuming would mix two libraries.
    #[error("{dir}: {reason}")]
    Mismatch {
        /// The library directory.
        dir: String,
        /// What differs.
        reason: String,
    },
    /// The step is not a task of the library.
    #[error("no task L = {step_length} m, H = {step_height} m in {dir}")]
    NotInLibrary {
        /// Step length asked for [m].
        step_length: f64,
        /// Step height asked for [m].
        step_height: f64,
        /// The library directory.
        dir: String,
    },
    /// A query needs solved tasks the library does not have.
    #[error("{dir}: {reason}")]
    Unavailable {
        /// The library directory.
        dir: String,
        /// What is missing.
        reason: String,
    },
    /// Gait settings or a primitive are invalid.
    #[error(transparent)]
    Gait(#[from] GaitError),
    /// The SEA data are invalid.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl LibraryError {
    /// An [`LibraryError::Io`] for `path`.
    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        LibraryError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        }
    }
}
