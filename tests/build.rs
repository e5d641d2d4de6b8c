//! Generates the test-only LCM types of `tests/lcm/*.lcm` (every construct of the language)
//! with the project's generator, as `lcmtypes` does for the contract.

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("lcm");
    let opts = lcmgen::rust::Options {
        root: "crate::testtypes".into(),
        registry: true,
    };
    if let Err(e) = lcmgen::build::generate_dir(&dir, "testtypes.rs", &opts) {
        panic!("{e}");
    }
}
