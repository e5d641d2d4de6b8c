//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Stdio};

/// Path of a model file under the crate's models directory.
pub fn model_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(rel)
}

/// Panics with an install hint when a command is missing (tests never pass silently).
pub fn require_command(cmd: &str, args: &[&str], hint: &str) {
    let ok = Command::new(cmd)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok();
    assert!(ok, "required tool `{cmd}` not found: {hint}");
}

/// The Python interpreter for the peers, by the rule of the whole workspace (the same as
/// `integration_tests::python` in `tests/src/lib.rs`, which this crate cannot depend on):
/// `$PYTHON` when set and not empty (scripts/test sets it to the project's venv), else the
/// workspace's venv `build/venv/bin/python` when it exists, else `python3` from `PATH`.
pub fn python() -> String {
    if let Some(p) = std::env::var_os("PYTHON").filter(|p| !p.is_empty()) {
        return p.to_string_lossy().into_owned();
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../build/venv/bin/python");
    if venv.exists() {
        return venv.to_string_lossy().into_owned();
    }
    "python3".into()
}

/// Panics with an install hint when Python cannot import pinocchio.
pub fn require_pinocchio() {
    let out = Command::new(python())
        .args(["-c", "import pinocchio"])
        .output();
    match out {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "Python package pinocchio is missing: install it with `pip install pin` ({})",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => panic!(
            "{} not found ({e}): install python3 and `pip install pin`",
            python()
        ),
    }
}

/// The peer script directory.
pub fn peers_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("peers")
}
