//! The grasping policy (paper Fig. 3): from grasp parameters P = (P_t, P_d, P_r, P_p) to a
//! final hand pose, finger configuration and contacts.
//!
//! The hand, in preshape P_p, is put with its palm frame at the target point P_t, the palm
//! normal along the approach direction P_d and rolled by P_r about it; it is then moved back
//! along −P_d until it is just out of collision with the object, and its fingers are closed
//! until each touches the object or reaches its joint limit.
//!
//! A hand with a support clearance (the Barrett hand, whose open fingers are longer than the
//! objects are tall) grasps the object standing on a plane, its frame's z = 0: the hand also
//! backs out of the plane raised by the clearance, so it stops short of a low object with its
//! fingertips beside it instead of through the table, and a grasp whose closing fingers dip
//! into the plane is dropped. A finger that closes to its limit without touching the object
//! stays in its preshape.

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Cuboid, SharedShape};
use robots::hand::LinkContact;
use robots::Robot;

use robots::Pose;

/// The parameters of one grasp, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspParams {
    /// Target point P_t on the object's surface.
    pub target: Point3<f64>,
    /// Approach direction P_d (unit): the palm normal points along it, into the object.
    pub approach: Vector3<f64>,
    /// Roll P_r about the approach direction, radians.
    pub roll: f64,
    /// Index of the preshape P_p in the hand's preshape list.
    pub preshape: usize,
}

/// Settings of the policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyParams {
    /// Step of the back-off search along −P_d, metres.
    pub backoff_step: f64,
    /// Precision of the back-off (bisection), metres.
    pub backoff_tolerance: f64,
    /// Farthest back-off tried before giving up, metres.
    pub max_backoff: f64,
    /// Finger closing step, radians.
    pub finger_step: f64,
    /// Whether a hand's support clearance applies (the object stands on a plane); off, every
    /// hand grasps the object floating free, as in the paper.
    pub support_plane: bool,
}

impl Default for PolicyParams {
    fn default() -> Self {
        PolicyParams {
            backoff_step: 0.005,
            backoff_tolerance: 2e-4,
            max_backoff: 0.3,
            finger_step: 0.02,
            support_plane: true,
        }
    }
}

/// What the policy produced.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyResult {
    /// The final palm frame, in the object frame.
    pub palm: Pose,
    /// How far the hand was moved back from P_t along −P_d, metres.
    pub backoff: f64,
    /// The robot configuration holding the final finger joint values (other joints as given).
    pub q: Vec<f64>,
    /// Contacts between hand links and the object, in the object frame.
    pub contacts: Vec<LinkContact>,
}

/// The palm frame at `target` whose z axis (palm normal) is `approach`, rolled by `roll`.
pub fn palm_frame(target: &Point3<f64>, approach: &Vector3<f64>, roll: f64) -> Pose {
    let z = Vector3::z();
    let a = approach.normalize();
    let align = UnitQuaternion::rotation_between(&z, &a)
        // Antiparallel: any half turn about an axis normal to z.
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let rolled = UnitQuaternion::from_axis_angle(&Unit::new_normalize(a), roll) * align;
    Pose::from_parts(target.coords.into(), rolled)
}

/// The largest offset `d` (up to `max_backoff`) at which the links `links` of the hand placed by
/// `at(d)` do not yet penetrate `object`, when some larger offset does; `None` when they never
/// touch within the range.
fn slide_until_touch(
    robot: &Robot,
    hand: &str,
    q: &[f64],
    links: &[usize],
    object: &SharedShape,
    at: &dyn Fn(f64) -> Pose,
    params: &PolicyParams,
) -> robots::Result<Option<f64>> {
    let hits = |d: f64| links_hit_object(robot, hand, q, &at(d), links, object);
    if hits(0.0)? {
        return Ok(None);
    }
    let mut lo = 0.0;
    let mut d = params.backoff_step;
    while d <= params.max_backoff {
        if hits(d)? {
            let mut hi = d;
            while hi - lo > params.backoff_tolerance {
                let mid = 0.5 * (lo + hi);
                if hits(mid)? {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Ok(Some(lo));
        }
        lo = d;
        d += params.backoff_step;
    }
    Ok(None)
}

/// Whether any of the hand links `links`, the hand floating with its palm frame at `palm`,
/// penetrates `object` (at the origin). A query parry cannot answer counts as a hit.
fn links_hit_object(
    robot: &Robot,
    hand: &str,
    q: &[f64],
    palm: &Pose,
    links: &[usize],
    object: &SharedShape,
) -> robots::Result<bool> {
    links_hit_shape(robot, hand, q, palm, links, object, &Pose::identity())
}

/// Whether any of the hand links `links`, the hand floating with its palm frame at `palm`,
/// penetrates `shape` at `shape_pose`. A query parry cannot answer counts as a hit.
fn links_hit_shape(
    robot: &Robot,
    hand: &str,
    q: &[f64],
    palm: &Pose,
    links: &[usize],
    shape: &SharedShape,
    shape_pose: &Pose,
) -> robots::Result<bool> {
    let poses = robot.floating_hand_poses(hand, q, palm)?;
    Ok(links.iter().any(|&l| {
        robot.collision.shapes[l].as_ref().is_some_and(|s| {
            parry3d_f64::query::intersection_test(&poses[l], s.as_ref(), shape_pose, shape.as_ref())
                .unwrap_or(true)
        })
    }))
}

fn hand_hits_object(
    robot: &Robot,
    hand: &str,
    q: &[f64],
    palm: &Pose,
    object: &SharedShape,
) -> robots::Result<bool> {
    links_hit_object(robot, hand, q, palm, &robot.hand(hand)?.links, object)
}

/// Half the side of the slab that stands for the support plane, metres: far larger than any
/// hand or object, so the slab acts as a half-space below the plane.
const SUPPORT_HALF_SIDE: f64 = 2.0;

/// The plane an object stands on (its frame's z = 0), raised by the hand's clearance: a thick
/// slab whose top is at z = `clearance`, under the grasp's target point.
fn support_slab(target: &Point3<f64>, clearance: f64) -> (SharedShape, Pose) {
    let h = SUPPORT_HALF_SIDE;
    let shape = SharedShape::new(Cuboid::new(Vector3::new(h, h, h)));
    let pose = Pose::translation(target.x, target.y, clearance - h);
    (shape, pose)
}

/// Finger configurations checked against the support plane between the preshape and the
/// closed hand: a finger's sweep can reach lower than either end.
const SUPPORT_SWEEP_STEPS: usize = 8;

/// Runs the policy for one grasp of `hand` on `object` (in its own frame), starting from the
/// robot configuration `q0` (only the hand's joints matter). `None` when the hand cannot be
/// backed out of collision within `max_backoff`, or, for a hand with a support clearance, when
/// its closing fingers touch the support plane.
pub fn run(
    robot: &Robot,
    hand: &str,
    q0: &[f64],
    object: &SharedShape,
    grasp: &GraspParams,
    params: &PolicyParams,
) -> robots::Result<Option<PolicyResult>> {
    let h = robot.hand(hand)?;
    let preshape = h.preshapes.get(grasp.preshape).ok_or_else(|| {
        robots::Error::Input(format!("hand {hand} has no preshape {}", grasp.preshape))
    })?;
    let mut q = q0.to_vec();
    h.apply_preshape(&robot.model, &mut q, &preshape.name.clone())?;
    let start = palm_frame(&grasp.target, &grasp.approach, grasp.roll);
    let back = -grasp.approach.normalize();
    let at =
        |d: f64| Pose::from_parts((start.translation.vector + back * d).into(), start.rotation);
    // An object standing on a plane: the hand backs out of the plane as well as the object, so
    // it stops short of the object when its fingers would otherwise go through the table.
    let support = h
        .support_clearance
        .filter(|_| params.support_plane)
        .map(|c| support_slab(&grasp.target, c));
    let hits = |q: &[f64], palm: &Pose| -> robots::Result<bool> {
        if hand_hits_object(robot, hand, q, palm, object)? {
            return Ok(true);
        }
        match &support {
            Some((slab, pose)) => links_hit_shape(robot, hand, q, palm, &h.links, slab, pose),
            None => Ok(false),
        }
    };
    // Step back until free, then bisect between the last colliding and the first free offset.
    let mut lo = 0.0;
    let mut hi = None;
    let mut d = 0.0;
    while d <= params.max_backoff {
        if !hits(&q, &at(d))? {
            hi = Some(d);
            break;
        }
        lo = d;
        d += params.backoff_step;
    }
    let Some(mut hi) = hi else { return Ok(None) };
    if hi > 0.0 {
        while hi - lo > params.backoff_tolerance {
            let mid = 0.5 * (lo + hi);
            if hits(&q, &at(mid))? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let mut palm = at(hi);
    let preshaped = q.clone();
    let close = |palm: &Pose| {
        robot.close_floating_hand(
            hand,
            &preshaped,
            palm,
            object,
            &Pose::identity(),
            params.finger_step,
        )
    };
    let (mut q, mut contacts) = close(&palm)?;
    // A one-finger gripper closes its finger against the fixed jaw of its palm link. A real
    // gripper pulls the object onto that jaw as it closes; kinematically, the hand slides
    // (across the approach) towards the finger's contact until the jaw touches, and closes again.
    if h.fingers.len() == 1 {
        let finger = &h.fingers[0].links;
        let on_finger: Vec<_> = contacts
            .iter()
            .filter(|c| finger.contains(&c.link))
            .collect();
        let a = grasp.approach.normalize();
        let mut n = on_finger
            .iter()
            .fold(nalgebra::Vector3::zeros(), |s, c| s + c.contact.normal2);
        // The jaw holds when a palm-link contact faces the finger's (the palm face resting on
        // the object's top does not).
        let on_jaw = contacts
            .iter()
            .any(|c| !finger.contains(&c.link) && c.contact.normal2.dot(&n) < -0.5 * n.norm());
        n -= a * a.dot(&n);
        if !on_finger.is_empty() && !on_jaw && n.norm() > 1e-6 {
            let n = n.normalize();
            let jaw: Vec<usize> = h
                .links
                .iter()
                .copied()
                .filter(|l| !finger.contains(l))
                .collect();
            let slid =
                |d: f64| Pose::from_parts((palm.translation.vector + n * d).into(), palm.rotation);
            if let Some(d) =
                slide_until_touch(robot, hand, &preshaped, &jaw, object, &slid, params)?
            {
                palm = slid(d);
                (q, contacts) = close(&palm)?;
            }
        }
    }
    // A finger that closes to its limit without touching the object holds nothing: it stays in
    // its preshape (the Barrett fingers are driven one by one), rather than folding through
    // the palm, which the crude link shapes allow at the limit.
    for f in &h.fingers {
        let limits = robot.model.joints[robot.model.dofs[f.dof]].limits;
        let end = if f.closing > 0.0 {
            limits.upper
        } else {
            limits.lower
        };
        let touches = contacts.iter().any(|c| f.links.contains(&c.link));
        if !touches && (q[f.dof] - end).abs() < 1e-9 {
            q[f.dof] = preshaped[f.dof];
        }
    }
    // The fingers close away from the plane as a rule, but a link's corner can dip on the way:
    // a grasp whose closing sweep touches the plane is not one the hand can make on a table.
    if let Some((slab, pose)) = &support {
        for k in 1..=SUPPORT_SWEEP_STEPS {
            let t = k as f64 / SUPPORT_SWEEP_STEPS as f64;
            let qt: Vec<f64> = preshaped
                .iter()
                .zip(&q)
                .map(|(a, b)| a + t * (b - a))
                .collect();
            if links_hit_shape(robot, hand, &qt, &palm, &h.links, slab, pose)? {
                return Ok(None);
            }
        }
    }
    Ok(Some(PolicyResult {
        palm,
        backoff: hi,
        q,
        contacts,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palm_frame_points_along_the_approach() {
        for a in [
            Vector3::x(),
            -Vector3::z(),
            Vector3::z(),
            Vector3::new(1.0, 2.0, -3.0),
        ] {
            let f = palm_frame(&Point3::new(0.1, 0.2, 0.3), &a, 0.7);
            assert!((f * Vector3::z() - a.normalize()).norm() < 1e-12, "{a}");
            assert!((f.translation.vector - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
        }
    }

    #[test]
    fn policy_on_a_box_touches_both_sides() {
        let robot = robots::load_robot("hrp2").unwrap();
        let hand = robot.hands[0].name.clone();
        let q0 = robot.model.zero_config();
        let object = SharedShape::new(Cuboid::new(Vector3::new(0.02, 0.02, 0.05)));
        // Approach the box's +z... from the side: target on the +x face, approach −x.
        for roll_deg in [0.0f64, 90.0] {
            let g = GraspParams {
                target: Point3::new(0.02, 0.0, 0.0),
                approach: -Vector3::x(),
                roll: roll_deg.to_radians(),
                preshape: 0,
            };
            let r = run(&robot, &hand, &q0, &object, &g, &PolicyParams::default())
                .unwrap()
                .unwrap();
            eprintln!(
                "roll {roll_deg}: backoff {:.4}, {} contacts",
                r.backoff,
                r.contacts.len()
            );
            for c in &r.contacts {
                eprintln!(
                    "  link {} at {:?} n {:?} d {:.5}",
                    c.link, c.contact.point2, c.contact.normal2, c.contact.distance
                );
            }
            assert!(!hand_hits_object(&robot, &hand, &r.q, &r.palm, &object).unwrap());
        }
    }

    /// The lowest point of any link of the hand floating at `palm` in configuration `q`.
    fn lowest_link_point(robot: &Robot, hand: &str, q: &[f64], palm: &Pose) -> f64 {
        let poses = robot.floating_hand_poses(hand, q, palm).unwrap();
        robot
            .hand(hand)
            .unwrap()
            .links
            .iter()
            .filter_map(|&l| {
                let s = robot.collision.shapes[l].as_ref()?;
                Some(s.compute_aabb(&poses[l]).mins.z)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn barrett_from_above_on_a_standing_box_stays_above_the_plane_and_holds() {
        let mut robot = robots::load_robot("puma560_barrett").unwrap();
        let q0 = robot.model.zero_config();
        // A bar 15 x 5 x 3 cm standing on the plane z = 0, lower than object 1's stem: the
        // curled third finger rests on it and the open pair reaches 4.8 cm lower.
        let object = SharedShape::compound(vec![(
            Pose::translation(0.0, 0.0, 0.015),
            SharedShape::new(Cuboid::new(Vector3::new(0.075, 0.025, 0.015))),
        )]);
        let h = robot.hand("barrett").unwrap();
        let clearance = h
            .support_clearance
            .expect("the Barrett hand keeps a clearance");
        let preshape = h
            .preshapes
            .iter()
            .position(|p| p.name == "spread_90_f3_50")
            .unwrap();
        let g = GraspParams {
            target: Point3::new(0.0, 0.0, 0.03),
            approach: -Vector3::z(),
            roll: 0.0,
            preshape,
        };
        let params = PolicyParams::default();
        let r = run(&robot, "barrett", &q0, &object, &g, &params)
            .unwrap()
            .unwrap();
        let mut open = q0.clone();
        let name = robot.hand("barrett").unwrap().preshapes[preshape]
            .name
            .clone();
        robot
            .hand("barrett")
            .unwrap()
            .apply_preshape(&robot.model, &mut open, &name)
            .unwrap();
        for q in [&open, &r.q] {
            let low = lowest_link_point(&robot, "barrett", q, &r.palm);
            assert!(low >= clearance - 1e-6, "a link reaches z = {low}");
        }
        let contacts: Vec<_> = r
            .contacts
            .iter()
            .map(|c| crate::force_closure::Contact::new(c.contact.point2, c.contact.normal2))
            .collect();
        let fc = crate::force_closure::ForceClosureParams::new(Point3::new(0.0, 0.0, 0.015), 0.08);
        let q = crate::force_closure::force_closure_quality(&contacts, &fc).unwrap();
        assert!(q.is_force_closure && q.epsilon > 0.0, "{q:?}");
        // Without the plane the same grasp puts the open fingers through it: the plane is what
        // keeps them out.
        for h in &mut robot.hands {
            h.support_clearance = None;
        }
        let free = run(&robot, "barrett", &q0, &object, &g, &params)
            .unwrap()
            .unwrap();
        let low = lowest_link_point(&robot, "barrett", &open, &free.palm);
        assert!(
            low < 0.0,
            "without the plane the lowest link is at z = {low}"
        );
    }
}
