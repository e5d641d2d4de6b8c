//! The online planner end to end on the shipped models and grasp sets: scenes, validation,
//! RRT-Connect, pick plans and the benchmark.

use plan::{Action, Step};
use planner::benchmark::{run_scene, BenchmarkSpec};
use planner::config::{grasps_dir_or, load_grasp_set, Config};
use planner::hand_over::{plan_hand_over, HandOverTask, HandUse};
use planner::motion::plan_reach;
use planner::pick::{plan_pick, PickTask};
use planner::rrt;
use planner::task_plan::Destination;
use planner::validation::{first_valid, GraspProblem};
use planner::Error;
use robots::Pose;
use scene::scene::{BodyKind, PlanningScene, Scene, SceneBody};

fn scene_file(name: &str) -> Scene {
    Scene::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
    )
    .unwrap()
}

fn config() -> Config {
    Config::load(None).unwrap()
}

#[test]
fn a_pick_and_place_plan_is_complete_and_collision_free() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("pick_and_place.toml");
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let place = Pose::translation(0.38, 0.0, 0.7);
    let task = PickTask {
        scene: &scene,
        object: "object2",
        hand: "right",
        chain: cfg.chain_for("hrp2", "right"),
        set: &set,
        destination: Destination::Place { pose: place },
        start: &start,
    };
    let plan = plan_pick(&robot, &task, &cfg.params).unwrap();
    assert_eq!(
        step_names(&plan.steps),
        [
            "open right",
            "approach",
            "move in",
            "close right",
            "attach right",
            "lift",
            "carry",
            "set down",
            "open right",
            "detach right",
            "retreat"
        ]
    );
    // Replay every trajectory on the full configuration; check continuity, limits, times,
    // and that the robot never hits an obstacle.
    let planning = PlanningScene::new(&scene, "object2").unwrap();
    let world = robots::Environment::from_bodies(planning.obstacles.bodies().to_vec()).unwrap();
    let q = replay(&robot, &plan.steps, &start, &world);
    assert_eq!(q, plan.final_q);
    assert!(plan.grasp.as_ref().unwrap().rank >= 1);
    // The same inputs give the same plan.
    let again = plan_pick(&robot, &task, &cfg.params).unwrap();
    assert_eq!(plan.steps, again.steps);
}

/// Replays a plan's trajectories on the full configuration from `start`: each step starts
/// where the last ended, stays within the joint position and velocity limits, has
/// increasing times, and the robot (checked by the robots crate, not the planner's world)
/// never hits an obstacle of `world` or itself. Returns the final configuration.
fn replay(
    robot: &robots::Robot,
    steps: &[Step],
    start: &[f64],
    world: &robots::Environment,
) -> Vec<f64> {
    let mut q = start.to_vec();
    let limits = robot.model.dof_limits();
    for s in steps {
        let t = match &s.action {
            Action::Move(trajectory)
            | Action::CloseHand { trajectory, .. }
            | Action::OpenHand { trajectory, .. } => trajectory,
            Action::Attach { .. } | Action::Detach { .. } => continue,
        };
        assert!(t.times[0] == 0.0 && t.times.windows(2).all(|w| w[1] > w[0]));
        let dofs: Vec<usize> = t
            .joint_names
            .iter()
            .map(|n| robot.model.dof_id(n).unwrap())
            .collect();
        for (k, p) in t.positions.iter().enumerate() {
            for (j, &d) in dofs.iter().enumerate() {
                if k == 0 {
                    assert!(
                        (q[d] - p[j]).abs() < 1e-9,
                        "a step starts where the last ended"
                    );
                }
                assert!(limits[d].contains(p[j], 1e-9));
                if k > 0 {
                    let v = (p[j] - t.positions[k - 1][j]).abs() / (t.times[k] - t.times[k - 1]);
                    assert!(v <= limits[d].velocity + 1e-9);
                }
                q[d] = p[j];
            }
            assert!(
                !robot.in_collision(&q, world).unwrap(),
                "collision at {q:?}"
            );
        }
    }
    q
}

fn step_names(steps: &[Step]) -> Vec<String> {
    steps
        .iter()
        .map(|s| match &s.action {
            Action::Move(_) => s.label.clone(),
            Action::CloseHand { hand, .. } => format!("close {hand}"),
            Action::OpenHand { hand, .. } => format!("open {hand}"),
            Action::Attach { hand, .. } => format!("attach {hand}"),
            Action::Detach { hand, .. } => format!("detach {hand}"),
        })
        .collect()
}

#[test]
fn a_hand_over_plan_passes_the_object_between_the_hands_and_places_it_upside_down() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("regrasp.toml");
    let right = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let left = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "left", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let place = scene.place_target.as_ref().unwrap().pose().unwrap();
    let task = HandOverTask {
        scene: &scene,
        object: "object2",
        giver: HandUse {
            hand: "right",
            chain: cfg.chain_for("hrp2", "right"),
            set: &right,
        },
        taker: HandUse {
            hand: "left",
            chain: cfg.chain_for("hrp2", "left"),
            set: &left,
        },
        hand_over_point: cfg.hand_over_point("hrp2").unwrap(),
        destination: Destination::Place { pose: place },
        start: &start,
    };
    let plan = plan_hand_over(&robot, &task, &cfg.params).unwrap();
    assert_eq!(
        step_names(&plan.steps),
        [
            "open right",
            "approach",
            "move in",
            "close right",
            "attach right",
            "lift",
            "carry to the hand-over",
            "open left",
            "approach the hand-over",
            "move in",
            "close left",
            "attach left",
            "open right",
            "detach right",
            "retreat",
            "return",
            "carry",
            "set down",
            "open left",
            "detach left",
            "retreat"
        ]
    );
    let planning = PlanningScene::new(&scene, "object2").unwrap();
    let world = robots::Environment::from_bodies(planning.obstacles.bodies().to_vec()).unwrap();
    assert_eq!(replay(&robot, &plan.steps, &start, &world), plan.final_q);
    // Follow the object as the sim bridge does: it keeps its pose in the palm of the hand
    // that took it first, and passes to the other hand when that one lets go.
    let mut object = planning.target_pose;
    let mut q = start.clone();
    let mut holders: Vec<(String, Pose)> = Vec::new();
    for s in &plan.steps {
        match &s.action {
            Action::Move(trajectory)
            | Action::CloseHand { trajectory, .. }
            | Action::OpenHand { trajectory, .. } => {
                for p in &trajectory.positions {
                    for (n, v) in trajectory.joint_names.iter().zip(p) {
                        q[robot.model.dof_id(n).unwrap()] = *v;
                    }
                    if let Some((hand, in_palm)) = holders.first() {
                        object = robot.palm_pose(hand, &q).unwrap() * in_palm;
                        // Held up, it touches no obstacle but what it stands on at either end.
                        let shape = planning.target.shape.clone();
                        let hits = world.intersecting(&shape, &object, &[]);
                        let names: Vec<&str> = hits
                            .iter()
                            .map(|&b| world.bodies()[b].name.as_str())
                            .collect();
                        assert!(names.iter().all(|n| *n == "table"), "{names:?}");
                    }
                }
            }
            Action::Attach { hand, .. } => {
                let in_palm = robot.palm_pose(hand, &q).unwrap().inverse() * object;
                holders.push((hand.clone(), in_palm));
            }
            Action::Detach { hand, .. } => {
                holders.retain(|(h, _)| h != hand);
                if let Some((h, in_palm)) = holders.first_mut() {
                    *in_palm = robot.palm_pose(h, &q).unwrap().inverse() * object;
                }
            }
        }
    }
    assert!(holders.is_empty());
    let placed = planning.robot_base * object;
    let err = (placed.translation.vector - place.translation.vector).norm();
    assert!(err < 0.005, "placed {err} m from the place pose");
    assert!(placed.rotation.angle_to(&place.rotation) < 0.03);
    assert!(
        (placed.rotation * nalgebra::Vector3::z()).z < -0.99,
        "upside down"
    );
    // Deterministic.
    let again = plan_hand_over(&robot, &task, &cfg.params).unwrap();
    assert_eq!(plan.steps, again.steps);
}

#[test]
fn a_hand_over_to_the_same_hand_or_to_an_unreachable_place_fails_with_the_reason() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("regrasp.toml");
    let right = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let left = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "left", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let hand = |h, set| HandUse {
        hand: h,
        chain: cfg.chain_for("hrp2", h),
        set,
    };
    let mut task = HandOverTask {
        scene: &scene,
        object: "object2",
        giver: hand("right", &right),
        taker: hand("right", &right),
        hand_over_point: cfg.hand_over_point("hrp2").unwrap(),
        destination: Destination::Place {
            pose: Pose::translation(0.38, 0.15, 0.8),
        },
        start: &start,
    };
    let e = plan_hand_over(&robot, &task, &cfg.params).unwrap_err();
    assert!(e.to_string().contains("needs two hands"), "{e}");
    // Two metres away: no grasp of the left hand puts it down there.
    task.taker = hand("left", &left);
    task.destination = Destination::Place {
        pose: Pose::translation(2.0, 0.15, 0.8),
    };
    let e = plan_hand_over(&robot, &task, &cfg.params).unwrap_err();
    assert!(matches!(e, Error::NoValidGrasp(_)), "{e}");
    assert!(e.to_string().contains("place pose"), "{e}");
}

#[test]
fn the_approach_path_never_passes_through_an_obstacle() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("pick_and_place.toml");
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let planning = PlanningScene::new(&scene, "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let problem = GraspProblem::new(
        &robot,
        "right",
        cfg.chain_for("hrp2", "right"),
        &set,
        &planning,
        &start,
    )
    .unwrap();
    let ranking = planner::ranking::rank(&problem, &cfg.params).unwrap();
    let order = ranking.order();
    let found = first_valid(&problem, &order, &cfg.params.validation).unwrap();
    let valid = found.grasp.expect("a valid grasp in the shipped scene");
    let reach = plan_reach(&problem, &valid, &cfg.params).unwrap();
    let dofs = robot.chain(&problem.chain).unwrap().dofs.clone();
    let world = problem.world();
    // Five times finer than the planner's edge checks.
    let fine = rrt::densify(&reach.approach, cfg.params.motion.rrt.edge_resolution / 5.0).unwrap();
    let mut q = problem.with_hand(&start, &set.grasps[valid.index].preshape_joints);
    for w in &fine {
        for (k, &d) in dofs.iter().enumerate() {
            q[d] = w[k];
        }
        assert!(world.is_free(&q), "{:?}", world.collision(&q));
    }
}

#[test]
fn an_unreachable_object_fails_with_the_reason() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let mut scene = scene_file("pick_and_place.toml");
    // Far beyond the arm, on a table of its own.
    for b in scene.bodies.iter_mut() {
        if b.name == "object2" {
            b.position = [1.6, 0.0, 0.7];
        }
        if b.name == "table" {
            b.position = [1.6, 0.0, 0.0];
        }
    }
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let task = PickTask {
        scene: &scene,
        object: "object2",
        hand: "right",
        chain: cfg.chain_for("hrp2", "right"),
        set: &set,
        destination: Destination::Place {
            pose: Pose::translation(0.4, 0.0, 0.7),
        },
        start: &start,
    };
    match plan_pick(&robot, &task, &cfg.params) {
        Err(Error::NoValidGrasp(m)) => assert!(m.contains("out of reach"), "{m}"),
        other => panic!("expected a failure, got {other:?}"),
    }
    let unknown = PickTask {
        object: "object9",
        ..task.clone()
    };
    assert!(matches!(
        plan_pick(&robot, &unknown, &cfg.params),
        Err(Error::Scene(scene::Error::UnknownObject { .. }))
    ));
}

#[test]
fn a_boxed_in_object_fails_with_the_reason() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let mut scene = scene_file("pick_and_place.toml");
    scene.bodies.retain(|b| b.kind != BodyKind::Obstacle);
    // Four tall boxes around the mug and one on top of them: no hand gets in.
    for (k, (x, y)) in [(0.47, -0.15), (0.33, -0.15), (0.40, -0.08), (0.40, -0.22)]
        .into_iter()
        .enumerate()
    {
        scene.bodies.push(SceneBody::new(
            &format!("wall{k}"),
            BodyKind::Obstacle,
            "obstacle_cylinder_large",
            &Pose::translation(x, y, 0.7),
        ));
    }
    scene.bodies.push(SceneBody::new(
        "lid",
        BodyKind::Obstacle,
        "obstacle_box_large",
        &Pose::translation(0.40, -0.15, 0.95),
    ));
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let task = PickTask {
        scene: &scene,
        object: "object2",
        hand: "right",
        chain: cfg.chain_for("hrp2", "right"),
        set: &set,
        destination: Destination::Place {
            pose: Pose::translation(0.4, 0.1, 0.7),
        },
        start: &start,
    };
    match plan_pick(&robot, &task, &cfg.params) {
        Err(Error::NoValidGrasp(m)) => {
            assert!(m.contains(&format!("{} grasps tested", set.len())), "{m}");
            assert!(m.contains("hit an obstacle"), "{m}");
        }
        other => panic!("expected a failure, got {other:?}"),
    }
}

#[test]
fn the_same_seed_gives_the_same_ranking_and_benchmark_numbers() {
    let cfg = config();
    let robot = robots::load_robot("hrp2").unwrap();
    let b = &cfg.benchmark["hrp2"];
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", "right", "object2").unwrap();
    let spec = BenchmarkSpec {
        hand: "right".into(),
        chain: cfg.chain_for("hrp2", "right").map(str::to_string),
        object: "object2".into(),
        start_pose: cfg.start_pose("hrp2").into(),
        scenes: b.scenes.clone(),
        count: 1,
        seed: 1234,
        naive_orders: 10,
        max_generated: 10,
    };
    let start = robot.named_pose("home").unwrap();
    let mut measured = 0;
    for seed in 300..306 {
        let scene = scene::scene_generator::random_scene(&b.scenes, "object2", seed).unwrap();
        let a = run_scene(&robot, &set, &spec, &cfg.params, &scene, seed, &start).unwrap();
        let again = run_scene(&robot, &set, &spec, &cfg.params, &scene, seed, &start).unwrap();
        let planning = PlanningScene::new(&scene, "object2").unwrap();
        let problem = GraspProblem::new(
            &robot,
            "right",
            cfg.chain_for("hrp2", "right"),
            &set,
            &planning,
            &start,
        )
        .unwrap();
        let r1 = planner::ranking::rank(&problem, &cfg.params).unwrap();
        let r2 = planner::ranking::rank(&problem, &cfg.params).unwrap();
        assert_eq!(r1.scores, r2.scores);
        match (a, again) {
            (Some(a), Some(b)) => {
                measured += 1;
                assert_eq!(
                    (&a.naive, a.scored, a.reached),
                    (&b.naive, b.scored, b.reached)
                );
                assert!(a.scored >= 1 && a.naive.iter().all(|&n| n >= 1 && n <= set.len()));
            }
            (None, None) => {}
            (a, b) => panic!("one run measured the scene, the other did not: {a:?} {b:?}"),
        }
    }
    assert!(measured > 0, "no scene of seeds 300..306 had a valid grasp");
}
