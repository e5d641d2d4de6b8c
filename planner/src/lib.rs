//! The grasp planner of "Grasp Planning in Complex Scenes" (Berenson et al., 2007).
//!
//! The grasp core (force-closure grasp sets, the scoring function, validation and the
//! bidirectional RRT) and the `planner serve` process are the subject of later issues; this
//! crate is the place they land in.
