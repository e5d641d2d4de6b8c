//! The collision world of the motion planner: the robot at a configuration against the
//! scene's obstacles, the target object (which the grasping hand may touch), itself, and an
//! object held in a hand (carried with it, checked like a robot link).

use std::cell::RefCell;

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use robots::{Environment, JointKind, Pose, Robot};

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
        self.check(q, true).err().map(|r| r.unwrap_or_default())
    }

    /// True when `q` is collision-free.
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.check(q, false).is_ok()
    }

    /// The collision check behind [`CollisionWorld::collision`] and
    /// [`CollisionWorld::is_free`]: `Err` at the first collision, in the order self-collision,
    /// then per link the obstacles and the target, then the held object; with `reason` the
    /// error names it (the lowest-numbered obstacle of the first link hitting any), without it
    /// the check stops at the first hit and names nothing (the planners' searches ask only
    /// whether a configuration is free, millions of times). Every narrow-phase test is behind
    /// a bounding-box test, with the links' boxes computed once per configuration.
    fn check(&self, q: &[f64], reason: bool) -> Result<(), Option<String>> {
        SCRATCH.with(|scratch| {
            let mut scratch = scratch.borrow_mut();
            // Another world (another robot, perhaps) may have used the buffers last.
            scratch.valid = false;
            self.check_with(q, reason, &mut scratch)
        })
    }

    /// [`CollisionWorld::is_free`] with the link poses and boxes of the last configuration
    /// `cache` saw (of this world; a new cache for each motion): only the links below a joint
    /// that moved are placed again, the same poses to the bit as a full forward kinematics.
    pub(crate) fn is_free_cached(&self, q: &[f64], cache: &mut CheckCache) -> bool {
        self.check_with(q, false, cache).is_ok()
    }

    fn check_with(
        &self,
        q: &[f64],
        reason: bool,
        cache: &mut CheckCache,
    ) -> Result<(), Option<String>> {
        if let Err(e) = cache.place(self.robot, q) {
            return Err(reason.then(|| e.to_string()));
        }
        let verdict = self.check_placed(reason, cache);
        if verdict.is_ok() {
            // The new reference: every test passed at these poses.
            cache.stale.fill(false);
        }
        verdict
    }

    /// The tests of [`CollisionWorld::check_with`] at the poses `cache` holds. A test whose
    /// inputs have not moved since the last configuration found free (`cache.stale`) passed
    /// then and would pass again, so it is left out.
    fn check_placed(&self, reason: bool, cache: &CheckCache) -> Result<(), Option<String>> {
        let model = &self.robot.model;
        let say = |f: &dyn Fn() -> String| Err(reason.then(f));
        let CheckCache {
            poses,
            aabbs,
            stale,
            ..
        } = cache;
        let collision = &self.robot.collision;
        let shapes = &collision.shapes;
        for &(a, b) in &self.robot.self_pairs {
            if (stale[a] || stale[b]) && collision.links_intersect(poses, aabbs, a, b) {
                return say(&|| {
                    format!(
                        "self-collision {} / {}",
                        model.links[a].name, model.links[b].name
                    )
                });
            }
        }
        let target = self
            .target
            .as_ref()
            .map(|(ts, tp)| (ts, tp, ts.compute_aabb(tp)));
        for (l, s) in shapes.iter().enumerate() {
            let (Some(s), Some(aabb), true) = (s, &aabbs[l], stale[l]) else {
                continue;
            };
            if !self.skip_links.contains(&l) && self.obstacles.collides_in(s, &poses[l], aabb, &[])
            {
                return say(&|| {
                    let b = self
                        .obstacles
                        .first_intersecting_in(s, &poses[l], aabb, &[])
                        .map_or_else(String::new, |b| self.obstacles.bodies()[b].name.clone());
                    format!("link {} hits {b}", model.links[l].name)
                });
            }
            if let Some((ts, tp, target_aabb)) = &target {
                // A failed narrow-phase query counts as a hit, but boxes apart cannot touch.
                if !self.target_touch_links.contains(&l)
                    && aabb.intersects(target_aabb)
                    && query::intersection_test(&poses[l], s.as_ref(), tp, ts.as_ref())
                        .unwrap_or(true)
                {
                    return say(&|| format!("link {} hits the target object", model.links[l].name));
                }
            }
        }
        if let Some(h) = &self.held {
            let Ok(hand) = self.robot.hand(&h.hand) else {
                return say(&|| format!("unknown hand {}", h.hand));
            };
            let pose = poses[hand.palm_link] * hand.palm_frame * h.in_palm;
            let held_stale = stale[hand.palm_link];
            if !held_stale {
                // Neither the held object nor a link it was tested against moved.
            } else if reason {
                if let Some(b) =
                    self.obstacles
                        .first_within(&h.shape, &pose, h.clearance, &h.may_touch)
                {
                    return say(&|| {
                        format!("the held object hits {}", self.obstacles.bodies()[b].name)
                    });
                }
            } else if self
                .obstacles
                .any_within(&h.shape, &pose, h.clearance, &h.may_touch)
            {
                return Err(None);
            }
            let held_aabb = h.shape.compute_aabb(&pose);
            for (l, s) in shapes.iter().enumerate() {
                let (Some(s), Some(aabb), true) = (s, &aabbs[l], held_stale || stale[l]) else {
                    continue;
                };
                if hand.links.contains(&l) || h.touch_links.contains(&l) {
                    continue;
                }
                if aabb.intersects(&held_aabb)
                    && query::intersection_test(&poses[l], s.as_ref(), &pose, h.shape.as_ref())
                        .unwrap_or(true)
                {
                    return say(&|| format!("the held object hits link {}", model.links[l].name));
                }
            }
        }
        Ok(())
    }
}

/// The link poses and boxes of the configuration last checked, and the joint values they were
/// computed from: [`CollisionWorld::is_free_cached`] places again only the links below a joint
/// whose value changed (a motion moves a few joints of many), and the per-thread buffers of
/// [`CollisionWorld::check`], so that a check allocates nothing.
#[derive(Default)]
pub(crate) struct CheckCache {
    poses: Vec<Pose>,
    aabbs: Vec<Option<Aabb>>,
    /// Each joint's value at `poses`.
    values: Vec<f64>,
    /// Per link: placed again by the last [`CheckCache::place`].
    moved: Vec<bool>,
    /// Per link: placed again since the last configuration found free (all, before the
    /// first), whose tests need not be repeated for the links that did not move.
    stale: Vec<bool>,
    /// Whether the buffers hold a configuration of this cache's robot.
    valid: bool,
}

impl CheckCache {
    /// Places the links at `q`: [`robots::Model::fk_into`]'s products, joint by joint, redone
    /// only where the joint's value or its parent link's pose changed (the same inputs give
    /// the same bits), and the boxes of the links that moved.
    fn place(&mut self, robot: &Robot, q: &[f64]) -> robots::Result<()> {
        let model = &robot.model;
        model.check_config(q)?;
        let links = model.links.len();
        let full =
            !self.valid || self.poses.len() != links || self.values.len() != model.joints.len();
        if full {
            self.poses.clear();
            self.poses.resize(links, Pose::identity());
            self.values.clear();
            self.values.resize(model.joints.len(), 0.0);
            self.aabbs.clear();
            self.aabbs.resize(links, None);
        }
        self.moved.clear();
        self.moved.resize(links, full);
        for (ji, j) in model.joints.iter().enumerate() {
            let fixed = j.kind == JointKind::Fixed;
            let v = if fixed { 0.0 } else { j.position(q) };
            if full || self.moved[j.parent] || v.to_bits() != self.values[ji].to_bits() {
                let parent = self.poses[j.parent];
                self.poses[j.child] = if fixed {
                    parent * j.origin
                } else {
                    parent * j.origin * j.motion(v)
                };
                self.values[ji] = v;
                self.moved[j.child] = true;
            }
        }
        if full {
            self.stale.clear();
            self.stale.resize(links, true);
        }
        for (l, s) in robot.collision.shapes.iter().enumerate() {
            if self.moved[l] {
                self.aabbs[l] = s.as_ref().map(|s| s.compute_aabb(&self.poses[l]));
                self.stale[l] = true;
            }
        }
        self.valid = true;
        Ok(())
    }
}

thread_local! {
    static SCRATCH: RefCell<CheckCache> = RefCell::new(CheckCache::default());
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::shape::Cuboid;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use robots::Body;

    /// A walk of the right arm among boxes, some steps free and some not: the check that
    /// places only the moved links and repeats only the moved links' tests says what the full
    /// check says, at every step.
    #[test]
    fn the_cached_check_agrees_with_the_full_one() {
        let robot = robots::load_robot("hrp2").unwrap();
        let boxes = [(0.35, -0.25, 0.9), (0.3, -0.45, 0.6), (0.5, 0.0, 0.75)];
        let env = Environment::from_bodies(
            boxes
                .iter()
                .enumerate()
                .map(|(k, &(x, y, z))| Body {
                    name: format!("box{k}"),
                    shape: SharedShape::new(Cuboid::new(nalgebra::Vector3::new(0.08, 0.08, 0.08))),
                    pose: Pose::translation(x, y, z),
                })
                .collect(),
        )
        .unwrap();
        let mut world = CollisionWorld::new(&robot, &env);
        world.target = Some((
            SharedShape::new(Cuboid::new(nalgebra::Vector3::new(0.03, 0.03, 0.05))),
            Pose::translation(0.4, -0.1, 0.8),
        ));
        let dofs = robot.chain("right_arm_chest").unwrap().dofs.clone();
        let limits = robot.model.dof_limits();
        let mut q = robot.named_pose("home").unwrap();
        let mut cache = CheckCache::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut free, mut hit) = (0, 0);
        for step in 0..600 {
            // Small steps of a few joints, and now and then a jump of all of them.
            for &d in &dofs {
                if step % 50 == 0 || rng.gen_bool(0.3) {
                    let (lo, hi) = (limits[d].lower, limits[d].upper);
                    let span = if step % 50 == 0 { hi - lo } else { 0.2 };
                    q[d] = (q[d] + span * (rng.gen::<f64>() - 0.5)).clamp(lo, hi);
                }
            }
            let full = world.is_free(&q);
            assert_eq!(world.is_free_cached(&q, &mut cache), full, "step {step}");
            if full {
                free += 1;
            } else {
                hit += 1;
            }
        }
        assert!(free > 50 && hit > 50, "{free} free, {hit} in collision");
    }
}
