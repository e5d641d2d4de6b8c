//! The simulation bridge: plays motion-capture scene frames in place of real hardware.
//!
//! `sim_bridge play` and `sim_bridge replay` are the subject of a later issue; this crate is
//! the place they land in.
