//! Tasks that name no hand: the planner chooses the hand (the grasps of every hand ranked
//! together) and, when no one hand can pick and deliver, hands the object over
//! ([`planner::task::Task::plan`]). A task that names a hand keeps it.

use plan::{Action, Step};
use planner::config::{grasps_dir_or, load_grasp_set, Config};
use planner::pick::{plan_pick, PickTask};
use planner::plan_replay::{object_position, replay_plan};
use planner::task::{Goal, GraspSets, Task};
use planner::task_plan::{Destination, TaskPlan};
use planner::Error;
use robots::Robot;
use scene::scene::Scene;

fn scene_file(name: &str) -> Scene {
    Scene::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name),
    )
    .unwrap()
}

fn drop_task(object: &str, hand: Option<&str>) -> Task {
    Task {
        object: object.into(),
        hand: hand.map(str::to_string),
        chain: None,
        goal: Goal::Pick(Destination::Drop {
            container: "trash_can".into(),
        }),
    }
}

/// Plans `task` as `planner plan` does: the grasp sets it says it needs, the configuration's
/// start pose.
fn plan(robot: &Robot, scene: &Scene, task: &Task) -> planner::Result<TaskPlan> {
    let cfg = Config::load(None).unwrap();
    let dir = grasps_dir_or(None).unwrap();
    let mut sets = GraspSets::new();
    for (hand, model) in task.grasp_sets_needed(robot, scene).unwrap() {
        let set = load_grasp_set(&dir, "hrp2", &hand, &model).unwrap();
        sets.insert((hand, model), set);
    }
    let start = robot.named_pose(cfg.start_pose("hrp2")).unwrap();
    task.plan(robot, &cfg, &sets, scene, &start)
}

/// The hands of the plan's attach steps, in order.
fn attaching_hands(steps: &[Step]) -> Vec<String> {
    steps
        .iter()
        .filter_map(|s| match &s.action {
            Action::Attach { hand, .. } => Some(hand.clone()),
            _ => None,
        })
        .collect()
}

/// Replays the plan with the robots crate's collision queries: no problem, and the object
/// ends where `check` says.
fn assert_replays_clean(robot: &Robot, scene: &Scene, plan: &TaskPlan, object: &str) {
    let start = robot.named_pose("home").unwrap();
    let r = replay_plan(robot, scene, &plan.steps, &start, 0.01).unwrap();
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert!(object_position(&r, object).is_some());
}

#[test]
fn with_no_hand_named_both_objects_of_the_trash_can_scene_are_dropped() {
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("trash_can.toml");
    let can = scene.body("trash_can").unwrap().position;
    for object in ["object1", "object2"] {
        let task = drop_task(object, None);
        assert_eq!(
            task.grasp_sets_needed(&robot, &scene).unwrap(),
            // Every hand, in the robot's order.
            [
                (
                    "left".to_string(),
                    scene.body(object).unwrap().model.clone()
                ),
                (
                    "right".to_string(),
                    scene.body(object).unwrap().model.clone()
                )
            ]
        );
        let p = plan(&robot, &scene, &task).unwrap();
        let grasp = p.grasp.as_ref().unwrap();
        // The can is on the right, out of the left hand's reach: the right hand drops it.
        assert_eq!(grasp.hand, "right");
        assert_eq!(attaching_hands(&p.steps), ["right"]);
        assert!(!p.steps.iter().any(|s| s.label.contains("hand over")));
        let start = robot.named_pose("home").unwrap();
        let r = replay_plan(&robot, &scene, &p.steps, &start, 0.01).unwrap();
        assert!(r.problems.is_empty(), "{object}: {:?}", r.problems);
        let at = object_position(&r, object).unwrap();
        assert!(
            (at.x - can[0]).abs() < 0.1 && (at.y - can[1]).abs() < 0.1,
            "{object} ends at {at}, the can is at {can:?}"
        );
    }
}

#[test]
fn a_named_hand_keeps_that_hand() {
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("trash_can.toml");
    let cfg = Config::load(None).unwrap();
    let dir = grasps_dir_or(None).unwrap();
    // Named right: the same plan as the pick planner's with that hand, byte for byte.
    let task = drop_task("object2", Some("right"));
    assert_eq!(
        task.grasp_sets_needed(&robot, &scene).unwrap(),
        [("right".to_string(), "object2".to_string())]
    );
    let p = plan(&robot, &scene, &task).unwrap();
    let set = load_grasp_set(&dir, "hrp2", "right", "object2").unwrap();
    let start = robot.named_pose("home").unwrap();
    let direct = plan_pick(
        &robot,
        &PickTask {
            scene: &scene,
            object: "object2",
            hand: "right",
            chain: cfg.chain_for("hrp2", "right"),
            set: &set,
            destination: Destination::Drop {
                container: "trash_can".into(),
            },
            start: &start,
        },
        &cfg.params,
    )
    .unwrap();
    assert_eq!(p.steps, direct.steps);
    assert_eq!(
        p.grasp.as_ref().unwrap().index,
        direct.grasp.as_ref().unwrap().index
    );
    assert_eq!(
        p.grasp.as_ref().unwrap().rank,
        direct.grasp.as_ref().unwrap().rank
    );
    // Named left: the left hand cannot reach above the can, and the planner neither takes the
    // right hand instead nor hands over.
    let e = plan(&robot, &scene, &drop_task("object2", Some("left"))).unwrap_err();
    let Error::NoValidGrasp(why) = e else {
        panic!("{e}")
    };
    assert!(why.contains("with hand left:"), "{why}");
    assert!(
        !why.contains("hand right") && !why.contains("hand-over"),
        "{why}"
    );
}

#[test]
fn on_the_left_scene_object2_fails_with_either_named_hand_and_object1_is_dropped() {
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("trash_can_left.toml");
    // The right hand cannot take object 2: every grasp hits an obstacle, is out of reach, or
    // cannot be planned.
    let e = plan(&robot, &scene, &drop_task("object2", Some("right"))).unwrap_err();
    let Error::NoValidGrasp(why) = &e else {
        panic!("{e}")
    };
    assert!(
        why.starts_with("118 grasps tested for object2 with hand right: 83 hit an obstacle"),
        "{why}"
    );
    // The left hand takes it but reaches above the can with none of its grasps.
    let e = plan(&robot, &scene, &drop_task("object2", Some("left"))).unwrap_err();
    let Error::NoValidGrasp(why) = &e else {
        panic!("{e}")
    };
    assert!(why.contains("with hand left:"), "{why}");
    assert!(why.contains("above the container"), "{why}");
    assert!(!why.contains("hand-over"), "{why}");
    // Object 1 stays droppable, by the right hand, with or without naming it.
    for hand in [Some("right"), None] {
        let p = plan(&robot, &scene, &drop_task("object1", hand)).unwrap();
        assert_eq!(attaching_hands(&p.steps), ["right"]);
        assert_replays_clean(&robot, &scene, &p, "object1");
    }
}

/// The left scene as it was first laid out: object 2 at the table's left edge, unturned, the
/// box and the cylinder close around it. The left hand picks it with two grasps only, neither
/// of which any grasp of the right hand that can drop it takes over.
fn left_edge_scene() -> Scene {
    let mut scene = scene_file("trash_can_left.toml");
    for b in &mut scene.bodies {
        match b.name.as_str() {
            "object2" => {
                b.position = [0.34, 0.29, 0.7];
                b.orientation = [1.0, 0.0, 0.0, 0.0];
            }
            "box" => b.position = [0.32, 0.18, 0.7],
            "cylinder" => b.position = [0.46, 0.34, 0.7],
            _ => {}
        }
    }
    scene
}

#[test]
fn with_no_hand_named_the_failure_counts_each_hand_and_the_hand_over() {
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = left_edge_scene();
    let e = plan(&robot, &scene, &drop_task("object2", None)).unwrap_err();
    let Error::NoValidGrasp(why) = &e else {
        panic!("{e}")
    };
    let (pick, hand_over) = why.split_once("; nor with a hand-over: ").expect(why);
    for part in [pick, hand_over] {
        assert!(
            part.contains("grasps tested for object2 with hand left"),
            "{part}"
        );
        assert!(
            part.contains("grasps tested for object2 with hand right"),
            "{part}"
        );
    }
    assert!(
        hand_over.contains("with hand left handing over to right"),
        "{hand_over}"
    );
    assert!(pick.contains("of hand left (rank "), "{pick}");
    // A hand-over that fails says why at the hand-over, not only that some pose was out of the
    // giving arm's reach.
    assert!(
        hand_over.contains(
            "grasp 95 of hand left (rank 1): unreachable: no grasp of hand right that can drop \
             it takes object2 at the "
        ),
        "{hand_over}"
    );
}

#[test]
fn on_the_left_scene_with_no_hand_named_object2_is_dropped_after_a_hand_over() {
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("trash_can_left.toml");
    let t = std::time::Instant::now();
    let p = plan(&robot, &scene, &drop_task("object2", None)).unwrap();
    eprintln!("planned in {:.2} s", t.elapsed().as_secs_f64());
    assert_eq!(p.grasp.as_ref().unwrap().hand, "left");
    assert_eq!(attaching_hands(&p.steps), ["left", "right"]);
    assert!(
        p.steps
            .iter()
            .any(|s| s.label == "hand over from left to right: carry to the hand-over"),
        "{:?}",
        p.steps.iter().map(|s| &s.label).collect::<Vec<_>>()
    );
    // Replayed with the robots crate's collision queries: no problem, and object 2 is let go
    // above the can, so that it falls into it.
    let start = robot.named_pose("home").unwrap();
    let r = replay_plan(&robot, &scene, &p.steps, &start, 0.01).unwrap();
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    let at = object_position(&r, "object2").unwrap();
    let can = scene.body("trash_can").unwrap().position;
    assert!(
        (at.x - can[0]).abs() < 0.1 && (at.y - can[1]).abs() < 0.1,
        "object2 ends at {at}, the can is at {can:?}"
    );
    // The same seed, the same plan.
    assert_eq!(
        plan(&robot, &scene, &drop_task("object2", None))
            .unwrap()
            .steps,
        p.steps
    );
}

#[test]
fn with_no_hand_named_a_place_no_one_hand_reaches_is_reached_by_a_hand_over() {
    // The regrasp scene: the mug on the right, to be placed upside down on the left. Neither
    // hand alone can; the planner hands over, and says so.
    let robot = robots::load_robot("hrp2").unwrap();
    let scene = scene_file("regrasp.toml");
    let place = scene.place_target.as_ref().unwrap().pose().unwrap();
    let task = |hand: Option<&str>| Task {
        object: "object2".into(),
        hand: hand.map(str::to_string),
        chain: None,
        goal: Goal::Pick(Destination::Place { pose: place }),
    };
    for hand in ["right", "left"] {
        let e = plan(&robot, &scene, &task(Some(hand))).unwrap_err();
        assert!(matches!(e, Error::NoValidGrasp(_)), "{hand}: {e}");
    }
    let p = plan(&robot, &scene, &task(None)).unwrap();
    let giver = p.grasp.as_ref().unwrap().hand.clone();
    let hands = attaching_hands(&p.steps);
    assert_eq!(hands.len(), 2, "{hands:?}");
    assert_eq!(hands[0], giver);
    assert_ne!(hands[0], hands[1]);
    let label = format!(
        "hand over from {} to {}: carry to the hand-over",
        hands[0], hands[1]
    );
    assert!(
        p.steps.iter().any(|s| s.label == label),
        "no step '{label}'"
    );
    let start = robot.named_pose("home").unwrap();
    let r = replay_plan(&robot, &scene, &p.steps, &start, 0.01).unwrap();
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    let at = object_position(&r, "object2").unwrap();
    let want = place.translation.vector;
    assert!(
        (at.coords - want).norm() < 0.01,
        "object2 ends at {at}, not {want}"
    );
    // The same seed, the same plan.
    assert_eq!(plan(&robot, &scene, &task(None)).unwrap().steps, p.steps);
}

#[test]
fn with_no_hand_named_a_chain_picks_among_the_hands_it_moves() {
    let robot = robots::load_robot("hrp2").unwrap();
    let mut task = drop_task("object1", None);
    task.chain = Some("left_arm_chest".into());
    assert_eq!(task.hands(&robot).unwrap(), ["left"]);
    task.chain = Some("chest".into());
    assert!(matches!(task.hands(&robot), Err(Error::InvalidInput(_))));
    task.chain = None;
    assert_eq!(task.hands(&robot).unwrap(), ["left", "right"]);
    task.hand = Some("left".into());
    assert_eq!(task.hands(&robot).unwrap(), ["left"]);
}
