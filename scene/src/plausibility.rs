//! Whether a scene is physically plausible, before anything is planned in it: a pure check of
//! its geometry and structure (not of its age: freshness is checked where scenes are received).
//!
//! The rules, checked in this order (the first one broken is reported, naming the body):
//!
//! 1. Every body has a name and a model, names are unique, and every pose is finite with a
//!    unit quaternion (to 1e-6); the same for the place target, whose half size must be
//!    positive and finite.
//! 2. There is exactly one robot base.
//! 3. Distances are measured from the robot base's position (the world frame's origin is
//!    where motion capture puts it; the base itself must be within the workspace radius of
//!    the world origin). Every other body's position, and the place target's, is within
//!    [`Plausibility::workspace_radius`] (default 50 m) of the base.
//! 4. Every body's model (but the robot base's, a robot) loads and has a finite size.
//! 5. Every target object that no hand holds rests on a support. Held objects (the
//!    `held_objects` of the robot state, see [`check_holding`]) are carried, not resting:
//!    they are exempt, and nothing rests on them. A target object rests on a support when
//!    - a vertical ray through the centre of its bounding box, from
//!      [`Plausibility::support_tolerance`] (default 5 cm) above its lowest point down to the
//!      same distance below it, meets a support body (one whose kind is in
//!      [`Plausibility::support_kinds`]: tables, containers, obstacles, other target objects by
//!      default) whose lowest point is below the object's: its bottom is within the
//!      tolerance of that body's top, with the body's footprint under its centre; or
//!    - it is inside a container: its centre is within the container's horizontal bounding
//!      box and its bottom between the container's bottom and its top (the tolerance either
//!      side), wherever it lies in it (on the floor, on another object, against a wall); or
//!    - its bottom is within the tolerance of [`Plausibility::support_plane_z`], an implicit
//!      horizontal support plane (none by default; the paper's benchmark scenes without a
//!      table stand on one).
//!
//! The floor is no support: an object that fell off the table is refused.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::Ray;
use parry3d_f64::shape::SharedShape;
use robots::Pose;

use crate::scene::{BodyKind, Scene, SceneBody};

/// The limits a plausible scene keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct Plausibility {
    /// How far from the robot base's position a body may be, metres (default 50).
    pub workspace_radius: f64,
    /// How far a target object's bottom may be from the top of its support (above it, or
    /// sunk into it: motion-capture noise), metres (default 0.05).
    pub support_tolerance: f64,
    /// The kinds of bodies a target object may rest on (default: tables, containers,
    /// obstacles and other target objects; the robot base never supports).
    pub support_kinds: Vec<BodyKind>,
    /// The height of an implicit horizontal support plane, metres, world frame (default
    /// none).
    pub support_plane_z: Option<f64>,
}

impl Default for Plausibility {
    fn default() -> Self {
        Plausibility {
            workspace_radius: 50.0,
            support_tolerance: 0.05,
            support_kinds: vec![
                BodyKind::Table,
                BodyKind::Container,
                BodyKind::Obstacle,
                BodyKind::TargetObject,
            ],
            support_plane_z: None,
        }
    }
}

/// Why a scene is implausible; its display is the status text, naming the body and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Implausible {
    /// The limits themselves are meaningless (a radius or tolerance not positive and finite).
    #[error("invalid plausibility limits: {reason}")]
    InvalidLimits {
        /// What is wrong with them.
        reason: String,
    },
    /// A body without a name.
    #[error("body #{index} of the scene has no name")]
    Unnamed {
        /// Its index in the scene's bodies.
        index: usize,
    },
    /// A body without a model.
    #[error("body {body} has no model")]
    NoModel {
        /// The body's name.
        body: String,
    },
    /// Two bodies of the same name.
    #[error("two bodies are named {body}")]
    DuplicateName {
        /// The name.
        body: String,
    },
    /// A pose with NaN or infinite values.
    #[error(
        "body {body} has a non-finite pose (position {position:?}, orientation {orientation:?})"
    )]
    NonFinitePose {
        /// The body's name (`place_target` for the place target).
        body: String,
        /// Its position.
        position: [f64; 3],
        /// Its orientation (w, x, y, z).
        orientation: [f64; 4],
    },
    /// An orientation that is not a unit quaternion.
    #[error("body {body} has an orientation that is not a unit quaternion (norm {norm})")]
    NotUnitOrientation {
        /// The body's name (`place_target` for the place target).
        body: String,
        /// The quaternion's norm.
        norm: f64,
    },
    /// The place target's rectangle has a size that is not positive and finite.
    #[error("place_target has a half size {half_size:?} that is not positive and finite")]
    BadPlaceTargetSize {
        /// Its half size.
        half_size: [f64; 2],
    },
    /// No body is the robot base.
    #[error("no robot base in the scene")]
    NoRobotBase,
    /// More than one body is a robot base.
    #[error("{} robot bases: {}", names.len(), names.join(", "))]
    SeveralRobotBases {
        /// Their names.
        names: Vec<String>,
    },
    /// The robot base is too far from the world origin.
    #[error(
        "robot base {body} is {} m from the world origin (workspace radius {} m)",
        metres(*distance),
        metres(*radius)
    )]
    BaseOutOfWorkspace {
        /// The base's name.
        body: String,
        /// Its distance from the world origin, metres.
        distance: f64,
        /// The workspace radius, metres.
        radius: f64,
    },
    /// A body (or the place target) is too far from the robot base.
    #[error(
        "body {body} is {} m from the robot's base (workspace radius {} m)",
        metres(*distance),
        metres(*radius)
    )]
    OutOfWorkspace {
        /// The body's name (`place_target` for the place target).
        body: String,
        /// Its distance from the robot base, metres.
        distance: f64,
        /// The workspace radius, metres.
        radius: f64,
    },
    /// A body's model cannot be loaded.
    #[error("body {body} has model {model}, which cannot be loaded: {reason}")]
    UnknownModel {
        /// The body's name.
        body: String,
        /// The model's name.
        model: String,
        /// Why it cannot be loaded.
        reason: String,
    },
    /// A body's model has a bounding box with non-finite values.
    #[error("body {body} (model {model}) has a non-finite size")]
    NonFiniteSize {
        /// The body's name.
        body: String,
        /// The model's name.
        model: String,
    },
    /// A target object no hand holds rests on nothing.
    #[error("target object {body} rests on no table or support surface")]
    Unsupported {
        /// The object's name.
        body: String,
    },
}

/// A distance for a message: millimetres at most, an exponent for huge or tiny values.
fn metres(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a >= 1e6 || (a > 0.0 && a < 1e-3) {
        return format!("{v:e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// The Euclidean norm without overflow (1e300 is 1e300, not infinity).
fn norm(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * v.iter().map(|c| (c / m) * (c / m)).sum::<f64>().sqrt()
}

/// Checks `scene` against `limits` with no object held: [`check_holding`] with no held
/// objects, loading the models from the robots crate.
///
/// # Errors
///
/// The first rule the scene breaks (see the module documentation).
pub fn check(scene: &Scene, limits: &Plausibility) -> Result<(), Implausible> {
    check_holding(scene, limits, &[])
}

/// Checks `scene` against `limits`, the objects named in `held` (the robot state's
/// `held_objects`, one per hand, `""` for an empty hand) being carried rather than resting;
/// the models are loaded from the robots crate (each once).
///
/// # Errors
///
/// The first rule the scene breaks (see the module documentation).
pub fn check_holding(
    scene: &Scene,
    limits: &Plausibility,
    held: &[String],
) -> Result<(), Implausible> {
    let mut cache: HashMap<String, SharedShape> = HashMap::new();
    check_with_shapes(scene, limits, held, &mut |model: &str| {
        if let Some(s) = cache.get(model) {
            return Ok(s.clone());
        }
        let s = robots::load_object(model).map_err(|e| e.to_string())?.shape;
        cache.insert(model.to_string(), s.clone());
        Ok(s)
    })
}

/// [`check_holding`] with the collision shape of each model (in the body's frame) from
/// `shape_of`, for callers that keep the shapes loaded; an `Err` of `shape_of` is the reason
/// the model cannot be loaded.
///
/// # Errors
///
/// The first rule the scene breaks (see the module documentation).
pub fn check_with_shapes(
    scene: &Scene,
    limits: &Plausibility,
    held: &[String],
    shape_of: &mut dyn FnMut(&str) -> Result<SharedShape, String>,
) -> Result<(), Implausible> {
    check_limits(limits)?;
    check_structure(scene)?;
    let base = robot_base(scene)?;
    check_workspace(scene, base, limits)?;
    // Rule 4: the models and their world bounding boxes (the robot base has none).
    let mut placed: Vec<Option<(SharedShape, Pose, Aabb)>> = Vec::with_capacity(scene.bodies.len());
    for b in &scene.bodies {
        if b.kind == BodyKind::RobotBase {
            placed.push(None);
            continue;
        }
        let shape = shape_of(&b.model).map_err(|reason| Implausible::UnknownModel {
            body: b.name.clone(),
            model: b.model.clone(),
            reason,
        })?;
        let local = shape.compute_local_aabb();
        let finite = local
            .mins
            .iter()
            .chain(local.maxs.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(Implausible::NonFiniteSize {
                body: b.name.clone(),
                model: b.model.clone(),
            });
        }
        // Checked finite and unit in rule 1.
        let pose = b.pose().map_err(|_| non_finite(b))?;
        let aabb = shape.compute_aabb(&pose);
        placed.push(Some((shape, pose, aabb)));
    }
    // Rule 5: every target object no hand holds rests on something.
    let is_held = |name: &str| held.iter().any(|h| !h.is_empty() && h == name);
    for (i, b) in scene.bodies.iter().enumerate() {
        if b.kind != BodyKind::TargetObject || is_held(&b.name) {
            continue;
        }
        let Some((_, _, aabb)) = &placed[i] else {
            continue;
        };
        let supports = scene
            .bodies
            .iter()
            .zip(&placed)
            .enumerate()
            .filter_map(|(j, (s, p))| {
                let usable = j != i && limits.support_kinds.contains(&s.kind) && !is_held(&s.name);
                p.as_ref().filter(|_| usable).map(|p| (s.kind, p))
            });
        let mut supported = limits
            .support_plane_z
            .is_some_and(|z| (aabb.mins.z - z).abs() <= limits.support_tolerance);
        for (kind, (shape, pose, support_box)) in supports {
            if supported {
                break;
            }
            // A support is below the object: its lowest point is under the object's (a
            // body above the object that the ray starts in does not hold it up).
            supported = (support_box.mins.z < aabb.mins.z
                && rests_on(aabb, shape, pose, limits.support_tolerance))
                || (kind == BodyKind::Container
                    && inside(aabb, support_box, limits.support_tolerance));
        }
        if !supported {
            return Err(Implausible::Unsupported {
                body: b.name.clone(),
            });
        }
    }
    Ok(())
}

fn check_limits(limits: &Plausibility) -> Result<(), Implausible> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(limits.workspace_radius) {
        return Err(Implausible::InvalidLimits {
            reason: format!(
                "workspace radius {} must be positive",
                limits.workspace_radius
            ),
        });
    }
    if !limits.support_tolerance.is_finite() || limits.support_tolerance < 0.0 {
        return Err(Implausible::InvalidLimits {
            reason: format!(
                "support tolerance {} must be finite and not negative",
                limits.support_tolerance
            ),
        });
    }
    if limits.support_plane_z.is_some_and(|z| !z.is_finite()) {
        return Err(Implausible::InvalidLimits {
            reason: format!(
                "support plane height {:?} must be finite",
                limits.support_plane_z
            ),
        });
    }
    Ok(())
}

fn non_finite(b: &SceneBody) -> Implausible {
    Implausible::NonFinitePose {
        body: b.name.clone(),
        position: b.position,
        orientation: b.orientation,
    }
}

/// Rule 1 for one pose.
fn check_pose(body: &str, position: &[f64; 3], orientation: &[f64; 4]) -> Result<(), Implausible> {
    if !position.iter().chain(orientation).all(|v| v.is_finite()) {
        return Err(Implausible::NonFinitePose {
            body: body.to_string(),
            position: *position,
            orientation: *orientation,
        });
    }
    let n = norm(orientation);
    if (n - 1.0).abs() > 1e-6 {
        return Err(Implausible::NotUnitOrientation {
            body: body.to_string(),
            norm: n,
        });
    }
    Ok(())
}

/// Rule 1.
fn check_structure(scene: &Scene) -> Result<(), Implausible> {
    let mut names = std::collections::HashSet::new();
    for (index, b) in scene.bodies.iter().enumerate() {
        if b.name.is_empty() {
            return Err(Implausible::Unnamed { index });
        }
        if b.model.is_empty() {
            return Err(Implausible::NoModel {
                body: b.name.clone(),
            });
        }
        if !names.insert(b.name.as_str()) {
            return Err(Implausible::DuplicateName {
                body: b.name.clone(),
            });
        }
        check_pose(&b.name, &b.position, &b.orientation)?;
    }
    if let Some(t) = &scene.place_target {
        check_pose("place_target", &t.position, &t.orientation)?;
        if !t.half_size.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(Implausible::BadPlaceTargetSize {
                half_size: t.half_size,
            });
        }
    }
    Ok(())
}

/// Rule 2: the one robot base.
fn robot_base(scene: &Scene) -> Result<&SceneBody, Implausible> {
    let bases: Vec<&SceneBody> = scene
        .bodies
        .iter()
        .filter(|b| b.kind == BodyKind::RobotBase)
        .collect();
    match bases.as_slice() {
        [] => Err(Implausible::NoRobotBase),
        [base] => Ok(base),
        many => Err(Implausible::SeveralRobotBases {
            names: many.iter().map(|b| b.name.clone()).collect(),
        }),
    }
}

/// Rule 3.
fn check_workspace(
    scene: &Scene,
    base: &SceneBody,
    limits: &Plausibility,
) -> Result<(), Implausible> {
    let radius = limits.workspace_radius;
    let from_origin = norm(&base.position);
    if from_origin > radius {
        return Err(Implausible::BaseOutOfWorkspace {
            body: base.name.clone(),
            distance: from_origin,
            radius,
        });
    }
    let from_base = |p: &[f64; 3]| {
        norm(&[
            p[0] - base.position[0],
            p[1] - base.position[1],
            p[2] - base.position[2],
        ])
    };
    let others = scene
        .bodies
        .iter()
        .filter(|b| b.kind != BodyKind::RobotBase)
        .map(|b| (b.name.as_str(), &b.position))
        .chain(
            scene
                .place_target
                .iter()
                .map(|t| ("place_target", &t.position)),
        );
    for (body, position) in others {
        let distance = from_base(position);
        if distance > radius {
            return Err(Implausible::OutOfWorkspace {
                body: body.to_string(),
                distance,
                radius,
            });
        }
    }
    Ok(())
}

/// Whether an object with bounding box `object` stands on the surface of `shape` at `pose`:
/// the vertical ray through its centre meets the shape within `tolerance` of its bottom.
fn rests_on(object: &Aabb, shape: &SharedShape, pose: &Pose, tolerance: f64) -> bool {
    let c = object.center();
    let ray = Ray::new(
        Point3::new(c.x, c.y, object.mins.z + tolerance),
        -Vector3::z(),
    );
    shape.cast_ray(pose, &ray, 2.0 * tolerance, true).is_some()
}

/// Whether an object with bounding box `object` is inside a container with bounding box
/// `container`: its centre over the container's footprint, its bottom between the
/// container's bottom and top (`tolerance` either side).
fn inside(object: &Aabb, container: &Aabb, tolerance: f64) -> bool {
    let c = object.center();
    let z = object.mins.z;
    (container.mins.x..=container.maxs.x).contains(&c.x)
        && (container.mins.y..=container.maxs.y).contains(&c.y)
        && z >= container.mins.z - tolerance
        && z <= container.maxs.z + tolerance
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn shipped(name: &str) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../planner/scenes")
            .join(name);
        Scene::read(&path).unwrap()
    }

    fn trash_can() -> Scene {
        shipped("trash_can.toml")
    }

    fn body_mut<'a>(s: &'a mut Scene, name: &str) -> &'a mut SceneBody {
        s.bodies.iter_mut().find(|b| b.name == name).unwrap()
    }

    fn refusal(s: &Scene) -> String {
        check(s, &Plausibility::default()).unwrap_err().to_string()
    }

    #[test]
    fn the_trash_can_scene_is_plausible() {
        check(&trash_can(), &Plausibility::default()).unwrap();
    }

    #[test]
    fn a_far_obstacle_is_refused_with_its_name() {
        let mut s = trash_can();
        body_mut(&mut s, "box").position = [1e300, 0.0, 0.7];
        let e = check(&s, &Plausibility::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "body box is 1e300 m from the robot's base (workspace radius 50 m)"
        );
        assert!(matches!(e, Implausible::OutOfWorkspace { ref body, .. } if body == "box"));
        // Just outside and just inside the radius (obstacles need no support).
        body_mut(&mut s, "box").position = [50.5, 0.0, 0.0];
        assert_eq!(
            refusal(&s),
            "body box is 50.5 m from the robot's base (workspace radius 50 m)"
        );
        body_mut(&mut s, "box").position = [30.0, 40.0, 1.0];
        assert!(refusal(&s).contains(" 50.01 m "), "{}", refusal(&s));
        body_mut(&mut s, "box").position = [30.0, 39.0, 0.0];
        check(&s, &Plausibility::default()).unwrap();
        // A smaller workspace refuses it.
        let small = Plausibility {
            workspace_radius: 5.0,
            ..Default::default()
        };
        assert_eq!(
            check(&s, &small).unwrap_err().to_string(),
            "body box is 49.204 m from the robot's base (workspace radius 5 m)"
        );
    }

    #[test]
    fn distances_are_from_the_robot_base() {
        let mut s = trash_can();
        for b in &mut s.bodies {
            b.position[0] += 30.0;
        }
        check(&s, &Plausibility::default()).unwrap();
        for b in &mut s.bodies {
            b.position[0] += 30.0;
        }
        assert_eq!(
            refusal(&s),
            "robot base hrp2 is 60 m from the world origin (workspace radius 50 m)"
        );
        let mut s = trash_can();
        s.place_target = Some(crate::PlaceTarget {
            position: [0.0, 0.0, 80.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
            half_size: [0.04, 0.04],
        });
        assert_eq!(
            refusal(&s),
            "body place_target is 80 m from the robot's base (workspace radius 50 m)"
        );
    }

    #[test]
    fn non_finite_poses_are_refused_with_the_body() {
        let mut s = trash_can();
        body_mut(&mut s, "cylinder").position[1] = f64::NAN;
        let e = check(&s, &Plausibility::default()).unwrap_err();
        assert!(matches!(e, Implausible::NonFinitePose { ref body, .. } if body == "cylinder"));
        assert!(
            e.to_string()
                .starts_with("body cylinder has a non-finite pose"),
            "{e}"
        );
        let mut s = trash_can();
        body_mut(&mut s, "table").orientation[0] = f64::INFINITY;
        assert!(refusal(&s).starts_with("body table has a non-finite pose"));
        let mut s = trash_can();
        body_mut(&mut s, "object2").orientation = [2.0, 0.0, 0.0, 0.0];
        assert_eq!(
            refusal(&s),
            "body object2 has an orientation that is not a unit quaternion (norm 2)"
        );
        let mut s = trash_can();
        s.place_target = Some(crate::PlaceTarget {
            position: [0.4, 0.1, 0.8],
            orientation: [1.0, 0.0, 0.0, 0.0],
            half_size: [0.04, f64::NAN],
        });
        assert!(matches!(
            check(&s, &Plausibility::default()),
            Err(Implausible::BadPlaceTargetSize { .. })
        ));
    }

    #[test]
    fn a_non_finite_size_is_refused_with_the_body() {
        let s = trash_can();
        let e = check_with_shapes(&s, &Plausibility::default(), &[], &mut |m: &str| {
            if m == "obstacle_box_medium" {
                Ok(SharedShape::cuboid(f64::NAN, 0.1, 0.1))
            } else {
                Ok(robots::load_object(m).unwrap().shape)
            }
        })
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "body box (model obstacle_box_medium) has a non-finite size"
        );
    }

    #[test]
    fn the_robot_base_must_be_there_once() {
        let mut s = trash_can();
        s.bodies.retain(|b| b.kind != BodyKind::RobotBase);
        assert_eq!(refusal(&s), "no robot base in the scene");
        assert_eq!(
            check(&Scene::default(), &Plausibility::default()),
            Err(Implausible::NoRobotBase)
        );
        let mut s = trash_can();
        let mut second = s.bodies[0].clone();
        second.name = "hrp2_b".into();
        second.position = [-1.0, 0.0, 0.0];
        s.bodies.push(second);
        assert_eq!(refusal(&s), "2 robot bases: hrp2, hrp2_b");
    }

    #[test]
    fn names_and_models_are_checked() {
        let mut s = trash_can();
        body_mut(&mut s, "cylinder").name = "box".into();
        assert_eq!(refusal(&s), "two bodies are named box");
        let mut s = trash_can();
        body_mut(&mut s, "cylinder").model = "sofa".into();
        assert!(
            refusal(&s).starts_with("body cylinder has model sofa, which cannot be loaded"),
            "{}",
            refusal(&s)
        );
        let mut s = trash_can();
        body_mut(&mut s, "cylinder").name = String::new();
        assert_eq!(refusal(&s), "body #5 of the scene has no name");
    }

    #[test]
    fn an_unsupported_object_is_refused_with_its_name() {
        // Lifted 30 cm above the table.
        let mut s = trash_can();
        body_mut(&mut s, "object2").position[2] = 1.0;
        assert_eq!(
            refusal(&s),
            "target object object2 rests on no table or support surface"
        );
        // Within the tolerance above the table top (noise), and just beyond it.
        body_mut(&mut s, "object2").position[2] = 0.74;
        check(&s, &Plausibility::default()).unwrap();
        body_mut(&mut s, "object2").position[2] = 0.66;
        check(&s, &Plausibility::default()).unwrap();
        body_mut(&mut s, "object2").position[2] = 0.76;
        assert!(check(&s, &Plausibility::default()).is_err());
        // Beyond the table's edge, at the table top's height; on the floor.
        let mut s = trash_can();
        body_mut(&mut s, "object2").position = [1.2, 0.1, 0.7];
        assert!(matches!(
            check(&s, &Plausibility::default()),
            Err(Implausible::Unsupported { ref body }) if body == "object2"
        ));
        body_mut(&mut s, "object2").position = [1.2, 0.1, 0.0];
        assert!(check(&s, &Plausibility::default()).is_err());
        // No table: the objects stand in the air.
        let mut s = trash_can();
        s.bodies.retain(|b| b.kind != BodyKind::Table);
        assert_eq!(
            refusal(&s),
            "target object object1 rests on no table or support surface"
        );
    }

    #[test]
    fn an_object_in_the_hand_is_not_resting() {
        let mut s = trash_can();
        body_mut(&mut s, "object2").position = [0.30, 0.0, 1.05];
        assert!(check(&s, &Plausibility::default()).is_err());
        let held = ["".to_string(), "object2".to_string()];
        check_holding(&s, &Plausibility::default(), &held).unwrap();
        // Still within the workspace.
        body_mut(&mut s, "object2").position = [0.30, 0.0, 1e9];
        assert!(check_holding(&s, &Plausibility::default(), &held).is_err());
        // An object on a held object rests on nothing.
        let mut s = trash_can();
        body_mut(&mut s, "object1").position[2] = 0.9;
        body_mut(&mut s, "object2").position = [0.42, -0.12, 0.94];
        assert_eq!(
            refusal(&s),
            "target object object1 rests on no table or support surface"
        );
        let held = ["object1".to_string()];
        assert_eq!(
            check_holding(&s, &Plausibility::default(), &held)
                .unwrap_err()
                .to_string(),
            "target object object2 rests on no table or support surface"
        );
    }

    #[test]
    fn an_object_in_a_container_is_supported() {
        // The trash can stands at (0.45, -0.35) on the table top; its floor is 1 cm thick,
        // its walls 40 cm high.
        let mut s = trash_can();
        body_mut(&mut s, "object1").position = [0.45, -0.35, 0.71];
        check(&s, &Plausibility::default()).unwrap();
        // Tilted against a wall, above the floor: still in the can.
        let o = body_mut(&mut s, "object1");
        o.position = [0.40, -0.30, 0.85];
        o.orientation = [0.9238795325112867, 0.3826834323650898, 0.0, 0.0];
        check(&s, &Plausibility::default()).unwrap();
        // Above the can: not in it.
        body_mut(&mut s, "object1").position = [0.45, -0.35, 1.3];
        assert_eq!(
            refusal(&s),
            "target object object1 rests on no table or support surface"
        );
        // A can standing on the floor beside the table.
        let mut s = trash_can();
        body_mut(&mut s, "trash_can").position = [0.45, -0.9, 0.0];
        body_mut(&mut s, "object1").position = [0.45, -0.9, 0.01];
        check(&s, &Plausibility::default()).unwrap();
    }

    #[test]
    fn an_object_on_an_obstacle_or_another_object_is_supported() {
        // The medium box's top: stand object 2 on it.
        let mut s = trash_can();
        let top = robots::load_object("obstacle_box_medium")
            .unwrap()
            .shape
            .compute_aabb(&body_mut(&mut s, "box").pose().unwrap())
            .maxs
            .z;
        body_mut(&mut s, "object2").position = [0.62, 0.0, top];
        check(&s, &Plausibility::default()).unwrap();
        // Unless only tables count.
        let tables = Plausibility {
            support_kinds: vec![BodyKind::Table],
            ..Default::default()
        };
        assert!(matches!(
            check(&s, &tables),
            Err(Implausible::Unsupported { ref body }) if body == "object2"
        ));
        // On object 1 (4 cm thick), 6 cm above the table: object 1 supports it.
        let mut s = trash_can();
        body_mut(&mut s, "object2").position = [0.42, -0.12, 0.76];
        check(&s, &Plausibility::default()).unwrap();
        s.bodies.retain(|b| b.name != "object1");
        assert!(check(&s, &Plausibility::default()).is_err());
    }

    #[test]
    fn an_implicit_support_plane() {
        let mut s = trash_can();
        s.bodies.retain(|b| b.kind != BodyKind::Table);
        let plane = Plausibility {
            support_plane_z: Some(0.7),
            ..Default::default()
        };
        check(&s, &plane).unwrap();
    }

    #[test]
    fn random_scenes_are_plausible() {
        let mut p = crate::scene_generator::RandomSceneParams {
            robot: "puma560_barrett".into(),
            table_model: Some("table".into()),
            table_position: [0.85, 0.0, 0.0],
            surface_height: 0.7,
            region_x: [0.5, 0.65],
            region_y: [-0.15, 0.15],
            obstacle_count: [3, 6],
            radius: 0.2,
            obstacle_models: vec![
                "obstacle_box_small".into(),
                "obstacle_cylinder_medium".into(),
            ],
            clearance: 0.005,
            attempts: 50,
        };
        for seed in 0..5 {
            let s = crate::scene_generator::random_scene(&p, "object2", seed).unwrap();
            check(&s, &Plausibility::default()).unwrap();
        }
        // Without a table the benchmark's objects stand on an implicit plane.
        p.table_model = None;
        let s = crate::scene_generator::random_scene(&p, "object2", 0).unwrap();
        assert!(check(&s, &Plausibility::default()).is_err());
        let plane = Plausibility {
            support_plane_z: Some(0.7),
            ..Default::default()
        };
        check(&s, &plane).unwrap();
    }

    #[test]
    fn meaningless_limits_are_refused() {
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let l = Plausibility {
                workspace_radius: r,
                ..Default::default()
            };
            assert!(matches!(
                check(&trash_can(), &l),
                Err(Implausible::InvalidLimits { .. })
            ));
        }
        let l = Plausibility {
            support_tolerance: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            check(&trash_can(), &l),
            Err(Implausible::InvalidLimits { .. })
        ));
    }

    #[test]
    fn distances_print_readably() {
        assert_eq!(metres(1e300), "1e300");
        assert_eq!(metres(50.0), "50");
        assert_eq!(metres(50.5), "50.5");
        assert_eq!(metres(-0.0001), "-1e-4");
        assert_eq!(metres(f64::INFINITY), "inf");
        assert_eq!(norm(&[1e300, 1e300, 0.0]), 1e300 * 2f64.sqrt());
        assert_eq!(norm(&[3.0, 4.0]), 5.0);
    }

    #[cfg(feature = "messages")]
    #[test]
    fn a_message_with_an_obstacle_at_1e300_is_refused_naming_it() {
        use lcmtypes::grasp::{Body, MocapScene};
        let s = trash_can();
        let code = |k: BodyKind| match k {
            BodyKind::RobotBase => Body::KIND_ROBOT_BASE,
            BodyKind::TargetObject => Body::KIND_TARGET_OBJECT,
            BodyKind::Obstacle => Body::KIND_OBSTACLE,
            BodyKind::Table => Body::KIND_TABLE,
            BodyKind::Container => Body::KIND_CONTAINER,
        };
        let mut bodies: Vec<Body> = s
            .bodies
            .iter()
            .map(|b| Body {
                name: b.name.clone(),
                kind: code(b.kind),
                pose: lcmtypes::grasp::Pose {
                    position: b.position,
                    orientation: b.orientation,
                },
                model: b.model.clone(),
            })
            .collect();
        bodies.push(Body {
            name: "obstacle3".into(),
            kind: Body::KIND_OBSTACLE,
            pose: lcmtypes::grasp::Pose {
                position: [1e300, 0.0, 0.7],
                orientation: [1.0, 0.0, 0.0, 0.0],
            },
            model: "obstacle_box_small".into(),
        });
        let m = MocapScene {
            utime: 1,
            seq: 1,
            num_bodies: bodies.len() as i32,
            bodies,
            ..Default::default()
        };
        let mut read = crate::message::scene_of(&m).unwrap();
        assert_eq!(
            check(&read, &Plausibility::default())
                .unwrap_err()
                .to_string(),
            "body obstacle3 is 1e300 m from the robot's base (workspace radius 50 m)"
        );
        read.bodies.pop();
        check(&read, &Plausibility::default()).unwrap();
    }
}
