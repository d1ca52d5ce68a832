//! Staleness check: the SHA-256 stamped into generated/model against urdf/.
use super::ModelError;
use seawalk_generated::model as k;
use sha2::{Digest, Sha256};
use std::path::Path;

/// Hash stamped into the generated kernels.
pub fn generated_sha256() -> &'static str {
    k::URDF_SHA256
}

/// Generator version stamped into the generated kernels.
pub fn generator_version() -> &'static str {
    k::GENERATOR_VERSION
}

/// The command that regenerates the kernels.
pub fn regenerate_command() -> &'static str {
    k::REGENERATE
}

/// Hex SHA-256 of a file.
pub fn sha256_file(path: &Path) -> Result<String, ModelError> {
    let bytes = std::fs::read(path).map_err(|e| ModelError::Io {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    let d = Sha256::digest(&bytes);
    Ok(d.iter().map(|b| format!("{b:02x}")).collect())
}

/// Ok when `urdf` is the file the kernels were generated from.
pub fn check(urdf: &Path) -> Result<(), ModelError> {
    let actual = sha256_file(urdf)?;
    if actual != k::URDF_SHA256 {
        return Err(ModelError::Stale {
            urdf: urdf.display().to_string(),
            generated: k::URDF_SHA256.into(),
            actual,
            command: k::REGENERATE.into(),
        });
    }
    Ok(())
}
