//! The one error type of the `scene` crate.
//!
//! Errors are reserved for input that cannot be given a meaning: a scene file that cannot be
//! read or parsed, a pose that is not finite or not a rotation, a body the scene does not have.

use std::path::PathBuf;

/// Everything that can go wrong in the `scene` library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the robot and object models (unknown names, bad configurations, …).
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// An argument has no meaning (NaN, infinite, negative where a positive value is needed, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// A file the planner reads (a grasp set, a scene) does not exist.
    #[error("file not found: {}", path.display())]
    FileMissing {
        /// The path that was looked for.
        path: PathBuf,
    },

    /// Reading or writing a file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// A name the scene or the task refers to is not in the scene.
    #[error("unknown object '{name}' (the scene has: {known})")]
    UnknownObject {
        /// The name asked for.
        name: String,
        /// The bodies the scene has.
        known: String,
    },
}

/// `Result` with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// An I/O error on `path`: [`Error::FileMissing`] when the file does not exist, else
/// [`Error::Io`].
pub(crate) fn io_error(path: &std::path::Path, source: std::io::Error) -> Error {
    if source.kind() == std::io::ErrorKind::NotFound {
        Error::FileMissing {
            path: path.to_path_buf(),
        }
    } else {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
