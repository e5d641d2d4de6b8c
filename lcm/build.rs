//! Generates bindings to Debian's `lcm/lcm.h` (LCM 1.3.1) with bindgen and links `-llcm`.
//!
//! `lcm.pc` requires glib-2.0, which `liblcm-dev` does not pull in, so the library is linked
//! directly instead of through pkg-config.

use std::path::{Path, PathBuf};

fn main() {
    let include = std::env::var("LCM_INCLUDE_DIR").unwrap_or_else(|_| "/usr/include".into());
    let header = Path::new(&include).join("lcm/lcm.h");
    println!("cargo:rerun-if-env-changed=LCM_INCLUDE_DIR");
    println!("cargo:rerun-if-changed=wrapper.h");
    if !header.exists() {
        panic!(
            "{} not found: install LCM's headers (Debian: apt-get install liblcm-dev libclang-dev), \
             or set LCM_INCLUDE_DIR",
            header.display()
        );
    }
    println!("cargo:rustc-link-lib=lcm");
    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{include}"))
        .allowlist_function("lcm_.*")
        .allowlist_type("lcm_.*")
        .allowlist_var("LCM_.*")
        .derive_default(true)
        .layout_tests(false)
        .generate()
        .unwrap_or_else(|e| panic!("bindgen failed on {}: {e}", header.display()));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("lcm_sys.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}
