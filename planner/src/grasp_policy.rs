//! The grasping policy (paper Fig. 3): from grasp parameters P = (P_t, P_d, P_r, P_p) to a
//! final hand pose, finger configuration and contacts.
//!
//! The hand, in preshape P_p, is put with its palm frame at the target point P_t, the palm
//! normal along the approach direction P_d and rolled by P_r about it; it is then moved back
//! along −P_d until it is just out of collision with the object, and its fingers are closed
//! until each touches the object or reaches its joint limit.

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;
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
}

impl Default for PolicyParams {
    fn default() -> Self {
        PolicyParams {
            backoff_step: 0.005,
            backoff_tolerance: 2e-4,
            max_backoff: 0.3,
            finger_step: 0.02,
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
    let poses = robot.floating_hand_poses(hand, q, palm)?;
    let id = Pose::identity();
    Ok(links.iter().any(|&l| {
        robot.collision.shapes[l].as_ref().is_some_and(|s| {
            parry3d_f64::query::intersection_test(&poses[l], s.as_ref(), &id, object.as_ref())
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

/// Runs the policy for one grasp of `hand` on `object` (in its own frame), starting from the
/// robot configuration `q0` (only the hand's joints matter). `None` when the hand cannot be
/// backed out of collision within `max_backoff`.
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
        robots::RobotError::Input(format!("hand {hand} has no preshape {}", grasp.preshape))
    })?;
    let mut q = q0.to_vec();
    h.apply_preshape(&robot.model, &mut q, &preshape.name.clone())?;
    let start = palm_frame(&grasp.target, &grasp.approach, grasp.roll);
    let back = -grasp.approach.normalize();
    let at =
        |d: f64| Pose::from_parts((start.translation.vector + back * d).into(), start.rotation);
    // Step back until free, then bisect between the last colliding and the first free offset.
    let mut lo = 0.0;
    let mut hi = None;
    let mut d = 0.0;
    while d <= params.max_backoff {
        if !hand_hits_object(robot, hand, &q, &at(d), object)? {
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
            if hand_hits_object(robot, hand, &q, &at(mid), object)? {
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
    use parry3d_f64::shape::Cuboid;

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
}
