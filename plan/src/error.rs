//! The one error type of the `plan` crate.
//!
//! A plan or trajectory that fails the check is not an error but a refusal with its reason
//! ([`crate::TrajectoryProblem`], [`crate::StartProblem`]); errors are for settings of the
//! check that have no meaning.

/// Everything that can go wrong in the `plan` crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A tolerance that is NaN, infinite or negative.
    #[error("{name} must be finite and not negative, got {value}")]
    Tolerance {
        /// Which tolerance ("start tolerance", "velocity tolerance", …).
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// `Result` with the crate's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
