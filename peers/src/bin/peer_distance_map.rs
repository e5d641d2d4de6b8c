//! Distance-map row: `planner::distance_map::compute_at` from the object's surface samples
//! (MuJoCo is given the rays too; default parameters: 1 cm samples, 64 rays in a π/12 cone,
//! 0.3 m cap) for a target object among obstacles, two scenes. Writes, per
//! scene, the obstacles' primitives (world poses), every ray (origin and direction, exactly
//! those of `compute`: the object's surface samples placed in the world, 1e-9 m off the
//! surface, `cone_directions` about the normal), the cap and our distances.

use std::hint::black_box;

use nalgebra::Vector3;
use peers::{object_primitives, pose, print_result, time_reps, Args};
use planner::distance_map::{compute, compute_at, cone_directions, DistanceMapParams};
use robots::{Environment, Pose};
use serde_json::json;

struct Scene {
    name: &'static str,
    target: &'static str,
    target_pose: Pose,
    /// (object, x, y, z, yaw)
    obstacles: Vec<(&'static str, f64, f64, f64, f64)>,
}

fn scenes() -> Vec<Scene> {
    vec![
        // planner/benches/scoring.rs: object 1 on the table among five obstacles.
        Scene {
            name: "scoring bench (object1, table + 5 obstacles)",
            target: "object1",
            target_pose: pose(0.45, -0.1, 0.7, Vector3::z() * 0.4),
            obstacles: vec![
                ("table", 0.75, 0.0, 0.0, 0.0),
                ("obstacle_box_small", 0.55, -0.05, 0.7, 0.0),
                ("obstacle_cylinder_medium", 0.40, 0.05, 0.7, 0.0),
                ("obstacle_box_medium", 0.35, -0.25, 0.7, 0.0),
                ("obstacle_cylinder_small", 0.58, -0.22, 0.7, 0.0),
                ("obstacle_box_large", 0.50, 0.12, 0.7, 0.0),
            ],
        },
        // Object 2 in the clutter: the table, the trash can, objects 1 and 3 and eight
        // obstacles close around it.
        Scene {
            name: "clutter (object2, table + trash can + 10 bodies)",
            target: "object2",
            target_pose: pose(0.6, 0.0, 0.7, Vector3::z() * 0.2),
            obstacles: vec![
                ("table", 0.75, 0.0, 0.0, 0.0),
                ("trash_can", 0.3, -0.7, 0.0, 0.0),
                ("object1", 0.45, -0.15, 0.7, 0.3),
                ("object3", 0.75, 0.12, 0.7, 1.0),
                ("obstacle_box_small", 0.62, 0.16, 0.7, 0.5),
                ("obstacle_box_medium", 0.78, -0.14, 0.7, 0.1),
                ("obstacle_box_large", 0.5, 0.25, 0.7, 0.9),
                ("obstacle_cylinder_small", 0.6, -0.16, 0.7, 0.0),
                ("obstacle_cylinder_medium", 0.45, 0.08, 0.7, 0.0),
                ("obstacle_cylinder_large", 0.9, 0.05, 0.7, 0.0),
                ("obstacle_box_small", 0.72, 0.3, 0.7, 2.0),
                ("obstacle_cylinder_small", 0.42, -0.3, 0.7, 0.0),
            ],
        },
    ]
}

fn main() {
    let args = Args::parse();
    let params = DistanceMapParams::default();
    let mut out = Vec::new();
    let mut results = Vec::new();
    for s in scenes() {
        let object = robots::load_object(s.target).unwrap();
        let mut env = Environment::new();
        let mut prims = Vec::new();
        for (i, &(obj, x, y, z, yaw)) in s.obstacles.iter().enumerate() {
            let o = robots::load_object(obj).unwrap();
            let p = pose(x, y, z, Vector3::z() * yaw);
            env.add(&format!("{obj}{i}"), o.shape.clone(), p).unwrap();
            prims.extend(object_primitives(obj, &p));
        }
        let map = compute(&object, &s.target_pose, &env, &params).unwrap();
        let mut rays = Vec::new();
        for (pt, n) in map.points.iter().zip(&map.normals) {
            let p = s.target_pose * pt;
            let n = s.target_pose.rotation * n;
            let origin = p + n * 1e-9;
            let dirs: Vec<[f64; 3]> = cone_directions(&n, params.half_angle, params.rays)
                .iter()
                .map(|d| [d.x, d.y, d.z])
                .collect();
            rays.push(json!({"origin": [origin.x, origin.y, origin.z], "dirs": dirs}));
        }
        // MuJoCo is given the rays; ours is timed from the same surface samples (the planner
        // samples an object's surface once for a given spacing; `compute` adds it).
        let samples = object.sample_surface(params.spacing, 0.005).unwrap();
        let ns = time_reps(args.reps, 20, |_| {
            black_box(compute_at(&samples, black_box(&s.target_pose), &env, &params).unwrap());
        });
        eprintln!(
            "distance map, {}: {} points x {} rays",
            s.name,
            map.points.len(),
            params.rays
        );
        out.push(json!({
            "scene": s.name,
            "obstacles": prims,
            "rays": rays,
            "cap": params.max_distance,
            "ours": map.distances,
        }));
        results.push(json!({"scene": s.name, "points": map.points.len(), "ours_ns": ns}));
    }
    args.write_inputs(&json!({"scenes": out}));
    // One result line per scene: the runner makes one row of each.
    for r in results {
        print_result(
            &format!(
                "planner distance_map::compute_at (samples given), {} points x {} rays, cap {} m",
                r["points"], params.rays, params.max_distance
            ),
            &serde_json::from_value::<Vec<f64>>(r["ours_ns"].clone()).unwrap(),
            json!({"scene": r["scene"], "points": r["points"]}),
        );
    }
}
