//! External baselines: find the Python environment's Pinocchio install and
//! build a C++ program against it, caching the binary under target/.
use std::path::{Path, PathBuf};
use std::process::Command;
use thiserror::Error;

/// Why a baseline could not be run.
#[derive(Debug, Error)]
pub enum BaselineError {
    /// Python or one of its packages is missing.
    #[error("{what}: {reason} (install with `pip install -r codegen/requirements.txt`; set SEAWALK_PYTHON to choose the interpreter)")]
    Python {
        /// What was being looked up.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// The C++ baseline did not compile or run.
    #[error("{what}: {reason}")]
    Build {
        /// Which step.
        what: String,
        /// Output of the failing step.
        reason: String,
    },
}

/// The Python interpreter baselines use: `$SEAWALK_PYTHON` or `python3`.
pub fn python() -> String {
    std::env::var("SEAWALK_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Runs `scripts/<name>` with `SEAWALK_PYTHON`, `request` as JSON on stdin,
/// and parses its stdout as JSON; the script's last stderr line is the reason
/// when it fails.
pub fn python_json<T: serde::de::DeserializeOwned>(
    name: &str,
    request: &serde_json::Value,
) -> Result<T, BaselineError> {
    use std::io::Write as _;
    let py = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts")
        .join(name);
    let err = |reason: String| BaselineError::Python {
        what: format!("Ipopt baseline: `{py} {}`", script.display()),
        reason,
    };
    // The request goes through a file, not a pipe: an interpreter that
    // exits before reading it (no casadi, say) would otherwise end this
    // process by SIGPIPE (its default action is restored in main) instead
    // of reporting the interpreter's own error.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!(
        "seawalk-request-{}-{call}-{name}.json",
        std::process::id()
    ));
    let stdin = std::fs::File::create(&path)
        .and_then(|mut f| f.write_all(request.to_string().as_bytes()))
        .and_then(|()| std::fs::File::open(&path));
    let _ = std::fs::remove_file(&path);
    let out = Command::new(&py)
        .arg(&script)
        .stdin(stdin.map_err(|e| err(format!("{}: {e}", path.display())))?)
        .output()
        .map_err(|e| err(e.to_string()))?;
    if !out.status.success() {
        let msg = String::from_utf8_lossy(&out.stderr);
        return Err(err(msg.lines().last().unwrap_or("failed").trim().into()));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| err(e.to_string()))
}

/// Installation prefix of Pinocchio's PyPI wheel (`pin`): holds include/ and lib/.
pub fn pinocchio_prefix() -> Result<PathBuf, BaselineError> {
    let code = "import os, pinocchio; p = os.path.dirname(pinocchio.__file__)\n\
                while p != '/' and not os.path.isdir(os.path.join(p, 'include', 'pinocchio')): p = os.path.dirname(p)\n\
                print(p)";
    let out = Command::new(python())
        .args(["-c", code])
        .output()
        .map_err(|e| BaselineError::Python {
            what: "bench: running Python".into(),
            reason: e.to_string(),
        })?;
    if !out.status.success() {
        return Err(BaselineError::Python {
            what: "bench: importing pinocchio".into(),
            reason: String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .into(),
        });
    }
    let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    for sub in [
        "include/pinocchio",
        "include/eigen3",
        "include/urdfdom_headers",
    ] {
        if !p.join(sub).is_dir() {
            return Err(BaselineError::Python {
                what: "bench: Pinocchio C++ headers".into(),
                reason: format!(
                    "{} not found (packages pin, cmeel-eigen, cmeel-urdfdom-headers)",
                    sub
                ),
            });
        }
    }
    Ok(p)
}

/// Compile `source` (C++) against Pinocchio once; reuse the binary while the
/// source and prefix are unchanged.
pub fn build_pinocchio_program(name: &str, source: &str) -> Result<PathBuf, BaselineError> {
    let prefix = pinocchio_prefix()?;
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let dir = Path::new(&target).join("bench-cache");
    std::fs::create_dir_all(&dir).map_err(|e| BaselineError::Build {
        what: format!("creating {}", dir.display()),
        reason: e.to_string(),
    })?;
    let key = {
        use sha2::{Digest, Sha256};
        let d = Sha256::digest(format!("{source}\n{}", prefix.display()).as_bytes());
        d.iter()
            .take(8)
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    let bin = dir.join(format!("{name}-{key}"));
    if bin.exists() {
        return Ok(bin);
    }
    let src = dir.join(format!("{name}.cpp"));
    std::fs::write(&src, source).map_err(|e| BaselineError::Build {
        what: format!("writing {}", src.display()),
        reason: e.to_string(),
    })?;
    let inc = |s: &str| format!("-I{}", prefix.join(s).display());
    let lib = prefix.join("lib");
    eprintln!("bench: compiling the Pinocchio baseline with g++ (once, about a minute)...");
    let out = Command::new("g++")
        .args(["-O3", "-DNDEBUG", "-std=c++17"])
        // The compile definitions Pinocchio's CMake config exports.
        .args([
            "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
            "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
            "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
            "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
            "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
            "-DPINOCCHIO_WITH_URDFDOM",
            "-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
            "-DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
            "-DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
        ])
        .args([
            inc("include"),
            inc("include/eigen3"),
            inc("include/urdfdom_headers"),
            inc("include/urdfdom"),
        ])
        .arg(&src)
        .arg("-o")
        .arg(&bin)
        .arg(format!("-L{}", lib.display()))
        .args(["-lpinocchio_default", "-lpinocchio_parsers"])
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .output()
        .map_err(|e| BaselineError::Build {
            what: "running g++".into(),
            reason: e.to_string(),
        })?;
    if !out.status.success() {
        let _ = std::fs::remove_file(&bin);
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(BaselineError::Build {
            what: "compiling the Pinocchio baseline".into(),
            reason: err
                .lines()
                .find(|l| l.contains("error"))
                .unwrap_or("g++ failed")
                .into(),
        });
    }
    Ok(bin)
}
