//! Errors of setting up a walk (a walk that falls is a result, not an error).
use thiserror::Error;

/// Why a walk could not be set up or its results not written.
#[derive(Debug, Error)]
pub enum WalkError {
    /// The scene did not build.
    #[error("walk scene: {reason}")]
    Scene {
        /// The scene error.
        reason: String,
    },
    /// The primitive is unusable.
    #[error("primitive: {reason}")]
    Primitive {
        /// What is wrong.
        reason: String,
    },
    /// The controller refused its settings.
    #[error("walking controller: {reason}")]
    Controller {
        /// The control error.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
}
