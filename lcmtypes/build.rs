//! Generates the Rust message types from `lcm/*.lcm` with the project's own generator.

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("lcm");
    if let Err(e) = lcmgen::build::generate_dir(&dir, "lcmtypes.rs", &Default::default()) {
        panic!("{e}");
    }
}
