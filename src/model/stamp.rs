//! Staleness check of the generated kernels (docs/architecture.md,
//! "What is generated and how it is checked").
//!
//! Three things can disagree: the kernels compiled into this binary, the
//! `generated/` directory on disk, and what `generated/` should be — the URDF
//! and the generator's own sources (`codegen/*.py`) on disk. Each stamp
//! records the URDF's SHA-256 and the SHA-256 of every generator source file,
//! so a disagreement names the file that changed and the command that fixes
//! it: regenerate (`generated/` is stale) or rebuild (`generated/` is newer
//! than this binary).
use super::urdf::UrdfFacts;
use super::ModelError;
use seawalk_generated::model as k;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The URDF `python3 -m codegen model` reads by default (relative to the checkout).
pub const DEFAULT_URDF: &str = "urdf/c_runner.urdf";

/// What one set of model kernels was generated from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stamp {
    /// SHA-256 of the URDF.
    pub urdf_sha256: String,
    /// Combined SHA-256 of the generator sources.
    pub generator_sha256: String,
    /// Generator version string.
    pub generator_version: String,
    /// Each generator source file (checkout-relative path) and its SHA-256.
    pub sources: Vec<(String, String)>,
}

impl Stamp {
    /// The stamp of the kernels compiled into this binary.
    pub fn compiled() -> Stamp {
        Stamp {
            urdf_sha256: k::URDF_SHA256.into(),
            generator_sha256: k::GENERATOR_SHA256.into(),
            generator_version: k::GENERATOR_VERSION.into(),
            sources: k::GENERATOR_SOURCES
                .iter()
                .map(|(p, s)| (p.to_string(), s.to_string()))
                .collect(),
        }
    }

    /// The stamp written into a `generated/model/mod.rs` on disk.
    pub fn read(mod_rs: &Path) -> Result<Stamp, ModelError> {
        let file = mod_rs.display().to_string();
        let text = std::fs::read_to_string(mod_rs).map_err(|e| ModelError::Io {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let missing = |what: &str| ModelError::Io {
            file: file.clone(),
            reason: format!("no {what} in the stamp (not written by this generator?)"),
        };
        let konst = |name: &str| {
            let key = format!("pub const {name}: &str = \"");
            text.lines()
                .find_map(|l| l.strip_prefix(key.as_str()))
                .and_then(|rest| rest.strip_suffix("\";"))
                .map(str::to_string)
                .ok_or_else(|| missing(name))
        };
        let mut sources = Vec::new();
        let mut in_list = false;
        for line in text.lines() {
            if line.starts_with("pub const GENERATOR_SOURCES") {
                in_list = true;
            } else if in_list && line.starts_with("];") {
                break;
            } else if in_list {
                let parts: Vec<&str> = line.split('"').collect();
                if parts.len() == 5 {
                    sources.push((parts[1].to_string(), parts[3].to_string()));
                }
            }
        }
        if sources.is_empty() {
            return Err(missing("GENERATOR_SOURCES"));
        }
        Ok(Stamp {
            urdf_sha256: konst("URDF_SHA256")?,
            generator_sha256: konst("GENERATOR_SHA256")?,
            generator_version: konst("GENERATOR_VERSION")?,
            sources,
        })
    }
}

/// Hash stamped into the compiled kernels.
pub fn generated_sha256() -> &'static str {
    k::URDF_SHA256
}

/// Generator version stamped into the compiled kernels.
pub fn generator_version() -> &'static str {
    k::GENERATOR_VERSION
}

/// The command that regenerates the compiled kernels.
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

/// The generator sources under `root` whose SHA-256 differs from the stamped
/// one: "codegen/x.py changed" or "codegen/x.py is missing" each (empty: none).
pub fn changed_sources<P: AsRef<str>, S: AsRef<str>>(
    root: &Path,
    stamped: &[(P, S)],
) -> Vec<String> {
    stamped
        .iter()
        .filter_map(|(path, sha)| {
            let path = path.as_ref();
            match sha256_file(&root.join(path)) {
                Ok(s) if s == sha.as_ref() => None,
                Ok(_) => Some(format!("{path} changed")),
                Err(_) => Some(format!("{path} is missing")),
            }
        })
        .collect()
}

/// Where the check looks.
#[derive(Debug, Clone)]
pub struct CheckPaths {
    /// The URDF the kernels must come from (missing or unreadable: an error).
    pub urdf: PathBuf,
    /// The checkout holding `generated/` and `codegen/`; either may be
    /// absent (an installed binary), and is then reported as not compared.
    pub root: PathBuf,
}

impl CheckPaths {
    /// The URDF `urdf`, the checkout in the current directory.
    pub fn new(urdf: impl Into<PathBuf>) -> CheckPaths {
        CheckPaths {
            urdf: urdf.into(),
            root: PathBuf::from("."),
        }
    }
}

/// What a passing check compared, one line each (for the user).
pub type Compared = Vec<String>;

/// Compare the compiled kernels, `generated/` on disk, the URDF and the
/// generator sources. Ok lists what was compared; a disagreement is
/// [`ModelError::Stale`] naming what changed and the command that fixes it.
pub fn check(p: &CheckPaths) -> Result<Compared, ModelError> {
    let urdf_sha = sha256_file(&p.urdf)?;
    let compiled = Stamp::compiled();
    let mod_rs = p.root.join("generated/model/mod.rs");
    let on_disk = if mod_rs.is_file() {
        Some(Stamp::read(&mod_rs)?)
    } else {
        None
    };
    let mut compared = Vec::new();
    let mut stale = Vec::new();
    // What the sources are compared with: generated/ when it is on disk (a
    // regeneration changes it), else the compiled kernels.
    let (reference, label, is, was) = match &on_disk {
        Some(s) => (s, "generated/", "is", "was"),
        None => {
            compared.push(format!(
                "generated/: not compared ({} not found)",
                mod_rs.display()
            ));
            (
                &compiled,
                "the kernels compiled into this binary",
                "are",
                "were",
            )
        }
    };
    let r = Reference {
        stamp: reference,
        label,
        was,
    };
    compare_urdf(p, &urdf_sha, &r, &mut compared, &mut stale)?;
    compare_generator(p, &r, &mut compared, &mut stale);
    let relative = p.urdf.strip_prefix(&p.root).unwrap_or(&p.urdf);
    let regen = if relative == Path::new(DEFAULT_URDF) {
        k::REGENERATE.to_string()
    } else {
        format!("python3 -m codegen model --urdf {}", p.urdf.display())
    };
    let mut findings = Vec::new();
    // The codegen journals a commit that replaces several files; a journal
    // left on disk means a run died midway (codegen/outdir.py).
    let journal = p.root.join("generated/.codegen-journal");
    if journal.exists() {
        findings.push(format!(
            "{} exists: a codegen run was interrupted while replacing files, generated/ may be half old, half new; run `{regen}` (it completes the interrupted commit first)",
            journal.display()
        ));
    }
    if !stale.is_empty() {
        let then = if on_disk.is_some() {
            " and commit, then rebuild with `cargo build`"
        } else {
            ", then rebuild with `cargo build`"
        };
        findings.push(format!(
            "{label} {is} stale: {}; regenerate with `{regen}`{then}",
            stale.join(", ")
        ));
    }
    if let Some(d) = &on_disk {
        compare_binary(d, &compiled, stale.is_empty(), &mut compared, &mut findings);
    }
    if findings.is_empty() {
        Ok(compared)
    } else {
        Err(ModelError::Stale {
            findings: findings.join("; "),
        })
    }
}

/// What the sources are compared with, and how to name it.
struct Reference<'a> {
    stamp: &'a Stamp,
    label: &'static str,
    /// "was" or "were", to agree with `label`.
    was: &'static str,
}

/// The URDF against the reference stamp; when it matches, urdf-rs's reading
/// of it against the numbers the codegen emitted.
fn compare_urdf(
    p: &CheckPaths,
    urdf_sha: &str,
    r: &Reference,
    compared: &mut Compared,
    stale: &mut Vec<String>,
) -> Result<(), ModelError> {
    let (reference, label, was) = (r.stamp, r.label, r.was);
    let short = |s: &str| s.chars().take(12).collect::<String>();
    if urdf_sha == reference.urdf_sha256 {
        compared.push(format!(
            "URDF {}: SHA-256 {} is the one {label} {was} generated from",
            p.urdf.display(),
            short(urdf_sha)
        ));
        // The same file read by urdf-rs: its joint limits and foot geometry
        // must be the numbers the codegen emitted (two readers agree).
        let d = UrdfFacts::read(&p.urdf)?.differences(&UrdfFacts::compiled());
        if !d.is_empty() {
            return Err(ModelError::Urdf {
                file: p.urdf.display().to_string(),
                field: "limits and foot geometry".into(),
                reason: format!(
                    "urdf-rs reads other numbers than the codegen emitted: {}",
                    d.join(", ")
                ),
            });
        }
        compared.push(
            "URDF read by urdf-rs: joint limits and foot geometry equal the compiled ones"
                .to_string(),
        );
    } else {
        // Name the numbers that changed, where the kernels carry them.
        let detail = match UrdfFacts::read(&p.urdf) {
            Ok(f) => {
                let d = f.differences(&UrdfFacts::compiled());
                if d.is_empty() {
                    String::new()
                } else {
                    format!(": {}", d.join(", "))
                }
            }
            Err(e) => format!(": {e}"),
        };
        stale.push(format!(
            "{} changed (SHA-256 {}, {label} {was} generated from {}){detail}",
            p.urdf.display(),
            short(urdf_sha),
            short(&reference.urdf_sha256)
        ));
    }
    Ok(())
}

/// The generator's sources under `codegen/` against the reference stamp.
fn compare_generator(
    p: &CheckPaths,
    r: &Reference,
    compared: &mut Compared,
    stale: &mut Vec<String>,
) {
    let (reference, label, was) = (r.stamp, r.label, r.was);
    let codegen = p.root.join("codegen");
    if codegen.is_dir() {
        let changed = changed_sources(&p.root, &reference.sources);
        if changed.is_empty() {
            compared.push(format!(
                "generator: {} source files under {} unchanged since {label} {was} generated",
                reference.sources.len(),
                codegen.display()
            ));
        }
        stale.extend(changed);
    } else {
        compared.push(format!(
            "generator sources: not compared ({} not found)",
            codegen.display()
        ));
    }
}

/// `generated/` on disk (stamp `on_disk`) against the compiled kernels.
fn compare_binary(
    on_disk: &Stamp,
    compiled: &Stamp,
    sources_fresh: bool,
    compared: &mut Compared,
    findings: &mut Vec<String>,
) {
    if on_disk == compiled {
        compared
            .push("binary: the compiled kernels carry the same stamp as generated/".to_string());
    } else if sources_fresh {
        findings.push(
            "generated/ is newer than this binary (its stamp differs from the compiled kernels'): rebuild with `cargo build`"
                .to_string(),
        );
    } else {
        findings.push(
            "this binary was also built from other kernels than generated/ holds".to_string(),
        );
    }
}
