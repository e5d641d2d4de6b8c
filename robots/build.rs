//! Embeds the shipped models (`models/`, the generator script left out) into the crate, so that
//! the binaries run without the source tree (see `src/registry.rs`).

use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let Some(out_dir) = std::env::var_os("OUT_DIR") else {
        eprintln!("OUT_DIR is not set: run this build script through cargo");
        std::process::exit(1);
    };
    let out = Path::new(&out_dir).join("models.rs");
    if let Err(e) = assets::build::embed_dir(&dir, &out, |name| !name.ends_with(".py")) {
        eprintln!("cannot embed the models: {e}");
        std::process::exit(1);
    }
}
