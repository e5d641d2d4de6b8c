//! The parameters of every plan: the distance map, scoring, validation and motion settings
//! ([`PlannerParams`], read from `planner.toml` by [`crate::config`]).

use crate::distance_map::DistanceMapParams;
use crate::rrt::RrtParams;
use crate::scoring::ScoringTable;
use crate::validation::ValidationParams;

/// Everything a plan needs to know besides the scene and task.
#[derive(Debug, Clone, Default)]
pub struct PlannerParams {
    /// The distance map.
    pub distance_map: DistanceMapParams,
    /// The scoring function.
    pub scoring: ScoringTable,
    /// Validation.
    pub validation: ValidationParams,
    /// Motion planning.
    pub motion: MotionParams,
}

/// Settings of the motion part of a plan.
#[derive(Debug, Clone)]
pub struct MotionParams {
    /// RRT-Connect settings.
    pub rrt: RrtParams,
    /// The pre-grasp pose backs the palm off along −P_d by this much, metres.
    pub pregrasp_distance: f64,
    /// How high the object is lifted (and lowered onto a place pose), metres.
    pub lift_height: f64,
    /// Clearance of a dropped object's lowest point above the container's rim, metres.
    pub drop_clearance: f64,
    /// Fraction of each joint's velocity limit the trajectories use.
    pub speed_scale: f64,
    /// Fraction of each joint's acceleration limit ([`robots::Robot::dof_accelerations`]) the
    /// trajectories use, in (0, 1].
    pub accel_scale: f64,
    /// Largest joint change between trajectory points, radians.
    pub max_joint_step: f64,
    /// Valid grasps tried before a pick fails.
    pub max_grasps: usize,
}

impl Default for MotionParams {
    fn default() -> Self {
        MotionParams {
            rrt: RrtParams::default(),
            pregrasp_distance: 0.06,
            lift_height: 0.06,
            drop_clearance: 0.04,
            speed_scale: 0.5,
            accel_scale: 0.5,
            max_joint_step: 0.05,
            max_grasps: 10,
        }
    }
}
