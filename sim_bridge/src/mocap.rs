//! The simulated world a motion-capture system would see, and the frames it reports.
//!
//! [`World`] holds every body of a scenario with its pose. Robot states
//! ([`World::apply_robot_state`]) move the robot's joints; a body a hand starts holding keeps
//! the pose it had relative to that hand's palm at that moment (palm⁻¹ × body) and from then
//! on is placed at palm × that offset; a body no hand holds any longer falls straight down
//! ([`World::step`], [`FallModel`]) onto the first resting body below it, or the floor
//! ([`crate::fall`]). [`Mocap`] turns the world into numbered frames, with seeded Gaussian
//! noise on the positions and seeded dropped frames.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;
use scene::{BodyKind, Scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{ObjectModel, Pose, Robot};

use crate::fall::{self, Support};
use crate::{Error, Result};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// How a released body falls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FallModel {
    /// Straight down from rest with this acceleration (m/s²), until it lands.
    Gravity(f64),
    /// Straight onto its resting place at the next [`World::step`].
    Instant,
}

impl Default for FallModel {
    fn default() -> Self {
        FallModel::Gravity(GRAVITY)
    }
}

/// Options of the simulated world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldOptions {
    /// How released bodies fall.
    pub fall: FallModel,
    /// Height of the floor (m): a body with nothing below it stops with its lowest point there.
    pub floor_z: f64,
}

impl Default for WorldOptions {
    fn default() -> Self {
        WorldOptions {
            fall: FallModel::default(),
            floor_z: 0.0,
        }
    }
}

/// What a body is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Standing still (where the scenario put it, where it was placed, or where it landed).
    Resting,
    /// Held by a hand.
    Held {
        /// The hand (the robot's name for it).
        hand: String,
        /// The body's pose in the palm frame, fixed when the hand took it.
        in_palm: Pose,
    },
    /// Falling straight down.
    Falling {
        /// Current downward speed, m/s.
        speed: f64,
    },
}

/// One body of the world.
#[derive(Debug, Clone)]
pub struct WorldBody {
    /// Unique name.
    pub name: String,
    /// What it is.
    pub kind: BodyKind,
    /// Its model in the robots crate.
    pub model: String,
    /// World pose.
    pub pose: Pose,
    shape: Option<SharedShape>,
    motion: Motion,
}

impl WorldBody {
    /// What the body is doing.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// Its collision shape (body frame); `None` for the robot base.
    pub fn shape(&self) -> Option<&SharedShape> {
        self.shape.as_ref()
    }
}

/// A robot state, as the world needs it (the content of `grasp.robot_state_t`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RobotStateInput {
    /// The robot's model name; empty to skip the check.
    pub robot: String,
    /// Joint names; joints not named keep their previous values (zero at first).
    pub joint_names: Vec<String>,
    /// Joint positions, in `joint_names` order.
    pub positions: Vec<f64>,
    /// Hand names: the robot's (`right`) or with `_hand` appended (`right_hand`).
    pub hand_names: Vec<String>,
    /// What each hand holds; empty for nothing.
    pub held_objects: Vec<String>,
}

/// Something that happened in the world.
#[derive(Debug, Clone, PartialEq)]
pub enum WorldEvent {
    /// A hand took a body.
    Grasped {
        /// The body.
        object: String,
        /// The hand.
        hand: String,
    },
    /// A body went from one hand to another.
    HandedOver {
        /// The body.
        object: String,
        /// The hand that held it.
        from: String,
        /// The hand that holds it now.
        to: String,
    },
    /// A hand let a body go; it starts falling.
    Released {
        /// The body.
        object: String,
        /// The hand.
        hand: String,
    },
    /// A falling body came to rest.
    Landed {
        /// The body.
        object: String,
        /// What it rests on; `None` for the floor.
        on: Option<String>,
        /// The height (m) of the body's frame.
        z: f64,
    },
}

#[derive(Debug, Clone)]
struct RobotInWorld {
    robot: Robot,
    base: Pose,
    q: Vec<f64>,
}

/// Every body of a scenario, the robot's joints, and what the hands hold.
#[derive(Debug, Clone)]
pub struct World {
    bodies: Vec<WorldBody>,
    robot: Option<RobotInWorld>,
    options: WorldOptions,
}

fn check_options(options: &WorldOptions) -> Result<()> {
    if let FallModel::Gravity(g) = options.fall {
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::InvalidOption(format!(
                "gravity must be positive and finite (got {g})"
            )));
        }
    }
    if !options.floor_z.is_finite() {
        return Err(Error::InvalidOption(format!(
            "floor height must be finite (got {})",
            options.floor_z
        )));
    }
    Ok(())
}

impl World {
    /// Loads the models of a scenario (the robot base's is a robot, the others objects) and
    /// puts every body at rest at its pose; the robot's joints start at zero.
    pub fn from_scene(scene: &Scene, options: WorldOptions) -> Result<World> {
        check_options(&options)?;
        scene.check()?;
        let mut cache: HashMap<String, ObjectModel> = HashMap::new();
        let mut bodies = Vec::new();
        let mut robot = None;
        for b in &scene.bodies {
            let pose = b.pose()?;
            let shape = if b.kind == BodyKind::RobotBase {
                let r = robots::load_robot(&b.model)?;
                let q = r.model.zero_config();
                robot = Some(RobotInWorld {
                    robot: r,
                    base: pose,
                    q,
                });
                None
            } else {
                if !cache.contains_key(&b.model) {
                    cache.insert(b.model.clone(), robots::load_object(&b.model)?);
                }
                cache.get(&b.model).map(|m| m.shape.clone())
            };
            bodies.push(WorldBody {
                name: b.name.clone(),
                kind: b.kind,
                model: b.model.clone(),
                pose,
                shape,
                motion: Motion::Resting,
            });
        }
        Ok(World {
            bodies,
            robot,
            options,
        })
    }

    /// Reads a scenario file (the planner's scene TOML) and loads it.
    pub fn from_scene_file(path: &Path, options: WorldOptions) -> Result<World> {
        World::from_scene(&Scene::read(path)?, options)
    }

    /// Every body, in the scenario's order.
    pub fn bodies(&self) -> &[WorldBody] {
        &self.bodies
    }

    /// A body by name.
    pub fn body(&self, name: &str) -> Option<&WorldBody> {
        self.bodies.iter().find(|b| b.name == name)
    }

    /// The robot standing on the robot base, if the scenario has one.
    pub fn robot(&self) -> Option<&Robot> {
        self.robot.as_ref().map(|r| &r.robot)
    }

    /// The robot's current joint positions (model order), if there is a robot.
    pub fn joint_positions(&self) -> Option<&[f64]> {
        self.robot.as_ref().map(|r| r.q.as_slice())
    }

    /// Whether some body is falling.
    pub fn is_falling(&self) -> bool {
        self.bodies
            .iter()
            .any(|b| matches!(b.motion, Motion::Falling { .. }))
    }

    /// The world pose of a hand's palm frame at the current joint positions.
    pub fn palm_pose(&self, hand: &str) -> Result<Pose> {
        let r = self.robot.as_ref().ok_or(Error::NoRobot)?;
        let name = hand_name(&r.robot, hand)?;
        Ok(r.base * r.robot.palm_pose(&name, &r.q)?)
    }

    fn index(&self, name: &str) -> Result<usize> {
        self.bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| Error::UnknownBody(name.to_string()))
    }

    /// Puts a body (not the robot base, not a held one) at `pose`, at rest.
    pub fn set_pose(&mut self, name: &str, pose: Pose) -> Result<()> {
        let i = self.index(name)?;
        let b = &mut self.bodies[i];
        if b.shape.is_none() || matches!(b.motion, Motion::Held { .. }) {
            return Err(Error::InvalidOption(format!(
                "'{name}' is the robot base or held by a hand; it cannot be moved"
            )));
        }
        b.pose = pose;
        b.motion = Motion::Resting;
        Ok(())
    }

    /// Lets a body (not the robot base) fall from where it is, as if a hand released it.
    pub fn drop_body(&mut self, name: &str) -> Result<()> {
        let i = self.index(name)?;
        let b = &mut self.bodies[i];
        if b.shape.is_none() {
            return Err(Error::InvalidOption(format!(
                "'{name}' is the robot base; it cannot fall"
            )));
        }
        b.motion = Motion::Falling { speed: 0.0 };
        Ok(())
    }

    /// Applies a robot state: new joint positions, bodies taken, handed over or released.
    /// A state that cannot be applied (unknown joint or hand, NaN, a body that does not exist,
    /// another robot) is an error and changes nothing.
    pub fn apply_robot_state(&mut self, state: &RobotStateInput) -> Result<Vec<WorldEvent>> {
        let r = self.robot.as_ref().ok_or(Error::NoRobot)?;
        if !state.robot.is_empty() && state.robot != r.robot.name() {
            return Err(Error::WrongRobot {
                expected: r.robot.name().to_string(),
                got: state.robot.clone(),
            });
        }
        if state.joint_names.len() != state.positions.len() {
            return Err(Error::Inconsistent(format!(
                "{} joint names but {} positions",
                state.joint_names.len(),
                state.positions.len()
            )));
        }
        if state.hand_names.len() != state.held_objects.len() {
            return Err(Error::Inconsistent(format!(
                "{} hand names but {} held objects",
                state.hand_names.len(),
                state.held_objects.len()
            )));
        }
        let model = &r.robot.model;
        let mut q = r.q.clone();
        for (name, &v) in state.joint_names.iter().zip(&state.positions) {
            let d = model.dof_id(name).map_err(|_| Error::UnknownJoint {
                name: name.clone(),
                robot: r.robot.name().to_string(),
                known: model.dof_names().join(", "),
            })?;
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    joint: name.clone(),
                    value: v,
                });
            }
            q[d] = v;
        }
        // (hand, body index) for every hand that holds something, in the state's order.
        let mut holds: Vec<(String, usize)> = Vec::new();
        for (hand, held) in state.hand_names.iter().zip(&state.held_objects) {
            let hand = hand_name(&r.robot, hand)?;
            if held.is_empty() {
                continue;
            }
            let i = self
                .bodies
                .iter()
                .position(|b| b.name == *held && b.shape.is_some())
                .ok_or_else(|| Error::UnknownObject {
                    hand: hand.clone(),
                    name: held.clone(),
                    known: self
                        .bodies
                        .iter()
                        .filter(|b| b.shape.is_some())
                        .map(|b| b.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            holds.push((hand, i));
        }
        let mut palms = HashMap::new();
        for h in &r.robot.hands {
            palms.insert(h.name.clone(), r.base * r.robot.palm_pose(&h.name, &q)?);
        }

        // Everything is checked: commit.
        if let Some(r) = self.robot.as_mut() {
            r.q = q;
        }
        let mut events = Vec::new();
        for (i, b) in self.bodies.iter_mut().enumerate() {
            let hands: Vec<&str> = holds
                .iter()
                .filter(|(_, j)| *j == i)
                .map(|(h, _)| h.as_str())
                .collect();
            let take = |hand: &str, pose: &Pose| Motion::Held {
                hand: hand.to_string(),
                in_palm: palms[hand].inverse() * pose,
            };
            match (&b.motion, hands.first()) {
                (Motion::Held { hand, .. }, Some(_)) if hands.contains(&hand.as_str()) => {}
                (Motion::Held { hand, .. }, Some(&to)) => {
                    events.push(WorldEvent::HandedOver {
                        object: b.name.clone(),
                        from: hand.clone(),
                        to: to.to_string(),
                    });
                    b.motion = take(to, &b.pose);
                }
                (Motion::Held { hand, .. }, None) => {
                    events.push(WorldEvent::Released {
                        object: b.name.clone(),
                        hand: hand.clone(),
                    });
                    b.motion = Motion::Falling { speed: 0.0 };
                }
                (_, Some(&hand)) => {
                    events.push(WorldEvent::Grasped {
                        object: b.name.clone(),
                        hand: hand.to_string(),
                    });
                    b.motion = take(hand, &b.pose);
                }
                (_, None) => {}
            }
            if let Motion::Held { hand, in_palm } = &b.motion {
                b.pose = palms[hand.as_str()] * in_palm;
            }
        }
        Ok(events)
    }

    /// Advances the world by `dt` seconds: falling bodies move down and land on the first
    /// resting body below them (held and falling bodies are not landed on), or on the floor.
    pub fn step(&mut self, dt: f64) -> Result<Vec<WorldEvent>> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(Error::InvalidOption(format!(
                "time step must be finite and >= 0 (got {dt})"
            )));
        }
        let mut events = Vec::new();
        for i in 0..self.bodies.len() {
            let Motion::Falling { speed } = self.bodies[i].motion else {
                continue;
            };
            let Some(shape) = self.bodies[i].shape.clone() else {
                continue;
            };
            let others: Vec<(usize, SharedShape, Pose)> = self
                .bodies
                .iter()
                .enumerate()
                .filter(|(j, o)| *j != i && o.motion == Motion::Resting)
                .filter_map(|(j, o)| o.shape.clone().map(|s| (j, s, o.pose)))
                .collect();
            let supports: Vec<Support> = others
                .iter()
                .map(|(_, s, p)| Support { shape: s, pose: p })
                .collect();
            let pose = self.bodies[i].pose;
            let drop = fall::drop_distance(&shape, &pose, &supports, self.options.floor_z);
            let (travel, speed) = match self.options.fall {
                FallModel::Gravity(g) => (speed * dt + 0.5 * g * dt * dt, speed + g * dt),
                FallModel::Instant => (f64::INFINITY, 0.0),
            };
            let on = drop.support.map(|k| self.bodies[others[k].0].name.clone());
            let b = &mut self.bodies[i];
            if travel >= drop.distance {
                b.pose = fall::lowered(&pose, drop.distance);
                b.motion = Motion::Resting;
                events.push(WorldEvent::Landed {
                    object: b.name.clone(),
                    on,
                    z: b.pose.translation.vector.z,
                });
            } else {
                b.pose = fall::lowered(&pose, travel);
                b.motion = Motion::Falling { speed };
            }
        }
        Ok(events)
    }
}

/// The robot's name for a hand: the name itself, or without a `_hand` suffix (the messages'
/// `right_hand` is the model's `right`).
fn hand_name(robot: &Robot, name: &str) -> Result<String> {
    if robot.hand(name).is_ok() {
        return Ok(name.to_string());
    }
    if let Some(short) = name.strip_suffix("_hand") {
        if robot.hand(short).is_ok() {
            return Ok(short.to_string());
        }
    }
    Err(Error::UnknownHand {
        name: name.to_string(),
        robot: robot.name().to_string(),
        known: robot
            .hands
            .iter()
            .map(|h| h.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Options of the simulated capture system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapOptions {
    /// Standard deviation (m) of the Gaussian noise added to each coordinate of each body's
    /// position in each frame (0: exact poses). Orientations are reported exactly.
    pub noise_std: f64,
    /// Probability that a frame is dropped (not reported; its sequence number is skipped).
    pub drop_probability: f64,
    /// Seed of the noise and of the drops.
    pub seed: u64,
}

impl Default for MocapOptions {
    fn default() -> Self {
        MocapOptions {
            noise_std: 0.0,
            drop_probability: 0.0,
            seed: 0,
        }
    }
}

/// One body in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameBody {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: BodyKind,
    /// Model name.
    pub model: String,
    /// Measured world pose.
    pub pose: Pose,
}

/// One motion-capture frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame number; dropped frames leave gaps.
    pub seq: u64,
    /// Every body of the world, in the scenario's order.
    pub bodies: Vec<FrameBody>,
}

/// The capture system: frames of a [`World`] with noise and drops.
///
/// Each frame's random draws come from their own ChaCha8 stream (seed, stream = frame
/// number), so frame `seq` is the same whatever frames were captured before it: a run is
/// reproducible from its seed even when the process skips frames it was too late for.
#[derive(Debug, Clone)]
pub struct Mocap {
    options: MocapOptions,
}

impl Mocap {
    /// A capture system; the noise must be finite and ≥ 0, the drop probability in [0, 1].
    pub fn new(options: MocapOptions) -> Result<Mocap> {
        if !(options.noise_std.is_finite() && options.noise_std >= 0.0) {
            return Err(Error::InvalidOption(format!(
                "noise must be a finite standard deviation >= 0 m (got {})",
                options.noise_std
            )));
        }
        if !(0.0..=1.0).contains(&options.drop_probability) {
            return Err(Error::InvalidOption(format!(
                "drop probability must be in [0, 1] (got {})",
                options.drop_probability
            )));
        }
        Ok(Mocap { options })
    }

    /// The options.
    pub fn options(&self) -> &MocapOptions {
        &self.options
    }

    fn rng(&self, seq: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.seed);
        rng.set_stream(seq);
        rng
    }

    /// Whether frame `seq` is dropped.
    pub fn is_dropped(&self, seq: u64) -> bool {
        self.rng(seq).gen::<f64>() < self.options.drop_probability
    }

    /// Frame `seq` of the world as it is now; `None` when that frame is dropped.
    pub fn capture(&self, world: &World, seq: u64) -> Option<Frame> {
        let mut rng = self.rng(seq);
        // The drop draw comes first, so the drops do not depend on the noise.
        if rng.gen::<f64>() < self.options.drop_probability {
            return None;
        }
        let std = self.options.noise_std;
        let bodies = world
            .bodies
            .iter()
            .map(|b| {
                let mut pose = b.pose;
                if std > 0.0 {
                    let n =
                        Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng));
                    pose.translation.vector += n * std;
                }
                FrameBody {
                    name: b.name.clone(),
                    kind: b.kind,
                    model: b.model.clone(),
                    pose,
                }
            })
            .collect();
        Some(Frame { seq, bodies })
    }
}

/// A standard normal sample (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trash-can scene of the paper's section IV-B (as `planner/scenes/trash_can.toml`
    /// had it; fixed here so that the known answers below stay put).
    const TRASH_CAN: &str = r#"
[[bodies]]
name = "hrp2"
kind = "robot_base"
model = "hrp2"
position = [0.0, 0.0, 0.0]
orientation = [1.0, 0.0, 0.0, 0.0]

[[bodies]]
name = "table"
kind = "table"
model = "table"
position = [0.65, 0.0, 0.0]
orientation = [1.0, 0.0, 0.0, 0.0]

[[bodies]]
name = "object1"
kind = "target_object"
model = "object1"
position = [0.42, -0.12, 0.7]
orientation = [0.9659258262890683, 0.0, 0.0, 0.25881904510252074]

[[bodies]]
name = "object2"
kind = "target_object"
model = "object2"
position = [0.40, 0.10, 0.7]
orientation = [1.0, 0.0, 0.0, 0.0]

[[bodies]]
name = "box"
kind = "obstacle"
model = "obstacle_box_medium"
position = [0.55, -0.08, 0.7]
orientation = [0.9238795325112867, 0.0, 0.0, 0.3826834323650898]

[[bodies]]
name = "cylinder"
kind = "obstacle"
model = "obstacle_cylinder_medium"
position = [0.50, 0.22, 0.7]
orientation = [1.0, 0.0, 0.0, 0.0]

[[bodies]]
name = "trash_can"
kind = "container"
model = "trash_can"
position = [0.55, -0.35, 0.7]
orientation = [1.0, 0.0, 0.0, 0.0]
"#;

    fn trash_can_world(fall: FallModel) -> World {
        World::from_scene(
            &Scene::from_toml(TRASH_CAN).unwrap(),
            WorldOptions {
                fall,
                ..Default::default()
            },
        )
        .unwrap()
    }

    fn z(world: &World, name: &str) -> f64 {
        world.body(name).unwrap().pose.translation.vector.z
    }

    /// Steps at 100 Hz until nothing falls (at most `max_s` seconds); the events and the
    /// time it took.
    fn settle(world: &mut World, max_s: f64) -> (Vec<WorldEvent>, f64) {
        let mut events = Vec::new();
        let mut t = 0.0;
        while world.is_falling() && t < max_s {
            events.extend(world.step(0.01).unwrap());
            t += 0.01;
        }
        (events, t)
    }

    fn state(joints: &[(&str, f64)], hands: &[(&str, &str)]) -> RobotStateInput {
        RobotStateInput {
            robot: "hrp2".into(),
            joint_names: joints.iter().map(|(n, _)| n.to_string()).collect(),
            positions: joints.iter().map(|(_, v)| *v).collect(),
            hand_names: hands.iter().map(|(h, _)| h.to_string()).collect(),
            held_objects: hands.iter().map(|(_, o)| o.to_string()).collect(),
        }
    }

    fn close(a: &Pose, b: &Pose, tol: f64) -> bool {
        (a.translation.vector - b.translation.vector).norm() < tol
            && a.rotation.angle_to(&b.rotation) < tol
    }

    #[test]
    fn loads_every_body_of_the_scenario() {
        let w = trash_can_world(FallModel::default());
        assert_eq!(w.bodies().len(), 7);
        assert_eq!(w.robot().unwrap().name(), "hrp2");
        assert!(w.body("hrp2").unwrap().shape().is_none());
        assert!(w.body("trash_can").unwrap().shape().is_some());
        assert!(!w.is_falling());
    }

    #[test]
    fn released_10_cm_above_the_table_it_lands_on_the_top() {
        let mut w = trash_can_world(FallModel::default());
        // Object 1's frame is on its underside; the table top is at z = 0.70.
        let mut p = w.body("object1").unwrap().pose;
        p.translation.vector = Vector3::new(0.75, 0.35, 0.80);
        w.set_pose("object1", p).unwrap();
        w.drop_body("object1").unwrap();
        let (events, t) = settle(&mut w, 5.0);
        assert!(
            (z(&w, "object1") - 0.70).abs() < 1e-3,
            "{}",
            z(&w, "object1")
        );
        // Free fall of 0.1 m takes sqrt(2 · 0.1 / 9.81) = 0.143 s.
        assert!((0.13..0.17).contains(&t), "{t}");
        assert!(matches!(
            &events[..],
            [WorldEvent::Landed { object, on: Some(on), .. }] if object == "object1" && on == "table"
        ));
        // Its orientation did not change, nor did its x, y.
        let q0 = trash_can_world(FallModel::default())
            .body("object1")
            .unwrap()
            .pose;
        let now = w.body("object1").unwrap().pose;
        assert!(now.rotation.angle_to(&q0.rotation) < 1e-12);
        assert_eq!(now.translation.vector.x, 0.75);
    }

    #[test]
    fn released_over_the_trash_can_it_lands_on_the_can_floor() {
        for fall in [FallModel::default(), FallModel::Instant] {
            let mut w = trash_can_world(fall);
            // The can stands on the table at (0.55, -0.35, 0.70): open top at 1.10, floor
            // (1 cm) top at 0.71.
            w.set_pose("object2", Pose::translation(0.55, -0.35, 1.2))
                .unwrap();
            w.drop_body("object2").unwrap();
            let (events, _) = settle(&mut w, 5.0);
            assert!(
                (z(&w, "object2") - 0.71).abs() < 1e-3,
                "{}",
                z(&w, "object2")
            );
            assert!(matches!(
                &events[..],
                [WorldEvent::Landed { on: Some(on), .. }] if on == "trash_can"
            ));
        }
        // With nothing below, it stops on the floor.
        let mut w = trash_can_world(FallModel::Instant);
        w.set_pose("object2", Pose::translation(3.0, 0.0, 1.0))
            .unwrap();
        w.drop_body("object2").unwrap();
        let events = w.step(0.0).unwrap();
        assert!(z(&w, "object2").abs() < 1e-9);
        assert!(matches!(&events[..], [WorldEvent::Landed { on: None, .. }]));
    }

    #[test]
    fn a_held_object_keeps_its_offset_to_the_moving_palm_and_falls_when_released() {
        let mut w = trash_can_world(FallModel::default());
        let start = w.body("object1").unwrap().pose;
        let e = w
            .apply_robot_state(&state(&[("r_elbow", -0.6)], &[("right_hand", "object1")]))
            .unwrap();
        assert_eq!(
            e,
            vec![WorldEvent::Grasped {
                object: "object1".into(),
                hand: "right".into()
            }]
        );
        // Taking it does not move it.
        assert!(close(&w.body("object1").unwrap().pose, &start, 1e-12));
        let offset = w.palm_pose("right").unwrap().inverse() * start;
        let mut palm_moved = 0.0;
        for k in 1..=20 {
            let a = k as f64 * 0.05;
            let before = w.palm_pose("right").unwrap();
            w.apply_robot_state(&state(
                &[
                    ("r_elbow", -0.6 - a),
                    ("r_shoulder_pitch", -a),
                    ("r_wrist_yaw", a),
                    ("chest_yaw", 0.2 * a),
                ],
                &[("right_hand", "object1"), ("left_hand", "")],
            ))
            .unwrap();
            let palm = w.palm_pose("right").unwrap();
            palm_moved += (palm.translation.vector - before.translation.vector).norm();
            let obj = w.body("object1").unwrap().pose;
            assert!(close(&(palm.inverse() * obj), &offset, 1e-9));
            assert!(matches!(
                w.body("object1").unwrap().motion(),
                Motion::Held { .. }
            ));
        }
        assert!(palm_moved > 0.2, "{palm_moved}");
        // The other bodies did not move.
        let fresh = trash_can_world(FallModel::default());
        assert!(close(
            &w.body("object2").unwrap().pose,
            &fresh.body("object2").unwrap().pose,
            1e-15
        ));
        // Released: it falls.
        let held_at = w.body("object1").unwrap().pose;
        let e = w
            .apply_robot_state(&state(&[], &[("right_hand", "")]))
            .unwrap();
        assert!(matches!(&e[..], [WorldEvent::Released { .. }]));
        assert!(w.is_falling());
        w.step(0.05).unwrap();
        let after = w.body("object1").unwrap().pose;
        assert!(after.translation.vector.z < held_at.translation.vector.z);
        assert_eq!(after.translation.vector.x, held_at.translation.vector.x);
    }

    #[test]
    fn hand_over_reanchors_to_the_new_hand() {
        let mut w = trash_can_world(FallModel::default());
        w.apply_robot_state(&state(&[], &[("right", "object2")]))
            .unwrap();
        let e = w
            .apply_robot_state(&state(&[], &[("right", "object2"), ("left", "object2")]))
            .unwrap();
        assert!(e.is_empty(), "{e:?}");
        let e = w
            .apply_robot_state(&state(&[], &[("right", ""), ("left", "object2")]))
            .unwrap();
        assert_eq!(
            e,
            vec![WorldEvent::HandedOver {
                object: "object2".into(),
                from: "right".into(),
                to: "left".into()
            }]
        );
        let offset = w.palm_pose("left").unwrap().inverse() * w.body("object2").unwrap().pose;
        w.apply_robot_state(&state(&[("l_elbow", -1.0)], &[("left", "object2")]))
            .unwrap();
        let now = w.palm_pose("left").unwrap().inverse() * w.body("object2").unwrap().pose;
        assert!(close(&now, &offset, 1e-9));
    }

    #[test]
    fn bad_states_are_errors_and_change_nothing() {
        let mut w = trash_can_world(FallModel::default());
        let q0 = w.joint_positions().unwrap().to_vec();
        let cases = [
            state(&[("no_such_joint", 0.1)], &[]),
            state(&[("r_elbow", f64::NAN)], &[]),
            state(&[("r_elbow", f64::INFINITY)], &[]),
            state(&[("r_elbow", 0.1)], &[("tentacle", "object1")]),
            state(&[("r_elbow", 0.1)], &[("right", "object9")]),
            state(&[("r_elbow", 0.1)], &[("right", "hrp2")]),
            RobotStateInput {
                robot: "puma560_barrett".into(),
                ..state(&[("r_elbow", 0.1)], &[])
            },
            RobotStateInput {
                positions: vec![],
                ..state(&[("r_elbow", 0.1)], &[])
            },
            RobotStateInput {
                held_objects: vec![],
                ..state(&[], &[("right", "object1")])
            },
        ];
        for c in &cases {
            assert!(w.apply_robot_state(c).is_err(), "{c:?}");
            assert_eq!(w.joint_positions().unwrap(), &q0[..]);
            assert_eq!(w.body("object1").unwrap().motion(), &Motion::Resting);
        }
        // A fixed joint of the model is not an actuated joint either.
        assert!(matches!(
            w.apply_robot_state(&state(&[("waist_fixed", 0.0)], &[])),
            Err(Error::UnknownJoint { .. })
        ));
        assert!(w.step(f64::NAN).is_err());
    }

    #[test]
    fn noise_repeats_with_its_seed_and_has_the_requested_std() {
        let w = trash_can_world(FallModel::default());
        let opts = MocapOptions {
            noise_std: 0.01,
            drop_probability: 0.0,
            seed: 42,
        };
        let a = Mocap::new(opts).unwrap();
        let b = Mocap::new(opts).unwrap();
        let other = Mocap::new(MocapOptions { seed: 43, ..opts }).unwrap();
        assert_eq!(a.capture(&w, 17), b.capture(&w, 17));
        assert_ne!(a.capture(&w, 17), other.capture(&w, 17));
        assert_ne!(a.capture(&w, 17), a.capture(&w, 18));
        let (mut n, mut sum, mut sq) = (0.0, 0.0, 0.0);
        for seq in 0..2000 {
            let f = a.capture(&w, seq).unwrap();
            assert_eq!(f.seq, seq);
            for (fb, wb) in f.bodies.iter().zip(w.bodies()) {
                assert_eq!(fb.pose.rotation, wb.pose.rotation);
                let d = fb.pose.translation.vector - wb.pose.translation.vector;
                for k in 0..3 {
                    n += 1.0;
                    sum += d[k];
                    sq += d[k] * d[k];
                }
            }
        }
        let mean = sum / n;
        let std = (sq / n - mean * mean).sqrt();
        assert!(mean.abs() < 0.0005, "mean {mean}");
        assert!((std - 0.01).abs() < 0.0005, "std {std}");
        // No noise: exact poses.
        let exact = Mocap::new(MocapOptions::default()).unwrap();
        let f = exact.capture(&w, 3).unwrap();
        for (fb, wb) in f.bodies.iter().zip(w.bodies()) {
            assert_eq!(fb.pose, wb.pose);
            assert_eq!(fb.name, wb.name);
            assert_eq!(fb.kind, wb.kind);
        }
    }

    #[test]
    fn frames_are_dropped_with_the_requested_probability() {
        let w = trash_can_world(FallModel::default());
        let m = Mocap::new(MocapOptions {
            noise_std: 0.0,
            drop_probability: 0.2,
            seed: 7,
        })
        .unwrap();
        let dropped = (0..5000).filter(|&s| m.capture(&w, s).is_none()).count();
        assert!((850..1150).contains(&dropped), "{dropped}");
        assert_eq!(
            (0..5000).filter(|&s| m.is_dropped(s)).count(),
            dropped,
            "is_dropped agrees with capture"
        );
        // The drops do not depend on the noise.
        let noisy = Mocap::new(MocapOptions {
            noise_std: 0.05,
            ..*m.options()
        })
        .unwrap();
        assert!((0..500).all(|s| m.is_dropped(s) == noisy.is_dropped(s)));
        let none = Mocap::new(MocapOptions::default()).unwrap();
        assert!((0..1000).all(|s| none.capture(&w, s).is_some()));
        let all = Mocap::new(MocapOptions {
            drop_probability: 1.0,
            ..Default::default()
        })
        .unwrap();
        assert!((0..1000).all(|s| all.capture(&w, s).is_none()));
        for bad in [-0.1, 1.5, f64::NAN] {
            assert!(Mocap::new(MocapOptions {
                drop_probability: bad,
                ..Default::default()
            })
            .is_err());
        }
        assert!(Mocap::new(MocapOptions {
            noise_std: -1.0,
            ..Default::default()
        })
        .is_err());
    }
}
