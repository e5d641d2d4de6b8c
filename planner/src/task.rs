//! A task as the planner receives it, and the one way it becomes a plan.
//!
//! `planner serve` builds a [`Task`] from a `TASK_REQUEST`, `planner plan` from its arguments;
//! both call [`Task::plan`], so that a task means the same thing whichever way it comes, with
//! the same defaults (the robot's first hand, the configuration's chain, the first other hand
//! to hand over to).

use robots::Robot;

use crate::config::Config;
use crate::hand_over::{plan_hand_over, HandOverTask, HandUse};
use crate::pick::{plan_pick, PickTask};
use crate::task_plan::{plan_go_to, Destination, TaskPlan};
use crate::{Error, Result};
use grasp::GraspSet;
use scene::scene::Scene;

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
    /// ([`plan_go_to`], [`plan_pick`],
    /// [`plan_hand_over`]) returns.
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
