//! Task plans: what the planner answers a task with.
//!
//! A [`TaskPlan`] is what the planner answers a [`crate::task::Task`] with: the steps the executor runs ([`plan::Step`]), the grasp chosen and the
//! time each stage took. The kinds of task have a module each: [`crate::pick`] (pick and
//! drop into a container, pick and place), [`crate::hand_over`] (the paper's regrasp), and
//! [`plan_go_to`] here (a chain to a named pose); [`crate::ranking`] scores a grasp set and
//! [`crate::motion`] holds the motion primitives they share.

use std::time::Instant;

use robots::{Pose, Robot};

use crate::collision_world::CollisionWorld;
use crate::motion::{connect, timed};
use crate::params::PlannerParams;
use crate::Result;
use plan::{Action, Step};
use scene::scene::{BodyKind, Scene};

/// Where a picked object goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// Dropped into this container body of the scene, from above its opening.
    Drop {
        /// The container's name in the scene.
        container: String,
    },
    /// Set down at this pose (world frame).
    Place {
        /// The object's pose once placed.
        pose: Pose,
    },
}

/// Seconds spent in each stage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// The distance map.
    pub distance_map: f64,
    /// Scoring and sorting.
    pub scoring: f64,
    /// Validation until the first valid grasp (of the one planned).
    pub validation: f64,
    /// The approach path (RRT-Connect and smoothing) of the chosen grasp.
    pub approach: f64,
    /// Everything, start to end.
    pub total: f64,
}

/// One hand's use in a task: the hand, the chain that moves it, its grasp set for the object.
#[derive(Debug, Clone, Copy)]
pub struct HandUse<'a> {
    /// The hand.
    pub hand: &'a str,
    /// The chain that moves it to and from the table (`None`: the hand's own).
    pub chain: Option<&'a str>,
    /// The hand's grasp set for the object.
    pub set: &'a grasp::GraspSet,
}

/// What the chosen grasp was.
#[derive(Debug, Clone, PartialEq)]
pub struct ChosenGrasp {
    /// The hand whose grasp it is (the one that picks the object).
    pub hand: String,
    /// Index of the grasp in its set.
    pub index: usize,
    /// Its position in the ranking, 1 = best (in the merged ranking of every hand when the
    /// planner chose the hand).
    pub rank: usize,
    /// Grasps validated until it (it included).
    pub tested: usize,
    /// Valid grasps whose plan failed before it.
    pub failed_plans: usize,
}

/// A task's plan.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPlan {
    /// The steps, in order.
    pub steps: Vec<Step>,
    /// The grasp used (pick tasks).
    pub grasp: Option<ChosenGrasp>,
    /// The robot's configuration at the end.
    pub final_q: Vec<f64>,
    /// Stage times.
    pub times: StageTimes,
}

/// Plans a move of `chain`'s joints from `start` to the named pose (e.g. "home"), among the
/// scene's bodies (none held).
pub fn plan_go_to(
    robot: &Robot,
    scene: &Scene,
    chain: &str,
    start: &[f64],
    pose_name: &str,
    params: &PlannerParams,
) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let mut goal = start.to_vec();
    let named = robot.named_pose(pose_name)?;
    let dofs = robot.chain(chain)?.dofs.clone();
    for &d in &dofs {
        goal[d] = named[d];
    }
    let planning = all_obstacles(scene)?;
    let world = CollisionWorld::new(robot, &planning);
    let (motion, _) = connect(&world, &dofs, start, &goal, &params.motion.rrt)?;
    Ok(TaskPlan {
        steps: vec![Step::new(
            format!("go to {pose_name}"),
            Action::Move(timed(robot, &motion, &params.motion)?),
        )],
        grasp: None,
        final_q: goal,
        times: StageTimes {
            total: t0.elapsed().as_secs_f64(),
            ..StageTimes::default()
        },
    })
}

/// Every body of the scene but the robot base, robot frame.
pub(crate) fn all_obstacles(scene: &Scene) -> Result<robots::Environment> {
    let base = scene.robot_base()?.inverse();
    let mut bodies = Vec::new();
    for b in &scene.bodies {
        if b.kind == BodyKind::RobotBase {
            continue;
        }
        bodies.push(robots::load_object(&b.model)?.body(&b.name, base * b.pose()?));
    }
    Ok(robots::Environment::from_bodies(bodies)?)
}
