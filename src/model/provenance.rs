//! What a result was made with: the URDF stamp of the compiled kernels and
//! the SEA file (with its hash). Every result file carries one, so a figure
//! can be traced to the robot data that produced it.
use super::{stamp, Model, SeaSource};
use serde::Serialize;

/// The robot data behind a result (the `"provenance"` object of result files).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Provenance {
    /// SHA-256 of the URDF the compiled kernels were generated from.
    pub urdf_sha256: &'static str,
    /// Version of the generator that wrote the kernels.
    pub generator_version: &'static str,
    /// The SEA data (K, B, limits) the run used.
    pub sea: SeaSource,
    /// Version of this binary.
    pub seawalk_version: &'static str,
}

impl Model {
    /// The provenance of results computed with this model.
    pub fn provenance(&self) -> Provenance {
        Provenance {
            urdf_sha256: stamp::generated_sha256(),
            generator_version: stamp::generator_version(),
            sea: self.sea().source.clone(),
            seawalk_version: env!("CARGO_PKG_VERSION"),
        }
    }
}
