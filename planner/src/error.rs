//! The one error type of the `planner` crate.
//!
//! Errors are reserved for input that cannot be given a meaning (NaN, unknown names, a damaged
//! file) and for tasks that cannot be done (no valid grasp, an unreachable pose, a motion the
//! RRT does not find); the grasp and scene libraries' errors pass through unchanged.

use std::path::PathBuf;

/// Everything that can go wrong in the `planner` library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the grasp library (force closure, grasp-set files, precomputation).
    #[error(transparent)]
    Grasp(#[from] grasp::Error),

    /// From the scene library (scene files, random scenes, held objects).
    #[error(transparent)]
    Scene(#[from] scene::Error),

    /// From the robot and object models (unknown names, bad configurations, …).
    #[error(transparent)]
    Robot(#[from] robots::Error),

    /// An argument has no meaning (NaN, infinite, negative where a positive value is needed, …).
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

    /// The motion planner's start configuration is invalid.
    #[error("motion planning: the start configuration is invalid: {0}")]
    StartInvalid(String),

    /// The motion planner's goal configuration is invalid.
    #[error("motion planning: the goal configuration is invalid: {0}")]
    GoalInvalid(String),

    /// The motion planner found no path within its budget.
    #[error(
        "motion planning: no path within the budget ({iterations} iterations, {seconds:.3} s)"
    )]
    PlanningBudgetSpent {
        /// Iterations run.
        iterations: usize,
        /// Seconds spent.
        seconds: f64,
    },

    /// The motion planner was still searching when its wall-clock safety deadline
    /// (`motion.safety_deadline_s`) passed. Budgets that decide a plan count iterations; this
    /// one only stops a runaway search, and fails the task instead of letting the machine's
    /// load pick another grasp.
    #[error(
        "planning took longer than the safety deadline of {deadline_s} s \
         (motion.safety_deadline_s; one RRT-Connect search, stopped after {iterations} \
         iterations): the task fails rather than try another grasp"
    )]
    PlanningDeadline {
        /// The deadline, seconds.
        deadline_s: f64,
        /// Iterations run when it passed.
        iterations: usize,
    },

    /// No grasp of the set is valid in the scene, or none of the valid ones could be planned.
    #[error("no valid grasp: {0}")]
    NoValidGrasp(String),

    /// A pose the task needs cannot be reached by the arm.
    #[error("unreachable: {0}")]
    Unreachable(String),
}

/// `Result` with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
