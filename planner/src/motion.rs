//! Motion primitives of the task plans: RRT-Connect paths between configurations of a chain
//! ([`crate::rrt`]), straight palm moves by IK, timing at the joints' velocity limits, the
//! pre-grasp palm, and the plan's steps as they are built.

use nalgebra::{Translation3, Vector3};
use robots::{IkMode, IkOptions, Pose, Robot};

use crate::collision_world::CollisionWorld;
use crate::params::{MotionParams, PlannerParams};
use crate::rrt::{self, JointBounds, RrtParams};
use crate::validation::{GraspProblem, ValidGrasp};
use crate::{Error, Result};
use plan::{Action, Step, Trajectory};

/// A motion through joint-space waypoints of some joints.
pub(crate) struct Motion {
    pub(crate) dofs: Vec<usize>,
    pub(crate) waypoints: Vec<Vec<f64>>,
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
pub(crate) fn bounds(robot: &Robot, dofs: &[usize]) -> JointBounds {
    let limits = robot.model.dof_limits();
    JointBounds {
        lower: dofs.iter().map(|&d| limits[d].lower).collect(),
        upper: dofs.iter().map(|&d| limits[d].upper).collect(),
    }
}

pub(crate) fn pick_dofs(q: &[f64], dofs: &[usize]) -> Vec<f64> {
    dofs.iter().map(|&d| q[d]).collect()
}

/// `base` with the joints `dofs` set to `values`.
pub(crate) fn with_dofs(base: &[f64], dofs: &[usize], values: &[f64]) -> Vec<f64> {
    let mut q = base.to_vec();
    for (&d, &v) in dofs.iter().zip(values) {
        q[d] = v;
    }
    q
}

/// `pose` moved by `by` (world frame), its orientation kept.
pub(crate) fn moved(pose: &Pose, by: Vector3<f64>) -> Pose {
    Translation3::from(by) * pose
}

/// RRT-Connect between two full configurations, moving only `dofs`.
pub(crate) fn connect(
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
    // returned is always checked at `params.edge_resolution`. Only a spent iteration budget
    // (or an invalid endpoint) leads to the second search; the wall-clock safety deadline fails
    // the motion.
    let coarse = RrtParams {
        edge_resolution: params.edge_resolution * 4.0,
        ..params.clone()
    };
    let quick = match rrt::rrt_connect(&a, &b, &joint_bounds, &free, &coarse) {
        Ok(p) => Some(p),
        Err(e @ Error::PlanningDeadline { .. }) => return Err(e),
        Err(_) => None,
    };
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
pub(crate) fn straight(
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
pub(crate) fn timed(robot: &Robot, motion: &Motion, params: &MotionParams) -> Result<Trajectory> {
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
pub(crate) fn palm_ik(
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

pub(crate) fn chain_dofs(problem: &GraspProblem) -> Result<Vec<usize>> {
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

/// The steps of a plan as it is built, each motion timed as it is added.
#[derive(Clone)]
pub(crate) struct Steps<'r> {
    pub(crate) robot: &'r Robot,
    pub(crate) params: &'r MotionParams,
    pub(crate) list: Vec<Step>,
}

impl<'r> Steps<'r> {
    pub(crate) fn new(robot: &'r Robot, params: &'r MotionParams) -> Self {
        Steps {
            robot,
            params,
            list: Vec::new(),
        }
    }

    /// Times `motion` and adds the step `step` makes of its trajectory.
    pub(crate) fn timed(
        &mut self,
        motion: &Motion,
        step: impl FnOnce(Trajectory) -> Step,
    ) -> Result<()> {
        let trajectory = timed(self.robot, motion, self.params)?;
        self.list.push(step(trajectory));
        Ok(())
    }

    pub(crate) fn motion(&mut self, label: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::new(label, Action::Move(trajectory))
        })
    }

    pub(crate) fn open(&mut self, hand: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::of_kind(Action::OpenHand {
                hand: hand.into(),
                trajectory,
            })
        })
    }

    pub(crate) fn close(&mut self, hand: &str, motion: &Motion) -> Result<()> {
        self.timed(motion, |trajectory| {
            Step::of_kind(Action::CloseHand {
                hand: hand.into(),
                trajectory,
            })
        })
    }

    pub(crate) fn attach(&mut self, hand: &str, object: &str) {
        self.list.push(Step::of_kind(Action::Attach {
            hand: hand.into(),
            object: object.into(),
        }));
    }

    pub(crate) fn detach(&mut self, hand: &str, object: &str) {
        self.list.push(Step::of_kind(Action::Detach {
            hand: hand.into(),
            object: object.into(),
        }));
    }
}

/// The end configuration of a motion: `from` with the motion's last waypoint.
pub(crate) fn end_of(from: &[f64], motion: &Motion) -> Vec<f64> {
    match motion.waypoints.last() {
        Some(last) => with_dofs(from, &motion.dofs, last),
        None => from.to_vec(),
    }
}
