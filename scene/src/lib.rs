//! Scenes of "Grasp Planning in Complex Scenes" (Berenson et al., 2007): what stands where.
//!
//! - [`scene`]: scene files (TOML): the robot's base, target objects, obstacles, the table,
//!   containers, an optional place target; [`PlanningScene`], a scene
//!   turned into collision shapes around one target.
//! - [`scene_generator`]: the paper's random benchmark scenes (section IV-A).
//! - [`object_follow`]: how an object moves with the hands that hold it, the one rule of the
//!   stack (the planner's plan replay, the pictures of a plan and the sim bridge use it).
//! - `message` (feature `messages`): a `grasp.mocap_scene_t` message as a scene.
//! - [`plausibility`]: whether a scene is physically plausible (finite poses within the
//!   workspace, one robot base, every target object resting on a support or held), a pure
//!   check before planning.
//! - [`error`]: the crate's one error type.

#![warn(missing_docs)]

pub mod error;
#[cfg(feature = "messages")]
pub mod message;
pub mod object_follow;
pub mod plausibility;
pub mod scene;
pub mod scene_generator;

pub use error::{Error, Result};
pub use scene::{BodyKind, PlaceTarget, PlanningScene, Scene, SceneBody};
