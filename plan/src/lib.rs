//! Plans and the one trajectory check of the grasp-planning stack.
//!
//! The planner builds a [`Plan`], its replay checks one, the executor runs one: all three use
//! these types, and the processes convert the `grasp.plan_t` message to and from them at their
//! edges (this crate knows no messages).
//! - [`plan`](mod@plan): [`Plan`], [`Step`] (a label and an [`Action`]), [`Trajectory`];
//! - [`check`]: the trajectory check with its [`Tolerances`] as parameters
//!   ([`check_motion`], [`check_trajectory`], [`StartCheck`]), whose refusals
//!   ([`TrajectoryProblem`], [`StartProblem`]) say why in words;
//! - [`error`]: the crate's one error type (tolerances without a meaning).

#![warn(missing_docs)]

pub mod check;
pub mod error;
pub mod plan;

pub use check::{
    check_motion, check_trajectory, JointLimits, Joints, StartCheck, StartProblem, Tolerances,
    TrajectoryProblem,
};
pub use error::{Error, Result};
pub use plan::{Action, Kind, Plan, Step, StepRef, Trajectory};
