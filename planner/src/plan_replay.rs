//! Replaying a plan as the executor and the sim bridge run it, and checking it with the
//! `robots` crate's collision queries rather than the planner's own [`crate::collision_world`]: a second
//! look at what the planner promised.
//!
//! The robot moves through every trajectory point and every configuration between them (at a
//! set joint resolution); objects follow the hands that hold them as the sim bridge moves them
//! ([`scene::object_follow`]). Checked at every configuration:
//! - each step starts where the last ended, times increase, positions, velocities and
//!   accelerations stay within the model's limits ([`plan::check_trajectory`] and
//!   [`plan::check::check_acceleration`], with [`Tolerances::REPLAY`]);
//! - the robot hits neither itself nor a fixed body (table, obstacle, container);
//! - no link touches an object, except the links of a hand that grasps that object in the plan;
//! - a held object hits no fixed body, except in the motion right after it is taken (the lift
//!   off what it stood on) and right before it is let go (the set-down).
//!
//! [`check_recorded_configuration`] checks a configuration the robot was recorded in against
//! a scene frame ([`FrameBodies`]) with the same allowances: no self-collision, no fixed body
//! hit, and no object touched but by the links of a hand that grasps it.

use std::collections::{BTreeSet, HashMap};

use nalgebra::Point3;
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use robots::{Environment, Pose, Robot};

use crate::rrt;
use crate::{Error, Result};
use plan::{Action, JointLimits, Joints, StartCheck, Step, Tolerances, Trajectory};
use scene::object_follow::FollowedObject;
use scene::scene::{BodyKind, Scene};

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// Configurations checked.
    pub configurations: usize,
    /// The robot's configuration at the end.
    pub final_q: Vec<f64>,
    /// Every object's pose at the end (robot frame), where it was let go or still held.
    pub object_poses: Vec<(String, Pose)>,
    /// What is wrong, each with its step; empty when the plan is sound.
    pub problems: Vec<String>,
}

struct Object {
    name: String,
    shape: SharedShape,
    /// Its pose (robot frame) and the hands that hold it.
    follow: FollowedObject,
    /// Links of the hands that grasp it somewhere in the plan.
    touch_links: BTreeSet<usize>,
}

/// Replays `steps` from `start` among the bodies of `scene`; see the module documentation.
/// `resolution` is the largest joint change (radians) between checked configurations.
/// Errors are for inputs that cannot be replayed at all (an unknown joint, hand or object, a
/// configuration of the wrong length); what is merely wrong is in the report's `problems`.
pub fn replay_plan(
    robot: &Robot,
    scene: &Scene,
    steps: &[Step],
    start: &[f64],
    resolution: f64,
) -> Result<ReplayReport> {
    robot.model.check_config(start)?;
    let to_robot = scene.robot_base()?.inverse();
    let mut fixed = Vec::new();
    let mut objects: Vec<Object> = Vec::new();
    for b in &scene.bodies {
        let pose = to_robot * b.pose()?;
        match b.kind {
            BodyKind::RobotBase => {}
            BodyKind::TargetObject => objects.push(Object {
                name: b.name.clone(),
                shape: robots::load_object(&b.model)?.shape,
                follow: FollowedObject::new(pose),
                touch_links: BTreeSet::new(),
            }),
            _ => fixed.push(robots::load_object(&b.model)?.body(&b.name, pose)),
        }
    }
    let fixed = Environment::from_bodies(fixed)?;
    let object_index = |objects: &[Object], name: &str| -> Result<usize> {
        objects.iter().position(|o| o.name == name).ok_or_else(|| {
            Error::Scene(scene::Error::UnknownObject {
                name: name.to_string(),
                known: objects
                    .iter()
                    .map(|o| o.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        })
    };
    for s in steps {
        if let Action::Attach { hand, object } | Action::Detach { hand, object } = &s.action {
            let links = robot.hand(hand)?.links.clone();
            let i = object_index(&objects, object)?;
            objects[i].touch_links.extend(links);
        }
    }
    // Where a held object may rest on something: the trajectory right after it is taken off
    // its support (the first hand takes it), and the motions from the last trajectory before
    // it is let go onto one (the last hand lets go) to that release.
    let mut may_rest: Vec<(usize, usize)> = Vec::new();
    let mut holding = vec![0usize; objects.len()];
    for (k, s) in steps.iter().enumerate() {
        let is_trajectory = |j: &usize| matches!(steps[*j].action, Action::Move(_));
        match &s.action {
            Action::Attach { object, .. } => {
                let i = object_index(&objects, object)?;
                holding[i] += 1;
                if holding[i] == 1 {
                    if let Some(j) = (k + 1..steps.len()).find(is_trajectory) {
                        may_rest.push((j, i));
                    }
                }
            }
            Action::Detach { object, .. } => {
                let i = object_index(&objects, object)?;
                holding[i] = holding[i].saturating_sub(1);
                if holding[i] == 0 {
                    let from = (0..k).rev().find(is_trajectory).unwrap_or(0);
                    may_rest.extend((from..k).map(|j| (j, i)));
                }
            }
            _ => {}
        }
    }
    let joints = RobotJoints::new(robot);
    let dof_limits: Vec<JointLimits> = robot
        .model
        .dof_names()
        .into_iter()
        .filter_map(|n| joints.joint(n).map(|(_, l)| l))
        .collect();
    let mut q = start.to_vec();
    let mut report = ReplayReport {
        configurations: 0,
        final_q: Vec::new(),
        object_poses: Vec::new(),
        problems: Vec::new(),
    };
    for (k, step) in steps.iter().enumerate() {
        let (what, trajectory) = match &step.action {
            Action::Move(trajectory) => (step.label.clone(), trajectory),
            Action::CloseHand { hand, trajectory } => (format!("closing {hand}"), trajectory),
            Action::OpenHand { hand, trajectory } => (format!("opening {hand}"), trajectory),
            Action::Attach { hand, object } => {
                let i = object_index(&objects, object)?;
                let palm = robot.palm_pose(hand, &q)?;
                if !objects[i].follow.attach(hand, &palm) {
                    report
                        .problems
                        .push(format!("step {k}: {hand} already holds {object}"));
                }
                continue;
            }
            Action::Detach { hand, object } => {
                let i = object_index(&objects, object)?;
                robot.hand(hand)?;
                if !objects[i].follow.detach(hand, |h| robot.palm_pose(h, &q))? {
                    report.problems.push(format!(
                        "step {k}: {hand} lets go of {object}, which it does not hold"
                    ));
                }
                continue;
            }
        };
        let label = format!("step {k} ({what})");
        let dofs = trajectory_dofs(robot, trajectory)?;
        // The one trajectory check, with the replay's tolerances; the start is where the
        // replay has the robot, whatever the earlier steps did.
        let checked = plan::check_trajectory(trajectory, &joints, &Tolerances::REPLAY)
            .map_err(|p| p.to_string())
            .and_then(|_| {
                StartCheck::new(&q, Tolerances::REPLAY.start)
                    .follow(&step.reference(k), trajectory, &dofs)
                    .map_err(|p| p.to_string())
            })
            .and_then(|_| {
                // Each motion from rest to rest: the planner's trajectories start and end
                // still, so no plan needs a join of two steps to be checked across.
                plan::check::check_acceleration(trajectory, &dofs, &dof_limits, &Tolerances::REPLAY)
                    .map_err(|p| p.to_string())
            });
        if let Err(p) = checked {
            report.problems.push(format!("{label}: {p}"));
        }
        let dense = rrt::densify(&trajectory.positions, resolution)?;
        let resting: Vec<usize> = may_rest
            .iter()
            .filter(|(j, _)| *j == k)
            .map(|(_, i)| *i)
            .collect();
        for x in &dense {
            for (&d, &v) in dofs.iter().zip(x) {
                q[d] = v;
            }
            report.configurations += 1;
            if let Some(p) = check_configuration(robot, &fixed, &mut objects, &q, &resting)? {
                report.problems.push(format!("{label}: {p}"));
                // One report per step: the first configuration that is wrong.
                break;
            }
        }
        // The step ends exactly at its last point.
        if let Some(last) = trajectory.positions.last() {
            for (&d, &v) in dofs.iter().zip(last) {
                q[d] = v;
            }
        }
    }
    report.final_q = q;
    report.object_poses = objects
        .into_iter()
        .map(|o| (o.name, o.follow.pose))
        .collect();
    Ok(report)
}

fn trajectory_dofs(robot: &Robot, t: &Trajectory) -> Result<Vec<usize>> {
    t.joint_names
        .iter()
        .map(|n| robot.model.dof_id(n).map_err(Error::from))
        .collect()
}

/// The robot's joints as the trajectory check finds them.
pub(crate) struct RobotJoints<'r> {
    robot: &'r Robot,
    /// Position, velocity and acceleration limits, in the model's configuration order.
    pub(crate) limits: Vec<JointLimits>,
}

impl<'r> RobotJoints<'r> {
    pub(crate) fn new(robot: &'r Robot) -> Self {
        let limits = robot
            .model
            .dof_limits()
            .iter()
            .zip(robot.dof_accelerations())
            .map(|(l, acceleration)| JointLimits {
                lower: l.lower,
                upper: l.upper,
                velocity: l.velocity,
                acceleration,
            })
            .collect();
        RobotJoints { robot, limits }
    }
}

impl Joints for RobotJoints<'_> {
    fn robot(&self) -> &str {
        self.robot.name()
    }

    fn joint(&self, name: &str) -> Option<(usize, JointLimits)> {
        let d = self.robot.model.dof_id(name).ok()?;
        Some((d, *self.limits.get(d)?))
    }
}

/// Moves held objects with their hands and checks one configuration; `resting`: objects
/// that may touch fixed bodies here.
fn check_configuration(
    robot: &Robot,
    fixed: &Environment,
    objects: &mut [Object],
    q: &[f64],
    resting: &[usize],
) -> Result<Option<String>> {
    let poses = robot.model.fk(q)?;
    for o in objects.iter_mut() {
        o.follow.follow(|hand| -> Result<robots::Pose> {
            let h = robot.hand(hand)?;
            Ok(poses[h.palm_link] * h.palm_frame)
        })?;
    }
    if robot.in_collision(q, fixed)? {
        return Ok(Some("the robot hits itself or a fixed body".to_string()));
    }
    for (i, o) in objects.iter().enumerate() {
        for (l, s) in robot.collision.shapes.iter().enumerate() {
            let Some(s) = s else { continue };
            if o.touch_links.contains(&l) {
                continue;
            }
            if query::intersection_test(&poses[l], s.as_ref(), &o.follow.pose, o.shape.as_ref())
                .unwrap_or(true)
            {
                return Ok(Some(format!(
                    "link {} hits {}",
                    robot.model.links[l].name, o.name
                )));
            }
        }
        if o.follow.is_held() && !resting.contains(&i) {
            if let Some(&b) = fixed.intersecting(&o.shape, &o.follow.pose, &[]).first() {
                return Ok(Some(format!(
                    "the held {} hits {}",
                    o.name,
                    fixed.bodies()[b].name
                )));
            }
        }
    }
    Ok(None)
}

/// The bodies of one scene frame as [`check_recorded_configuration`] checks a configuration
/// against them, in the robot's frame: the fixed bodies (table, obstacles, containers) and
/// the target objects, apart. The default has no bodies: a configuration is then checked for
/// self-collision only.
#[derive(Default)]
pub struct FrameBodies {
    fixed: Environment,
    objects: Environment,
}

impl FrameBodies {
    /// The bodies of `scene`, placed relative to its robot base. `shapes` caches the object
    /// models' collision shapes by model name, so that a log's frames load each model once.
    ///
    /// # Errors
    ///
    /// A scene without a robot base, a body with a bad pose or an unknown model.
    pub fn new(scene: &Scene, shapes: &mut HashMap<String, SharedShape>) -> Result<FrameBodies> {
        let to_robot = scene.robot_base()?.inverse();
        let (mut fixed, mut objects) = (Vec::new(), Vec::new());
        for b in &scene.bodies {
            if b.kind == BodyKind::RobotBase {
                continue;
            }
            let shape = match shapes.get(&b.model) {
                Some(s) => s.clone(),
                None => {
                    let s = robots::load_object(&b.model)?.shape;
                    shapes.insert(b.model.clone(), s.clone());
                    s
                }
            };
            let body = robots::Body {
                name: b.name.clone(),
                shape,
                pose: to_robot * b.pose()?,
            };
            if b.kind == BodyKind::TargetObject {
                objects.push(body);
            } else {
                fixed.push(body);
            }
        }
        Ok(FrameBodies {
            fixed: Environment::from_bodies(fixed)?,
            objects: Environment::from_bodies(objects)?,
        })
    }
}

/// Checks a configuration `q` the robot was recorded in against the bodies of a scene frame,
/// with the allowances of [`replay_plan`]: the robot must hit neither itself nor a fixed
/// body, and may touch a target object only with the links of a hand that grasps it (`grasps`:
/// (hand, object) pairs, such as a plan's attaches; the hand holding an object or closing on
/// it touches it). `None` when nothing is wrong, else what is ("link r_elbow hits link
/// chest (self-collision)", "link r_hand hits obstacle_2").
///
/// # Errors
///
/// A configuration of the wrong length or out of the model's domain, or a hand of `grasps`
/// the robot does not have.
pub fn check_recorded_configuration(
    robot: &Robot,
    bodies: &FrameBodies,
    q: &[f64],
    grasps: &BTreeSet<(String, String)>,
) -> Result<Option<String>> {
    let poses = robot.model.fk(q)?;
    let shapes = &robot.collision.shapes;
    let pair_depth = |a: usize, b: usize| match (&shapes[a], &shapes[b]) {
        (Some(x), Some(y)) => robots::penetration_depth(x, &poses[a], y, &poses[b]),
        _ => 0.0,
    };
    if let Some(&(a, b)) = robot
        .collision
        .colliding_pairs(&poses, &robot.self_pairs)
        .iter()
        .find(|&&(a, b)| pair_depth(a, b) > robots::GRAZE_TOLERANCE)
    {
        return Ok(Some(format!(
            "link {} hits link {} (self-collision)",
            robot.model.links[a].name, robot.model.links[b].name
        )));
    }
    let link = |l: usize| robot.model.links[l].name.clone();
    // A graze of at most robots::GRAZE_TOLERANCE is touching (the planner checks its paths at
    // samples; a recorded state falls between them), as the executor counts it.
    let depth = |l: usize, env: &robots::Environment, b: usize| -> f64 {
        let body = &env.bodies()[b];
        shapes[l].as_ref().map_or(0.0, |s| {
            robots::penetration_depth(s, &poses[l], &body.shape, &body.pose)
        })
    };
    if let Some(&(l, b)) = robot
        .env_collisions_at(&poses, &bodies.fixed, &[], &[])
        .iter()
        .find(|&&(l, b)| depth(l, &bodies.fixed, b) > robots::GRAZE_TOLERANCE)
    {
        return Ok(Some(format!(
            "link {} hits {} ({:.1} mm deep)",
            link(l),
            bodies.fixed.bodies()[b].name,
            depth(l, &bodies.fixed, b) * 1e3
        )));
    }
    let mut touching: Vec<(usize, &str)> = Vec::new();
    for (hand, object) in grasps {
        touching.extend(
            robot
                .hand(hand)?
                .links
                .iter()
                .map(|&l| (l, object.as_str())),
        );
    }
    for (l, b) in robot.env_collisions_at(&poses, &bodies.objects, &[], &[]) {
        let object = &bodies.objects.bodies()[b].name;
        if !touching.contains(&(l, object.as_str()))
            && depth(l, &bodies.objects, b) > robots::GRAZE_TOLERANCE
        {
            return Ok(Some(format!("link {} hits {object}", link(l))));
        }
    }
    Ok(None)
}

/// The (hand, object) pairs a plan's attaches and detaches name: the grasps whose hand may
/// touch its object ([`check_recorded_configuration`]).
pub fn grasps_of(steps: &[Step]) -> BTreeSet<(String, String)> {
    steps
        .iter()
        .filter_map(|s| match &s.action {
            Action::Attach { hand, object } | Action::Detach { hand, object } => {
                Some((hand.clone(), object.clone()))
            }
            _ => None,
        })
        .collect()
}

/// The position of an object's frame origin, robot frame, from a report.
pub fn object_position(report: &ReplayReport, name: &str) -> Option<Point3<f64>> {
    report
        .object_poses
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, p)| Point3::from(p.translation.vector))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{grasps_dir_or, load_grasp_set, Config};
    use crate::pick::{plan_pick, PickTask};
    use crate::task_plan::Destination;

    fn scene() -> Scene {
        Scene::read(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pick_and_place.toml"),
        )
        .unwrap()
    }

    fn a_plan(robot: &Robot, scene: &Scene, start: &[f64]) -> Vec<Step> {
        let cfg = Config::load(None).unwrap();
        let set =
            load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
        let task = PickTask {
            scene,
            object: "object2",
            hand: "right",
            chain: cfg.chain_for("hrp2", "right"),
            set: &set,
            destination: Destination::Place {
                pose: Pose::translation(0.38, 0.0, 0.7),
            },
            start,
        };
        plan_pick(robot, &task, &cfg.params).unwrap().steps
    }

    #[test]
    fn a_planned_pick_replays_clean_and_puts_the_object_where_asked() {
        let robot = robots::load_robot("hrp2").unwrap();
        let scene = scene();
        let start = robot.named_pose("home").unwrap();
        let steps = a_plan(&robot, &scene, &start);
        let r = replay_plan(&robot, &scene, &steps, &start, 0.01).unwrap();
        assert!(r.problems.is_empty(), "{:?}", r.problems);
        assert!(r.configurations > 100);
        let p = object_position(&r, "object2").unwrap();
        assert!((p - Point3::new(0.38, 0.0, 0.7)).norm() < 0.005, "{p}");
    }

    #[test]
    fn a_plan_through_an_obstacle_or_out_of_its_limits_is_reported() {
        let robot = robots::load_robot("hrp2").unwrap();
        let mut scene = scene();
        let start = robot.named_pose("home").unwrap();
        let steps = a_plan(&robot, &scene, &start);
        // An obstacle where the plan carries the object: a large box over the place pose.
        scene.bodies.push(scene::scene::SceneBody::new(
            "in_the_way",
            BodyKind::Obstacle,
            "obstacle_box_large",
            &Pose::translation(0.38, 0.0, 0.7),
        ));
        let r = replay_plan(&robot, &scene, &steps, &start, 0.01).unwrap();
        assert!(
            r.problems
                .iter()
                .any(|p| p.contains("in_the_way") || p.contains("fixed body")),
            "{:?}",
            r.problems
        );
        // A trajectory point pushed past a joint limit.
        let mut bad = steps.clone();
        if let Action::Move(trajectory) = &mut bad[1].action {
            let last = trajectory.positions.len() - 1;
            trajectory.positions[last][0] = 100.0;
        }
        let r = replay_plan(&robot, &self::scene(), &bad, &start, 0.01).unwrap();
        assert!(
            r.problems.iter().any(|p| p.contains("outside its limits")),
            "{:?}",
            r.problems
        );
    }

    #[test]
    fn a_plan_timed_too_fast_for_the_acceleration_limits_is_reported() {
        let robot = robots::load_robot("hrp2").unwrap();
        let scene = scene();
        let start = robot.named_pose("home").unwrap();
        let mut steps = a_plan(&robot, &scene, &start);
        // The first move 1.5 times as fast: its speeds stay within the limits (0.75 of them),
        // its accelerations do not (1.125 of them).
        let k = steps
            .iter()
            .position(|s| matches!(s.action, Action::Move(_)))
            .unwrap();
        if let Action::Move(trajectory) = &mut steps[k].action {
            for t in &mut trajectory.times {
                *t /= 1.5;
            }
        }
        let r = replay_plan(&robot, &scene, &steps, &start, 0.01).unwrap();
        assert_eq!(r.problems.len(), 1, "{:?}", r.problems);
        let p = &r.problems[0];
        assert!(
            p.starts_with(&format!("step {k} ("))
                && p.contains("accelerates at")
                && p.contains("at point ")
                && p.contains("above its acceleration limit 10.0000/s²"),
            "{p}"
        );
    }
}
