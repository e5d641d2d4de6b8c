//! Scenes: the robot's base, the target object, the table, obstacles and containers, with
//! their poses, as the motion-capture system reports them (the content of `grasp.mocap_scene_t`).
//!
//! A scene file is TOML, one `[[bodies]]` table per body:
//!
//! ```toml
//! [[bodies]]
//! name = "object1"
//! kind = "target_object"       # robot_base, target_object, obstacle, table, container
//! model = "object1"            # a model of the robots crate
//! position = [0.45, -0.1, 0.7] # metres, world frame
//! orientation = [1, 0, 0, 0]   # unit quaternion w, x, y, z
//! ```
//!
//! [`PlanningScene`] turns a scene into collision environments in the robot's base frame, the
//! frame every planner computation uses.

use std::path::Path;

use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use robots::{Environment, ObjectModel, Pose};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// What a body of the scene is (the `KIND_*` constants of `grasp.body_t`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyKind {
    /// The robot's base; its model is a robot.
    RobotBase,
    /// An object the planner may be asked to grasp.
    TargetObject,
    /// Anything in the way.
    Obstacle,
    /// A support surface.
    Table,
    /// Something objects are dropped into (the trash can).
    Container,
}

impl BodyKind {
    /// The kind in words, with its article ("a table", "the robot base"), for messages.
    pub fn in_words(self) -> &'static str {
        match self {
            BodyKind::RobotBase => "the robot base",
            BodyKind::TargetObject => "a target object",
            BodyKind::Obstacle => "an obstacle",
            BodyKind::Table => "a table",
            BodyKind::Container => "a container",
        }
    }
}

/// One body of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneBody {
    /// Unique name in the scene.
    pub name: String,
    /// What the body is.
    pub kind: BodyKind,
    /// The model's name in the robots crate.
    pub model: String,
    /// Position, metres, world frame.
    pub position: [f64; 3],
    /// Orientation, unit quaternion (w, x, y, z).
    pub orientation: [f64; 4],
}

impl SceneBody {
    /// A body at `pose`.
    pub fn new(name: &str, kind: BodyKind, model: &str, pose: &Pose) -> Self {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        SceneBody {
            name: name.to_string(),
            kind,
            model: model.to_string(),
            position: [t.x, t.y, t.z],
            orientation: [q.w, q.i, q.j, q.k],
        }
    }

    /// The body's pose; an error for non-finite values or a quaternion that is not unit
    /// (to 1e-6).
    pub fn pose(&self) -> Result<Pose> {
        pose_from_parts(&self.position, &self.orientation)
            .map_err(|reason| Error::InvalidInput(format!("body '{}': {reason}", self.name)))
    }
}

/// A pose from a position and a (w, x, y, z) quaternion, checked: finite, unit to 1e-6 (then
/// normalised exactly).
pub fn pose_from_parts(
    position: &[f64; 3],
    orientation: &[f64; 4],
) -> std::result::Result<Pose, String> {
    if !position.iter().chain(orientation).all(|v| v.is_finite()) {
        return Err(format!(
            "pose has non-finite values (position {position:?}, orientation {orientation:?})"
        ));
    }
    let [w, x, y, z] = *orientation;
    let q = Quaternion::new(w, x, y, z);
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(format!(
            "orientation {orientation:?} is not a unit quaternion (norm {})",
            q.norm()
        ));
    }
    Ok(Pose::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// A scene: every body with its pose.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The bodies, in any order; names are unique.
    #[serde(default)]
    pub bodies: Vec<SceneBody>,
    /// Where a place task of this scenario is to put its object (the regrasp demo's target
    /// rectangle); not part of what motion capture sees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub place_target: Option<PlaceTarget>,
}

/// A target rectangle on a surface and the pose an object is to be placed at inside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaceTarget {
    /// The object's place pose: position, metres, world frame (the rectangle's centre below).
    pub position: [f64; 3],
    /// The object's place orientation, unit quaternion (w, x, y, z).
    pub orientation: [f64; 4],
    /// Half the rectangle's size along world x and y, metres: the object's frame must end
    /// within it.
    pub half_size: [f64; 2],
}

impl PlaceTarget {
    /// The place pose; an error for non-finite values or a quaternion that is not unit.
    pub fn pose(&self) -> Result<Pose> {
        pose_from_parts(&self.position, &self.orientation)
            .map_err(|reason| Error::InvalidInput(format!("place_target: {reason}")))
    }
}

impl Scene {
    /// Parses a TOML scene and checks it ([`Scene::check`]).
    pub fn from_toml(text: &str) -> Result<Scene> {
        let scene: Scene =
            toml::from_str(text).map_err(|e| Error::InvalidInput(format!("scene: {e}")))?;
        scene.check()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn read(path: &Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::error::io_error(path, e))?;
        Scene::from_toml(&text).map_err(|e| Error::InvalidInput(format!("{}: {e}", path.display())))
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of strings and numbers cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Writes the scene as TOML.
    pub fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_toml()).map_err(|source| {
            Error::File(assets::FileError::Io {
                path: path.to_path_buf(),
                source,
            })
        })
    }

    /// Checks names are unique and non-empty, poses finite with unit quaternions, and that
    /// there is at most one robot base.
    pub fn check(&self) -> Result<()> {
        let mut names = std::collections::HashSet::new();
        for b in &self.bodies {
            if b.name.is_empty() || b.model.is_empty() {
                return Err(Error::InvalidInput(
                    "scene: every body needs a name and a model".into(),
                ));
            }
            if !names.insert(b.name.as_str()) {
                return Err(Error::InvalidInput(format!(
                    "scene: two bodies are named '{}'",
                    b.name
                )));
            }
            b.pose()?;
        }
        if let Some(t) = &self.place_target {
            t.pose()?;
            if !t.half_size.iter().all(|h| h.is_finite() && *h > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "scene: place_target half_size {:?} must be positive",
                    t.half_size
                )));
            }
        }
        if self
            .bodies
            .iter()
            .filter(|b| b.kind == BodyKind::RobotBase)
            .count()
            > 1
        {
            return Err(Error::InvalidInput(
                "scene: more than one robot base".into(),
            ));
        }
        Ok(())
    }

    /// A body by name.
    pub fn body(&self, name: &str) -> Result<&SceneBody> {
        self.bodies
            .iter()
            .find(|b| b.name == name)
            .ok_or_else(|| Error::UnknownObject {
                name: name.to_string(),
                known: self
                    .bodies
                    .iter()
                    .map(|b| b.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The robot base's pose in the world (identity when the scene has no robot base).
    pub fn robot_base(&self) -> Result<Pose> {
        match self.bodies.iter().find(|b| b.kind == BodyKind::RobotBase) {
            Some(b) => b.pose(),
            None => Ok(Pose::identity()),
        }
    }

    /// The names of the target objects.
    pub fn targets(&self) -> Vec<&str> {
        self.bodies
            .iter()
            .filter(|b| b.kind == BodyKind::TargetObject)
            .map(|b| b.name.as_str())
            .collect()
    }
}

/// A scene ready for planning around one target object: models loaded, every pose in the
/// robot's base frame.
#[derive(Clone)]
pub struct PlanningScene {
    /// The world pose of the robot's base.
    pub robot_base: Pose,
    /// The name of the target body.
    pub target_name: String,
    /// The target's model.
    pub target: ObjectModel,
    /// The target's pose, robot frame.
    pub target_pose: Pose,
    /// Every body but the robot base and the target, robot frame (the target's obstacles).
    pub obstacles: Environment,
    /// The kinds of the bodies of `obstacles`, by index.
    pub obstacle_kinds: Vec<BodyKind>,
    /// The model names of the bodies of `obstacles`, by index.
    pub obstacle_models: Vec<String>,
}

impl PlanningScene {
    /// Loads the models of `scene` and sets it up for grasping `target` (a body of any kind
    /// but the robot base).
    pub fn new(scene: &Scene, target: &str) -> Result<PlanningScene> {
        scene.check()?;
        let robot_base = scene.robot_base()?;
        let to_robot = robot_base.inverse();
        let t = scene.body(target)?;
        if t.kind == BodyKind::RobotBase {
            return Err(Error::InvalidInput(format!(
                "'{target}' is the robot base, not an object"
            )));
        }
        let target_model = robots::load_object(&t.model)?;
        let target_pose = to_robot * t.pose()?;
        let mut bodies = Vec::new();
        let mut kinds = Vec::new();
        let mut models = Vec::new();
        let mut cache: Vec<(String, ObjectModel)> = Vec::new();
        for b in &scene.bodies {
            if b.kind == BodyKind::RobotBase || b.name == target {
                continue;
            }
            let model = match cache.iter().find(|(n, _)| *n == b.model) {
                Some((_, m)) => m.clone(),
                None => {
                    let m = robots::load_object(&b.model)?;
                    cache.push((b.model.clone(), m.clone()));
                    m
                }
            };
            bodies.push(model.body(&b.name, to_robot * b.pose()?));
            kinds.push(b.kind);
            models.push(b.model.clone());
        }
        Ok(PlanningScene {
            robot_base,
            target_name: target.to_string(),
            target: target_model,
            target_pose,
            obstacles: Environment::from_bodies(bodies)?,
            obstacle_kinds: kinds,
            obstacle_models: models,
        })
    }

    /// The same scene with the target at `pose` (robot frame): where it will be once placed,
    /// or held up for a hand-over.
    pub fn with_target_pose(&self, pose: Pose) -> PlanningScene {
        PlanningScene {
            target_pose: pose,
            ..self.clone()
        }
    }

    /// The body of `obstacles` right below `point` (robot frame), the first one a vertical
    /// ray down hits: what an object resting there stands on.
    pub fn support_below(&self, point: &nalgebra::Point3<f64>) -> Option<usize> {
        self.obstacles
            .cast_ray(point, &-nalgebra::Vector3::z(), 10.0)
            .map(|h| h.body)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped trash-can scene file.
    fn trash_can_file() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/scenes/trash_can.toml")
    }

    /// The robot, the table and object 1 of the trash-can scene, the table 10 cm further
    /// away and object 1 square to it at (0.45, -0.1) on its top.
    fn small_scene() -> Scene {
        let mut s = Scene::read(&trash_can_file()).unwrap();
        s.bodies
            .retain(|b| ["hrp2", "table", "object1"].contains(&b.name.as_str()));
        for b in &mut s.bodies {
            match b.name.as_str() {
                "table" => b.position = [0.75, 0.0, 0.0],
                "object1" => {
                    b.position = [0.45, -0.1, 0.7];
                    b.orientation = [1.0, 0.0, 0.0, 0.0];
                }
                _ => {}
            }
        }
        s
    }

    #[test]
    fn parses_and_round_trips() {
        let s = small_scene();
        assert_eq!(s.bodies.len(), 3);
        assert_eq!(s.targets(), vec!["object1"]);
        let again = Scene::from_toml(&s.to_toml()).unwrap();
        assert_eq!(s, again);
        let p = PlanningScene::new(&s, "object1").unwrap();
        assert_eq!(p.obstacles.bodies().len(), 1);
        assert!((p.target_pose.translation.vector.x - 0.45).abs() < 1e-12);
        assert_eq!(
            p.support_below(&nalgebra::Point3::new(0.45, -0.1, 0.75)),
            Some(0)
        );
    }

    #[test]
    fn bad_scenes_are_errors() {
        let text = std::fs::read_to_string(trash_can_file()).unwrap();
        // The scene file with the first `from` in it made `to`.
        let edited = |from: &str, to: &str| {
            let t = text.replacen(from, to, 1);
            assert_ne!(t, text, "no {from:?} in the scene file");
            t
        };
        let cases = [
            // The robot base's orientation (the first body's) is not a unit quaternion.
            edited(
                "orientation = [1.0, 0.0, 0.0, 0.0]",
                "orientation = [2.0, 0.0, 0.0, 0.0]",
            ),
            edited("name = \"table\"", "name = \"hrp2\""),
            edited("kind = \"table\"", "kind = \"furniture\""),
            edited("position = [0.65, 0.0, 0.0]", "position = [0.65, 0.0]"),
            edited("position = [0.65, 0.0, 0.0]", "position = [0.65, nan, 0.0]"),
            "[[bodies]]\nname = \"x\"".to_string(),
            "not toml [".to_string(),
        ];
        for c in &cases {
            let e = Scene::from_toml(c).unwrap_err();
            assert!(matches!(e, Error::InvalidInput(_)), "{e}");
        }
        let s = Scene::from_toml(&text).unwrap();
        assert!(matches!(
            PlanningScene::new(&s, "object9"),
            Err(Error::UnknownObject { .. })
        ));
        let mut bad = s.clone();
        assert_eq!(bad.bodies[1].name, "table");
        bad.bodies[1].model = "sofa".into();
        assert!(matches!(
            PlanningScene::new(&bad, "object1"),
            Err(Error::Robot(_))
        ));
        assert!(matches!(
            Scene::read(Path::new("/nonexistent/scene.toml")),
            Err(Error::File(assets::FileError::Missing { .. }))
        ));
    }
}
