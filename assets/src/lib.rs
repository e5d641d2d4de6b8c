//! Files built into the binaries, so that they run without the source tree.
//!
//! A build script embeds a directory with [`build::embed_dir`] (an `include_bytes!` table in
//! `OUT_DIR`); the crate wraps that table in a [`Bundle`]. At run time
//! [`Bundle::materialise`] writes the files once into the user's cache directory
//! ([`cache_dir`]: `$XDG_CACHE_HOME/grasp-stack`, else `$HOME/.cache/grasp-stack`), in a
//! directory named after the bundle and a hash of its contents (`models-0123456789abcdef`), so
//! that loaders keep reading real files that users can open, and a binary with other contents
//! never reads a stale copy.
//!
//! The directory appears atomically (written under a temporary name, then renamed), so two
//! processes starting together never see a half-written tree; an existing directory is reused
//! once its files are checked against the embedded bytes, and replaced when they differ.
//!
//! ```
//! static FILES: &[(&str, &[u8])] = &[("a/one.txt", b"1"), ("two.txt", b"2")];
//! static BUNDLE: assets::Bundle = assets::Bundle::new("example", FILES);
//!
//! let cache = tempfile::tempdir().unwrap();
//! let dir = BUNDLE.materialise_in(cache.path())?;
//! assert_eq!(dir.file_name().unwrap().to_str().unwrap(), BUNDLE.dir_name());
//! assert_eq!(std::fs::read(dir.join("a/one.txt")).unwrap(), b"1");
//! assert_eq!(BUNDLE.materialise_in(cache.path())?, dir); // reused
//! # Ok::<(), assets::Error>(())
//! ```

#![deny(missing_docs)]

pub mod build;

use std::ffi::OsString;
use std::io::ErrorKind;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use sha2::{Digest, Sha256};

/// The directory of this project inside the user's cache directory.
pub const CACHE_SUBDIR: &str = "grasp-stack";

/// Every failure of the `assets` crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Neither `XDG_CACHE_HOME` nor `HOME` names a directory (both unset, empty or relative).
    #[error("no cache directory: neither XDG_CACHE_HOME nor HOME is set to an absolute path")]
    NoCacheDir,
    /// A file or directory could not be read, written or renamed.
    #[error("cannot access {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A bundle holds a file name that cannot be written below its directory.
    #[error("bad file name {name:?} in the built-in {bundle} files: {reason}")]
    BadName {
        /// The bundle.
        bundle: &'static str,
        /// The file name.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A directory to embed holds a file whose name is not UTF-8 (build scripts only).
    #[error("cannot embed {}: the file name is not UTF-8", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
    },
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A file the stack reads or writes (a grasp set, a scene) that is missing or cannot be used:
/// the one I/O error of the libraries that read files, each naming the file.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file does not exist.
    #[error("file not found: {}", path.display())]
    Missing {
        /// The path that was looked for.
        path: PathBuf,
    },
    /// Reading or writing it failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl FileError {
    /// The error of an I/O operation on `path`: [`FileError::Missing`] when the file does not
    /// exist, else [`FileError::Io`].
    pub fn new(path: &Path, source: std::io::Error) -> FileError {
        if source.kind() == ErrorKind::NotFound {
            FileError::Missing {
                path: path.to_path_buf(),
            }
        } else {
            FileError::Io {
                path: path.to_path_buf(),
                source,
            }
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The project's cache directory: `$XDG_CACHE_HOME/grasp-stack` if `XDG_CACHE_HOME` is an
/// absolute path, else `$HOME/.cache/grasp-stack` if `HOME` is one, else
/// [`Error::NoCacheDir`]. Nothing is created.
pub fn cache_dir() -> Result<PathBuf> {
    cache_dir_from(std::env::var_os("XDG_CACHE_HOME"), std::env::var_os("HOME"))
}

/// [`cache_dir`] for given values of `XDG_CACHE_HOME` and `HOME` (relative or empty values
/// count as unset, as the XDG base directory specification says).
pub fn cache_dir_from(xdg_cache_home: Option<OsString>, home: Option<OsString>) -> Result<PathBuf> {
    let absolute = |v: Option<OsString>| v.map(PathBuf::from).filter(|p| p.is_absolute());
    if let Some(xdg) = absolute(xdg_cache_home) {
        return Ok(xdg.join(CACHE_SUBDIR));
    }
    if let Some(home) = absolute(home) {
        return Ok(home.join(".cache").join(CACHE_SUBDIR));
    }
    Err(Error::NoCacheDir)
}

/// One embedded file: its name relative to the bundle's directory (`/`-separated) and its
/// contents.
pub type File = (&'static str, &'static [u8]);

/// A set of files built into the binary (see [`build::embed_dir`]).
#[derive(Debug, Clone, Copy)]
pub struct Bundle {
    name: &'static str,
    files: &'static [File],
}

/// What an existing bundle directory holds.
enum State {
    Missing,
    Intact,
    Stale,
}

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A name for a temporary sibling of `target` unique to this process and call.
fn sibling(parent: &Path, dir_name: &str, what: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.subsec_nanos())
        .unwrap_or(0);
    parent.join(format!(
        ".{dir_name}.{what}-{}-{n}-{nanos}",
        std::process::id()
    ))
}

impl Bundle {
    /// A bundle named `name` (the prefix of its directory name) of `files`.
    pub const fn new(name: &'static str, files: &'static [File]) -> Bundle {
        Bundle { name, files }
    }

    /// The bundle's name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The embedded files, as given to [`Bundle::new`].
    pub fn files(&self) -> &'static [File] {
        self.files
    }

    /// The contents of the file named `name`, if the bundle has it.
    pub fn get(&self, name: &str) -> Option<&'static [u8]> {
        self.files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, bytes)| *bytes)
    }

    /// The first 16 hex digits of a SHA-256 over the file names and contents (each name and
    /// each content preceded by its length as a little-endian `u64`, in table order).
    pub fn hash(&self) -> String {
        let mut h = Sha256::new();
        for (name, bytes) in self.files {
            h.update((name.len() as u64).to_le_bytes());
            h.update(name.as_bytes());
            h.update((bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        }
        h.finalize()[..8]
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// The name of the bundle's directory: `NAME-HASH` (see [`Bundle::hash`]).
    pub fn dir_name(&self) -> String {
        format!("{}-{}", self.name, self.hash())
    }

    /// The files written into [`cache_dir`]: see [`Bundle::materialise_in`].
    pub fn materialise(&self) -> Result<PathBuf> {
        self.materialise_in(&cache_dir()?)
    }

    /// The files written into `parent/NAME-HASH` (see [`Bundle::dir_name`]), and that
    /// directory. A directory already there is reused when every file in it has the embedded
    /// contents; otherwise it is replaced. The new directory is written under a temporary name
    /// and renamed into place, so other processes see either no directory or a complete one.
    /// `parent` is created (mode 0700) if needed.
    pub fn materialise_in(&self, parent: &Path) -> Result<PathBuf> {
        self.check_names()?;
        let dir_name = self.dir_name();
        let target = parent.join(&dir_name);
        // A few rounds: another process may be replacing a stale copy at the same time.
        for _ in 0..4 {
            match self.state(&target) {
                State::Intact => return Ok(target),
                State::Stale => {
                    let aside = sibling(parent, &dir_name, "stale");
                    match std::fs::rename(&target, &aside) {
                        Ok(()) => {
                            let _ = std::fs::remove_dir_all(&aside);
                        }
                        Err(e) if e.kind() == ErrorKind::NotFound => {}
                        Err(e) => return Err(io(&target)(e)),
                    }
                }
                State::Missing => {}
            }
            create_private_dir_all(parent)?;
            let tmp = sibling(parent, &dir_name, "tmp");
            if let Err(e) = self.write_into(&tmp) {
                let _ = std::fs::remove_dir_all(&tmp);
                return Err(e);
            }
            match std::fs::rename(&tmp, &target) {
                Ok(()) => return Ok(target),
                Err(e) => {
                    let _ = std::fs::remove_dir_all(&tmp);
                    // Lost a race: another process put its copy there first; check it.
                    if !target.exists() {
                        return Err(io(&target)(e));
                    }
                }
            }
        }
        Err(Error::Io {
            path: target,
            source: std::io::Error::other("kept being replaced while it was being unpacked"),
        })
    }

    fn check_names(&self) -> Result<()> {
        for (i, (name, _)) in self.files.iter().enumerate() {
            let bad = |reason| Error::BadName {
                bundle: self.name,
                name: name.to_string(),
                reason,
            };
            if name.is_empty() || name.contains('\0') || name.contains('\\') {
                return Err(bad("empty, or with a NUL or a backslash"));
            }
            let p = Path::new(name);
            if !p.components().all(|c| matches!(c, Component::Normal(_)))
                || name.split('/').any(|c| c.is_empty() || c == ".")
            {
                return Err(bad("not a plain relative path"));
            }
            if self.files[..i].iter().any(|(n, _)| n == name) {
                return Err(bad("listed twice"));
            }
        }
        Ok(())
    }

    fn state(&self, dir: &Path) -> State {
        if !dir.is_dir() {
            return if dir.exists() {
                State::Stale
            } else {
                State::Missing
            };
        }
        for (name, bytes) in self.files {
            match std::fs::read(dir.join(name)) {
                Ok(b) if b == *bytes => {}
                _ => return State::Stale,
            }
        }
        State::Intact
    }

    fn write_into(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir(dir).map_err(io(dir))?;
        for (name, bytes) in self.files {
            let path = dir.join(name);
            if let Some(p) = path.parent() {
                std::fs::create_dir_all(p).map_err(io(p))?;
            }
            std::fs::write(&path, bytes).map_err(io(&path))?;
        }
        Ok(())
    }
}

/// `create_dir_all` with mode 0700 for the directories it creates (the XDG specification's
/// mode for base directories).
fn create_private_dir_all(dir: &Path) -> Result<()> {
    let mut b = std::fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        b.mode(0o700);
    }
    b.create(dir).map_err(io(dir))
}

#[cfg(test)]
mod tests {
    use super::*;

    static FILES: &[File] = &[("x/a.txt", b"alpha"), ("b.bin", &[0, 1, 2])];
    static B: Bundle = Bundle::new("test", FILES);

    #[test]
    fn cache_dir_follows_xdg_then_home() {
        let s = |v: &str| Some(OsString::from(v));
        assert_eq!(
            cache_dir_from(s("/c"), s("/h")).unwrap(),
            Path::new("/c/grasp-stack")
        );
        assert_eq!(
            cache_dir_from(s("rel"), s("/h")).unwrap(),
            Path::new("/h/.cache/grasp-stack")
        );
        assert_eq!(
            cache_dir_from(s(""), s("/h")).unwrap(),
            Path::new("/h/.cache/grasp-stack")
        );
        assert!(matches!(
            cache_dir_from(None, s("")),
            Err(Error::NoCacheDir)
        ));
        assert!(matches!(cache_dir_from(None, None), Err(Error::NoCacheDir)));
    }

    #[test]
    fn the_hash_covers_names_and_contents() {
        static C: Bundle = Bundle::new("test", &[("x/a.txt", b"alphb"), ("b.bin", &[0, 1, 2])]);
        static D: Bundle = Bundle::new("test", &[("x/b.txt", b"alpha"), ("b.bin", &[0, 1, 2])]);
        static E: Bundle = Bundle::new("test", &[("ab", b""), ("", b"")]);
        static F: Bundle = Bundle::new("test", &[("a", b"b"), ("", b"")]);
        assert_eq!(B.hash().len(), 16);
        assert_eq!(B.hash(), Bundle::new("test", FILES).hash());
        assert_ne!(B.hash(), C.hash());
        assert_ne!(B.hash(), D.hash());
        assert_ne!(E.hash(), F.hash());
        assert!(B.dir_name().starts_with("test-"));
        assert_eq!(B.get("x/a.txt"), Some(&b"alpha"[..]));
        assert_eq!(B.get("nope"), None);
    }

    #[test]
    fn materialise_writes_reuses_and_repairs() {
        let cache = tempfile::tempdir().unwrap();
        let parent = cache.path().join("new/cache");
        let dir = B.materialise_in(&parent).unwrap();
        assert_eq!(dir, parent.join(B.dir_name()));
        assert_eq!(std::fs::read(dir.join("x/a.txt")).unwrap(), b"alpha");
        assert_eq!(std::fs::read(dir.join("b.bin")).unwrap(), [0, 1, 2]);
        // Reused as it is (an extra file stays).
        std::fs::write(dir.join("extra"), b"").unwrap();
        assert_eq!(B.materialise_in(&parent).unwrap(), dir);
        assert!(dir.join("extra").exists());
        // A changed or missing file: the copy is replaced.
        std::fs::write(dir.join("x/a.txt"), b"edited").unwrap();
        assert_eq!(B.materialise_in(&parent).unwrap(), dir);
        assert_eq!(std::fs::read(dir.join("x/a.txt")).unwrap(), b"alpha");
        assert!(!dir.join("extra").exists());
        std::fs::remove_file(dir.join("b.bin")).unwrap();
        B.materialise_in(&parent).unwrap();
        assert_eq!(std::fs::read(dir.join("b.bin")).unwrap(), [0, 1, 2]);
        // No temporary directories are left behind.
        let names: Vec<_> = std::fs::read_dir(&parent)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, [OsString::from(B.dir_name())]);
    }

    #[test]
    fn processes_starting_together_see_complete_trees() {
        let cache = tempfile::tempdir().unwrap();
        let parent = cache.path().to_path_buf();
        let threads: Vec<_> = (0..8)
            .map(|_| {
                let parent = parent.clone();
                std::thread::spawn(move || {
                    let dir = B.materialise_in(&parent).unwrap();
                    assert_eq!(std::fs::read(dir.join("x/a.txt")).unwrap(), b"alpha");
                    assert_eq!(std::fs::read(dir.join("b.bin")).unwrap(), [0, 1, 2]);
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        assert_eq!(std::fs::read_dir(&parent).unwrap().count(), 1);
    }

    #[test]
    fn bad_names_are_errors() {
        for name in ["", "/abs", "../up", "a/../b", "a//b", "./a", "a/", "a\\b"] {
            static EMPTY: &[u8] = b"";
            let files: &'static [File] =
                Box::leak(vec![(&*name.to_string().leak(), EMPTY)].into_boxed_slice());
            let b = Bundle::new("bad", files);
            let dir = tempfile::tempdir().unwrap();
            assert!(
                matches!(b.materialise_in(dir.path()), Err(Error::BadName { .. })),
                "{name:?}"
            );
        }
        static TWICE: Bundle = Bundle::new("twice", &[("a", b"1"), ("a", b"2")]);
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(
            TWICE.materialise_in(dir.path()),
            Err(Error::BadName { .. })
        ));
    }

    #[test]
    fn an_unwritable_cache_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, b"").unwrap();
        let e = B.materialise_in(&file.join("below")).unwrap_err();
        assert!(e.to_string().contains("file"), "{e}");
    }
}
