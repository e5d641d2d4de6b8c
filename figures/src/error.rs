//! The one error type of the `figures` crate.

use std::path::PathBuf;

/// Everything that can go wrong while drawing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the robot and object models.
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// From the planner library (a plan or scene that cannot be replayed for its key frames).
    #[error(transparent)]
    Planner(#[from] planner::Error),

    /// From the scene library.
    #[error(transparent)]
    Scene(#[from] scene::Error),

    /// An argument has no meaning (NaN, a value a log axis cannot show, an unknown format, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// Drawing a plot failed.
    #[error("drawing {}: {reason}", path.display())]
    Plot {
        /// The file being drawn.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// `Result` with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
