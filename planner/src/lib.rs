//! The grasp planner of "Grasp Planning in Complex Scenes" (Berenson et al., 2007).
//!
//! Everything here is free of LCM; the `planner` binary is the thin process around it.
//!
//! Offline (paper sections II-A..C):
//! - [`force_closure`]: the ε force-closure quality of a set of contacts (friction cones,
//!   6-D wrench hull by Qhull) and an independent LP force-closure test.
//! - [`grasp_set`]: the versioned, checksummed binary grasp-set file and a cache directory
//!   keyed by hand, object and parameter hashes.
//! - [`grasp_policy`]: the paper's grasping policy (Fig. 3): palm at P_t along P_d, rolled by
//!   P_r, in preshape P_p, backed out of collision, fingers closed until contact.
//! - [`precompute`]: N·R·M candidates from ray-grid surface samples, run through the policy
//!   in parallel, scored by [`force_closure`], kept in a [`GraspSet`]; and the centre-approach
//!   policy of the paper's reference [1] for comparison.
//! - [`render`]: Fig. 4-style pictures of a grasp set.
//!
//! Online (sections II-D, II-E, III, IV-A):
//! - [`scene`], [`scene_generator`]: scene files and the paper's random scenes.
//! - [`distance_map`] and [`scoring`]: the cone distance map of equation 2 and
//!   G = exp(c1·G_q)·exp(c2·G_b)·exp(c3·G_e) over a grasp set.
//! - [`validation`]: the grasping policy in the scene, IK, collisions; [`world`]: the collision
//!   world (obstacles, the target, a held object).
//! - [`rrt`]: seeded RRT-Connect with shortcut smoothing; [`task_plan`]: complete pick and
//!   hand-over plans; [`plan_replay`]: a plan replayed and checked with the `robots` crate's
//!   collision queries, as the executor and the sim bridge run it.
//! - [`benchmark`], [`plot`]: the paper's naive-vs-scored benchmark and its Fig. 9 box plots.
//! - [`config`]: the planner's TOML configuration.
//! - [`error`]: the crate's one error type.
//!
//! Conventions and the file layout are documented in `docs/force-closure.md`.

#![warn(missing_docs)]

pub mod benchmark;
pub mod config;
pub mod distance_map;
pub mod error;
pub mod force_closure;
pub mod grasp_policy;
pub mod grasp_set;
pub mod object_follow;
pub mod plan_replay;
pub mod plot;
pub mod precompute;
pub mod render;
pub mod rrt;
pub mod scene;
pub mod scene_generator;
pub mod scoring;
pub mod task_plan;
pub mod validation;
pub mod world;

pub use error::{Error, ModelKind, Result};
pub use force_closure::{
    contact_wrenches, epsilon_of_wrenches, force_closure_quality, lp_force_closure,
    max_distance_from, wrench_rank, Contact, ForceClosureParams, ForceClosureQuality,
    LpForceClosure, Wrench,
};
pub use grasp_set::{
    hash_bytes, Grasp, GraspCache, GraspCacheKey, GraspContact, GraspSet, GraspSetHeader,
    SamplingParams,
};
