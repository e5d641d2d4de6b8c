//! For build scripts: a directory embedded as an `include_bytes!` table.
//!
//! ```no_run
//! // build.rs of a crate with `assets` as a build-dependency and a dependency:
//! let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
//! let out = std::path::Path::new(&std::env::var_os("OUT_DIR").unwrap()).join("models.rs");
//! assets::build::embed_dir(&dir, &out, |name| !name.ends_with(".py")).unwrap();
//! ```
//!
//! and in the crate:
//!
//! ```ignore
//! static MODELS: assets::Bundle =
//!     assets::Bundle::new("models", include!(concat!(env!("OUT_DIR"), "/models.rs")));
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::{io, Error, Result};

/// Writes to `out` a Rust expression of type `&'static [(&'static str, &'static [u8])]`: every
/// regular file below `dir` whose name relative to `dir` (`/`-separated) passes `keep`, as
/// `(name, include_bytes!(absolute path))`, sorted by name. Files and directories whose names
/// start with `.` are left out, and so are links to directories (files behind links are
/// embedded). Prints `cargo:rerun-if-changed=DIR` (Cargo then watches the
/// whole tree). Returns the number of files.
pub fn embed_dir(dir: &Path, out: &Path, keep: impl Fn(&str) -> bool) -> Result<usize> {
    let root = dir.canonicalize().map_err(io(dir))?;
    let mut files = Vec::new();
    walk(&root, &root, &keep, &mut files)?;
    files.sort();
    let mut text = String::from("&[\n");
    for (name, path) in &files {
        let path = path
            .to_str()
            .ok_or_else(|| Error::NotUtf8 { path: path.clone() })?;
        // `{:?}` of a str is a valid Rust string literal.
        let _ = writeln!(text, "    ({name:?}, include_bytes!({path:?}) as &[u8]),");
    }
    text.push_str("]\n");
    let unchanged = std::fs::read_to_string(out).is_ok_and(|old| old == text);
    if !unchanged {
        std::fs::write(out, text).map_err(io(out))?;
    }
    println!("cargo:rerun-if-changed={}", dir.display());
    Ok(files.len())
}

fn walk(
    root: &Path,
    dir: &Path,
    keep: &dyn Fn(&str) -> bool,
    out: &mut Vec<(String, PathBuf)>,
) -> Result<()> {
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let path = entry.path();
        let file_name = entry.file_name();
        let Some(file_name) = file_name.to_str() else {
            return Err(Error::NotUtf8 { path });
        };
        if file_name.starts_with('.') {
            continue;
        }
        let meta = std::fs::metadata(&path).map_err(io(&path))?;
        let link = entry.file_type().map_err(io(&path))?.is_symlink();
        if meta.is_dir() && !link {
            walk(root, &path, keep, out)?;
        } else if meta.is_file() {
            let rel = path.strip_prefix(root).unwrap_or(&path);
            let name = rel
                .components()
                .map(|c| c.as_os_str().to_str())
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| Error::NotUtf8 { path: path.clone() })?
                .join("/");
            if keep(&name) {
                out.push((name, path));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_the_kept_files_sorted() {
        let d = tempfile::tempdir().unwrap();
        let src = d.path().join("src");
        std::fs::create_dir_all(src.join("sub/deeper")).unwrap();
        std::fs::create_dir_all(src.join(".git")).unwrap();
        std::fs::write(src.join("z.toml"), "z").unwrap();
        std::fs::write(src.join("sub/deeper/a.urdf"), "a").unwrap();
        std::fs::write(src.join("gen.py"), "").unwrap();
        std::fs::write(src.join(".hidden"), "").unwrap();
        std::fs::write(src.join(".git/x"), "").unwrap();
        let out = d.path().join("table.rs");
        let n = embed_dir(&src, &out, |n| !n.ends_with(".py")).unwrap();
        assert_eq!(n, 2);
        let text = std::fs::read_to_string(&out).unwrap();
        let a = text.find("\"sub/deeper/a.urdf\"").unwrap();
        let z = text.find("\"z.toml\"").unwrap();
        assert!(a < z, "{text}");
        assert!(!text.contains("gen.py") && !text.contains("hidden") && !text.contains(".git"));
        let canon = src.canonicalize().unwrap();
        assert!(text.contains(&format!("{:?}", canon.join("z.toml").to_str().unwrap())));
    }

    #[test]
    fn a_missing_directory_is_an_error() {
        let d = tempfile::tempdir().unwrap();
        let e = embed_dir(&d.path().join("nope"), &d.path().join("t.rs"), |_| true).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e}");
    }
}
