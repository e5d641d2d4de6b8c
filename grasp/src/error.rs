//! The one error type of the `grasp` crate.
//!
//! Errors are reserved for input that cannot be given a meaning (NaN coordinates, a negative
//! friction coefficient, a damaged file). A contact set that merely fails to be force closure
//! (too few contacts, wrenches that do not span 6-D) is a *result*, not an error, so that a
//! precomputation over thousands of grasps never stops on one bad grasp.
use std::path::PathBuf;

/// Which model a hash in a grasp-set file belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HashedModel {
    /// The hand (manipulator) model.
    Hand,
    /// The object model.
    Object,
}

impl std::fmt::Display for HashedModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            HashedModel::Hand => "hand",
            HashedModel::Object => "object",
        })
    }
}

/// Everything that can go wrong in the `grasp` library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the robot and object models (unknown names, bad configurations, …).
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// An argument has no meaning (NaN, infinite, negative where a positive value is needed, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// Qhull failed on a wrench set that passed the rank check (should not happen; reported
    /// rather than hidden so that a numerical problem is seen).
    #[error("convex hull computation failed: {0}")]
    Hull(String),

    /// The LP solver of the independent force-closure check failed for a reason other than
    /// infeasibility.
    #[error("force-closure LP failed: {0}")]
    Lp(String),

    /// A file that is missing or cannot be read or written.
    #[error(transparent)]
    File(#[from] assets::FileError),

    /// The file does not start with the grasp-set magic bytes.
    #[error("{}: not a grasp-set file (first bytes {found:02x?})", path.display())]
    WrongMagic {
        /// The file concerned.
        path: PathBuf,
        /// The first bytes found (up to the magic's length).
        found: Vec<u8>,
    },

    /// The file is a grasp-set file of a format version this build cannot read.
    #[error("{}: unknown grasp-set format version {found} (this build reads version {supported})", path.display())]
    UnknownVersion {
        /// The file concerned.
        path: PathBuf,
        /// The version in the file.
        found: u32,
        /// The version this build reads and writes.
        supported: u32,
    },

    /// The file ends before the data it declares.
    #[error("{}: truncated at byte offset {offset}: {needed} more bytes needed, {available} available", path.display())]
    Truncated {
        /// The file concerned.
        path: PathBuf,
        /// Byte offset in the file at which data was missing.
        offset: u64,
        /// How many bytes the next item needed.
        needed: u64,
        /// How many bytes were left.
        available: u64,
    },

    /// The body's checksum does not match the one stored in the file.
    #[error("{}: corrupt: body checksum mismatch (stored {stored:08x}, computed {computed:08x})", path.display())]
    ChecksumMismatch {
        /// The file concerned.
        path: PathBuf,
        /// The CRC32 stored in the file.
        stored: u32,
        /// The CRC32 of the body as read.
        computed: u32,
    },

    /// The file is structurally damaged in a way the checksum did not catch (or was written
    /// with inconsistent data): bad UTF-8, a count that does not fit, trailing bytes, …
    #[error("{}: corrupt at byte offset {offset}: {reason}", path.display())]
    Corrupt {
        /// The file concerned.
        path: PathBuf,
        /// Byte offset in the file of the offending item.
        offset: u64,
        /// What is wrong.
        reason: String,
    },

    /// The file was computed for a different hand or object model.
    #[error("{}: {model} model hash mismatch: expected {expected}, file has {found}", path.display())]
    HashMismatch {
        /// The file concerned.
        path: PathBuf,
        /// Which model.
        model: HashedModel,
        /// The expected hash, hex.
        expected: String,
        /// The hash stored in the file, hex.
        found: String,
    },
}

/// `Result` with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// An I/O error on `path` as the crate's error ([`assets::FileError::new`]).
pub(crate) fn io_error(path: &std::path::Path, source: std::io::Error) -> Error {
    Error::File(assets::FileError::new(path, source))
}
