//! Embeds the shipped grasp sets (`grasps/*.grasps`) into the crate, so that the binaries run
//! without the source tree (see `src/config.rs`; `planner.toml` is embedded there with
//! `include_str!`).

use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("grasps");
    let Some(out_dir) = std::env::var_os("OUT_DIR") else {
        eprintln!("OUT_DIR is not set: run this build script through cargo");
        std::process::exit(1);
    };
    let out = Path::new(&out_dir).join("grasps.rs");
    if let Err(e) = assets::build::embed_dir(&dir, &out, |name| name.ends_with(".grasps")) {
        eprintln!("cannot embed the grasp sets: {e}");
        std::process::exit(1);
    }
}
