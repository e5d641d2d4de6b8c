//! The one error type of the `planner` command and process.

use std::path::PathBuf;

/// Everything that can go wrong in a `planner` command or in `planner serve`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the online planner (scoring, validation, motion, configuration, …).
    #[error(transparent)]
    Planner(#[from] planner::Error),

    /// From the grasp library (grasp-set files, precomputation).
    #[error(transparent)]
    Grasp(#[from] grasp::Error),

    /// From the scene library (scene files).
    #[error(transparent)]
    Scene(#[from] scene::Error),

    /// From drawing a picture.
    #[error(transparent)]
    Figures(#[from] figures::Error),

    /// From the robot and object models.
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// The key options of `planner serve`: no key and no --insecure, or a key file that
    /// cannot be read.
    #[error(transparent)]
    Auth(#[from] auth::Error),

    /// LCM could not be opened, subscribed to or published on.
    #[error("LCM: {0}")]
    Lcm(#[from] lcm::Error),

    /// A subscription's channel closed (the LCM handler thread ended).
    #[error("the LCM subscription closed")]
    SubscriptionClosed,

    /// A planning worker thread panicked (a bug: reported instead of taking the process down).
    #[error("the planning worker panicked: {0}")]
    WorkerPanicked(String),

    /// An argument or an input file has no meaning.
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// Reading or writing a file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// `Result` with the command's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
