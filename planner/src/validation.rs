//! Grasp validation (paper section II-E): a grasp of the set, moved to the object's pose in
//! the scene, is valid when
//! 1. the grasping policy run in the scene touches nothing but the object: the hand at its
//!    final pose, open (as it arrives, in the preshape), while its fingers close, and closed,
//!    hits no obstacle;
//! 2. the arm reaches the palm pose (IK);
//! 3. the arm and the body at that configuration hit neither an obstacle, the object (links
//!    other than the hand's), nor themselves.
//!
//! Grasps are tested in a given order (rank order or a random one) until the first valid one;
//! the number tested is what the paper's benchmark compares.

use robots::{IkMode, IkOptions, Pose, Robot};

use crate::collision_world::CollisionWorld;
use crate::{Error, Result};
use grasp::grasp_set::{Grasp, GraspSet};
use grasp::precompute::hand_dofs;
use scene::scene::PlanningScene;

/// Finger configurations checked between the preshape and the closed hand.
const FINGER_SWEEP_STEPS: usize = 8;

/// Settings of validation.
#[derive(Debug, Clone)]
pub struct ValidationParams {
    /// The IK settings (seeded).
    pub ik: IkOptions,
}

impl Default for ValidationParams {
    fn default() -> Self {
        ValidationParams {
            // Fewer restarts than the interactive default: most grasps of a cluttered scene are
            // out of reach, and each restart of an unreachable pose costs a full DLS run.
            ik: IkOptions {
                restarts: 8,
                position_tolerance: 1e-4,
                rotation_tolerance: 1e-3,
                ..IkOptions::default()
            },
        }
    }
}

/// Why a grasp is not valid in the scene.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The hand, placed by the grasp, hits an obstacle (named).
    HandHitsObstacle(String),
    /// IK found no arm configuration for the palm pose.
    Unreachable(String),
    /// Every IK solution collides (the first reason given).
    ArmCollides(String),
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::HandHitsObstacle(b) => write!(f, "the hand hits {b}"),
            Rejection::Unreachable(r) => write!(f, "out of the arm's reach ({r})"),
            Rejection::ArmCollides(r) => write!(f, "the arm collides ({r})"),
        }
    }
}

/// A grasp valid in the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidGrasp {
    /// Index of the grasp in its set.
    pub index: usize,
    /// The palm pose, robot frame.
    pub palm: Pose,
    /// The robot at the grasp with the hand open (preshape).
    pub q_open: Vec<f64>,
    /// The robot at the grasp with the hand closed on the object.
    pub q_closed: Vec<f64>,
}

/// One hand, its arm chain and its grasp set, in a scene, from a start configuration.
pub struct GraspProblem<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The grasping hand.
    pub hand: String,
    /// The chain that moves it (the hand's own chain, or e.g. one with the chest).
    pub chain: String,
    /// The hand's grasp set for the target.
    pub set: &'a GraspSet,
    /// The scene.
    pub scene: &'a PlanningScene,
    /// The robot's configuration before the grasp; joints outside the chain keep its values.
    pub start: Vec<f64>,
    /// The hand's actuated joints, in the order of the set's finger joints.
    pub hand_dofs: Vec<usize>,
    /// Links besides this hand's that may touch the target: the other hand's, holding it
    /// during a hand-over. Empty normally.
    pub holding_links: Vec<usize>,
}

impl<'a> GraspProblem<'a> {
    /// Sets up validation; checks the set belongs to the hand and the start configuration.
    pub fn new(
        robot: &'a Robot,
        hand: &str,
        chain: Option<&str>,
        set: &'a GraspSet,
        scene: &'a PlanningScene,
        start: &[f64],
    ) -> Result<Self> {
        let h = robot.hand(hand)?;
        let chain = chain.unwrap_or(&h.chain).to_string();
        robot.chain(&chain)?;
        robot.model.check_config(start)?;
        let dofs = hand_dofs(robot, hand)?;
        let names: Vec<&str> = dofs
            .iter()
            .map(|&d| robot.model.joints[robot.model.dofs[d]].name.as_str())
            .collect();
        if names != set.header.finger_joint_names {
            return Err(Error::InvalidInput(format!(
                "the grasp set's finger joints {:?} are not hand {hand}'s {names:?}",
                set.header.finger_joint_names
            )));
        }
        Ok(GraspProblem {
            robot,
            hand: hand.to_string(),
            chain,
            set,
            scene,
            start: start.to_vec(),
            hand_dofs: dofs,
            holding_links: Vec::new(),
        })
    }

    /// Where the arm reaches from, robot frame: the origin of the link `reach_from` (the
    /// hand's [`ScoringParams::reach_from`](crate::scoring::ScoringParams::reach_from), its
    /// shoulder) at the start configuration; with none, the robot's base origin. G_b measures approach directions against the vector from
    /// here to the object: from the floor under a humanoid, that vector points up through the
    /// table and favours grasps from below it.
    pub fn reach_origin(&self, reach_from: Option<&str>) -> Result<nalgebra::Point3<f64>> {
        match reach_from {
            None => Ok(nalgebra::Point3::origin()),
            Some(link) => {
                let l = self.robot.model.link_id(link)?;
                let pose = self.robot.model.link_pose(&self.start, l)?;
                Ok(nalgebra::Point3::from(pose.translation.vector))
            }
        }
    }

    /// The grasp's palm pose in the robot frame.
    pub fn palm_pose(&self, grasp: &Grasp) -> Pose {
        self.scene.target_pose * grasp.hand_pose
    }

    /// `q` with the hand joints set to `values` (set order).
    pub fn with_hand(&self, q: &[f64], values: &[f64]) -> Vec<f64> {
        let mut q = q.to_vec();
        for (&d, &v) in self.hand_dofs.iter().zip(values) {
            q[d] = v;
        }
        q
    }

    /// The world the arm moves in before grasping: obstacles, and the target, which only the
    /// hand may touch.
    pub fn world(&self) -> CollisionWorld<'_> {
        let mut w = CollisionWorld::new(self.robot, &self.scene.obstacles);
        w.target = Some((self.scene.target.shape.clone(), self.scene.target_pose));
        w.target_touch_links = self
            .robot
            .hand(&self.hand)
            .map(|h| h.links.clone())
            .unwrap_or_default();
        w.target_touch_links.extend(&self.holding_links);
        w
    }

    /// Validates grasp `index` of the set.
    pub fn validate(
        &self,
        index: usize,
        params: &ValidationParams,
    ) -> Result<std::result::Result<ValidGrasp, Rejection>> {
        let grasp = self.set.grasps.get(index).ok_or_else(|| {
            Error::InvalidInput(format!(
                "grasp {index} is not in the set ({} grasps)",
                self.set.len()
            ))
        })?;
        let palm = self.palm_pose(grasp);
        let open = self.with_hand(&self.start, &grasp.preshape_joints);
        // 1. The policy in the scene: the hand, open as it arrives, while its fingers close, and
        // closed, touches no obstacle (a finger's sweep can reach lower than either end).
        let sweep: Vec<Vec<f64>> = (0..=FINGER_SWEEP_STEPS)
            .map(|k| {
                let t = k as f64 / FINGER_SWEEP_STEPS as f64;
                let v: Vec<f64> = grasp
                    .preshape_joints
                    .iter()
                    .zip(&grasp.finger_joints)
                    .map(|(a, b)| a + t * (b - a))
                    .collect();
                self.with_hand(&self.start, &v)
            })
            .collect();
        for q in &sweep {
            let hits = self.robot.hand_env_collisions(
                &self.hand,
                q,
                Some(&palm),
                &self.scene.obstacles,
                &[],
            )?;
            if let Some(&(_, b)) = hits.first() {
                return Ok(Err(Rejection::HandHitsObstacle(
                    self.scene.obstacles.bodies()[b].name.clone(),
                )));
            }
        }
        // 2. IK for the arm, from the start configuration with the hand open. A closed-form
        // solver gives every branch cheaply, and one that collides may have a free sibling.
        let mut ik = params.ik.clone();
        if self.robot.chain(&self.chain)?.solver == robots::kinematics::ChainSolver::Puma560 {
            ik.mode = IkMode::All;
        }
        let solutions = match self
            .robot
            .ik_palm_on(&self.hand, &self.chain, &palm, &open, &ik)
        {
            Ok(s) => s,
            Err(robots::Error::Unreachable { reason, .. }) => {
                return Ok(Err(Rejection::Unreachable(reason)))
            }
            Err(e) => return Err(e.into()),
        };
        // 3. Arm and body free of collision, open and closed.
        let world = self.world();
        let mut first_reason = None;
        for s in &solutions {
            let q_open = s.q.clone();
            let q_closed = self.with_hand(&q_open, &grasp.finger_joints);
            match world
                .collision(&q_open)
                .or_else(|| world.collision(&q_closed))
            {
                None => {
                    return Ok(Ok(ValidGrasp {
                        index,
                        palm,
                        q_open,
                        q_closed,
                    }))
                }
                Some(r) => {
                    first_reason.get_or_insert(r);
                }
            }
        }
        Ok(Err(match first_reason {
            Some(r) => Rejection::ArmCollides(r),
            None => Rejection::Unreachable("no IK solution".into()),
        }))
    }
}

/// What testing grasps in an order found.
#[derive(Debug, Clone)]
pub struct FirstValid {
    /// The first valid grasp, if any.
    pub grasp: Option<ValidGrasp>,
    /// How many grasps were tested (the valid one included).
    pub tested: usize,
    /// How many were rejected for each reason: hand hits an obstacle, unreachable, arm collides.
    pub rejections: [usize; 3],
}

/// Tests the grasps `order` in turn until one is valid.
pub fn first_valid(
    problem: &GraspProblem,
    order: &[usize],
    params: &ValidationParams,
) -> Result<FirstValid> {
    let mut out = FirstValid {
        grasp: None,
        tested: 0,
        rejections: [0; 3],
    };
    for &i in order {
        out.tested += 1;
        match problem.validate(i, params)? {
            Ok(v) => {
                out.grasp = Some(v);
                break;
            }
            Err(r) => out.rejections[rejection_slot(&r)] += 1,
        }
    }
    Ok(out)
}

/// The index of a rejection reason in [`FirstValid::rejections`].
pub fn rejection_slot(r: &Rejection) -> usize {
    match r {
        Rejection::HandHitsObstacle(_) => 0,
        Rejection::Unreachable(_) => 1,
        Rejection::ArmCollides(_) => 2,
    }
}
