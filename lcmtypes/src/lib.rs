//! The message contract of the grasp-planning stack.
//!
//! The types are generated at build time from the `.lcm` files in `lcmtypes/lcm/` (LCM
//! package `grasp`) by the project's generator (`lcmgen`); those files are the contract, and
//! `lcm-gen` turns the same files into Java (for `lcm-spy`) and Python. Every type implements
//! [`lcm::Message`] and serde, with its fields under their `.lcm` names.
//!
//! ```
//! use lcm::Message;
//! use lcmtypes::grasp::Pose;
//!
//! let pose = Pose { position: [0.4, 0.0, 0.8], orientation: [1.0, 0.0, 0.0, 0.0] };
//! let bytes = pose.encode().unwrap();
//! assert_eq!(Pose::decode(&bytes).unwrap(), pose);
//! ```

include!(concat!(env!("OUT_DIR"), "/lcmtypes.rs"));

pub mod channels;
pub mod plan_message;
