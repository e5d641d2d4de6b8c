//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in the sim bridge: a scenario that does not load, an option
/// out of range, a robot state that cannot be applied, a log with nothing to replay, a key
/// that cannot be read, LCM.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario file does not parse or check (from the planner's scene reader).
    #[error("scenario: {0}")]
    Scene(#[from] scene::Error),

    /// A model of the scenario does not load, or a kinematics query failed.
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// An option or argument has no meaning (a rate of zero, a negative noise, NaN, ...).
    #[error("invalid option: {0}")]
    InvalidOption(String),

    /// A robot state names a joint the robot does not have (or one that is not actuated).
    #[error("robot state: unknown joint '{name}' (actuated joints of {robot}: {known})")]
    UnknownJoint {
        /// The name in the state.
        name: String,
        /// The robot model.
        robot: String,
        /// The robot's actuated joints, comma-separated.
        known: String,
    },

    /// A robot state has a NaN or infinite joint position.
    #[error("robot state: joint '{joint}' has the non-finite position {value}")]
    NotFinite {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },

    /// A robot state whose arrays do not match (names vs positions, hands vs held objects).
    #[error("robot state: {0}")]
    Inconsistent(String),

    /// A robot state names a hand the robot does not have.
    #[error("robot state: unknown hand '{name}' (hands of {robot}: {known})")]
    UnknownHand {
        /// The name in the state.
        name: String,
        /// The robot model.
        robot: String,
        /// The robot's hands, comma-separated.
        known: String,
    },

    /// A robot state of another robot than the scenario's robot base.
    #[error("robot state of robot '{got}', but the scenario's robot is '{expected}'")]
    WrongRobot {
        /// The scenario's robot model.
        expected: String,
        /// The `robot` field of the state.
        got: String,
    },

    /// A robot state arrived but the scenario has no robot base to apply it to.
    #[error("robot state: the scenario has no robot base")]
    NoRobot,

    /// A name given on the command line or in code is not a body of the scenario.
    #[error("no body named '{0}' in the scenario")]
    UnknownBody(String),

    /// A log holds no event to replay.
    #[error("{}: no events on {channels} to replay", path.display())]
    NothingToReplay {
        /// The log file.
        path: PathBuf,
        /// The channels asked for, comma-separated.
        channels: String,
    },

    /// The key options: no key and no `--insecure`, or a key file that cannot be read.
    #[error(transparent)]
    Key(#[from] auth::Error),

    /// From LCM: opening, publishing, subscribing, or reading a log file.
    #[error(transparent)]
    Lcm(#[from] lcm::Error),
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
