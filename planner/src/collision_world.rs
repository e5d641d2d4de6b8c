//! The collision world of the motion planner: the robot at a configuration against the
//! scene's obstacles, the target object (which the grasping hand may touch), itself, and an
//! object held in a hand (carried with it, checked like a robot link).

use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use robots::{Environment, Pose, Robot};

/// An object held by a hand: where it sits relative to the palm frame.
#[derive(Clone)]
pub struct HeldObject {
    /// The hand holding it.
    pub hand: String,
    /// Its shape.
    pub shape: SharedShape,
    /// The object's pose in the palm frame (the inverse of the grasp's palm-in-object pose).
    pub in_palm: Pose,
    /// Obstacle bodies the held object may touch (what it rests on while it is lifted or set
    /// down).
    pub may_touch: Vec<usize>,
    /// Links besides the holding hand's that may touch it: the other hand's, while it takes
    /// the object over or lets it go in a hand-over.
    pub touch_links: Vec<usize>,
    /// How far the held object keeps from every obstacle but `may_touch` (m). The path is
    /// checked at samples; between two, a carried object sweeps further than a link near the
    /// base, and the executor's re-check of the same path at other samples would find it
    /// grazing what it passed. [`HELD_CLEARANCE`] normally.
    pub clearance: f64,
}

/// The clearance a held object keeps from the obstacles it does not rest on (m): 5 mm, the
/// executor's graze tolerance ([`robots::GRAZE_TOLERANCE`]), so that what it sweeps between
/// two samples stays within what the executor tolerates. Without it the trash-can hand-over
/// carried an object 5.6 mm into the can's wall between two samples; with 1 cm, object 1 of
/// the trash-can scene, which stands that close to the can, had no lift pose.
pub const HELD_CLEARANCE: f64 = 0.005;

/// The robot among obstacles, with an optional free target object and an optional held one.
#[derive(Clone)]
pub struct CollisionWorld<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Every body but the robot, the target and the held object; robot frame.
    pub obstacles: &'a Environment,
    /// The target object standing free (shape and robot-frame pose), if any.
    pub target: Option<(SharedShape, Pose)>,
    /// Links allowed to touch the free target (the grasping hand's, while it closes).
    pub target_touch_links: Vec<usize>,
    /// The object held, if any.
    pub held: Option<HeldObject>,
    /// Links not checked against obstacles (e.g. the hand resting on what it holds); empty
    /// normally.
    pub skip_links: Vec<usize>,
}

impl<'a> CollisionWorld<'a> {
    /// A world of obstacles only.
    pub fn new(robot: &'a Robot, obstacles: &'a Environment) -> Self {
        CollisionWorld {
            robot,
            obstacles,
            target: None,
            target_touch_links: Vec::new(),
            held: None,
            skip_links: Vec::new(),
        }
    }

    /// What `q` collides with, as a readable reason; `None` when it is free. Invalid
    /// configurations (wrong length, NaN) are reported too.
    pub fn collision(&self, q: &[f64]) -> Option<String> {
        let model = &self.robot.model;
        let poses = match model.fk(q) {
            Ok(p) => p,
            Err(e) => return Some(e.to_string()),
        };
        let shapes = &self.robot.collision.shapes;
        let aabbs = self.robot.collision.link_aabbs(&poses);
        for &(a, b) in &self.robot.self_pairs {
            if self.robot.collision.links_intersect(&poses, &aabbs, a, b) {
                return Some(format!(
                    "self-collision {} / {}",
                    model.links[a].name, model.links[b].name
                ));
            }
        }
        for (l, s) in shapes.iter().enumerate() {
            let Some(s) = s else { continue };
            if !self.skip_links.contains(&l) {
                if let Some(&b) = self.obstacles.intersecting(s, &poses[l], &[]).first() {
                    return Some(format!(
                        "link {} hits {}",
                        model.links[l].name,
                        self.obstacles.bodies()[b].name
                    ));
                }
            }
            if let Some((ts, tp)) = &self.target {
                if !self.target_touch_links.contains(&l)
                    && query::intersection_test(&poses[l], s.as_ref(), tp, ts.as_ref())
                        .unwrap_or(true)
                {
                    return Some(format!(
                        "link {} hits the target object",
                        model.links[l].name
                    ));
                }
            }
        }
        if let Some(h) = &self.held {
            let Ok(hand) = self.robot.hand(&h.hand) else {
                return Some(format!("unknown hand {}", h.hand));
            };
            let pose = poses[hand.palm_link] * hand.palm_frame * h.in_palm;
            if let Some(b) = self
                .obstacles
                .first_within(&h.shape, &pose, h.clearance, &h.may_touch)
            {
                return Some(format!(
                    "the held object hits {}",
                    self.obstacles.bodies()[b].name
                ));
            }
            for (l, s) in shapes.iter().enumerate() {
                let Some(s) = s else { continue };
                if hand.links.contains(&l) || h.touch_links.contains(&l) {
                    continue;
                }
                if query::intersection_test(&poses[l], s.as_ref(), &pose, h.shape.as_ref())
                    .unwrap_or(true)
                {
                    return Some(format!("the held object hits link {}", model.links[l].name));
                }
            }
        }
        None
    }

    /// True when `q` is collision-free.
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.collision(q).is_none()
    }
}
