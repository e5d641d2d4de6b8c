//! The crate's one error type.

use std::path::PathBuf;

/// Every failure of the `robots` crate: bad files, bad input values, unknown names and
/// unreachable poses.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A URDF file could not be parsed or describes an unsupported or inconsistent model.
    #[error("bad URDF {source_name}: {message}")]
    Urdf {
        /// File name or `<string>`.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A TOML configuration (robot config or allowed-collision list) is malformed.
    #[error("bad config {path}: {message}")]
    Config {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// No model of that name exists in the model directory.
    #[error("unknown model '{name}' (known models: {known})")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// Comma-separated known names.
        known: String,
    },
    /// A name (joint, link, chain, hand, preshape or pose) is not defined in the model.
    #[error("unknown {kind} '{name}' in model '{model}' (known: {known})")]
    UnknownName {
        /// What kind of name: "joint", "link", "chain", "hand", "preshape", "pose".
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The model.
        model: String,
        /// Comma-separated known names.
        known: String,
    },
    /// A joint vector has the wrong number of values.
    #[error("expected {expected} joint values, got {got}")]
    WrongLength {
        /// Number of actuated joints.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// A joint value is NaN or infinite.
    #[error("joint '{joint}' has a non-finite value {value}")]
    NotFinite {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
    /// A joint value is outside the joint's position limits.
    #[error("joint '{joint}' value {value} is outside its limits [{lower}, {upper}]")]
    OutOfLimits {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// Inverse kinematics found no solution.
    #[error("no IK solution for chain '{chain}': {reason}")]
    Unreachable {
        /// The chain.
        chain: String,
        /// Why: closest error reached, or which branch test failed.
        reason: String,
    },
    /// Malformed user input (JSON, pose, options).
    #[error("invalid input: {0}")]
    Input(String),
    /// Rendering or image writing failed.
    #[error("render failed: {0}")]
    Render(String),
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
