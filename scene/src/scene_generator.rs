//! The paper's random scenes (section IV-A): the robot's base fixed, the target object placed
//! at random where the robot can reach it, obstacles placed at random around it within a
//! radius (20 cm), each rotated at random about the vertical axis, none colliding with another
//! or with the object. Seeded: the same parameters and seed give the same scene.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{Environment, Pose};
use serde::{Deserialize, Serialize};

use crate::scene::{BodyKind, Scene, SceneBody};
use crate::{Error, Result};

/// How random scenes are made for one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSceneParams {
    /// The robot model (its base at the world origin).
    pub robot: String,
    /// The table model, if the scene has one (the paper's benchmark scenes name none: the
    /// object and the obstacles stand on an implicit plane).
    #[serde(default)]
    pub table_model: Option<String>,
    /// Table position (world frame, its frame on the floor), metres.
    #[serde(default)]
    pub table_position: [f64; 3],
    /// Height of the surface the object and the obstacles stand on, metres.
    pub surface_height: f64,
    /// Range of the target object's x position (world), metres: where the robot can reach.
    pub region_x: [f64; 2],
    /// Range of the target object's y position (world), metres.
    pub region_y: [f64; 2],
    /// Smallest and largest number of obstacles (inclusive).
    pub obstacle_count: [usize; 2],
    /// Obstacles' centres lie within this distance of the object's position, metres.
    pub radius: f64,
    /// The models obstacles are drawn from, uniformly.
    pub obstacle_models: Vec<String>,
    /// Smallest gap between any two bodies on the table, metres.
    pub clearance: f64,
    /// Placement attempts per obstacle before the scene is given fewer obstacles.
    pub attempts: usize,
}

impl RandomSceneParams {
    /// Checks that ranges are ordered and finite and that models are named.
    pub fn check(&self) -> Result<()> {
        let finite = self
            .table_position
            .iter()
            .chain(&self.region_x)
            .chain(&self.region_y)
            .chain([&self.surface_height, &self.radius, &self.clearance])
            .all(|v| v.is_finite());
        if !finite
            || self.region_x[0] > self.region_x[1]
            || self.region_y[0] > self.region_y[1]
            || self.obstacle_count[0] > self.obstacle_count[1]
            || self.radius < 0.0
            || self.clearance < 0.0
            || (self.obstacle_count[1] > 0 && self.obstacle_models.is_empty())
            || self.attempts == 0
        {
            return Err(Error::InvalidInput(format!(
                "random scene parameters are inconsistent: {self:?}"
            )));
        }
        Ok(())
    }
}

fn on_surface(x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// A random scene with `target` (an object model) as the target object, named like its model.
pub fn random_scene(params: &RandomSceneParams, target: &str, seed: u64) -> Result<Scene> {
    params.check()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let table = match &params.table_model {
        Some(m) => Some((m.as_str(), robots::load_object(m)?)),
        None => None,
    };
    let object = robots::load_object(target)?;
    let obstacle_models = params
        .obstacle_models
        .iter()
        .map(|m| robots::load_object(m))
        .collect::<robots::Result<Vec<_>>>()?;
    let table_pose = Pose::translation(
        params.table_position[0],
        params.table_position[1],
        params.table_position[2],
    );
    let table_aabb = table
        .as_ref()
        .map(|(_, t)| t.shape.compute_aabb(&table_pose));
    let z = params.surface_height;
    let inside_table = |aabb: &parry3d_f64::bounding_volume::Aabb| {
        table_aabb.is_none_or(|t| {
            aabb.mins.x >= t.mins.x
                && aabb.maxs.x <= t.maxs.x
                && aabb.mins.y >= t.mins.y
                && aabb.maxs.y <= t.maxs.y
        })
    };
    // The object stands wholly on the table (an overhang would leave its underside free).
    let mut object_pose = Pose::identity();
    for attempt in 0..params.attempts {
        object_pose = on_surface(
            rng.gen_range(params.region_x[0]..=params.region_x[1]),
            rng.gen_range(params.region_y[0]..=params.region_y[1]),
            z,
            rng.gen_range(0.0..std::f64::consts::TAU),
        );
        if inside_table(&object.shape.compute_aabb(&object_pose)) {
            break;
        }
        if attempt + 1 == params.attempts {
            return Err(Error::InvalidInput(format!(
                "random scene: {target} does not fit on the table in the region x {:?}, y {:?}",
                params.region_x, params.region_y
            )));
        }
    }
    let mut scene = Scene {
        bodies: vec![SceneBody::new(
            &params.robot,
            BodyKind::RobotBase,
            &params.robot,
            &Pose::identity(),
        )],
        place_target: None,
    };
    if let Some((model, _)) = &table {
        scene
            .bodies
            .push(SceneBody::new("table", BodyKind::Table, model, &table_pose));
    }
    scene.bodies.push(SceneBody::new(
        target,
        BodyKind::TargetObject,
        target,
        &object_pose,
    ));
    // The bodies on the table so far, for the clearance test.
    let mut placed = Environment::new();
    placed.add(target, object.shape.clone(), object_pose)?;
    let count = rng.gen_range(params.obstacle_count[0]..=params.obstacle_count[1]);
    for k in 0..count {
        let which = rng.gen_range(0..obstacle_models.len());
        let model = &obstacle_models[which];
        for _ in 0..params.attempts {
            // Uniform in the disc about the object.
            let r = params.radius * rng.gen::<f64>().sqrt();
            let a = rng.gen_range(0.0..std::f64::consts::TAU);
            let yaw = rng.gen_range(0.0..std::f64::consts::TAU);
            let t = object_pose.translation.vector;
            let pose = on_surface(t.x + r * a.cos(), t.y + r * a.sin(), z, yaw);
            let aabb = model.shape.compute_aabb(&pose);
            let on_table = inside_table(&aabb);
            let free = placed
                .distance(&model.shape, &pose, &[])
                .is_none_or(|(_, d)| d >= params.clearance);
            if on_table && free {
                let name = format!("obstacle{}", k + 1);
                placed.add(&name, model.shape.clone(), pose)?;
                scene.bodies.push(SceneBody::new(
                    &name,
                    BodyKind::Obstacle,
                    &params.obstacle_models[which],
                    &pose,
                ));
                break;
            }
        }
    }
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> RandomSceneParams {
        RandomSceneParams {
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
                "obstacle_box_medium".into(),
                "obstacle_cylinder_medium".into(),
            ],
            clearance: 0.005,
            attempts: 50,
        }
    }

    #[test]
    fn scenes_follow_the_rules_and_repeat() {
        let p = params();
        for seed in 0..20 {
            let s = random_scene(&p, "object2", seed).unwrap();
            assert_eq!(s, random_scene(&p, "object2", seed).unwrap());
            let object = s.body("object2").unwrap().pose().unwrap();
            let obstacles: Vec<_> = s
                .bodies
                .iter()
                .filter(|b| b.kind == BodyKind::Obstacle)
                .collect();
            assert!(obstacles.len() <= 6);
            let mut env = Environment::new();
            env.add(
                "object2",
                robots::load_object("object2").unwrap().shape,
                object,
            )
            .unwrap();
            for b in &obstacles {
                let pose = b.pose().unwrap();
                let d = (pose.translation.vector - object.translation.vector).xy();
                assert!(d.norm() <= 0.2 + 1e-12);
                assert!((pose.translation.vector.z - 0.7).abs() < 1e-12);
                // Rotated about the vertical only.
                assert!(((pose.rotation * Vector3::z()) - Vector3::z()).norm() < 1e-12);
                let shape = robots::load_object(&b.model).unwrap().shape;
                let (_, gap) = env.distance(&shape, &pose, &[]).unwrap();
                assert!(gap >= 0.005 - 1e-9, "seed {seed}: gap {gap}");
                env.add(&b.name, shape, pose).unwrap();
            }
        }
        assert_ne!(
            random_scene(&p, "object2", 1).unwrap(),
            random_scene(&p, "object2", 2).unwrap()
        );
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = params();
        p.region_x = [0.7, 0.5];
        assert!(random_scene(&p, "object2", 0).is_err());
        let mut p = params();
        p.obstacle_models = vec!["sofa".into()];
        assert!(random_scene(&p, "object2", 0).is_err());
        assert!(random_scene(&params(), "object9", 0).is_err());
    }
}
