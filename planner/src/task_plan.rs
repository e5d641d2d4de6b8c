//! Task plans: from a scene and a task to the steps the executor runs.
//!
//! A pick plan (paper sections II-E and IV-B) takes the grasps in rank order, validates them
//! ([`crate::validation`]) and, for the first valid one that can be planned:
//! 1. opens the hand to the grasp's preshape;
//! 2. **approach**: an RRT-Connect path ([`crate::rrt`]) to a pre-grasp pose, the palm backed off
//!    along −P_d;
//! 3. **move in** to the grasp, **close** the hand, **attach** the object;
//! 4. **lift** it, **carry** it (RRT-Connect, the held object checked for collisions too) to
//!    above the container (pick-and-drop) or above the place pose and down onto it
//!    (pick-and-place);
//! 5. **release** (open, detach) and **retreat**.
//!
//! A grasp whose plan fails gives way to the next valid grasp; when none is left the error says
//! why each failed.

use std::time::Instant;

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use robots::{IkMode, IkOptions, Pose, Robot};

use crate::distance_map::{self, DistanceMap, DistanceMapParams};
use grasp::grasp_set::{Grasp, GraspSet};
use crate::rrt::{self, JointBounds, RrtParams};
use scene::scene::{BodyKind, PlanningScene, Scene};
use crate::scoring::{score_grasps, GraspScore, ScoringParams};
use crate::validation::{GraspProblem, ValidGrasp, ValidationParams};
use crate::collision_world::{HeldObject, CollisionWorld};
use crate::{Error, Result};
use plan::{Action, Step, Trajectory};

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
            max_joint_step: 0.05,
            max_grasps: 10,
        }
    }
}

/// Everything a plan needs to know besides the scene and task.
#[derive(Debug, Clone, Default)]
pub struct PlannerParams {
    /// The distance map.
    pub distance_map: DistanceMapParams,
    /// The scoring function.
    pub scoring: ScoringParams,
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

/// The ranking of a grasp set in a scene.
#[derive(Debug, Clone)]
pub struct Ranking {
    /// Grasps best first.
    pub scores: Vec<GraspScore>,
    /// The distance map G_e was read from.
    pub map: DistanceMap,
    /// Seconds for the distance map.
    pub distance_map_seconds: f64,
    /// Seconds for scoring.
    pub scoring_seconds: f64,
}

impl Ranking {
    /// The grasp indices, best first.
    pub fn order(&self) -> Vec<usize> {
        self.scores.iter().map(|s| s.index).collect()
    }
}

/// Scores every grasp of the problem's set for its scene's target, seen from where the arm
/// reaches from ([`GraspProblem::reach_origin`]).
pub fn rank(problem: &GraspProblem, params: &PlannerParams) -> Result<Ranking> {
    let (set, scene) = (problem.set, problem.scene);
    let reach_from = problem.reach_origin(&params.scoring)?;
    let t = Instant::now();
    let map = distance_map::compute(
        &scene.target,
        &scene.target_pose,
        &scene.obstacles,
        &params.distance_map,
    )?;
    let distance_map_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let scoring = params.scoring.for_hand(problem.robot.name(), &problem.hand);
    let scores = score_grasps(set, &scene.target_pose, &reach_from, &map, &scoring)?;
    Ok(Ranking {
        scores,
        map,
        distance_map_seconds,
        scoring_seconds: t.elapsed().as_secs_f64(),
    })
}

/// A motion through joint-space waypoints of some joints.
struct Motion {
    dofs: Vec<usize>,
    waypoints: Vec<Vec<f64>>,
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

/// The approach to a validated grasp: the pre-grasp configuration and the smoothed path to it.
#[derive(Debug, Clone)]
pub struct Reach {
    /// The grasp.
    pub grasp: ValidGrasp,
    /// The robot at the pre-grasp pose, hand open.
    pub q_pregrasp: Vec<f64>,
    /// Smoothed waypoints from the (hand-opened) start to the pre-grasp, chain joints.
    pub approach: Vec<Vec<f64>>,
    /// RRT-Connect iterations used.
    pub iterations: usize,
}

/// Joint bounds of some dofs from the model's limits.
fn bounds(robot: &Robot, dofs: &[usize]) -> JointBounds {
    let limits = robot.model.dof_limits();
    JointBounds {
        lower: dofs.iter().map(|&d| limits[d].lower).collect(),
        upper: dofs.iter().map(|&d| limits[d].upper).collect(),
    }
}

fn pick_dofs(q: &[f64], dofs: &[usize]) -> Vec<f64> {
    dofs.iter().map(|&d| q[d]).collect()
}

/// `base` with the joints `dofs` set to `values`.
fn with_dofs(base: &[f64], dofs: &[usize], values: &[f64]) -> Vec<f64> {
    let mut q = base.to_vec();
    for (&d, &v) in dofs.iter().zip(values) {
        q[d] = v;
    }
    q
}

/// `pose` moved by `by` (world frame), its orientation kept.
fn moved(pose: &Pose, by: Vector3<f64>) -> Pose {
    Translation3::from(by) * pose
}

/// RRT-Connect between two full configurations, moving only `dofs`.
fn connect(
    world: &CollisionWorld,
    dofs: &[usize],
    from: &[f64],
    to: &[f64],
    params: &RrtParams,
) -> Result<(Motion, usize)> {
    let free = |x: &[f64]| world.is_free(&with_dofs(from, dofs, x));
    let (a, b) = (pick_dofs(from, dofs), pick_dofs(to, dofs));
    let joint_bounds = bounds(world.robot, dofs);
    // Search with edges checked four times coarser, then check the smoothed path at the full
    // resolution; only when that fails, search again at the full resolution. The path
    // returned is always checked at `params.edge_resolution`.
    let coarse = RrtParams {
        edge_resolution: params.edge_resolution * 4.0,
        ..params.clone()
    };
    let quick = rrt::rrt_connect(&a, &b, &joint_bounds, &free, &coarse).ok();
    if let Some(p) = quick {
        if p.waypoints
            .windows(2)
            .all(|w| rrt::edge_is_free(&w[0], &w[1], params.edge_resolution, &free))
        {
            return Ok((
                Motion {
                    dofs: dofs.to_vec(),
                    waypoints: p.waypoints,
                },
                p.iterations,
            ));
        }
    }
    let path = rrt::rrt_connect(&a, &b, &joint_bounds, &free, params).map_err(|e| match e {
        Error::StartInvalid(r) => Error::StartInvalid(format!(
            "{r}: {}",
            world.collision(from).unwrap_or_default()
        )),
        Error::GoalInvalid(r) => {
            Error::GoalInvalid(format!("{r}: {}", world.collision(to).unwrap_or_default()))
        }
        e => e,
    })?;
    Ok((
        Motion {
            dofs: dofs.to_vec(),
            waypoints: path.waypoints,
        },
        path.iterations,
    ))
}

/// A straight joint-space motion, checked at the RRT's edge resolution.
fn straight(
    world: &CollisionWorld,
    dofs: &[usize],
    from: &[f64],
    to: &[f64],
    what: &str,
    params: &RrtParams,
) -> Result<Motion> {
    let free = |x: &[f64]| world.is_free(&with_dofs(from, dofs, x));
    let (a, b) = (pick_dofs(from, dofs), pick_dofs(to, dofs));
    if !rrt::edge_is_free(&a, &b, params.edge_resolution, &free) {
        // Name the first collision along the motion.
        let reason = rrt::densify(&[a.clone(), b.clone()], params.edge_resolution)?
            .iter()
            .find_map(|x| world.collision(&with_dofs(from, dofs, x)))
            .unwrap_or_else(|| "a configuration along it collides".into());
        return Err(Error::Unreachable(format!("{what}: {reason}")));
    }
    Ok(Motion {
        dofs: dofs.to_vec(),
        waypoints: vec![a, b],
    })
}

/// Times a motion: each segment as long as its slowest joint needs at `speed_scale` of its
/// velocity limit.
fn timed(robot: &Robot, motion: &Motion, params: &MotionParams) -> Result<Trajectory> {
    let limits = robot.model.dof_limits();
    let dense = rrt::densify(&motion.waypoints, params.max_joint_step)?;
    let mut times = vec![0.0];
    for w in dense.windows(2) {
        let dt = motion
            .dofs
            .iter()
            .enumerate()
            .map(|(k, &d)| (w[1][k] - w[0][k]).abs() / (limits[d].velocity * params.speed_scale))
            .fold(0.0, f64::max)
            .max(0.01);
        times.push(times.last().copied().unwrap_or(0.0) + dt);
    }
    if dense.len() == 1 {
        times.truncate(1);
    }
    Ok(Trajectory {
        joint_names: motion
            .dofs
            .iter()
            .map(|&d| robot.model.joints[robot.model.dofs[d]].name.clone())
            .collect(),
        times,
        positions: dense,
    })
}

/// IK for a palm pose near `near` (robot frame), checked against `world`.
fn palm_ik(
    problem: &GraspProblem,
    world: &CollisionWorld,
    palm: &Pose,
    near: &[f64],
    ik: &IkOptions,
    what: &str,
) -> Result<Vec<f64>> {
    // Every solution, nearest first: the nearest may collide where another does not.
    // More restarts than validation uses: a plan needs these few poses, not hundreds.
    let mut opts = ik.clone();
    opts.mode = IkMode::All;
    opts.restarts = opts.restarts.max(40);
    let sols = problem
        .robot
        .ik_palm_on(&problem.hand, &problem.chain, palm, near, &opts)
        .map_err(|e| Error::Unreachable(format!("{what}: {e}")))?;
    let mut reason = None;
    for s in sols {
        match world.collision(&s.q) {
            None => return Ok(s.q),
            Some(r) => {
                reason.get_or_insert(r);
            }
        }
    }
    Err(Error::Unreachable(format!(
        "{what}: {}",
        reason.unwrap_or_else(|| "no IK solution".into())
    )))
}

fn chain_dofs(problem: &GraspProblem) -> Result<Vec<usize>> {
    Ok(problem.robot.chain(&problem.chain)?.dofs.clone())
}

/// The pre-grasp pose of a palm: backed off along −P_d (the palm's z axis) by `distance`.
pub fn pregrasp_palm(palm: &Pose, distance: f64) -> Pose {
    moved(palm, palm.rotation * Vector3::z() * -distance)
}

/// Plans the approach to a validated grasp: open hand at the start, RRT-Connect to the
/// pre-grasp, smoothed.
pub fn plan_reach(
    problem: &GraspProblem,
    valid: &ValidGrasp,
    params: &PlannerParams,
) -> Result<Reach> {
    let grasp = &problem.set.grasps[valid.index];
    let world = problem.world();
    let start_open = problem.with_hand(&problem.start, &grasp.preshape_joints);
    let pre = pregrasp_palm(&valid.palm, params.motion.pregrasp_distance);
    let q_pregrasp = palm_ik(
        problem,
        &world,
        &pre,
        &valid.q_open,
        &params.validation.ik,
        "the pre-grasp pose",
    )?;
    let dofs = chain_dofs(problem)?;
    let (motion, iterations) =
        connect(&world, &dofs, &start_open, &q_pregrasp, &params.motion.rrt)?;
    Ok(Reach {
        grasp: valid.clone(),
        q_pregrasp,
        approach: motion.waypoints,
        iterations,
    })
}

/// A pick: grasp the scene's target with `hand` and take it to `destination`.
#[derive(Debug, Clone)]
pub struct PickTask<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object to pick (a body of the scene).
    pub object: &'a str,
    /// The hand.
    pub hand: &'a str,
    /// The chain moving the hand (`None`: the hand's own).
    pub chain: Option<&'a str>,
    /// The hand's grasp set for the object.
    pub set: &'a GraspSet,
    /// Where the object goes.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

/// Plans a pick; see the module documentation.
pub fn plan_pick(robot: &Robot, task: &PickTask, params: &PlannerParams) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let scene = PlanningScene::new(task.scene, task.object)?;
    let problem = GraspProblem::new(robot, task.hand, task.chain, task.set, &scene, task.start)?;
    plan_in_rank_order(&problem, task.object, params, t0, |valid| {
        plan_pick_with(robot, &problem, task, valid, params)
    })
}

/// A plan's steps, its final configuration and the seconds its approach took to plan.
type Planned = (Vec<Step>, Vec<f64>, f64);

/// Ranks the grasps of `problem`, validates them in rank order and plans each valid one with
/// `plan` until one succeeds; after `max_grasps` valid grasps that could not be planned, or
/// when none is left, the error counts the rejections and says why each plan failed.
fn plan_in_rank_order(
    problem: &GraspProblem,
    object: &str,
    params: &PlannerParams,
    t0: Instant,
    mut plan: impl FnMut(&ValidGrasp) -> Result<Planned>,
) -> Result<TaskPlan> {
    if let Some(r) = problem.world().collision(&problem.start) {
        return Err(Error::StartInvalid(format!(
            "the robot's current configuration collides: {r}"
        )));
    }
    let ranking = rank(problem, params)?;
    let mut times = StageTimes {
        distance_map: ranking.distance_map_seconds,
        scoring: ranking.scoring_seconds,
        ..StageTimes::default()
    };
    let mut failures: Vec<String> = Vec::new();
    let mut rejections = [0usize; 3];
    let mut tested = 0;
    let t_val = Instant::now();
    for (rank_pos, s) in ranking.scores.iter().enumerate() {
        tested += 1;
        let valid = match problem.validate(s.index, &params.validation)? {
            Ok(v) => v,
            Err(r) => {
                rejections[crate::validation::rejection_slot(&r)] += 1;
                continue;
            }
        };
        if failures.is_empty() {
            times.validation = t_val.elapsed().as_secs_f64();
        }
        match plan(&valid) {
            Ok((steps, final_q, approach_seconds)) => {
                times.approach = approach_seconds;
                times.total = t0.elapsed().as_secs_f64();
                return Ok(TaskPlan {
                    steps,
                    grasp: Some(ChosenGrasp {
                        index: s.index,
                        rank: rank_pos + 1,
                        tested,
                        failed_plans: failures.len(),
                    }),
                    final_q,
                    times,
                });
            }
            Err(e) => {
                tracing::debug!("grasp {} valid but not plannable: {e}", s.index);
                failures.push(format!("grasp {} (rank {}): {e}", s.index, rank_pos + 1));
                if failures.len() >= params.motion.max_grasps {
                    break;
                }
            }
        }
    }
    let summary = format!(
        "{} grasps tested for {} with hand {}: {} hit an obstacle, {} out of reach, {} arm in collision",
        tested, object, problem.hand, rejections[0], rejections[1], rejections[2]
    );
    Err(Error::NoValidGrasp(if failures.is_empty() {
        summary
    } else {
        format!(
            "{summary}; {} valid grasps could not be planned: {}",
            failures.len(),
            failures.join("; ")
        )
    }))
}

/// The palm poses (robot frame) that put the held object, kept upright as grasped, above the
/// container's opening: a ring of headings about the vertical.
fn drop_palms(
    scene: &PlanningScene,
    container: &str,
    grasp: &Grasp,
    object_pose: &Pose,
    clearance: f64,
) -> Result<Vec<Pose>> {
    let id = scene
        .obstacles
        .body_id(container)
        .ok_or_else(|| Error::UnknownObject {
            name: container.to_string(),
            known: scene
                .obstacles
                .bodies()
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    if scene.obstacle_kinds[id] != BodyKind::Container {
        return Err(Error::InvalidInput(format!(
            "'{container}' is not a container"
        )));
    }
    let body = &scene.obstacles.bodies()[id];
    let top = body.shape.compute_aabb(&body.pose);
    let centre = top.center();
    let object_aabb = scene.target.shape.compute_local_aabb();
    let mut out = Vec::new();
    for k in 0..12 {
        let yaw = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            k as f64 * std::f64::consts::TAU / 12.0,
        );
        let rotation = yaw * object_pose.rotation;
        // Lowest point of the object at this orientation, relative to its frame.
        let low = object_aabb
            .vertices()
            .iter()
            .map(|v| (rotation * v.coords).z)
            .fold(f64::INFINITY, f64::min);
        let pose = Pose::from_parts(
            Translation3::new(centre.x, centre.y, top.maxs.z + clearance - low),
            rotation,
        );
        out.push(pose * grasp.hand_pose);
    }
    Ok(out)
}

/// The steps of a plan as it is built, each motion timed as it is added.
#[derive(Clone)]
struct Steps<'r> {
    robot: &'r Robot,
    params: &'r MotionParams,
    list: Vec<Step>,
}

impl<'r> Steps<'r> {
    fn new(robot: &'r Robot, params: &'r MotionParams) -> Self {
        Steps {
            robot,
            params,
            list: Vec::new(),
        }
    }

    /// Times `motion` and adds the step `step` makes of its trajectory.
    fn timed(&mut self, motion: &Motion, step: impl FnOnce(Trajectory) -> Step) -> Result<()> {
        let trajectory = timed(self.robot, motion, self.params)?;
        self.list.push(step(trajectory));
        Ok(())
    }

    fn motion(&mut self, label: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::new(label, Action::Move(trajectory))
        })
    }

    fn open(&mut self, hand: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::of_kind(Action::OpenHand {
                hand: hand.into(),
                trajectory,
            })
        })
    }

    fn close(&mut self, hand: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::of_kind(Action::CloseHand {
                hand: hand.into(),
                trajectory,
            })
        })
    }

    fn attach(&mut self, hand: &str, object: &str) {
        self.list.push(Step::of_kind(Action::Attach {
            hand: hand.into(),
            object: object.into(),
        }));
    }

    fn detach(&mut self, hand: &str, object: &str) {
        self.list.push(Step::of_kind(Action::Detach {
            hand: hand.into(),
            object: object.into(),
        }));
    }
}

/// One hand's part of a plan: its grasp problem (hand, chain, scene) and the grasp by which
/// it holds the object.
struct Grip<'p, 'a> {
    problem: &'p GraspProblem<'a>,
    grasp: &'a Grasp,
    object: &'p str,
}

impl<'a> Grip<'_, 'a> {
    /// The world with the object in this hand, touching nothing.
    fn holding_world(&self) -> CollisionWorld<'a> {
        self.holding_world_touching(Vec::new(), Vec::new())
    }

    /// The world with the object in this hand, resting on (touching) the obstacle bodies
    /// `may_touch` and touched by the other hand's `touch_links`.
    fn holding_world_touching(&self, may_touch: Vec<usize>, touch_links: Vec<usize>) -> CollisionWorld<'a> {
        let mut w = CollisionWorld::new(self.problem.robot, &self.problem.scene.obstacles);
        w.held = Some(HeldObject {
            hand: self.problem.hand.clone(),
            shape: self.problem.scene.target.shape.clone(),
            in_palm: self.grasp.hand_pose.inverse(),
            may_touch,
            touch_links,
        });
        w
    }

    fn hand_links(&self) -> Vec<usize> {
        self.problem
            .robot
            .hand(&self.problem.hand)
            .map(|h| h.links.clone())
            .unwrap_or_default()
    }
}

/// The object lifted in the hand: the configuration and how long the approach took to plan.
struct Lifted {
    q: Vec<f64>,
    approach_seconds: f64,
}

/// Steps 1–4 of a pick up to the lift: open the hand, approach, move in, close, attach, lift.
fn pick_up(
    steps: &mut Steps,
    grip: &Grip,
    valid: &ValidGrasp,
    start: &[f64],
    params: &PlannerParams,
) -> Result<Lifted> {
    let (problem, grasp, m) = (grip.problem, grip.grasp, &params.motion);
    let arm = chain_dofs(problem)?;
    let t = Instant::now();
    let reach = plan_reach(problem, valid, params)?;
    let approach_seconds = t.elapsed().as_secs_f64();
    let start_open = problem.with_hand(start, &grasp.preshape_joints);
    let world = problem.world();
    let hand_dofs = &problem.hand_dofs;
    let open = straight(
        &world,
        hand_dofs,
        start,
        &start_open,
        "opening the hand",
        &m.rrt,
    )?;
    steps.open(&problem.hand, &open)?;
    steps.motion(
        "approach",
        &Motion {
            dofs: arm.clone(),
            waypoints: reach.approach.clone(),
        },
    )?;
    let move_in = straight(
        &world,
        &arm,
        &reach.q_pregrasp,
        &valid.q_open,
        "moving in",
        &m.rrt,
    )?;
    steps.motion("move in", &move_in)?;
    let close = straight(
        &world,
        hand_dofs,
        &valid.q_open,
        &valid.q_closed,
        "closing the hand",
        &m.rrt,
    )?;
    steps.close(&problem.hand, &close)?;
    steps.attach(&problem.hand, grip.object);
    // Holding it: the object moves with the palm and may touch what it stands on.
    let scene = problem.scene;
    let support = scene.support_below(&(scene.target_pose * nalgebra::Point3::new(0.0, 0.0, 1e-3)));
    let lift_world = grip.holding_world_touching(support.into_iter().collect(), Vec::new());
    let lifted_palm = moved(&valid.palm, Vector3::z() * m.lift_height);
    let q_lift = palm_ik(
        problem,
        &lift_world,
        &lifted_palm,
        &valid.q_closed,
        &params.validation.ik,
        "the lift pose",
    )?;
    let lift = straight(
        &lift_world,
        &arm,
        &valid.q_closed,
        &q_lift,
        "lifting",
        &m.rrt,
    )?;
    steps.motion("lift", &lift)?;
    Ok(Lifted {
        q: q_lift,
        approach_seconds,
    })
}

/// A straight retreat to the first of `palms` the arm reaches: the goal checked in `clear`
/// (touching nothing), the motion in `touching` (the hand may touch what it let go of as it
/// leaves).
fn retreat(
    problem: &GraspProblem,
    clear: &CollisionWorld,
    touching: &CollisionWorld,
    q_from: &[f64],
    palms: &[Pose],
    params: &PlannerParams,
) -> Result<Motion> {
    let arm = chain_dofs(problem)?;
    let mut last_error = None;
    for palm in palms {
        match palm_ik(
            problem,
            clear,
            palm,
            q_from,
            &params.validation.ik,
            "the retreat pose",
        )
        .and_then(|q| straight(touching, &arm, q_from, &q, "retreating", &params.motion.rrt))
        {
            Ok(motion) => return Ok(motion),
            Err(e) => last_error = Some(e),
        }
    }
    Err(last_error.unwrap_or_else(|| Error::Unreachable("the retreat pose".into())))
}

/// The end configuration of a motion: `from` with the motion's last waypoint.
fn end_of(from: &[f64], motion: &Motion) -> Vec<f64> {
    match motion.waypoints.last() {
        Some(last) => with_dofs(from, &motion.dofs, last),
        None => from.to_vec(),
    }
}

/// Steps 4–5 of a pick from the object held at `q_from`: carry it to `destination`, set it
/// down or drop it, release it and retreat. Returns the final configuration.
fn deliver(
    steps: &mut Steps,
    grip: &Grip,
    q_from: &[f64],
    destination: &Destination,
    params: &PlannerParams,
) -> Result<Vec<f64>> {
    let (problem, grasp, m) = (grip.problem, grip.grasp, &params.motion);
    let (robot, scene) = (problem.robot, problem.scene);
    let arm = chain_dofs(problem)?;
    let carry_world = grip.holding_world();
    let (q_release, set_down) = match destination {
        Destination::Drop { container } => {
            let palms = drop_palms(
                scene,
                container,
                grasp,
                &scene.target_pose,
                m.drop_clearance,
            )?;
            let mut found = None;
            let mut last = None;
            for p in &palms {
                match palm_ik(
                    problem,
                    &carry_world,
                    p,
                    q_from,
                    &params.validation.ik,
                    "above the container",
                ) {
                    Ok(q) => {
                        found = Some(q);
                        break;
                    }
                    Err(e) => last = Some(e),
                }
            }
            let q = found.ok_or_else(|| {
                last.unwrap_or_else(|| Error::Unreachable("above the container".into()))
            })?;
            (q, None)
        }
        Destination::Place { pose } => {
            let place = scene.robot_base.inverse() * pose;
            let palm = place * grasp.hand_pose;
            let above = moved(&palm, Vector3::z() * m.lift_height);
            let q_above = palm_ik(
                problem,
                &carry_world,
                &above,
                q_from,
                &params.validation.ik,
                "above the place pose",
            )?;
            // Set down, it may touch what it will stand on.
            let support = scene.support_below(&(place * nalgebra::Point3::new(0.0, 0.0, 1e-3)));
            let down_world = grip.holding_world_touching(support.into_iter().collect(), Vec::new());
            let q_place = palm_ik(
                problem,
                &down_world,
                &palm,
                &q_above,
                &params.validation.ik,
                "the place pose",
            )?;
            let down = straight(
                &down_world,
                &arm,
                &q_above,
                &q_place,
                "setting down",
                &m.rrt,
            )?;
            (q_above, Some((down, q_place, place)))
        }
    };
    let (carry, _) = connect(&carry_world, &arm, q_from, &q_release, &m.rrt)?;
    steps.motion("carry", &carry)?;
    let (q_at_release, object_after) = match set_down {
        Some((down, q_place, place)) => {
            steps.motion("set down", &down)?;
            (q_place, Some(place))
        }
        None => (q_release, None),
    };
    let q_opened = problem.with_hand(&q_at_release, &grasp.preshape_joints);
    // Opening and retreating: the released object (placed) may touch only the hand's links.
    let mut after = CollisionWorld::new(robot, &scene.obstacles);
    if let Some(place) = object_after {
        after.target = Some((scene.target.shape.clone(), place));
        after.target_touch_links = grip.hand_links();
    }
    let open = straight(
        &after,
        &problem.hand_dofs,
        &q_at_release,
        &q_opened,
        "releasing",
        &m.rrt,
    )?;
    steps.open(&problem.hand, &open)?;
    steps.detach(&problem.hand, grip.object);
    let palm_now = robot.palm_pose(&problem.hand, &q_opened)?;
    // Retreat: back along −P_d, up, or towards the robot, whichever the arm reaches freely.
    let shift = |v: Vector3<f64>| moved(&palm_now, v * m.pregrasp_distance);
    let mut candidates = vec![pregrasp_palm(&palm_now, m.pregrasp_distance)];
    if object_after.is_none() {
        candidates.insert(0, shift(Vector3::z()));
    }
    candidates.push(shift(Vector3::z()));
    candidates.push(shift(-Vector3::x()));
    let mut clear = after.clone();
    clear.target_touch_links.clear();
    let back = retreat(problem, &clear, &after, &q_opened, &candidates, params)?;
    steps.motion("retreat", &back)?;
    Ok(end_of(&q_opened, &back))
}

fn plan_pick_with(
    robot: &Robot,
    problem: &GraspProblem,
    task: &PickTask,
    valid: &ValidGrasp,
    params: &PlannerParams,
) -> Result<Planned> {
    let grip = Grip {
        problem,
        grasp: &problem.set.grasps[valid.index],
        object: task.object,
    };
    let mut steps = Steps::new(robot, &params.motion);
    let lifted = pick_up(&mut steps, &grip, valid, task.start, params)?;
    let q_end = deliver(&mut steps, &grip, &lifted.q, &task.destination, params)?;
    Ok((steps.list, q_end, lifted.approach_seconds))
}

/// One hand's use in a task: the hand, the chain that moves it, its grasp set for the object.
#[derive(Debug, Clone, Copy)]
pub struct HandUse<'a> {
    /// The hand.
    pub hand: &'a str,
    /// The chain that moves it to and from the table (`None`: the hand's own).
    pub chain: Option<&'a str>,
    /// The hand's grasp set for the object.
    pub set: &'a GraspSet,
}

/// A hand-over (the paper's regrasp task): the giving hand picks the object and holds it up
/// at the hand-over point, the taking hand grasps it there, the giving hand lets go and
/// returns to where it started, and the taking hand takes the object to `destination`.
#[derive(Debug, Clone)]
pub struct HandOverTask<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object (a body of the scene).
    pub object: &'a str,
    /// The hand that picks it.
    pub giver: HandUse<'a>,
    /// The hand that takes it over.
    pub taker: HandUse<'a>,
    /// Where the hands meet, robot frame: the object's centre is held there.
    pub hand_over_point: nalgebra::Point3<f64>,
    /// Where the taking hand puts the object.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

/// Candidate object poses at the hand-over, robot frame: the object's centre at `point`, its
/// orientation the one it was picked in, tilted by a quarter or half turn (or not) and turned
/// about the vertical.
fn hand_over_poses(scene: &PlanningScene, point: &nalgebra::Point3<f64>) -> Vec<Pose> {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let centre = scene.target.shape.compute_local_aabb().center();
    let tilts = [
        UnitQuaternion::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    ];
    let mut out = Vec::new();
    for tilt in tilts {
        for k in 0..HAND_OVER_HEADINGS {
            let yaw = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                k as f64 * TAU / HAND_OVER_HEADINGS as f64,
            );
            let rotation = yaw * tilt * scene.target_pose.rotation;
            let at = point.coords - rotation * centre.coords;
            out.push(Pose::from_parts(Translation3::from(at), rotation));
        }
    }
    out
}

/// How well a grasp's approach at `object_pose` points along `towards` (1: exactly).
fn facing(object_pose: &Pose, grasp: &Grasp, towards: &Vector3<f64>) -> f64 {
    ((object_pose * grasp.hand_pose).rotation * Vector3::z()).dot(towards)
}

/// Headings about the vertical of each tilt of the object at the hand-over.
const HAND_OVER_HEADINGS: usize = 8;

/// Hand-over grasp pairs tried for each grasp of the giving hand before the next one.
const HAND_OVER_TRIES: usize = 12;

/// Grasps of the taking hand tried at one hand-over pose before the next pose.
const HAND_OVER_TRIES_PER_POSE: usize = 2;

/// Plans a hand-over; see [`HandOverTask`]. The giving hand's grasps are taken in rank order
/// as in [`plan_pick`]; for each, the hand-over poses with the giving palm facing the taking
/// hand come first, and the taking hand's grasps are those valid at the destination too
/// (so that it can put the object down as it holds it), facing the giving hand first.
pub fn plan_hand_over(
    robot: &Robot,
    task: &HandOverTask,
    params: &PlannerParams,
) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let (giver, taker) = (&task.giver, &task.taker);
    let giver_hand = robot.hand(giver.hand)?;
    let taker_hand = robot.hand(taker.hand)?;
    if giver_hand.name == taker_hand.name {
        return Err(Error::InvalidInput(format!(
            "a hand-over needs two hands; both are '{}'",
            giver.hand
        )));
    }
    // At the hand-over each hand moves on its own chain: the giving hand must hold still
    // while the taking one closes, and the other way round.
    let giver_own = robot.chain(&giver_hand.chain)?;
    let taker_own = robot.chain(&taker_hand.chain)?;
    if giver_own.dofs.iter().any(|d| taker_own.dofs.contains(d)) {
        return Err(Error::InvalidInput(format!(
            "hands {} and {} share joints in their chains ({}, {}); a hand-over needs two arms \
             that move independently",
            giver.hand, taker.hand, giver_hand.chain, taker_hand.chain
        )));
    }
    let scene = PlanningScene::new(task.scene, task.object)?;
    let problem = GraspProblem::new(
        robot,
        giver.hand,
        giver.chain,
        giver.set,
        &scene,
        task.start,
    )?;
    // The taking hand's grasps that can put the object down at a place pose (with the giving
    // arm back where it started); every grasp for a drop.
    let place_ok: Vec<usize> = match &task.destination {
        Destination::Place { pose } => {
            let placed = scene.with_target_pose(scene.robot_base.inverse() * pose);
            let at_place = GraspProblem::new(
                robot,
                taker.hand,
                taker.chain,
                taker.set,
                &placed,
                task.start,
            )?;
            let mut ok = Vec::new();
            for i in 0..taker.set.len() {
                if at_place.validate(i, &params.validation)?.is_ok() {
                    ok.push(i);
                }
            }
            if ok.is_empty() {
                return Err(Error::NoValidGrasp(format!(
                    "none of the {} grasps of hand {} can put {} down at the place pose",
                    taker.set.len(),
                    taker.hand,
                    task.object
                )));
            }
            ok
        }
        Destination::Drop { .. } => (0..taker.set.len()).collect(),
    };
    // From the giving palm towards the taking one, at the start.
    let towards = (robot.palm_pose(taker.hand, task.start)?.translation.vector
        - robot.palm_pose(giver.hand, task.start)?.translation.vector)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::y);
    plan_in_rank_order(&problem, task.object, params, t0, |valid| {
        HandOverAttempt {
            task,
            problem: &problem,
            valid,
            place_ok: &place_ok,
            towards,
        }
        .plan(params)
    })
}

/// A hand-over planned from one valid grasp of the giving hand.
struct HandOverAttempt<'t, 'a> {
    task: &'t HandOverTask<'a>,
    problem: &'t GraspProblem<'t>,
    valid: &'t ValidGrasp,
    place_ok: &'t [usize],
    towards: Vector3<f64>,
}

impl HandOverAttempt<'_, '_> {
    /// The giving hand's grip on the object.
    fn giver_grip(&self) -> Grip<'_, '_> {
        Grip {
            problem: self.problem,
            grasp: &self.problem.set.grasps[self.valid.index],
            object: self.task.object,
        }
    }

    fn plan(&self, params: &PlannerParams) -> Result<Planned> {
        let (task, problem) = (self.task, self.problem);
        let robot = problem.robot;
        let scene = problem.scene;
        let giver_grip = self.giver_grip();
        let mut steps = Steps::new(robot, &params.motion);
        let lifted = pick_up(&mut steps, &giver_grip, self.valid, task.start, params)?;
        let carry_world = giver_grip.holding_world();
        let mut poses = hand_over_poses(scene, &task.hand_over_point);
        poses.sort_by(|a, b| {
            facing(b, giver_grip.grasp, &self.towards).total_cmp(&facing(
                a,
                giver_grip.grasp,
                &self.towards,
            ))
        });
        let mut last_error = None;
        let mut tries = 0;
        for object_pose in &poses {
            let mut tries_here = 0;
            let palm = object_pose * giver_grip.grasp.hand_pose;
            let q_meet = match palm_ik(
                problem,
                &carry_world,
                &palm,
                &lifted.q,
                &params.validation.ik,
                "the hand-over pose",
            ) {
                Ok(q) => q,
                Err(e) => {
                    last_error = Some(e);
                    continue;
                }
            };
            let meeting = scene.with_target_pose(*object_pose);
            let taker_hand = robot.hand(task.taker.hand)?;
            let mut taker = GraspProblem::new(
                robot,
                task.taker.hand,
                Some(&taker_hand.chain),
                task.taker.set,
                &meeting,
                &q_meet,
            )?;
            taker.holding_links = giver_grip.hand_links();
            let mut order = self.place_ok.to_vec();
            let away = -self.towards;
            let score = |i: usize| facing(object_pose, &task.taker.set.grasps[i], &away);
            order.sort_by(|&a, &b| score(b).total_cmp(&score(a)));
            for i in order {
                let Ok(taken) = taker.validate(i, &params.validation)? else {
                    continue;
                };
                let mut attempt = steps.clone();
                match self.exchange(&mut attempt, &taker, &taken, &lifted.q, &q_meet, params) {
                    Ok(q_end) => return Ok((attempt.list, q_end, lifted.approach_seconds)),
                    Err(e) => {
                        tracing::debug!("hand-over with grasp {i} of {}: {e}", task.taker.hand);
                        last_error = Some(e);
                    }
                }
                tries += 1;
                tries_here += 1;
                if tries >= HAND_OVER_TRIES || tries_here >= HAND_OVER_TRIES_PER_POSE {
                    break;
                }
            }
            if tries >= HAND_OVER_TRIES {
                break;
            }
        }
        Err(last_error.unwrap_or_else(|| {
            Error::Unreachable(format!(
                "no grasp of hand {} reaches {} at the hand-over point and puts it down",
                task.taker.hand, task.object
            ))
        }))
    }

    /// From the object lifted (`q_lift`): carry it to the hand-over (`q_meet`), the taking
    /// hand grasps it (`taken`), the giving one lets go, retreats and returns, and the taking
    /// one delivers it. Returns the final configuration.
    fn exchange(
        &self,
        steps: &mut Steps,
        taker: &GraspProblem,
        taken: &ValidGrasp,
        q_lift: &[f64],
        q_meet: &[f64],
        params: &PlannerParams,
    ) -> Result<Vec<f64>> {
        let (task, giver) = (self.task, self.problem);
        let (robot, scene, m) = (giver.robot, giver.scene, &params.motion);
        let giver_grip = self.giver_grip();
        let taker_grip = Grip {
            problem: taker,
            grasp: &taker.set.grasps[taken.index],
            object: task.object,
        };
        // The giving hand holds the object up at the hand-over point.
        let carry_world = giver_grip.holding_world();
        let (carry, _) = connect(&carry_world, &chain_dofs(giver)?, q_lift, q_meet, &m.rrt)?;
        steps.motion("carry to the hand-over", &carry)?;
        // The taking hand opens, approaches, moves in (it may touch the object now) and closes.
        let taker_arm = chain_dofs(taker)?;
        let q_taker_open = taker.with_hand(q_meet, &taker_grip.grasp.preshape_joints);
        let open = straight(
            &carry_world,
            &taker.hand_dofs,
            q_meet,
            &q_taker_open,
            "opening the taking hand",
            &m.rrt,
        )?;
        steps.open(&taker.hand, &open)?;
        // Held up in front of the chest the taking arm may be near the end of its reach:
        // back off less when the full distance is out of it.
        let mut q_pre = Err(Error::Unreachable(
            "the taking hand's pre-grasp pose".into(),
        ));
        for fraction in [1.0, 0.5, 0.25] {
            let pre = pregrasp_palm(&taken.palm, fraction * m.pregrasp_distance);
            q_pre = palm_ik(
                taker,
                &carry_world,
                &pre,
                &taken.q_open,
                &params.validation.ik,
                "the taking hand's pre-grasp pose",
            );
            if q_pre.is_ok() {
                break;
            }
        }
        let q_pre = q_pre?;
        let (approach, _) = connect(&carry_world, &taker_arm, &q_taker_open, &q_pre, &m.rrt)?;
        steps.motion("approach the hand-over", &approach)?;
        let meet_world = giver_grip.holding_world_touching(Vec::new(), taker_grip.hand_links());
        let move_in = straight(
            &meet_world,
            &taker_arm,
            &q_pre,
            &taken.q_open,
            "the taking hand moving in",
            &m.rrt,
        )?;
        steps.motion("move in", &move_in)?;
        let close = straight(
            &meet_world,
            &taker.hand_dofs,
            &taken.q_open,
            &taken.q_closed,
            "closing the taking hand",
            &m.rrt,
        )?;
        steps.close(&taker.hand, &close)?;
        steps.attach(&taker.hand, task.object);
        // Now in the taking hand: the giving hand opens (touching it) and lets go.
        let release_world = taker_grip.holding_world_touching(Vec::new(), giver_grip.hand_links());
        let q_released = giver.with_hand(&taken.q_closed, &giver_grip.grasp.preshape_joints);
        let open = straight(
            &release_world,
            &giver.hand_dofs,
            &taken.q_closed,
            &q_released,
            "releasing the giving hand",
            &m.rrt,
        )?;
        steps.open(&giver.hand, &open)?;
        steps.detach(&giver.hand, task.object);
        // The giving hand backs off on its own chain (the body holds still, and so does the
        // object), then its arm returns to where it started.
        let giver_hand = robot.hand(&giver.hand)?;
        let giver_alone = GraspProblem::new(
            robot,
            &giver.hand,
            Some(&giver_hand.chain),
            giver.set,
            taker.scene,
            &q_released,
        )?;
        let palm_now = robot.palm_pose(&giver.hand, &q_released)?;
        let shift = |v: Vector3<f64>| moved(&palm_now, v * m.pregrasp_distance);
        let candidates = [
            pregrasp_palm(&palm_now, m.pregrasp_distance),
            shift(-self.towards),
            shift(-Vector3::x()),
            shift(Vector3::z()),
        ];
        let in_taker = taker_grip.holding_world();
        let own = chain_dofs(&giver_alone)?;
        let back = match retreat(
            &giver_alone,
            &in_taker,
            &release_world,
            &q_released,
            &candidates,
            params,
        ) {
            Ok(b) => b,
            // A 6-DOF arm stretched to the hand-over may reach no exact palm pose nearby:
            // back off in joint space, part of the way to where the arm started, to the
            // first configuration clear of the object.
            Err(e) => [0.2, 0.35, 0.5]
                .iter()
                .find_map(|f| {
                    let part: Vec<f64> = own
                        .iter()
                        .map(|&d| q_released[d] + f * (task.start[d] - q_released[d]))
                        .collect();
                    let goal = with_dofs(&q_released, &own, &part);
                    if !in_taker.is_free(&goal) {
                        return None;
                    }
                    straight(
                        &release_world,
                        &own,
                        &q_released,
                        &goal,
                        "retreating",
                        &m.rrt,
                    )
                    .ok()
                })
                .ok_or(e)?,
        };
        steps.motion("retreat", &back)?;
        let q_back = end_of(&q_released, &back);
        let q_home = with_dofs(&q_back, &own, &pick_dofs(task.start, &own));
        let (home, _) = connect(&in_taker, &own, &q_back, &q_home, &m.rrt)?;
        steps.motion("return", &home)?;
        // The taking hand, on its configured chain, takes the object to the destination.
        let taker_chain = GraspProblem::new(
            robot,
            &taker.hand,
            task.taker.chain,
            taker.set,
            scene,
            &q_home,
        )?;
        let delivery = Grip {
            problem: &taker_chain,
            grasp: taker_grip.grasp,
            object: task.object,
        };
        deliver(steps, &delivery, &q_home, &task.destination, params)
    }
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
fn all_obstacles(scene: &Scene) -> Result<robots::Environment> {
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
