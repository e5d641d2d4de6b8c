//! A task as the planner receives it, and the one way it becomes a plan.
//!
//! `planner serve` builds a [`Task`] from a `TASK_REQUEST`, `planner plan` from its arguments;
//! both call [`Task::plan`], so that a task means the same thing whichever way it comes, with
//! the same defaults (with no hand named, the hand the planner chooses, handing over when no
//! one hand can do it; the configuration's chain; the first other hand to hand over to).

use plan::Action;
use robots::Robot;

use crate::config::Config;
use crate::hand_over::{
    plan_hand_over, plan_hand_over_any, AnyHandOver, HandOverTask, HandUse, HAND_OVER_CARRY_LABEL,
};
use crate::pick::{plan_pick, plan_pick_any, AnyHandPick, PickTask};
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
    /// The hand; `None`: the planner chooses (see [`Task::plan`]); a go-to moves the robot's
    /// first hand.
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
    /// The hand named, checked, else the robot's first: the hand of a go-to, and the giving
    /// hand of everything else when one is named. With none named, a pick or a hand-over
    /// chooses among [`Task::hands`] instead.
    ///
    /// # Errors
    ///
    /// An unknown hand, or a robot without hands.
    pub fn hand(&self, robot: &Robot) -> Result<String> {
        hand_or_first(robot, self.hand.as_deref())
    }

    /// The hands that may pick the object: the one named; with none, every hand of the robot
    /// (in the robot's order, which breaks ties of G) that the task's chain moves, if it names
    /// one (a chain moves a hand when it has every joint of the hand's own chain).
    ///
    /// # Errors
    ///
    /// An unknown hand or chain, a robot without hands, or a chain that moves none.
    pub fn hands(&self, robot: &Robot) -> Result<Vec<String>> {
        if self.hand.is_some() {
            return Ok(vec![self.hand(robot)?]);
        }
        let Some(chain) = &self.chain else {
            hand_or_first(robot, None)?;
            return Ok(robot.hands.iter().map(|h| h.name.clone()).collect());
        };
        let dofs = &robot.chain(chain)?.dofs;
        let mut moved = Vec::new();
        for h in &robot.hands {
            if robot.chain(&h.chain)?.dofs.iter().all(|d| dofs.contains(d)) {
                moved.push(h.name.clone());
            }
        }
        if moved.is_empty() {
            return Err(Error::InvalidInput(format!(
                "chain {chain} moves none of the robot's hands"
            )));
        }
        Ok(moved)
    }

    /// The hand that takes the object over (hand-overs only): the one named, else the robot's
    /// first hand other than [`Task::hand`]. (With no giving hand named, each hand the planner
    /// may give with hands over to the named taking hand, else to the first other hand.)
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
            None => other_hand(robot, &hand)?,
        }))
    }

    /// The grasp sets the task needs, as (hand, object model): none for a go-to, the hand's for
    /// a pick, both hands' for a hand-over; every hand's for a pick or hand-over that names no
    /// hand (the planner chooses, and may hand over).
    ///
    /// # Errors
    ///
    /// An unknown hand or object.
    pub fn grasp_sets_needed(&self, robot: &Robot, scene: &Scene) -> Result<Vec<(String, String)>> {
        if matches!(self.goal, Goal::GoTo { .. }) {
            return Ok(Vec::new());
        }
        let model = scene.body(&self.object)?.model.clone();
        if self.hand.is_none() {
            self.hands(robot)?;
            return Ok(robot
                .hands
                .iter()
                .map(|h| (h.name.clone(), model.clone()))
                .collect());
        }
        let mut needed = vec![(self.hand(robot)?, model.clone())];
        if let Some(to) = self.to_hand(robot)? {
            needed.push((to, model));
        }
        Ok(needed)
    }

    /// Plans the task in `scene` from the robot's configuration `start`, with the grasp sets
    /// `sets` (at least [`Task::grasp_sets_needed`]) and the configuration `cfg`.
    ///
    /// A pick that names no hand is planned with the hand the planner chooses
    /// ([`plan_pick_any`]); when no hand can both pick the object and take it to the
    /// destination, with a hand-over ([`plan_hand_over_any`]) between any two hands, whose
    /// plan says so in the label of its step to the hand-over ("hand over from left to right:
    /// carry to the hand-over"). A hand-over that names no giving hand gives with the hand
    /// the planner chooses.
    ///
    /// # Errors
    ///
    /// Unknown names, a missing grasp set, and whatever the planner of the goal
    /// ([`plan_go_to`], [`plan_pick`], [`plan_pick_any`],
    /// [`plan_hand_over`], [`plan_hand_over_any`]) returns.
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
            Goal::Pick(destination) if self.hand.is_none() => {
                self.plan_any_hand_pick(robot, cfg, sets, scene, start, destination)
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
                to_hand,
                to_chain,
                destination,
            } if self.hand.is_none() => {
                let point = cfg.hand_over_point(robot.name())?;
                let to_hand = to_hand
                    .as_deref()
                    .map(|h| robot.hand(h).map(|h| h.name.clone()))
                    .transpose()?;
                let mut pairs = Vec::new();
                for giver in self.hands(robot)? {
                    if to_hand.as_deref() == Some(giver.as_str()) {
                        continue;
                    }
                    let taker = match &to_hand {
                        Some(t) => t.clone(),
                        None => other_hand(robot, &giver)?,
                    };
                    let taker_chain = to_chain
                        .clone()
                        .or_else(|| cfg.chain_for(robot.name(), &taker).map(str::to_string));
                    pairs.push((giver, taker, taker_chain));
                }
                let uses = pairs
                    .iter()
                    .map(|(giver, taker, taker_chain)| {
                        Ok((
                            self.hand_use(robot, cfg, giver, set_of(giver)?),
                            HandUse {
                                hand: taker,
                                chain: taker_chain.as_deref(),
                                set: set_of(taker)?,
                            },
                        ))
                    })
                    .collect::<Result<Vec<_>>>()?;
                let task = AnyHandOver {
                    scene,
                    object: &self.object,
                    pairs: uses,
                    hand_over_point: point,
                    destination: destination.clone(),
                    start,
                };
                plan_hand_over_any(robot, &task, &cfg.params)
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

    /// One of [`Task::hands`] as the planner uses it when it chooses the hand: the task's
    /// chain if it names one (it moves the hand), else the configuration's, else the hand's own.
    fn hand_use<'a>(
        &'a self,
        robot: &Robot,
        cfg: &'a Config,
        hand: &'a str,
        set: &'a GraspSet,
    ) -> HandUse<'a> {
        HandUse {
            hand,
            chain: self
                .chain
                .as_deref()
                .or_else(|| cfg.chain_for(robot.name(), hand)),
            set,
        }
    }

    /// A pick with the hand the planner chooses, else through a hand-over; see [`Task::plan`].
    fn plan_any_hand_pick(
        &self,
        robot: &Robot,
        cfg: &Config,
        sets: &GraspSets,
        scene: &Scene,
        start: &[f64],
        destination: &Destination,
    ) -> Result<TaskPlan> {
        let t0 = std::time::Instant::now();
        let model = &scene.body(&self.object)?.model;
        let set_of = |h: &str| -> Result<&GraspSet> {
            sets.get(&(h.to_string(), model.clone()))
                .ok_or_else(|| Error::InvalidInput(format!("no grasp set of hand {h} for {model}")))
        };
        let hands = self.hands(robot)?;
        let uses = hands
            .iter()
            .map(|h| Ok(self.hand_use(robot, cfg, h, set_of(h)?)))
            .collect::<Result<Vec<_>>>()?;
        let pick = AnyHandPick {
            scene,
            object: &self.object,
            hands: uses.clone(),
            destination: destination.clone(),
            start,
        };
        let why = match plan_pick_any(robot, &pick, &cfg.params) {
            Err(Error::NoValidGrasp(why)) => why,
            other => return other,
        };
        // No hand picks it and delivers it: one picks, hands it over, the other delivers.
        let mut pairs = Vec::new();
        for giver in &uses {
            for taker in &robot.hands {
                if taker.name != giver.hand {
                    pairs.push((
                        *giver,
                        HandUse {
                            hand: &taker.name,
                            chain: cfg.chain_for(robot.name(), &taker.name),
                            set: set_of(&taker.name)?,
                        },
                    ));
                }
            }
        }
        if pairs.is_empty() {
            return Err(Error::NoValidGrasp(why));
        }
        let point = match cfg.hand_over_point(robot.name()) {
            Ok(p) => p,
            Err(e) => return Err(Error::NoValidGrasp(format!("{why}; no hand-over: {e}"))),
        };
        let hand_over = AnyHandOver {
            scene,
            object: &self.object,
            pairs,
            hand_over_point: point,
            destination: destination.clone(),
            start,
        };
        match plan_hand_over_any(robot, &hand_over, &cfg.params) {
            Ok(mut plan) => {
                label_hand_over(&mut plan);
                plan.times.total = t0.elapsed().as_secs_f64();
                Ok(plan)
            }
            Err(e @ Error::PlanningDeadline { .. }) => Err(e),
            Err(Error::NoValidGrasp(h)) => Err(Error::NoValidGrasp(format!(
                "{why}; nor with a hand-over: {h}"
            ))),
            Err(e) => Err(Error::NoValidGrasp(format!(
                "{why}; nor with a hand-over: {e}"
            ))),
        }
    }
}

/// The label of the step that carries the object to the hand-over in a plan the planner chose
/// to hand over in: "hand over from GIVER to TAKER: carry to the hand-over", the hands those of
/// its first two attach steps.
fn label_hand_over(plan: &mut TaskPlan) {
    let holders: Vec<String> = plan
        .steps
        .iter()
        .filter_map(|s| match &s.action {
            Action::Attach { hand, .. } => Some(hand.clone()),
            _ => None,
        })
        .collect();
    let [giver, taker, ..] = holders.as_slice() else {
        return;
    };
    if let Some(step) = plan
        .steps
        .iter_mut()
        .find(|s| s.label == HAND_OVER_CARRY_LABEL)
    {
        step.label = format!("hand over from {giver} to {taker}: {HAND_OVER_CARRY_LABEL}");
    }
}

/// The robot's first hand other than `hand`.
fn other_hand(robot: &Robot, hand: &str) -> Result<String> {
    robot
        .hands
        .iter()
        .find(|h| h.name != hand)
        .map(|h| h.name.clone())
        .ok_or_else(|| Error::InvalidInput("a hand-over needs a robot with two hands".into()))
}
