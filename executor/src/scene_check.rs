//! The plan against the world: self-collision and collision with the latest motion-capture
//! scene along the whole path, and which attaches the scene allows.
//!
//! The executor checks with the robots crate's own collision checks (its collision model, its
//! allowed-collision list), not with the planner's, so that a planner bug does not pass the
//! executor unseen. Along the path's samples ([`crate::envelope::Path::samples`], at most
//! [`SceneCheckConfig::max_step`] apart per joint, as fine as the planner validates):
//! - no two links of the robot reach into each other deeper than
//!   [`SceneCheckConfig::tolerance`], but the pairs the robot's allowed-collision list skips;
//! - no object a hand holds reaches into a body of the scene (it is carried at its grasp);
//! - no link touches a body of the scene, with these exceptions: an object held at that time
//!   (it moves with the hand: the scene shows it there) is not checked, nor one the plan let go
//!   of before (where it falls or rests is not in the scene yet; the next frames show it, and
//!   the running re-check then sees it); the links of a hand may touch a *target object* (a
//!   hand closes on what it grasps, and opens beside what it set down). The robot base body
//!   is the robot itself.
//!
//! An attach is allowed only for a target object of the scene whose bounding box, where the
//! object is at that time (where the scene shows it, or carried by the hand holding it), lies
//! within [`SceneCheckConfig::reach`] of the attaching hand's palm.

use std::collections::HashMap;

use parry3d_f64::bounding_volume::Aabb;
use plan::Kind;
use robots::{Environment, Pose, Robot};
use scene::BodyKind;

use crate::envelope::{Path, PathProblem, Violation};
use crate::plan_check::CheckedPlan;

/// A scene frame ready for checks: every body but the robot base, in the robot's frame.
#[derive(Clone)]
pub struct Scene {
    /// The frame's time stamp (µs).
    pub utime: i64,
    names: Vec<String>,
    kinds: Vec<BodyKind>,
    env: Environment,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("utime", &self.utime)
            .field("bodies", &self.names)
            .finish()
    }
}

/// Builds [`Scene`]s from frames, loading each object model once.
#[derive(Default)]
pub struct SceneBuilder {
    models: HashMap<String, robots::ObjectModel>,
}

impl SceneBuilder {
    /// A builder with no models loaded yet.
    pub fn new() -> SceneBuilder {
        SceneBuilder::default()
    }

    /// The scene of a frame stamped `utime` (as read by [`scene::message::scene_of`]).
    ///
    /// # Errors
    ///
    /// A sentence naming the problem: no robot base, a bad pose, or a model that does not
    /// load.
    pub fn build(&mut self, utime: i64, frame: &scene::Scene) -> Result<Scene, String> {
        let to_robot = frame.robot_base().map_err(|e| e.to_string())?.inverse();
        let mut names = Vec::new();
        let mut kinds = Vec::new();
        let mut placed = Vec::new();
        for b in frame
            .bodies
            .iter()
            .filter(|b| b.kind != BodyKind::RobotBase)
        {
            let pose = b
                .pose()
                .map_err(|e| format!("scene body '{}': {e}", b.name))?;
            let model = match self.models.get(&b.model) {
                Some(m) => m,
                None => {
                    let m = robots::load_object(&b.model)
                        .map_err(|e| format!("scene body '{}': {e}", b.name))?;
                    self.models.entry(b.model.clone()).or_insert(m)
                }
            };
            placed.push(model.body(&b.name, to_robot * pose));
            names.push(b.name.clone());
            kinds.push(b.kind);
        }
        let env = Environment::from_bodies(placed).map_err(|e| e.to_string())?;
        Ok(Scene {
            utime,
            names,
            kinds,
            env,
        })
    }
}

impl Scene {
    fn body(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The kind of the body named `name`, if the scene has it.
    pub fn kind_of(&self, name: &str) -> Option<BodyKind> {
        self.body(name).map(|i| self.kinds[i])
    }
}

/// The settings of the scene check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneCheckConfig {
    /// Largest joint motion between two checked configurations (rad or m). Default 0.005, the
    /// planner's edge resolution.
    pub max_step: f64,
    /// How far from the palm an object's bounding box may be for the hand to attach it (m).
    /// Default 0.05.
    pub reach: f64,
    /// The deepest a link may reach into a scene body before it counts as a collision (m).
    /// Default [`robots::GRAZE_TOLERANCE`] (5 mm): collisions are checked at samples, the
    /// planner's and the executor's at different points of the same path, so a path the
    /// planner found free may graze a body between its samples; deeper is refused.
    pub tolerance: f64,
}

impl Default for SceneCheckConfig {
    fn default() -> Self {
        SceneCheckConfig {
            max_step: 0.005,
            reach: 0.05,
            tolerance: robots::GRAZE_TOLERANCE,
        }
    }
}

/// Where each object is along the plan: who holds it and how.
struct Holdings {
    /// Objects held: the hand's name and the object's pose in the palm frame.
    held: HashMap<String, (String, Pose)>,
    /// Objects let go of during the plan: where they go then (dropped into a container, set
    /// down and left) is not known from the scene at hand, so they are not checked until the
    /// next scene shows them.
    released: Vec<String>,
}

/// Checks the rest of a plan, from time `from` on its path, against `scene`: collisions at
/// every sample and every attach (see the module's documentation). `held` is what each hand
/// holds at `from` (the joint space's hand order), `q_from` the configuration there. At most
/// `budget` samples are checked (the running re-check's bound; `None` for all), the nearest in
/// time first.
///
/// # Errors
///
/// The first problem in time order: a collision at a sample, or an attach the scene does not
/// allow.
#[allow(clippy::too_many_arguments)]
pub fn check_plan(
    robot: &Robot,
    hands: &[String],
    plan: &CheckedPlan,
    path: &Path,
    scene: &Scene,
    from: f64,
    held: &[String],
    cfg: &SceneCheckConfig,
    budget: Option<usize>,
) -> Result<(), PathProblem> {
    let mut q = vec![0.0; robot.model.dof()];
    let mut qd = q.clone();
    path.at(from, &mut q, &mut qd);
    // The held objects at `from`, with their pose in the palm from where the scene shows them.
    let mut holdings = Holdings {
        held: HashMap::new(),
        released: Vec::new(),
    };
    for (h, object) in hands.iter().zip(held) {
        if object.is_empty() {
            continue;
        }
        if let (Some(i), Ok(palm)) = (scene.body(object), robot.palm_pose(h, &q)) {
            let in_palm = palm.inverse() * scene.env.bodies()[i].pose;
            holdings.held.insert(object.clone(), (h.clone(), in_palm));
        }
    }
    // Events (attach, detach) after `from`, in order, at their times.
    let events: Vec<(f64, usize)> = plan
        .steps()
        .iter()
        .enumerate()
        .filter(|(i, s)| {
            matches!(s.kind(), Kind::Attach | Kind::Detach) && path.spans()[*i].start >= from
        })
        .map(|(i, _)| (path.spans()[i].start, i))
        .collect();
    let hand_links: Vec<usize> = robot.hands.iter().flat_map(|h| h.links.clone()).collect();
    let limit = budget.unwrap_or(usize::MAX);
    let samples = path.samples(from, cfg.max_step, limit.saturating_add(1));
    let mut next_event = 0;
    for (n, (t, step, qs)) in samples.iter().enumerate() {
        // The events up to this sample's time change what is held before it is checked.
        while let Some(&(te, i)) = events.get(next_event) {
            if te > *t {
                break;
            }
            apply_event(robot, hands, plan, path, scene, &mut holdings, i, te, cfg)?;
            next_event += 1;
        }
        if n >= limit {
            return Ok(());
        }
        if let Some(v) = collision_at(robot, scene, &holdings, &hand_links, qs, cfg.tolerance) {
            return Err(PathProblem {
                step: path.step_ref(*step),
                time: *t,
                violation: v,
            });
        }
    }
    for &(te, i) in &events[next_event..] {
        apply_event(robot, hands, plan, path, scene, &mut holdings, i, te, cfg)?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn apply_event(
    robot: &Robot,
    hands: &[String],
    plan: &CheckedPlan,
    path: &Path,
    scene: &Scene,
    holdings: &mut Holdings,
    index: usize,
    time: f64,
    cfg: &SceneCheckConfig,
) -> Result<(), PathProblem> {
    let s = &plan.steps()[index];
    let Some(hand) = s.hand().and_then(|h| hands.get(h)) else {
        return Ok(());
    };
    let mut q = vec![0.0; robot.model.dof()];
    let mut qd = q.clone();
    path.at(time, &mut q, &mut qd);
    let refuse = |why: String| PathProblem {
        step: path.step_ref(index),
        time,
        violation: Violation::Attach { why },
    };
    let palm = robot
        .palm_pose(hand, &q)
        .map_err(|e| refuse(format!("no palm for hand {hand}: {e}")))?;
    let object = s.object();
    match s.kind() {
        Kind::Attach => {
            let Some(i) = scene.body(object) else {
                return Err(refuse(format!("'{object}' is not a body of the scene")));
            };
            if scene.kinds[i] != BodyKind::TargetObject {
                return Err(refuse(format!(
                    "'{object}' is {}, not a target object",
                    scene.kinds[i].in_words()
                )));
            }
            let body = &scene.env.bodies()[i];
            let pose = match holdings.held.get(object) {
                Some((holder, in_palm)) => match robot.palm_pose(holder, &q) {
                    Ok(p) => p * in_palm,
                    Err(_) => body.pose,
                },
                None => body.pose,
            };
            let gap = distance_to_box(&body.shape.compute_aabb(&pose), &palm);
            if gap > cfg.reach {
                return Err(refuse(format!(
                    "'{object}' is {gap:.3} m from the {hand} palm (reach {} m)",
                    cfg.reach
                )));
            }
            holdings
                .held
                .insert(object.to_string(), (hand.clone(), palm.inverse() * pose));
        }
        Kind::Detach => {
            // The object stays where the hand leaves it; in a hand-over, it stays with the
            // hand that took it.
            let released: Vec<String> = holdings
                .held
                .iter()
                .filter(|(o, (h, _))| h == hand && (object.is_empty() || *o == object))
                .map(|(o, _)| o.clone())
                .collect();
            holdings
                .held
                .retain(|o, (h, _)| !(h == hand && (object.is_empty() || o == object)));
            holdings.released.extend(released);
        }
        _ => {}
    }
    Ok(())
}

/// The distance from the palm's origin to a box (0 inside).
fn distance_to_box(aabb: &Aabb, palm: &Pose) -> f64 {
    let p = palm.translation.vector;
    (0..3)
        .map(|k| {
            (aabb.mins[k] - p[k])
                .max(p[k] - aabb.maxs[k])
                .max(0.0)
                .powi(2)
        })
        .sum::<f64>()
        .sqrt()
}

/// The first collision of the robot at `q`: self, then with the scene.
fn collision_at(
    robot: &Robot,
    scene: &Scene,
    holdings: &Holdings,
    hand_links: &[usize],
    q: &[f64],
    tolerance: f64,
) -> Option<Violation> {
    let model = &robot.model;
    let poses = match model.fk(q) {
        Ok(p) => p,
        Err(e) => {
            return Some(Violation::SelfCollision {
                a: format!("no kinematics ({e})"),
                b: String::new(),
            })
        }
    };
    let aabbs = robot.collision.link_aabbs(&poses);
    let shapes = &robot.collision.shapes;
    let link_depth = |a: usize, b: usize| match (&shapes[a], &shapes[b]) {
        (Some(x), Some(y)) => robots::penetration_depth(x, &poses[a], y, &poses[b]),
        _ => 0.0,
    };
    for &(a, b) in &robot.self_pairs {
        if robot.collision.links_intersect(&poses, &aabbs, a, b) && link_depth(a, b) > tolerance {
            return Some(Violation::SelfCollision {
                a: model.links[a].name.clone(),
                b: model.links[b].name.clone(),
            });
        }
    }
    // Held and released objects are not obstacles of the robot's links; only target objects
    // can be held (a saved state naming the table would otherwise hide the table).
    let skip: Vec<usize> = holdings
        .held
        .keys()
        .chain(&holdings.released)
        .filter_map(|o| scene.body(o))
        .filter(|&b| scene.kinds[b] == BodyKind::TargetObject)
        .collect();
    // A held object is carried with its hand: it must not reach into the rest of the scene
    // (it rests on its support when lifted or set down: a graze, within the tolerance).
    for (object, (hand, in_palm)) in &holdings.held {
        // The palm from the link poses computed above, not from another FK.
        let (Some(i), Ok(h)) = (scene.body(object), robot.hand(hand)) else {
            continue;
        };
        let palm = poses[h.palm_link] * h.palm_frame;
        let carried = &scene.env.bodies()[i];
        let pose = palm * in_palm;
        for b in scene.env.intersecting(&carried.shape, &pose, &skip) {
            if b == i {
                continue;
            }
            let body = &scene.env.bodies()[b];
            let depth = robots::penetration_depth(&carried.shape, &pose, &body.shape, &body.pose);
            if depth > tolerance {
                return Some(Violation::Collision {
                    link: format!("{object} (held by {hand})"),
                    body: scene.names[b].clone(),
                    depth,
                });
            }
        }
    }
    for (l, s) in robot.collision.shapes.iter().enumerate() {
        let Some(s) = s else { continue };
        for b in scene.env.intersecting(s, &poses[l], &skip) {
            if scene.kinds[b] == BodyKind::TargetObject && hand_links.contains(&l) {
                continue;
            }
            let body = &scene.env.bodies()[b];
            let depth = robots::penetration_depth(s, &poses[l], &body.shape, &body.pose);
            if depth <= tolerance {
                continue;
            }
            return Some(Violation::Collision {
                link: model.links[l].name.clone(),
                body: scene.names[b].clone(),
                depth,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::{EnvelopeConfig, Path};
    use crate::joint_space::JointSpace;
    use crate::plan_check::{self, CheckConfig};
    use plan::{Action, Plan, Step, Trajectory};

    /// HRP2 at home in the trash-can scene.
    fn setup() -> (Robot, JointSpace, Scene, Vec<f64>) {
        let robot = robots::load_robot("hrp2").unwrap();
        let space = JointSpace::from_robot(&robot).unwrap();
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../planner/scenes/trash_can.toml");
        let frame = scene::Scene::read(&file).unwrap();
        let scene = SceneBuilder::new().build(1, &frame).unwrap();
        let home = robot.named_pose("home").unwrap();
        (robot, space, scene, home)
    }

    fn check(steps: Vec<Step>) -> Result<(), PathProblem> {
        let (robot, space, scene, home) = setup();
        let p = Plan {
            plan_id: 1,
            task_id: 1,
            steps,
        };
        let checked = plan_check::prepare(&p, &space, &CheckConfig::default()).unwrap();
        let path = Path::build(&checked, &home, &space, &EnvelopeConfig::default()).unwrap();
        let held = vec![String::new(); space.hands().len()];
        let cfg = SceneCheckConfig::default();
        check_plan(
            &robot,
            space.hands(),
            &checked,
            &path,
            &scene,
            0.0,
            &held,
            &cfg,
            None,
        )
    }

    /// The right arm from home (shoulder pitch 0.2, elbow -0.6) to `to`, slowly.
    fn arm(to: [f64; 2]) -> Step {
        let n = 41;
        let times: Vec<f64> = (0..n).map(|k| 4.0 * k as f64 / (n - 1) as f64).collect();
        let positions = times
            .iter()
            .map(|t| {
                let s = (1.0 - (std::f64::consts::PI * t / 4.0).cos()) / 2.0;
                vec![0.2 + s * (to[0] - 0.2), -0.6 + s * (to[1] + 0.6)]
            })
            .collect();
        Step::new(
            "arm",
            Action::Move(Trajectory {
                joint_names: vec!["r_shoulder_pitch".into(), "r_elbow".into()],
                times,
                positions,
            }),
        )
    }

    fn attach(object: &str) -> Step {
        Step::of_kind(Action::Attach {
            hand: "right".into(),
            object: object.into(),
        })
    }

    #[test]
    fn a_clear_motion_passes_and_one_into_the_table_does_not() {
        assert_eq!(check(vec![arm([0.4, -0.3])]), Ok(()));
        let p = check(vec![arm([0.0, -0.9])]).unwrap_err();
        assert!(
            matches!(&p.violation, Violation::Collision { body, depth, .. } if body == "table" && *depth > 0.005),
            "{p}"
        );
        assert!(
            p.to_string().starts_with("collision: step 0 (arm) at "),
            "{p}"
        );
    }

    #[test]
    fn only_a_target_object_within_reach_is_attached() {
        let r = check(vec![attach("ghost_object")]).unwrap_err();
        assert_eq!(
            r.to_string(),
            "attach: step 0 (attach) at 0.000 s: 'ghost_object' is not a body of the scene"
        );
        let r = check(vec![attach("table")]).unwrap_err();
        assert!(
            r.to_string()
                .ends_with("'table' is a table, not a target object"),
            "{r}"
        );
        let r = check(vec![attach("object1")]).unwrap_err();
        assert!(
            r.to_string()
                .contains("m from the right palm (reach 0.05 m)"),
            "{r}"
        );
    }
}
