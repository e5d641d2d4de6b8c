//! The online grasp planner of "Grasp Planning in Complex Scenes" (Berenson et al., 2007,
//! sections II-D, II-E, III and IV): given a scene, a robot state and a precomputed grasp set
//! (the [`grasp`] crate), it ranks the grasps, validates them in rank order and plans the motion.
//!
//! Everything here is free of LCM and of any command line; the `planner` binary
//! (`planner_cli`) is the thin process around it.
//!
//! - [`distance_map`] and [`scoring`]: the cone distance map of equation 2 and
//!   G = exp(c1·G_q)·exp(c2·G_b)·exp(c3·G_e) over a grasp set.
//! - [`validation`]: the grasping policy in the scene, IK, collisions; [`collision_world`]: the
//!   collision world (obstacles, the target, a held object).
//! - [`rrt`]: seeded RRT-Connect with shortcut smoothing; [`task_plan`]: complete pick and
//!   hand-over plans; [`plan_replay`]: a plan replayed and checked with the `robots` crate's
//!   collision queries, as the executor and the sim bridge run it.
//! - [`benchmark`]: the paper's naive-vs-scored benchmark (its tables and box plots are drawn
//!   by the `figures` crate).
//! - [`config`]: the planner's TOML configuration.
//! - [`error`]: the crate's one error type.

#![warn(missing_docs)]

pub mod benchmark;
pub mod collision_world;
pub mod config;
pub mod distance_map;
pub mod error;
pub mod hand_over;
pub mod lifecycle;
pub mod motion;
pub mod params;
pub mod pick;
pub mod plan_replay;
pub mod ranking;
pub mod rrt;
pub mod scoring;
pub mod task;
pub mod task_plan;
pub mod validation;

pub use error::{Error, Result};
