//! The project's pictures and tables, drawn without system fonts (a bundled DejaVu Sans).
//!
//! - [`render`]: a grasp set on its object (the paper's Fig. 4), the distance map and the
//!   scores over a grasp set (Fig. 6, 7), a plan's key frames.
//! - [`plot`]: colour bars, box plots (Fig. 9) and the font.
//! - [`benchmark`]: the benchmark's Markdown table and box plots.
//! - [`error`]: the crate's one error type.

#![warn(missing_docs)]

pub mod benchmark;
pub mod error;
pub mod plot;
pub mod render;

pub use error::{Error, Result};
