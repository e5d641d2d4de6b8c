//! Task plans: what the planner answers a task with, and the parameters of every kind of plan.
//!
//! A [`Task`] is what the planner is asked ([`Task::plan`] plans it, for `planner serve` and
//! `planner plan` alike); a [`TaskPlan`] is the steps the executor runs ([`plan::Step`]), the grasp chosen and the
//! time each stage took. The kinds of task have a module each: [`crate::pick`] (pick and
//! drop into a container, pick and place), [`crate::hand_over`] (the paper's regrasp), and
//! [`plan_go_to`] here (a chain to a named pose); [`crate::ranking`] scores a grasp set and
//! [`crate::motion`] holds the motion primitives they share.

use std::time::Instant;

use robots::{Pose, Robot};

use crate::collision_world::CollisionWorld;
use crate::config::Config;
use crate::distance_map::DistanceMapParams;
use crate::hand_over::{plan_hand_over, HandOverTask, HandUse};
use crate::motion::{connect, timed, MotionParams};
use crate::pick::{plan_pick, PickTask};
use crate::scoring::ScoringTable;
use crate::validation::ValidationParams;
use crate::{Error, Result};
use grasp::GraspSet;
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

/// What the chosen grasp was.
#[derive(Debug, Clone, PartialEq)]
pub struct ChosenGrasp {
    /// Index of the grasp in its set.
    pub index: usize,
    /// Its position in the ranking, 1 = best.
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

/// What a task asks for besides the object and the hand.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    /// Move the hand's chain to a named pose of the robot.
    GoTo {
        /// The pose's name (`robots info ROBOT` lists them).
        pose: String,
    },
    /// Pick the object with the hand and take it to the destination.
    Pick(Destination),
    /// Pick the object with the hand, hand it over to `to_hand` in front of the chest, which
    /// takes it to the destination (the paper's regrasp).
    HandOver {
        /// The hand that takes the object over; `None`: the robot's first other hand.
        to_hand: Option<String>,
        /// The chain moving it; `None`: the configuration's, else the hand's own.
        to_chain: Option<String>,
        /// Where the taking hand puts the object.
        destination: Destination,
    },
}

/// A task as the planner receives it, from a `TASK_REQUEST` (`planner serve`) or from the
/// command line (`planner plan`): both build one and call [`Task::plan`], so that a task
/// means the same thing whichever way it comes.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The object (a body of the scene).
    pub object: String,
    /// The hand; `None`: the robot's first hand.
    pub hand: Option<String>,
    /// The chain moving it; `None`: the configuration's, else the hand's own.
    pub chain: Option<String>,
    /// What to do.
    pub goal: Goal,
}

/// The hand named, checked, else the robot's first: the default hand of every task and
/// command.
///
/// # Errors
///
/// An unknown hand, or a robot without hands.
pub fn hand_or_first(robot: &Robot, hand: Option<&str>) -> Result<String> {
    match hand {
        Some(h) => Ok(robot.hand(h)?.name.clone()),
        None => robot
            .hands
            .first()
            .map(|h| h.name.clone())
            .ok_or_else(|| Error::InvalidInput("the robot has no hand".into())),
    }
}

/// Grasp sets by (hand, object model).
pub type GraspSets = std::collections::BTreeMap<(String, String), GraspSet>;

impl Task {
    /// The hand that acts first: the one named, else the robot's first.
    ///
    /// # Errors
    ///
    /// An unknown hand, or a robot without hands.
    pub fn hand(&self, robot: &Robot) -> Result<String> {
        hand_or_first(robot, self.hand.as_deref())
    }

    /// The hand that takes the object over (hand-overs only): the one named, else the robot's
    /// first hand other than [`Task::hand`].
    ///
    /// # Errors
    ///
    /// An unknown hand, or a robot with one hand.
    pub fn to_hand(&self, robot: &Robot) -> Result<Option<String>> {
        let Goal::HandOver { to_hand, .. } = &self.goal else {
            return Ok(None);
        };
        let hand = self.hand(robot)?;
        Ok(Some(match to_hand {
            Some(h) => robot.hand(h)?.name.clone(),
            None => robot
                .hands
                .iter()
                .find(|h| h.name != hand)
                .map(|h| h.name.clone())
                .ok_or_else(|| {
                    Error::InvalidInput("a hand-over needs a robot with two hands".into())
                })?,
        }))
    }

    /// The grasp sets the task needs, as (hand, object model): none for a go-to, the hand's for
    /// a pick, both hands' for a hand-over.
    ///
    /// # Errors
    ///
    /// An unknown hand or object.
    pub fn grasp_sets_needed(&self, robot: &Robot, scene: &Scene) -> Result<Vec<(String, String)>> {
        if matches!(self.goal, Goal::GoTo { .. }) {
            return Ok(Vec::new());
        }
        let model = scene.body(&self.object)?.model.clone();
        let mut needed = vec![(self.hand(robot)?, model.clone())];
        if let Some(to) = self.to_hand(robot)? {
            needed.push((to, model));
        }
        Ok(needed)
    }

    /// Plans the task in `scene` from the robot's configuration `start`, with the grasp sets
    /// `sets` (at least [`Task::grasp_sets_needed`]) and the configuration `cfg`.
    ///
    /// # Errors
    ///
    /// Unknown names, a missing grasp set, and whatever the planner of the goal
    /// ([`plan_go_to`], [`plan_pick`](crate::pick::plan_pick),
    /// [`plan_hand_over`](crate::hand_over::plan_hand_over)) returns.
    pub fn plan(
        &self,
        robot: &Robot,
        cfg: &Config,
        sets: &GraspSets,
        scene: &Scene,
        start: &[f64],
    ) -> Result<TaskPlan> {
        let hand = self.hand(robot)?;
        let chain = self
            .chain
            .as_deref()
            .or_else(|| cfg.chain_for(robot.name(), &hand));
        let set_of = |h: &str| -> Result<&GraspSet> {
            let model = &scene.body(&self.object)?.model;
            sets.get(&(h.to_string(), model.clone()))
                .ok_or_else(|| Error::InvalidInput(format!("no grasp set of hand {h} for {model}")))
        };
        match &self.goal {
            Goal::GoTo { pose } => {
                let chain = match chain {
                    Some(c) => c.to_string(),
                    None => robot.hand(&hand)?.chain.clone(),
                };
                plan_go_to(robot, scene, &chain, start, pose, &cfg.params)
            }
            Goal::Pick(destination) => {
                let pick = PickTask {
                    scene,
                    object: &self.object,
                    hand: &hand,
                    chain,
                    set: set_of(&hand)?,
                    destination: destination.clone(),
                    start,
                };
                plan_pick(robot, &pick, &cfg.params)
            }
            Goal::HandOver {
                to_chain,
                destination,
                ..
            } => {
                let to_hand = self.to_hand(robot)?.unwrap_or_default();
                let hand_over = HandOverTask {
                    scene,
                    object: &self.object,
                    giver: HandUse {
                        hand: &hand,
                        chain,
                        set: set_of(&hand)?,
                    },
                    taker: HandUse {
                        hand: &to_hand,
                        chain: to_chain
                            .as_deref()
                            .or_else(|| cfg.chain_for(robot.name(), &to_hand)),
                        set: set_of(&to_hand)?,
                    },
                    hand_over_point: cfg.hand_over_point(robot.name())?,
                    destination: destination.clone(),
                    start,
                };
                plan_hand_over(robot, &hand_over, &cfg.params)
            }
        }
    }
}
