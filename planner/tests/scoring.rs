//! The distance map and the scoring function on scenes with known answers.

use grasp::grasp_set::{Grasp, GraspSet, GraspSetHeader, SamplingParams};
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::shape::{Cuboid, SharedShape};
use planner::distance_map::{compute, DistanceMapParams};
use planner::scoring::{score_grasps, HandScoring, ScoringParams, ScoringTable};
use robots::{Environment, Model, ObjectModel, Pose};

/// A 4 cm cube centred at its frame's origin.
fn cube() -> ObjectModel {
    let urdf = r#"<robot name="cube"><link name="base"><collision><geometry><box size="0.04 0.04 0.04"/></geometry></collision></link></robot>"#;
    ObjectModel::from_model(Model::from_urdf_str(urdf).unwrap()).unwrap()
}

/// A wall (1 m × 1 m, 2 cm thick) whose face towards −x is at x = `face_x`.
fn wall_at(face_x: f64) -> Environment {
    let mut env = Environment::new();
    let shape = SharedShape::new(Cuboid::new(Vector3::new(0.01, 0.5, 0.5)));
    env.add("wall", shape, Pose::translation(face_x + 0.01, 0.0, 0.0))
        .unwrap();
    env
}

#[test]
fn distance_map_of_a_wall_at_a_known_distance() {
    let object = cube();
    // The cube's +x face is at x = 0.02; the wall's face at 0.10: 8 cm of clearance.
    let env = wall_at(0.10);
    let params = DistanceMapParams::default();
    let map = compute(&object, &Pose::identity(), &env, &params).unwrap();
    let mut facing = 0;
    for ((p, n), d) in map.points.iter().zip(&map.normals).zip(&map.distances) {
        if n.x > 0.99 {
            // Along the normal the wall is 8 cm away; every other ray of the cone is longer.
            assert!((d - 0.08).abs() < 1e-9, "{p}: {d}");
            facing += 1;
        } else if n.x < -0.99 {
            assert_eq!(*d, params.max_distance, "{p}");
        }
        assert!(*d >= 0.0 && *d <= params.max_distance);
    }
    assert!(facing >= 9, "{facing} points on the face towards the wall");

    // Moved with its pose: the same cube 5 cm further from the wall sees 13 cm.
    let moved = compute(&object, &Pose::translation(-0.05, 0.0, 0.0), &env, &params).unwrap();
    for (n, d) in moved.normals.iter().zip(&moved.distances) {
        if n.x > 0.99 {
            assert!((d - 0.13).abs() < 1e-9, "{d}");
        }
    }
}

#[test]
fn bad_distance_map_settings_are_errors() {
    let bad = DistanceMapParams {
        rays: 0,
        ..Default::default()
    };
    assert!(compute(&cube(), &Pose::identity(), &Environment::new(), &bad).is_err());
}

fn grasp(target: Point3<f64>, approach: Vector3<f64>, epsilon: f64) -> Grasp {
    Grasp {
        target,
        approach,
        roll: 0.0,
        preshape_index: 0,
        preshape_joints: vec![],
        hand_pose: Isometry3::identity(),
        finger_joints: vec![],
        contacts: vec![],
        epsilon,
        volume: 0.0,
    }
}

fn set_of(grasps: Vec<Grasp>) -> GraspSet {
    GraspSet {
        header: GraspSetHeader {
            hand_hash: [0; 32],
            object_hash: [0; 32],
            tool_version: "test".into(),
            hand_name: "hand".into(),
            object_name: "cube".into(),
            sampling: SamplingParams {
                grid_spacing: 0.02,
                num_rolls: 1,
                preshape_names: vec!["open".into()],
            },
            mu: 0.4,
            cone_edges: 8,
            center_of_mass: Point3::origin(),
            torque_scale: 0.035,
            finger_joint_names: vec![],
        },
        grasps,
    }
}

#[test]
fn a_grasp_into_a_nearby_wall_ranks_below_one_into_free_space() {
    let object = cube();
    let env = wall_at(0.05);
    let map = compute(
        &object,
        &Pose::identity(),
        &env,
        &DistanceMapParams::default(),
    )
    .unwrap();
    // Same quality; both approach at right angles to the robot's direction (G_b = 0 for both).
    let set = set_of(vec![
        grasp(Point3::new(0.02, 0.0, 0.0), -Vector3::x(), 0.05), // from the wall's side
        grasp(Point3::new(-0.02, 0.0, 0.0), Vector3::x(), 0.05), // from open space
    ]);
    let robot = Point3::new(0.0, -1.0, 0.0);
    let scores = score_grasps(
        &set,
        &Pose::identity(),
        &robot,
        &map,
        &ScoringParams::default(),
    )
    .unwrap();
    assert_eq!(scores[0].index, 1, "{scores:?}");
    assert!((scores[1].environment - 0.03).abs() < 1e-6, "{scores:?}");
    assert!(scores[0].environment > 0.2);
    assert!(scores.iter().all(|s| s.direction.abs() < 1e-12));
}

#[test]
fn each_term_orders_grasps_as_the_paper_says() {
    let object = cube();
    let map = compute(
        &object,
        &Pose::identity(),
        &Environment::new(),
        &DistanceMapParams::default(),
    )
    .unwrap();
    let robot = Point3::new(-1.0, 0.0, 0.0);
    // G_b: approaching along robot→object (palm away from the robot) beats approaching back
    // towards the robot; G_q: the higher ε wins when all else is equal.
    let set = set_of(vec![
        grasp(Point3::new(0.02, 0.0, 0.0), -Vector3::x(), 0.05),
        grasp(Point3::new(-0.02, 0.0, 0.0), Vector3::x(), 0.05),
        grasp(Point3::new(-0.02, 0.01, 0.0), Vector3::x(), 0.08),
    ]);
    let s = score_grasps(
        &set,
        &Pose::identity(),
        &robot,
        &map,
        &ScoringParams::default(),
    )
    .unwrap();
    let order: Vec<usize> = s.iter().map(|g| g.index).collect();
    assert_eq!(order, [2, 1, 0], "{s:?}");
    assert!((s[1].direction - 1.0).abs() < 1e-12 && (s[2].direction + 1.0).abs() < 1e-12);
    // The object's pose turns the approach directions: rotated half a turn, the order flips.
    let turned = Pose::from_parts(
        Default::default(),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
    );
    let t = score_grasps(&set, &turned, &robot, &map, &ScoringParams::default()).unwrap();
    assert_eq!(t[0].index, 0, "{t:?}");
    // The robot at the object's position is an error, not a NaN ranking.
    assert!(score_grasps(
        &set,
        &Pose::identity(),
        &Point3::origin(),
        &map,
        &ScoringParams::default()
    )
    .is_err());
}

#[test]
fn with_contacts_a_finger_closing_next_to_a_wall_lowers_g_e() {
    use grasp::grasp_set::GraspContact;
    use planner::scoring::ClearanceAt;
    let object = cube();
    // The wall 3 cm beyond the cube's +x face; two pinches from above (+z), the same target,
    // one closing its fingers on the ±x faces (one of them next to the wall), one on the ±y faces.
    let env = wall_at(0.05);
    let map = compute(
        &object,
        &Pose::identity(),
        &env,
        &DistanceMapParams::default(),
    )
    .unwrap();
    let contact = |x: f64, y: f64| GraspContact {
        point: Point3::new(x, y, 0.0),
        normal: Vector3::new(x, y, 0.0).normalize(),
        link: "finger".into(),
    };
    let mut by_the_wall = grasp(Point3::new(0.0, 0.0, 0.02), -Vector3::z(), 0.05);
    by_the_wall.contacts = vec![contact(0.02, 0.0), contact(-0.02, 0.0)];
    let mut free = grasp(Point3::new(0.0, 0.0, 0.02), -Vector3::z(), 0.05);
    free.contacts = vec![contact(0.0, 0.02), contact(0.0, -0.02)];
    let set = set_of(vec![by_the_wall, free]);
    let robot = Point3::new(0.0, -1.0, 0.0);
    let with_contacts = ScoringParams {
        clearance_at: ClearanceAt::TargetAndContacts,
        ..Default::default()
    };
    let s = score_grasps(&set, &Pose::identity(), &robot, &map, &with_contacts).unwrap();
    assert_eq!(s[0].index, 1, "{s:?}");
    assert!((s[1].environment - 0.03).abs() < 1e-6, "{s:?}");
    assert!(s[0].environment > 0.1, "{s:?}");
    // The paper's G_e reads the map at the target only: both grasps score the same.
    let at_target = score_grasps(
        &set,
        &Pose::identity(),
        &robot,
        &map,
        &ScoringParams::default(),
    )
    .unwrap();
    assert_eq!(at_target[0].environment, at_target[1].environment);
    assert!(at_target[0].environment > 0.1, "{at_target:?}");
    // Configured per hand, `for_hand` picks it for that hand only.
    let mut p = ScoringTable::default();
    p.by_hand.insert(
        ("puma560_barrett".into(), "barrett".into()),
        HandScoring {
            reach_from: None,
            clearance_at: Some(ClearanceAt::TargetAndContacts),
        },
    );
    assert_eq!(
        p.for_hand("puma560_barrett", "barrett").clearance_at,
        ClearanceAt::TargetAndContacts
    );
    assert_eq!(
        p.for_hand("hrp2", "right").clearance_at,
        ClearanceAt::Target
    );
}

/// The map casts each point's rays only against the bodies its cone can reach; the values must
/// be the same, to the bit, as casting every ray against the whole environment (its bounding
/// volume hierarchy), on every shipped scene and target.
#[test]
fn the_culled_distance_map_equals_casting_against_the_whole_environment() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let params = DistanceMapParams::default();
    let mut compared = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&scenes)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        let scene = scene::Scene::read(&path).unwrap();
        for body in scene
            .bodies
            .iter()
            .filter(|b| b.kind == scene::BodyKind::TargetObject)
        {
            let ps = scene::PlanningScene::new(&scene, &body.name).unwrap();
            let map = compute(&ps.target, &ps.target_pose, &ps.obstacles, &params).unwrap();
            for ((p, n), d) in map.points.iter().zip(&map.normals).zip(&map.distances) {
                let n = ps.target_pose.rotation * n;
                let origin = ps.target_pose * p + n * 1e-9;
                let mut best = params.max_distance;
                for dir in
                    planner::distance_map::cone_directions(&n, params.half_angle, params.rays)
                {
                    if let Some(hit) = ps.obstacles.cast_ray(&origin, &dir, best) {
                        best = best.min(hit.distance);
                    }
                }
                assert_eq!(
                    d.to_bits(),
                    best.max(0.0).to_bits(),
                    "{} {}: {p}: {d} against {best}",
                    path.display(),
                    body.name
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 1000, "{compared} points compared");
}
