//! The one error type of the `scene` crate.
//!
//! Errors are reserved for input that cannot be given a meaning: a scene file that cannot be
//! read or parsed, a pose that is not finite or not a rotation, a body the scene does not have.

/// Everything that can go wrong in the `scene` library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the robot and object models (unknown names, bad configurations, …).
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// An argument has no meaning (NaN, infinite, negative where a positive value is needed, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// A file that is missing or cannot be read or written.
    #[error(transparent)]
    File(#[from] assets::FileError),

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

/// An I/O error on `path` as the crate's error ([`assets::FileError::new`]).
pub(crate) fn io_error(path: &std::path::Path, source: std::io::Error) -> Error {
    Error::File(assets::FileError::new(path, source))
}
