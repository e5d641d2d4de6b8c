//! The sim bridge: it stands in for the motion-capture system and the world around the robot.
//!
//! - [`mocap`]: the simulated world of a scenario (a scene file in the planner's TOML format,
//!   [`scene::Scene`]): robot states move the robot; a body the hands hold moves with them by
//!   the stack's one rule, [`scene::object_follow::FollowedObject`] (it keeps its pose
//!   relative to the palm of the first hand that took it, and passes to the next holder when
//!   that hand lets go); only target objects can be held (a claimed hold of an unknown name
//!   or of a fixed body is refused and reported, and the rest of the state applies); a
//!   released body falls straight down under gravity onto the first resting body below it
//!   (table top, the trash can's floor) or the floor at z = 0. Frames carry seeded Gaussian
//!   noise on the positions and seeded dropped frames.
//! - [`fall`]: how far a body can fall (a shape cast straight down; ray casts as fallback).
//! - [`replay`]: when each event of a recording is sent again, for a speed factor and looping.
//!
//! The library has no LCM in it; the `sim_bridge` process binds it to `MOCAP_SCENE` and
//! `ROBOT_STATE`:
//!
//! ```text
//! sim_bridge play SCENARIO [--rate 100] [--noise 0.0] [--drop 0.0] [--seed 0] [--duration S]
//!                          [--key-file FILE | --insecure]
//! sim_bridge replay LOG [--speed 1.0] [--loop] [--channel MOCAP_SCENE] [--key-file FILE | --insecure]
//! ```
//!
//! ```
//! use sim_bridge::mocap::{Mocap, MocapOptions, RobotStateInput, SimWorld, WorldOptions};
//! # let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/scenes");
//! let mut world = SimWorld::from_scene_file(&scenes.join("trash_can.toml"), WorldOptions::default())?;
//! // The right hand takes object 1, then the elbow bends: object 1 follows the palm.
//! let state = |elbow: f64, held: &str| RobotStateInput {
//!     joint_names: vec!["r_elbow".into()],
//!     positions: vec![elbow],
//!     hand_names: vec!["right".into()],
//!     held_objects: vec![held.into()],
//!     ..Default::default()
//! };
//! world.apply_robot_state(&state(-0.6, "object1"))?;
//! world.apply_robot_state(&state(-0.9, "object1"))?;
//! // Released: it falls, and lands within a few seconds.
//! world.apply_robot_state(&state(-0.9, ""))?;
//! while world.is_falling() {
//!     world.step(0.01)?;
//! }
//! let mocap = Mocap::new(MocapOptions { noise_std: 0.001, seed: 1, ..Default::default() })?;
//! let frame = mocap.capture(&world, 0).expect("no drops by default");
//! assert_eq!(frame.bodies.len(), world.bodies().len());
//! # Ok::<(), sim_bridge::Error>(())
//! ```

#![deny(missing_docs)]

pub mod error;
pub mod fall;
pub mod mocap;
pub mod replay;

pub use error::{Error, Result};
