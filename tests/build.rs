//! Generates the test-only LCM types of `tests/lcm/*.lcm` (every construct of the language)
//! with the project's generator, as `lcmtypes` does for the contract.

use std::path::PathBuf;

fn main() {
    let dir =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it")).join("lcm");
    println!("cargo:rerun-if-changed={}", dir.display());
    let files = lcmgen::TypeSet::lcm_files_in(&dir).unwrap_or_else(|e| panic!("{e}"));
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let set = lcmgen::TypeSet::parse_files(&files).unwrap_or_else(|e| panic!("{e}"));
    let opts = lcmgen::rust::Options {
        root: "crate::testtypes".into(),
        registry: true,
    };
    let code = lcmgen::rust::generate(&set, &opts).unwrap_or_else(|e| panic!("{e}"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("testtypes.rs");
    std::fs::write(&out, code).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}
