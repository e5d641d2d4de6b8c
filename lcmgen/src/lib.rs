//! `lcmgen`: this project's Rust generator for LCM type definitions.
//!
//! LCM (Lightweight Communications and Marshalling) ships `lcm-gen` for C, C++, Java, Python,
//! Lua and C#, but not for Rust. This crate reads the same `.lcm` language, checks it the way
//! `lcm-gen` does, computes every type's fingerprint with `lcm-gen`'s algorithm, and writes Rust
//! source for the types (structs, constants, encode, decode, fingerprint, serde). The wire
//! format it targets is LCM's: see the `lcm` crate.
//!
//! ```
//! let set = lcmgen::TypeSet::parse_sources(&[(
//!     "pose_t.lcm".to_string(),
//!     "package geo; struct pose_t { double position[3]; double orientation[4]; }".to_string(),
//! )])
//! .unwrap();
//! let pose = set.get("geo.pose_t").unwrap();
//! assert_eq!(set.fingerprint(pose), 0x993f6a8bc31b3367);
//! let rust = lcmgen::rust::generate(&set, &lcmgen::rust::Options::default()).unwrap();
//! assert!(rust.contains("pub struct Pose"));
//! ```

pub mod ast;
pub mod build;
pub mod error;
pub mod fingerprint;
pub mod parse;
pub mod rust;
pub mod typeset;

pub use ast::{Constant, Dimension, EnumDef, Member, Primitive, StructDef, TypeDef, TypeRef};
pub use error::Error;
pub use typeset::TypeSet;
