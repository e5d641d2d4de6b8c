//! The one error type of the `executor` crate.
//!
//! Errors are reserved for what stops the executor from starting or running: a robot model that
//! cannot be loaded, a start pose outside the joint limits, settings without a meaning, LCM that
//! cannot be opened. A plan that is refused is not an error but a result with its reason
//! ([`crate::plan_check::Rejection`]), so that no message can stop the process.

/// Everything that can go wrong in the executor library and process.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the robot models (unknown robot, unknown pose, bad model files).
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// A setting or argument without a meaning (a zero rate, a NaN tolerance, a start
    /// configuration of the wrong length or outside the limits, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),

    /// From the LCM transport (the process only; the library does not talk LCM).
    #[error(transparent)]
    Lcm(#[from] lcm::Error),

    /// A thread of the process could not be started or ended abnormally.
    #[error("thread {name}: {what}")]
    Thread {
        /// The thread's name.
        name: &'static str,
        /// What happened.
        what: String,
    },
}

/// `Result` with the crate's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
