//! For build scripts: generate Rust from every `.lcm` file of a directory into `OUT_DIR`.

use std::path::Path;

use crate::{rust, Error, TypeSet};

/// Generates Rust for every `*.lcm` file in `dir` into `$OUT_DIR/out_name`, and tells Cargo to
/// rerun when any of them changes. Meant to be called from `build.rs`; the error names the
/// file and line of a bad definition.
pub fn generate_dir(dir: &Path, out_name: &str, opts: &rust::Options) -> Result<(), Error> {
    println!("cargo:rerun-if-changed={}", dir.display());
    let files = TypeSet::lcm_files_in(dir)?;
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let set = TypeSet::parse_files(&files)?;
    let code = rust::generate(&set, opts)?;
    let out_dir = std::env::var_os("OUT_DIR").ok_or_else(|| {
        Error::Semantic("OUT_DIR is not set: call this from a build script".into())
    })?;
    let out = Path::new(&out_dir).join(out_name);
    std::fs::write(&out, code).map_err(|source| Error::Io { path: out, source })
}
