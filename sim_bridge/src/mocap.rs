//! The simulated world a motion-capture system would see, and the frames it reports.
//!
//! [`SimWorld`] holds every body of a scenario with its pose. Robot states
//! ([`SimWorld::apply_robot_state`]) move the robot's joints, and the bodies the hands hold move
//! with them by the stack's one held-object rule, [`FollowedObject`]: a body keeps the pose it
//! had relative to the palm of the first hand that took it; when that hand lets go, it passes
//! to the next holder where it is. Only target objects can be held: a state that says a hand
//! holds an unknown name or a fixed body is applied without that hold
//! ([`WorldEvent::AttachRefused`]). A body no hand holds any longer falls straight down
//! ([`SimWorld::step`], [`FallModel`]) onto the first resting body below it, or the floor
//! ([`crate::fall`]). [`Mocap`] turns the world into numbered frames, with seeded Gaussian
//! noise on the positions and seeded dropped frames.

use std::collections::HashMap;
use std::convert::Infallible;
use std::path::Path;

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{ObjectModel, Pose, Robot};
use scene::object_follow::FollowedObject;
use scene::{BodyKind, Scene};

use crate::fall::{self, Support};
use crate::{Error, Result};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// How a released body falls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FallModel {
    /// Straight down from rest with this acceleration (m/s²), until it lands.
    Gravity(f64),
    /// Straight onto its resting place at the next [`SimWorld::step`].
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
    /// Held by hands; it follows the first of them ([`FollowedObject`]).
    Held {
        /// The hand it follows (the robot's name for it).
        hand: String,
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
    shape: Option<SharedShape>,
    /// Its world pose and the hands that hold it.
    place: FollowedObject,
    /// Its downward speed (m/s) while it falls; `None` while it rests or is held.
    fall_speed: Option<f64>,
}

impl WorldBody {
    /// World pose.
    pub fn pose(&self) -> &Pose {
        &self.place.pose
    }

    /// The hands that hold it, the one it follows first.
    pub fn holders(&self) -> &[String] {
        self.place.holders()
    }

    /// What the body is doing.
    pub fn motion(&self) -> Motion {
        match (self.place.holders().first(), self.fall_speed) {
            (Some(hand), _) => Motion::Held { hand: hand.clone() },
            (None, Some(speed)) => Motion::Falling { speed },
            (None, None) => Motion::Resting,
        }
    }

    fn is_resting(&self) -> bool {
        !self.place.is_held() && self.fall_speed.is_none()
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
    /// A robot state said a hand holds something that cannot be carried (a name the
    /// scenario does not have, or a body that is not a target object); the world refused it
    /// and the body, if any, stays where it is. Reported when the claim starts, not again
    /// while the following states repeat it.
    AttachRefused {
        /// The hand (the robot's name for it).
        hand: String,
        /// The name the state gave.
        object: String,
        /// Why it cannot be carried.
        why: AttachRefusal,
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

/// Why a hold was refused ([`WorldEvent::AttachRefused`]): only a target object of the
/// scenario can be carried.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttachRefusal {
    /// The scenario has no body of that name.
    NoSuchBody,
    /// The body is fixed: a table, an obstacle, a container or the robot base.
    Fixed(BodyKind),
}

impl std::fmt::Display for AttachRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AttachRefusal::NoSuchBody => f.write_str("no such body"),
            // A target object is never refused; named for completeness.
            AttachRefusal::Fixed(BodyKind::TargetObject) => f.write_str("a target object"),
            AttachRefusal::Fixed(kind) => write!(f, "{} is fixed", kind.in_words()),
        }
    }
}

#[derive(Debug, Clone)]
struct RobotInWorld {
    robot: Robot,
    base: Pose,
    q: Vec<f64>,
}

/// Every body of a scenario, the robot's joints, and what the hands hold.
#[derive(Debug, Clone)]
pub struct SimWorld {
    bodies: Vec<WorldBody>,
    robot: Option<RobotInWorld>,
    options: WorldOptions,
    /// (hand, name) of the holds the last robot state claimed and the world refused.
    refused: Vec<(String, String)>,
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

impl SimWorld {
    /// Loads the models of a scenario (the robot base's is a robot, the others objects) and
    /// puts every body at rest at its pose; the robot's joints start at zero.
    pub fn from_scene(scene: &Scene, options: WorldOptions) -> Result<SimWorld> {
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
                shape,
                place: FollowedObject::new(pose),
                fall_speed: None,
            });
        }
        Ok(SimWorld {
            bodies,
            robot,
            options,
            refused: Vec::new(),
        })
    }

    /// Reads a scenario file (the planner's scene TOML) and loads it.
    pub fn from_scene_file(path: &Path, options: WorldOptions) -> Result<SimWorld> {
        SimWorld::from_scene(&Scene::read(path)?, options)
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
        self.bodies.iter().any(|b| b.fall_speed.is_some())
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
        if b.shape.is_none() || b.place.is_held() {
            return Err(Error::InvalidOption(format!(
                "'{name}' is the robot base or held by a hand; it cannot be moved"
            )));
        }
        b.place.pose = pose;
        b.fall_speed = None;
        Ok(())
    }

    /// Lets a body (not the robot base) fall from where it is, as if a hand released it (the
    /// hands that held it, if any, no longer do).
    pub fn drop_body(&mut self, name: &str) -> Result<()> {
        let i = self.index(name)?;
        let b = &mut self.bodies[i];
        if b.shape.is_none() {
            return Err(Error::InvalidOption(format!(
                "'{name}' is the robot base; it cannot fall"
            )));
        }
        b.place = FollowedObject::new(b.place.pose);
        b.fall_speed = Some(0.0);
        Ok(())
    }

    /// Applies a robot state: new joint positions, bodies taken, handed over or released.
    /// A state that cannot be applied (unknown joint or hand, NaN, mismatched arrays, another
    /// robot) is an error and changes nothing. Only target objects can be carried: a hand said
    /// to hold a name the scenario does not have, or a fixed body (table, obstacle, container,
    /// robot base), holds nothing — the rest of the state applies, the body stays where it is,
    /// and [`WorldEvent::AttachRefused`] reports it when the claim starts.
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
        // (hand, body index) for every hand that holds something, in the state's order; a
        // hold of anything but a target object of the scenario is refused (the rest of the
        // state applies), and reported once while the state keeps claiming it.
        let mut holds: Vec<(String, usize)> = Vec::new();
        let mut refused: Vec<(String, String, AttachRefusal)> = Vec::new();
        for (hand, held) in state.hand_names.iter().zip(&state.held_objects) {
            let hand = hand_name(&r.robot, hand)?;
            if held.is_empty() {
                continue;
            }
            match self.bodies.iter().position(|b| b.name == *held) {
                Some(i) if self.bodies[i].kind == BodyKind::TargetObject => holds.push((hand, i)),
                Some(i) => refused.push((
                    hand,
                    held.clone(),
                    AttachRefusal::Fixed(self.bodies[i].kind),
                )),
                None => refused.push((hand, held.clone(), AttachRefusal::NoSuchBody)),
            }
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
        for (hand, object, why) in &refused {
            if !self.refused.iter().any(|(h, o)| h == hand && o == object) {
                events.push(WorldEvent::AttachRefused {
                    hand: hand.clone(),
                    object: object.clone(),
                    why: *why,
                });
            }
        }
        self.refused = refused.into_iter().map(|(h, o, _)| (h, o)).collect();
        // Every hand's palm is in `palms`: the held-object rule's look-ups cannot fail.
        let palm = |hand: &str| Ok::<Pose, Infallible>(palms[hand]);
        for (i, b) in self.bodies.iter_mut().enumerate() {
            let hands: Vec<&str> = holds
                .iter()
                .filter(|(_, j)| *j == i)
                .map(|(h, _)| h.as_str())
                .collect();
            // The hands that no longer hold it let go, those that now do take hold, and it
            // follows its first holder; the change of that holder is what is reported.
            let followed = b.place.holders().first().cloned();
            let letting_go: Vec<String> = b
                .place
                .holders()
                .iter()
                .filter(|h| !hands.contains(&h.as_str()))
                .cloned()
                .collect();
            for hand in &letting_go {
                let Ok(_) = b.place.detach(hand, palm);
            }
            for hand in &hands {
                b.place.attach(hand, &palms[*hand]);
            }
            let Ok(()) = b.place.follow(palm);
            match (followed, b.place.holders().first()) {
                (None, Some(hand)) => {
                    events.push(WorldEvent::Grasped {
                        object: b.name.clone(),
                        hand: hand.clone(),
                    });
                    b.fall_speed = None;
                }
                (Some(from), Some(to)) if from != *to => {
                    events.push(WorldEvent::HandedOver {
                        object: b.name.clone(),
                        from,
                        to: to.clone(),
                    });
                }
                (Some(hand), None) => {
                    events.push(WorldEvent::Released {
                        object: b.name.clone(),
                        hand,
                    });
                    b.fall_speed = Some(0.0);
                }
                _ => {}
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
            let Some(speed) = self.bodies[i].fall_speed else {
                continue;
            };
            let Some(shape) = self.bodies[i].shape.clone() else {
                continue;
            };
            let others: Vec<(usize, SharedShape, Pose)> = self
                .bodies
                .iter()
                .enumerate()
                .filter(|(j, o)| *j != i && o.is_resting())
                .filter_map(|(j, o)| o.shape.clone().map(|s| (j, s, *o.pose())))
                .collect();
            let supports: Vec<Support> = others
                .iter()
                .map(|(_, s, p)| Support { shape: s, pose: p })
                .collect();
            let pose = *self.bodies[i].pose();
            let drop = fall::drop_distance(&shape, &pose, &supports, self.options.floor_z);
            let (travel, speed) = match self.options.fall {
                FallModel::Gravity(g) => (speed * dt + 0.5 * g * dt * dt, speed + g * dt),
                FallModel::Instant => (f64::INFINITY, 0.0),
            };
            let on = drop.support.map(|k| self.bodies[others[k].0].name.clone());
            let b = &mut self.bodies[i];
            if travel >= drop.distance {
                b.place.pose = fall::lowered(&pose, drop.distance);
                b.fall_speed = None;
                events.push(WorldEvent::Landed {
                    object: b.name.clone(),
                    on,
                    z: b.place.pose.translation.vector.z,
                });
            } else {
                b.place.pose = fall::lowered(&pose, travel);
                b.fall_speed = Some(speed);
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

/// The capture system: frames of a [`SimWorld`] with noise and drops.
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
    pub fn capture(&self, world: &SimWorld, seq: u64) -> Option<Frame> {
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
                let mut pose = *b.pose();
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
mod tests;
