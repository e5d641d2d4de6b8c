//! Robot and object models, kinematics and collision for the grasp-planning stack.
//!
//! * [`Model`]: a kinematic tree loaded from URDF (urdf-rs), with joint limits and mimic joints.
//! * Forward kinematics of every link ([`Model::fk`]) and geometric Jacobians
//!   ([`Model::jacobian`], [`Model::chain_jacobian`]).
//! * Inverse kinematics ([`ik`]): damped least squares with limits and seeded restarts for any
//!   chain, and the closed-form Puma 560 solver ([`puma_ik`]) with all eight branches.
//! * Collision ([`collision`]): link shapes placed by FK, an [`Environment`] of bodies behind a
//!   bounding-volume hierarchy, self-collision with an allowed-collision list ([`acl`]), hand
//!   contacts, distances and ray casts (parry3d-f64).
//! * [`Robot`]: a model with its TOML configuration (chains, hands, preshapes, poses), and
//!   [`ObjectModel`] for scene objects; both located through [`models_dir`].
//!
//! The project's pose type is [`Pose`] (`nalgebra::Isometry3<f64>`).
//!
//! ```
//! use robots::{load_object, load_robot, Environment, IkOptions, Pose};
//!
//! let hrp2 = load_robot("hrp2")?;
//! let q = hrp2.named_pose("home")?; // one value per actuated joint
//! let poses = hrp2.fk(&q)?; // indexed like hrp2.model.links
//! assert_eq!(poses.len(), hrp2.model.links.len());
//! let palm = hrp2.palm_pose("right", &q)?;
//! let sols = hrp2.ik_palm("right", &palm, &q, &IkOptions::default())?;
//! assert!(sols[0].position_error < 1e-3);
//! assert!(hrp2.self_collisions(&q)?.is_empty());
//! let table = load_object("table")?;
//! let mut env = Environment::new();
//! env.add("table", table.shape.clone(), Pose::translation(0.75, 0.0, 0.0))?;
//! assert!(!hrp2.in_collision(&q, &env)?);
//! # Ok::<(), robots::Error>(())
//! ```

#![deny(missing_docs)]

pub mod acl;
pub mod collision;
pub mod config;
pub mod error;
pub mod hand;
pub mod ik;
pub mod json;
pub mod kinematics;
pub mod mesh;
pub mod model;
pub mod objects;
pub mod puma_ik;
pub mod registry;
pub mod render;
pub mod robot;

pub use acl::{AllowedCollisions, AllowedPair, AllowedReason};
pub use collision::{
    contact_points, penetration_depth, Body, CollisionModel, Contact, Environment, RayHit,
    GRAZE_TOLERANCE,
};
pub use config::{ChainConfig, HandConfig, LimitsConfig, RobotConfig, DEFAULT_ACCELERATION};
pub use error::{Error, Result};
pub use hand::Hand;
pub use ik::{IkMode, IkOptions, IkSolution};
pub use kinematics::Chain;
pub use model::{Geometry, GeometryShape, Joint, JointKind, Limits, Link, Mimic, Model};
pub use objects::{ObjectModel, SurfacePoint};
pub use registry::{list_models, load_object, load_robot, models_dir, ModelEntry, ModelKind};
pub use robot::Robot;

/// The project's one pose type: a rigid transform (rotation + translation) in metres.
pub type Pose = nalgebra::Isometry3<f64>;

/// Re-export of the math crate so that users get the same nalgebra version.
pub use nalgebra;
/// Re-export of the collision crate so that users get the same parry version.
pub use parry3d_f64;
