//! A motion-capture frame (`grasp.mocap_scene_t`) as a [`Scene`]: the one reading of the
//! message, for every process that receives it (the planner, its log checker, the executor).
//! Behind the `messages` feature, so that the scene crate alone knows no LCM types.

use lcmtypes::grasp::{Body, MocapScene};

use crate::scene::{pose_from_parts, BodyKind, Scene, SceneBody};
use crate::{Error, Result};

/// The kind of a `grasp.body_t` kind code, `None` for a code the contract does not define.
pub fn kind_of(code: i8) -> Option<BodyKind> {
    match code {
        Body::KIND_ROBOT_BASE => Some(BodyKind::RobotBase),
        Body::KIND_TARGET_OBJECT => Some(BodyKind::TargetObject),
        Body::KIND_OBSTACLE => Some(BodyKind::Obstacle),
        Body::KIND_TABLE => Some(BodyKind::Table),
        Body::KIND_CONTAINER => Some(BodyKind::Container),
        _ => None,
    }
}

/// A motion-capture frame as a scene, checked ([`Scene::check`]).
///
/// # Errors
///
/// [`Error::InvalidInput`] naming the first body with an unknown kind or a bad pose, or what
/// the scene check finds.
pub fn scene_of(m: &MocapScene) -> Result<Scene> {
    let mut bodies = Vec::with_capacity(m.bodies.len());
    for b in &m.bodies {
        let kind = kind_of(b.kind).ok_or_else(|| {
            Error::InvalidInput(format!(
                "scene body '{}' has an unknown kind {}",
                b.name, b.kind
            ))
        })?;
        let pose = pose_from_parts(&b.pose.position, &b.pose.orientation)
            .map_err(|r| Error::InvalidInput(format!("scene body '{}': {r}", b.name)))?;
        bodies.push(SceneBody::new(&b.name, kind, &b.model, &pose));
    }
    let scene = Scene {
        bodies,
        place_target: None,
    };
    scene.check()?;
    Ok(scene)
}
