//! Errors of the model layer.
use thiserror::Error;

/// What can go wrong when building or checking a model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// Bad SEA data: file, field and reason.
    #[error("{file}: {field}: {reason}")]
    Sea {
        /// Source file.
        file: String,
        /// Offending field, e.g. `K[1][1]`.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// K is not invertible.
    #[error("joint stiffness K is singular")]
    SingularStiffness,
    /// The kernels disagree with the URDF, the generator sources or this
    /// binary: what changed and the command that fixes it.
    #[error("{findings}")]
    Stale {
        /// One sentence per disagreement, joined by "; ".
        findings: String,
    },
    /// The URDF read at run time (urdf-rs) is malformed or lacks what the
    /// kernels need: file, element and reason.
    #[error("{file}: {field}: {reason}")]
    Urdf {
        /// URDF file.
        file: String,
        /// Offending element, e.g. `joint 'l_knee'`.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A file could not be read.
    #[error("{file}: {reason}")]
    Io {
        /// File.
        file: String,
        /// Reason.
        reason: String,
    },
    /// A state given to a CLI/eval call is malformed.
    #[error("{file}: {field}: {reason}")]
    State {
        /// Source file.
        file: String,
        /// Field.
        field: String,
        /// Reason.
        reason: String,
    },
}
