//! The executor: drives a kinematic HRP2 model along the planner's plans.
//!
//! The control loop and the `executor serve` process are the subject of a later issue; this
//! crate is the place they land in.
