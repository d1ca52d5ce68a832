//! SEA and actuator parameters (`urdf/c_runner.toml`), read with serde and
//! validated: K and B are full 6x6 matrices (biarticular coupling allowed),
//! symmetric positive definite.
//!
//! The commands read this file at run time ([`SeaParams::resolve`]), so an
//! edited stiffness is what runs; the copy compiled into the binary is used
//! only when the default file does not exist (run outside a checkout), and
//! the caller is told so. Every parameter set remembers where it came from
//! ([`SeaSource`]: file and SHA-256) for the result files.
use super::{Mat6, ModelError};
use nalgebra::Cholesky;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// The bundled robot's SEA data (compiled in, so `Model::bundled` needs no
/// files; the commands prefer the file on disk).
pub const BUNDLED_SEA_TOML: &str = include_str!("../../urdf/c_runner.toml");

/// Where the commands look for SEA data when `--sea` is not given.
pub const DEFAULT_SEA_FILE: &str = "urdf/c_runner.toml";

/// Where a set of SEA parameters came from (recorded in every result file).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SeaSource {
    /// The file read, or `<bundled urdf/c_runner.toml>` for the compiled-in copy.
    pub file: String,
    /// SHA-256 of its bytes (hex).
    pub sha256: String,
    /// `true` for the copy compiled into the binary.
    pub bundled: bool,
}

/// Hex SHA-256 of some bytes.
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SEA spring, motor and motor-control data of one robot.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct SeaParams {
    /// Joint stiffness K [Nm/rad], symmetric positive definite, (3).
    pub K: Mat6,
    /// Projected motor inertia B [kg m^2], symmetric positive definite, (4).
    pub B: Mat6,
    /// Motor torque limit |tau_m| [Nm] (7).
    pub tau_m_max: f64,
    /// Motor speed limit |thetad| [rad/s] (7).
    pub thetad_max: f64,
    /// Link-side torque limit |tau| [Nm].
    pub tau_max: f64,
    /// Motor position loop gain K_P [1/s] (30).
    pub kp: f64,
    /// Motor velocity loop gain K_V,I [Nm/rad] (30).
    pub kvi: f64,
    /// Motor velocity loop gain K_V,P [Nm s/rad] (30).
    pub kvp: f64,
    /// Motor-side viscous friction [Nm s/rad] (simulation).
    pub motor_viscous: f64,
    /// Motor-side Coulomb friction [Nm] (simulation).
    pub motor_coulomb: f64,
    /// The file these numbers were read from.
    pub source: SeaSource,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct SeaFile {
    K: Vec<Vec<f64>>,
    B: Vec<Vec<f64>>,
    limits: Limits,
    motor_control: MotorControl,
    friction: Option<Friction>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Limits {
    tau_m_max: f64,
    thetad_max: f64,
    tau_max: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorControl {
    kp: f64,
    kvi: f64,
    kvp: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Friction {
    viscous: f64,
    coulomb: f64,
}

impl SeaParams {
    /// Parse and validate SEA data; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ModelError> {
        let raw: SeaFile = toml::from_str(text).map_err(|e| ModelError::Sea {
            file: file.into(),
            field: "toml".into(),
            reason: e.message().to_string()
                + &e.span()
                    .map(|s| format!(" (at line {})", text[..s.start].lines().count().max(1)))
                    .unwrap_or_default(),
        })?;
        let err = |field: &str, reason: String| ModelError::Sea {
            file: file.into(),
            field: field.into(),
            reason,
        };
        let k = matrix6(&raw.K, "K", file)?;
        let b = matrix6(&raw.B, "B", file)?;
        for (name, m) in [("K", &k), ("B", &b)] {
            for i in 0..6 {
                if m[(i, i)] <= 0.0 {
                    return Err(err(
                        &format!("{name}[{i}][{i}]"),
                        format!("must be positive, got {}", m[(i, i)]),
                    ));
                }
                for j in 0..i {
                    let (a, c) = (m[(i, j)], m[(j, i)]);
                    if (a - c).abs() > 1e-9 * (1.0 + a.abs().max(c.abs())) {
                        return Err(err(
                            &format!("{name}[{i}][{j}]"),
                            format!("not symmetric ({a} vs {name}[{j}][{i}] = {c})"),
                        ));
                    }
                }
            }
            if Cholesky::new(*m).is_none() {
                return Err(err(name, "not positive definite".into()));
            }
        }
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(err(field, format!("must be positive and finite, got {v}")))
            }
        };
        let fr = raw.friction.unwrap_or(Friction {
            viscous: 0.0,
            coulomb: 0.0,
        });
        let nonneg = |field: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(err(field, format!("must be >= 0 and finite, got {v}")))
            }
        };
        Ok(SeaParams {
            K: k,
            B: b,
            tau_m_max: positive("limits.tau_m_max", raw.limits.tau_m_max)?,
            thetad_max: positive("limits.thetad_max", raw.limits.thetad_max)?,
            tau_max: positive("limits.tau_max", raw.limits.tau_max)?,
            kp: positive("motor_control.kp", raw.motor_control.kp)?,
            kvi: positive("motor_control.kvi", raw.motor_control.kvi)?,
            kvp: positive("motor_control.kvp", raw.motor_control.kvp)?,
            motor_viscous: nonneg("friction.viscous", fr.viscous)?,
            motor_coulomb: nonneg("friction.coulomb", fr.coulomb)?,
            source: SeaSource {
                file: file.into(),
                sha256: sha256_hex(text.as_bytes()),
                bundled: false,
            },
        })
    }

    /// Read and validate a SEA TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Sea {
            file: file.clone(),
            field: "file".into(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// The bundled robot's data (compiled in).
    pub fn bundled() -> Self {
        let mut p = Self::from_toml_str(BUNDLED_SEA_TOML, "<bundled urdf/c_runner.toml>")
            .expect("the bundled urdf/c_runner.toml is valid (tested)");
        p.source.bundled = true;
        p
    }

    /// These data as a SEA TOML file that [`Self::from_toml_str`] reads
    /// back to the same numbers (each in Rust's shortest round-trip form):
    /// `seawalk stiffness --out` writes a designed stiffness this way, for
    /// `--sea`. `header` (comment lines) goes first.
    pub fn to_toml(&self, header: &str) -> String {
        let rows = |m: &Mat6| {
            (0..6)
                .map(|i| (0..6).map(|j| m[(i, j)]).collect())
                .collect()
        };
        let file = SeaFile {
            K: rows(&self.K),
            B: rows(&self.B),
            limits: Limits {
                tau_m_max: self.tau_m_max,
                thetad_max: self.thetad_max,
                tau_max: self.tau_max,
            },
            motor_control: MotorControl {
                kp: self.kp,
                kvi: self.kvi,
                kvp: self.kvp,
            },
            friction: Some(Friction {
                viscous: self.motor_viscous,
                coulomb: self.motor_coulomb,
            }),
        };
        // The schema is the reader's own structs: one definition of the file.
        let body = toml::to_string(&file).expect("numbers and tables serialise to TOML");
        format!("{header}{body}")
    }

    /// The SEA data a command runs with: `explicit` (`--sea FILE`) if
    /// given, else [`DEFAULT_SEA_FILE`] if it exists, else the compiled-in
    /// copy. The second value is a note for the user when the compiled-in
    /// copy is used (outside a checkout).
    pub fn resolve(explicit: Option<&Path>) -> Result<(Self, Option<String>), ModelError> {
        if let Some(p) = explicit {
            return Ok((Self::from_toml_file(p)?, None));
        }
        let default = Path::new(DEFAULT_SEA_FILE);
        if default.exists() {
            return Ok((Self::from_toml_file(default)?, None));
        }
        let p = Self::bundled();
        let note = format!(
            "{DEFAULT_SEA_FILE} not found here: using the SEA data compiled into this binary \
             (sha256 {}); pass --sea FILE to use another",
            &p.source.sha256[..12]
        );
        Ok((p, Some(note)))
    }
}

fn matrix6(rows: &[Vec<f64>], name: &str, file: &str) -> Result<Mat6, ModelError> {
    let err = |field: String, reason: String| ModelError::Sea {
        file: file.into(),
        field,
        reason,
    };
    if rows.len() != 6 {
        return Err(err(
            name.into(),
            format!("must be a 6x6 matrix, got {} rows", rows.len()),
        ));
    }
    let mut m = Mat6::zeros();
    for (i, r) in rows.iter().enumerate() {
        if r.len() != 6 {
            return Err(err(
                format!("{name}[{i}]"),
                format!("row must have 6 entries, got {}", r.len()),
            ));
        }
        for (j, &v) in r.iter().enumerate() {
            if !v.is_finite() {
                return Err(err(format!("{name}[{i}][{j}]"), "not finite".into()));
            }
            m[(i, j)] = v;
        }
    }
    Ok(m)
}
