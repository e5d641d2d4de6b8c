//! Motion primitives of the task plans: RRT-Connect paths between configurations of a chain
//! ([`crate::rrt`]), straight palm moves by IK, timing within the joints' velocity and
//! acceleration limits, the pre-grasp palm, and the plan's steps as they are built.

use std::cell::RefCell;

use nalgebra::{Translation3, Vector3};
use robots::{IkMode, IkOptions, Pose, Robot};

use crate::collision_world::{CheckCache, CollisionWorld};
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

/// The collision predicate of a motion of `dofs` from `from`: whether `from` with those joints
/// set to the values given is free ([`with_dofs`] into one buffer, which every call overwrites
/// at the same joints, instead of a new configuration per check), the links that the joints
/// do not move placed once ([`CollisionWorld::is_free_cached`]).
fn free_on<'w>(
    world: &'w CollisionWorld,
    from: &[f64],
    dofs: &'w [usize],
) -> impl Fn(&[f64]) -> bool + 'w {
    let state = RefCell::new((from.to_vec(), CheckCache::default()));
    move |x: &[f64]| {
        let mut state = state.borrow_mut();
        let (q, cache) = &mut *state;
        for (&d, &v) in dofs.iter().zip(x) {
            q[d] = v;
        }
        world.is_free_cached(q, cache)
    }
}

/// RRT-Connect between two full configurations, moving only `dofs`.
pub(crate) fn connect(
    world: &CollisionWorld,
    dofs: &[usize],
    from: &[f64],
    to: &[f64],
    params: &RrtParams,
) -> Result<(Motion, usize)> {
    let free = free_on(world, from, dofs);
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
    let free = free_on(world, from, dofs);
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

/// Shortest duration of the motion between two waypoints (s): a segment whose joints barely
/// move (or not at all) still takes this long, so that its points' times stay well apart.
/// Stretching a whole segment's profile keeps it within the limits (velocities scale with
/// 1/c, accelerations with 1/c²); stretching single intervals, as the timing before the
/// acceleration limits did, would not.
const MIN_SEGMENT_DURATION: f64 = 0.01;

/// The time law of one straight segment between two waypoints: the path parameter
/// s ∈ [0, 1] (q = a + s (b − a)) follows a trapezoidal speed profile from rest to rest —
/// constant acceleration `accel` up to `speed`, cruise, the mirror deceleration — or a
/// triangular one when the segment is too short to reach `speed`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SegmentProfile {
    /// Largest ṡ (1/s).
    speed: f64,
    /// Largest |s̈| (1/s²).
    accel: f64,
    /// s at the end of the acceleration phase (0.5 for a triangle).
    s_ramp: f64,
    /// Duration of the acceleration phase (s).
    t_ramp: f64,
    /// Duration of the whole profile (s).
    duration: f64,
}

impl SegmentProfile {
    /// The fastest profile from `a` to `b` (joints `dofs`) within `speed_scale` of each
    /// joint's velocity limit and `accel_scale` of its acceleration limit, stretched to
    /// [`MIN_SEGMENT_DURATION`] when shorter.
    fn new(
        robot: &Robot,
        dofs: &[usize],
        a: &[f64],
        b: &[f64],
        params: &MotionParams,
    ) -> Result<SegmentProfile> {
        let limits = robot.model.dof_limits();
        let accelerations = robot.dof_accelerations();
        let (mut speed, mut accel) = (f64::INFINITY, f64::INFINITY);
        for (k, &d) in dofs.iter().enumerate() {
            let delta = (b[k] - a[k]).abs();
            if delta == 0.0 {
                continue;
            }
            let v = limits[d].velocity * params.speed_scale;
            if v.is_nan() || v <= 0.0 {
                return Err(Error::InvalidInput(format!(
                    "joint '{}' has no velocity limit but must move",
                    robot.model.joints[robot.model.dofs[d]].name
                )));
            }
            // Joint k moves delta·ṡ and accelerates delta·s̈.
            speed = speed.min(v / delta);
            accel = accel.min(accelerations[d] * params.accel_scale / delta);
        }
        if !speed.is_finite() {
            // Nothing moves: a wait, at rest all along.
            return Ok(SegmentProfile {
                speed: 1.0 / MIN_SEGMENT_DURATION,
                accel: f64::INFINITY,
                s_ramp: 0.0,
                t_ramp: 0.0,
                duration: MIN_SEGMENT_DURATION,
            });
        }
        let mut profile = SegmentProfile::fastest(speed, accel);
        if profile.duration < MIN_SEGMENT_DURATION {
            let c = MIN_SEGMENT_DURATION / profile.duration;
            profile = SegmentProfile::fastest(speed / c, accel / (c * c));
        }
        Ok(profile)
    }

    /// The profile of a unit path at most `speed` and `accel`.
    fn fastest(speed: f64, accel: f64) -> SegmentProfile {
        if speed * speed >= accel {
            // Triangle: accelerate over the first half, decelerate over the second.
            let t_ramp = (1.0 / accel).sqrt();
            SegmentProfile {
                speed: accel * t_ramp,
                accel,
                s_ramp: 0.5,
                t_ramp,
                duration: 2.0 * t_ramp,
            }
        } else {
            let t_ramp = speed / accel;
            SegmentProfile {
                speed,
                accel,
                s_ramp: 0.5 * speed * t_ramp,
                t_ramp,
                duration: t_ramp + 1.0 / speed,
            }
        }
    }

    /// The time (s from the segment's start) at which the path parameter reaches `s`.
    fn time_at(&self, s: f64) -> f64 {
        if s >= 1.0 {
            self.duration
        } else if !self.accel.is_finite() {
            s * self.duration
        } else if s <= self.s_ramp {
            (2.0 * s / self.accel).sqrt()
        } else if s < 1.0 - self.s_ramp {
            self.t_ramp + (s - self.s_ramp) / self.speed
        } else {
            self.duration - (2.0 * (1.0 - s) / self.accel).sqrt()
        }
    }
}

/// Times a motion. The points are the motion's waypoints densified to
/// [`MotionParams::max_joint_step`]; along each straight segment between two waypoints the
/// robot follows a [`SegmentProfile`] from rest to rest, so that every joint stays within
/// `speed_scale` of its velocity limit and `accel_scale` of its acceleration limit. Sampled
/// at any points, such a profile keeps the finite-difference velocities and accelerations the
/// executor and the replay check ([`plan::check::check_acceleration`]) within those bounds too,
/// waypoints included, where the motion comes to rest and turns.
pub(crate) fn timed(robot: &Robot, motion: &Motion, params: &MotionParams) -> Result<Trajectory> {
    // The first waypoint (none for an empty motion), checked as densify checks every one.
    let first = &motion.waypoints[..motion.waypoints.len().min(1)];
    let mut positions = rrt::densify(first, params.max_joint_step)?;
    let mut times = vec![0.0; positions.len()];
    for w in motion.waypoints.windows(2) {
        let profile = SegmentProfile::new(robot, &motion.dofs, &w[0], &w[1], params)?;
        // Densified one segment at a time, these are the points densify gives the whole path.
        let dense = rrt::densify(w, params.max_joint_step)?;
        let n = (dense.len() - 1) as f64;
        let t0 = times.last().copied().unwrap_or(0.0);
        for (i, q) in dense.into_iter().enumerate().skip(1) {
            // The fraction densify interpolated the point at.
            times.push(t0 + profile.time_at(i as f64 / n));
            positions.push(q);
        }
    }
    Ok(Trajectory {
        joint_names: motion
            .dofs
            .iter()
            .map(|&d| robot.model.joints[robot.model.dofs[d]].name.clone())
            .collect(),
        times,
        positions,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan_replay::RobotJoints;
    use plan::check::check_acceleration;
    use plan::{check_trajectory, JointLimits, Tolerances};

    /// The robot's limits as the replay checks them.
    fn limits(robot: &Robot) -> Vec<JointLimits> {
        RobotJoints::new(robot).limits
    }

    /// The right arm from home through two turns, a repeated waypoint and a tiny step.
    fn arm_motion(robot: &Robot) -> Motion {
        let dofs = robot.chain("right_arm").unwrap().dofs.clone();
        let home = pick_dofs(&robot.named_pose("home").unwrap(), &dofs);
        let mut far = home.clone();
        far[0] -= 1.2; // a long segment: ramps and a cruise
        far[2] += 0.3;
        let mut back = far.clone();
        back[0] += 0.1; // a short one, reversing joint 0: a triangle
        back[3] -= 0.05;
        let mut tiny = back.clone();
        tiny[1] += 1e-6;
        Motion {
            dofs,
            waypoints: vec![home, far.clone(), back.clone(), back, tiny],
        }
    }

    /// The largest |a_k| / (accel_scale × limit) and |v_k| / (speed_scale × limit) of a
    /// trajectory, by the executor's finite-difference rule.
    fn peak_ratios(robot: &Robot, t: &Trajectory, dofs: &[usize], p: &MotionParams) -> (f64, f64) {
        let l = limits(robot);
        let n = t.times.len();
        let (mut acc, mut vel) = (0.0f64, 0.0f64);
        for (c, &d) in dofs.iter().enumerate() {
            let v: Vec<f64> = (0..n - 1)
                .map(|k| {
                    (t.positions[k + 1][c] - t.positions[k][c]) / (t.times[k + 1] - t.times[k])
                })
                .collect();
            for k in 0..n {
                let (vb, db) = if k > 0 {
                    (v[k - 1], t.times[k] - t.times[k - 1])
                } else {
                    (0.0, 0.0)
                };
                let (va, da) = if k + 1 < n {
                    (v[k], t.times[k + 1] - t.times[k])
                } else {
                    (0.0, 0.0)
                };
                acc = acc
                    .max((2.0 * (va - vb) / (db + da)).abs() / (l[d].acceleration * p.accel_scale));
            }
            for x in &v {
                vel = vel.max(x.abs() / (l[d].velocity * p.speed_scale));
            }
        }
        (acc, vel)
    }

    #[test]
    fn a_timed_motion_keeps_its_points_and_stays_within_velocity_and_acceleration() {
        let robot = robots::load_robot("hrp2").unwrap();
        let motion = arm_motion(&robot);
        let params = MotionParams::default();
        let t = timed(&robot, &motion, &params).unwrap();
        // The points are densify's, bit for bit; only the times are the profile's.
        assert_eq!(
            t.positions,
            rrt::densify(&motion.waypoints, params.max_joint_step).unwrap()
        );
        assert_eq!(t.times.len(), t.positions.len());
        assert_eq!(t.times[0], 0.0);
        let ids = check_trajectory(&t, &RobotJoints::new(&robot), &Tolerances::REPLAY).unwrap();
        assert_eq!(ids, motion.dofs);
        check_acceleration(&t, &ids, &limits(&robot), &Tolerances::REPLAY).unwrap();
        // Within the scaled limits, and reaching them: the long segment cruises at
        // speed_scale of joint 0's limit, the ramps accelerate at accel_scale of its limit.
        let (acc, vel) = peak_ratios(&robot, &t, &motion.dofs, &params);
        assert!(acc <= 1.0 + 1e-9 && acc > 0.9, "acceleration ratio {acc}");
        assert!(vel <= 1.0 + 1e-9 && vel > 0.99, "velocity ratio {vel}");
        // At rest at the start, at the end and at every waypoint: the first and last
        // intervals are the slowest of their segments.
        let speed = |k: usize| {
            (0..motion.dofs.len())
                .map(|c| (t.positions[k + 1][c] - t.positions[k][c]).abs())
                .fold(0.0, f64::max)
                / (t.times[k + 1] - t.times[k])
        };
        let n = t.times.len();
        assert!(
            speed(0) < 0.25 * speed(n / 4),
            "{} {}",
            speed(0),
            speed(n / 4)
        );
        // The long segment: 1.2 rad of joint 0 at 1.75 rad/s and 5 rad/s² takes
        // 0.35 + 1.2 / 1.75 s.
        let first_waypoint_end = t
            .positions
            .iter()
            .position(|q| q == &motion.waypoints[1])
            .unwrap();
        let expected = 0.35 + 1.2 / 1.75;
        assert!(
            (t.times[first_waypoint_end] - expected).abs() < 1e-9,
            "{}",
            t.times[first_waypoint_end]
        );
        // The repeated waypoint and the 1e-6 rad step each take the shortest segment time.
        let total = *t.times.last().unwrap();
        assert!((t.times[n - 1] - t.times[n - 2] - MIN_SEGMENT_DURATION).abs() < 1e-12);
        assert!((t.times[n - 2] - t.times[n - 3] - MIN_SEGMENT_DURATION).abs() < 1e-12);
        assert!(total > expected);
    }

    #[test]
    fn harsher_scales_give_faster_motions_still_within_the_limits() {
        let robot = robots::load_robot("hrp2").unwrap();
        let motion = arm_motion(&robot);
        let slow = MotionParams::default();
        let fast = MotionParams {
            speed_scale: 1.0,
            accel_scale: 1.0,
            ..MotionParams::default()
        };
        let (ts, tf) = (
            timed(&robot, &motion, &slow).unwrap(),
            timed(&robot, &motion, &fast).unwrap(),
        );
        assert_eq!(ts.positions, tf.positions);
        assert!(tf.times.last() < ts.times.last());
        check_acceleration(&tf, &motion.dofs, &limits(&robot), &Tolerances::REPLAY).unwrap();
        let (acc, vel) = peak_ratios(&robot, &tf, &motion.dofs, &fast);
        assert!(acc <= 1.0 + 1e-9 && vel <= 1.0 + 1e-9, "{acc} {vel}");
    }

    #[test]
    fn one_waypoint_is_one_point_at_rest_and_none_is_no_point() {
        let robot = robots::load_robot("hrp2").unwrap();
        let params = MotionParams::default();
        let one = Motion {
            dofs: vec![0, 1],
            waypoints: vec![vec![0.1, 0.2]],
        };
        let t = timed(&robot, &one, &params).unwrap();
        assert_eq!((t.times, t.positions), (vec![0.0], vec![vec![0.1, 0.2]]));
        let none = Motion {
            dofs: vec![0],
            waypoints: vec![],
        };
        let t = timed(&robot, &none, &params).unwrap();
        assert!(t.times.is_empty() && t.positions.is_empty());
    }

    #[test]
    fn a_profile_is_a_trapezoid_or_a_triangle_from_rest_to_rest() {
        // 1 /s at most, 4 /s²: 0.25 s ramps over 0.125 each, 0.75 s cruise.
        let p = SegmentProfile::fastest(1.0, 4.0);
        assert_eq!((p.s_ramp, p.t_ramp, p.duration), (0.125, 0.25, 1.25));
        assert_eq!(p.time_at(0.0), 0.0);
        assert!((p.time_at(0.125) - 0.25).abs() < 1e-15);
        assert!((p.time_at(0.5) - 0.625).abs() < 1e-15);
        assert!((p.time_at(1.0 - 0.5 * 4.0 * 0.01) - (1.25 - 0.1)).abs() < 1e-12);
        assert_eq!(p.time_at(1.0), 1.25);
        // Too short to reach 3 /s at 4 /s²: the peak is 2 /s at 0.5 s.
        let p = SegmentProfile::fastest(3.0, 4.0);
        assert_eq!(
            (p.speed, p.s_ramp, p.t_ramp, p.duration),
            (2.0, 0.5, 0.5, 1.0)
        );
        assert!((p.time_at(0.5) - 0.5).abs() < 1e-15);
    }
}
