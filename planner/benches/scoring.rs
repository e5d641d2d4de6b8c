//! The distance map and the scores of a whole grasp set for one cluttered scene: the paper's
//! online step (its distance map took about 1 s on a 3 GHz CPU; issue 5's goal is < 50 ms for
//! map and scores together). Prints its figures; `cargo bench -p planner --bench scoring`.

use std::time::Instant;

use grasp::precompute::model_hashes;
use grasp::GraspSet;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use planner::distance_map::{compute, DistanceMapParams};
use planner::scoring::{score_grasps, ScoringParams};
use robots::{Environment, Pose};

fn main() {
    let object = robots::load_object("object1").unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("grasps");
    let (hh, oh) = model_hashes("hrp2", "object1").unwrap();
    let set =
        GraspSet::read_from(dir.join("hrp2_right_object1.grasps"), Some(hh), Some(oh)).unwrap();
    let object_pose = Pose::from_parts(
        Vector3::new(0.45, -0.1, 0.7).into(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
    );
    // Table and five obstacles around the object, as in the paper's benchmark scenes.
    let mut env = Environment::new();
    let table = robots::load_object("table").unwrap();
    env.add(
        "table",
        table.shape.clone(),
        Pose::translation(0.75, 0.0, 0.0),
    )
    .unwrap();
    for (i, (name, x, y)) in [
        ("obstacle_box_small", 0.55, -0.05),
        ("obstacle_cylinder_medium", 0.40, 0.05),
        ("obstacle_box_medium", 0.35, -0.25),
        ("obstacle_cylinder_small", 0.58, -0.22),
        ("obstacle_box_large", 0.50, 0.12),
    ]
    .into_iter()
    .enumerate()
    {
        let o = robots::load_object(name).unwrap();
        env.add(
            &format!("obstacle{i}"),
            o.shape.clone(),
            Pose::translation(x, y, 0.7),
        )
        .unwrap();
    }
    let params = DistanceMapParams::default();
    let robot = Point3::origin();
    let runs = 20;
    let (mut t_map, mut t_score) = (0.0, 0.0);
    let mut points = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let map = compute(&object, &object_pose, &env, &params).unwrap();
        t_map += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let scores =
            score_grasps(&set, &object_pose, &robot, &map, &ScoringParams::default()).unwrap();
        t_score += t.elapsed().as_secs_f64();
        points = map.points.len();
        assert_eq!(scores.len(), set.grasps.len());
    }
    println!(
        "distance map: {points} points x {} rays: {:.2} ms; scores of {} grasps: {:.3} ms; together {:.2} ms (mean of {runs}, one thread)",
        params.rays,
        1e3 * t_map / runs as f64,
        set.grasps.len(),
        1e3 * t_score / runs as f64,
        1e3 * (t_map + t_score) / runs as f64
    );
}
