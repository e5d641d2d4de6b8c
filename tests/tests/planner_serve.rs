//! `planner serve` over real udpm in a private network namespace: it plans a task from the
//! scene and robot state it hears, answers every bad request with a failure status and the
//! reason, survives garbage and truncated packets on every channel it reads (counting them),
//! and, killed mid-task and restarted, serves the next request. The scene is the shipped
//! `planner/scenes/pick_and_place.toml`; every plan of the recorded log passes
//! `planner check-plans`. Authentication: what the tests publish is signed with the test key
//! ([`integration_tests::signed`]); unsigned, wrongly keyed and replayed task requests are not
//! planned and are counted by reason in PLANNER_STATUS; without a key the planner does not
//! start, and with `--insecure` it runs and says so.
//!
//! No executor runs here: the planner is given a configuration in which the test's one robot
//! state and scene stay fresh for an hour and a plan that no executor takes fails its task
//! after 0.3 s, so that the next task is planned ([`test_config`]). The task lifecycle with
//! the real executor is `task_lifecycle.rs`.

use std::process::Stdio;
use std::time::Duration;

use integration_tests::{
    built_bin, check_log, command_fails, command_ok, echo_lines, echo_ready, hex, lines_of,
    peer_script, python, signed, wait_for_line, workspace_root, KillOnDrop, LogRecorder, Netns,
    TEST_LCM_URL,
};
use lcm::Message;
use lcmtypes::grasp::{Body, MocapScene, PlannerStatus, Pose, RobotState, TaskRequest, TaskState};
use serde_json::Value;

type Lines = std::sync::mpsc::Receiver<String>;

/// The shipped configuration with the `[serve]` timings of these tests (module docs), written
/// into a file that lives as long as the test binary.
fn test_config() -> std::path::PathBuf {
    static CONFIG: std::sync::OnceLock<tempfile::TempPath> = std::sync::OnceLock::new();
    CONFIG
        .get_or_init(|| {
            config_with(&[
                ("scene_max_age", "3600.0"),
                ("state_max_age", "3600.0"),
                ("executor_timeout", "0.3"),
                ("input_timeout", "2.0"),
            ])
        })
        .to_path_buf()
}

/// The shipped configuration with these `[serve]` settings replaced, in a temporary file.
fn config_with(serve: &[(&str, &str)]) -> tempfile::TempPath {
    let file = tempfile::NamedTempFile::new().unwrap();
    integration_tests::write_planner_config(file.path(), serve);
    file.into_temp_path()
}

/// `msg` stamped now and signed: what a live sender publishes.
fn fresh_scene(msg: &MocapScene) -> Vec<u8> {
    let mut m = msg.clone();
    m.utime = lcm::utime_now();
    signed("MOCAP_SCENE", &m)
}

/// The same for a robot state.
fn fresh_state(msg: &RobotState) -> Vec<u8> {
    let mut m = msg.clone();
    m.utime = lcm::utime_now();
    signed("ROBOT_STATE", &m)
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: [x, y, z],
        orientation: [1.0, 0.0, 0.0, 0.0],
    }
}

/// The shipped scene `planner/scenes/pick_and_place.toml` (HRP2 at a table with the mug,
/// object 2, and two obstacles) as the sim bridge would send it, with the mug at `object` and
/// the table's x at `table_x`.
fn scene(object: Pose, table_x: f64) -> MocapScene {
    use scene::scene::{BodyKind, Scene};
    let file = Scene::read(&workspace_root().join("planner/scenes/pick_and_place.toml"))
        .expect("the shipped pick-and-place scene");
    let bodies: Vec<Body> = file
        .bodies
        .iter()
        .map(|b| {
            let mut pose = Pose {
                position: b.position,
                orientation: b.orientation,
            };
            match b.name.as_str() {
                "object2" => pose = object.clone(),
                "table" => pose.position[0] = table_x,
                _ => {}
            }
            Body {
                name: b.name.clone(),
                kind: match b.kind {
                    BodyKind::RobotBase => Body::KIND_ROBOT_BASE,
                    BodyKind::TargetObject => Body::KIND_TARGET_OBJECT,
                    BodyKind::Obstacle => Body::KIND_OBSTACLE,
                    BodyKind::Table => Body::KIND_TABLE,
                    BodyKind::Container => Body::KIND_CONTAINER,
                },
                pose,
                model: b.model.clone(),
            }
        })
        .collect();
    assert!(bodies.iter().any(|b| b.name == "object2") && bodies.iter().any(|b| b.name == "table"));
    MocapScene {
        utime: lcm::utime_now(),
        seq: 1,
        num_bodies: bodies.len() as i32,
        bodies,
        ..Default::default()
    }
}

fn home_state() -> RobotState {
    let robot = robots::load_robot("hrp2").unwrap();
    let q = robot.named_pose("home").unwrap();
    let names: Vec<String> = robot
        .model
        .dof_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    RobotState {
        robot: "hrp2".into(),
        base_pose: pose(0.0, 0.0, 0.0),
        num_joints: names.len() as i32,
        joint_names: names,
        velocities: vec![0.0; q.len()],
        positions: q,
        num_hands: 2,
        hand_names: vec!["right".into(), "left".into()],
        held_objects: vec![String::new(), String::new()],
        ..Default::default()
    }
}

fn task(id: i64, object: &str) -> TaskRequest {
    TaskRequest {
        task_id: id,
        task: TaskRequest::TASK_PICK_AND_PLACE,
        object: object.into(),
        place_pose: pose(0.38, 0.0, 0.7),
        hand: "right".into(),
        ..Default::default()
    }
}

/// Publishes (channel, bytes) pairs from the Python peer inside the namespace.
fn publish(ns: &Netns, messages: &[(&str, Vec<u8>)]) {
    command_ok(
        ns.command(python())
            .arg(peer_script("publish_raw.py"))
            .arg(TEST_LCM_URL)
            .args(messages.iter().map(|(c, b)| format!("{c}={}", hex(b)))),
    );
}

fn start_planner(ns: &Netns) -> (KillOnDrop, Lines) {
    start_planner_with(ns, &[])
}

fn start_planner_with(ns: &Netns, extra: &[&std::ffi::OsStr]) -> (KillOnDrop, Lines) {
    start_planner_configured(ns, &test_config(), extra)
}

fn start_planner_configured(
    ns: &Netns,
    config: &std::path::Path,
    extra: &[&std::ffi::OsStr],
) -> (KillOnDrop, Lines) {
    let mut child = ns
        .command(built_bin("planner"))
        .args(["serve", "--robot", "hrp2", "--objects", "object2"])
        .args(["--lcm-url", TEST_LCM_URL])
        .arg("--config")
        .arg(config)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    wait_for_line(&err, "planner: serving", Duration::from_secs(300)).expect("the planner starts");
    (KillOnDrop(child), err)
}

/// The next PLAN or PLANNER_STATUS message (as JSON) that satisfies `pred`.
/// The next event (as lcmtool echo prints it: channel, msg and, with `--verify`, the verdict
/// on its tag in `auth`) on PLAN or PLANNER_STATUS whose message satisfies `pred`.
fn next_event(out: &Lines, secs: u64, mut pred: impl FnMut(&str, &Value) -> bool) -> Value {
    let deadline = std::time::Instant::now() + Duration::from_secs(secs);
    while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
        let Ok(line) = out.recv_timeout(left) else {
            break;
        };
        let Ok(v) = serde_json::from_str::<Value>(&line) else {
            continue;
        };
        let ch = v["channel"].as_str().unwrap_or("").to_string();
        if pred(&ch, &v["msg"]) {
            return v;
        }
    }
    panic!("no matching message within {secs} s");
}

/// The next PLAN or PLANNER_STATUS message (as JSON) that satisfies `pred`.
fn next(out: &Lines, secs: u64, pred: impl FnMut(&str, &Value) -> bool) -> Value {
    next_event(out, secs, pred)["msg"].clone()
}

/// `lcmtool echo --verify` of PLAN and PLANNER_STATUS in the namespace, listening: the
/// process (with its stderr lines, kept while it runs) and its stdout lines.
fn echo_verified(ns: &Netns) -> ((KillOnDrop, Lines), Lines) {
    let (child, out, err) = echo_ready(
        ns,
        "PLAN|PLANNER_STATUS|TASK_STATUS",
        TEST_LCM_URL,
        &["--verify"],
    );
    ((child, err), out)
}

/// The entry of task `task_id` in the next TASK_STATUS that has it in `state`.
fn task_entry(out: &Lines, secs: u64, task_id: i64, state: i8) -> Value {
    let mut entry = Value::Null;
    next(out, secs, |ch, m| {
        ch == "TASK_STATUS"
            && m["tasks"].as_array().unwrap().iter().any(|t| {
                let hit = t["task_id"] == task_id && t["state"] == state as i64;
                if hit {
                    entry = t.clone();
                }
                hit
            })
    });
    entry
}

/// The reason task `task_id` failed, from TASK_STATUS.
fn failed(out: &Lines, task_id: i64) -> String {
    let t = task_entry(out, 30, task_id, TaskState::STATE_FAILED);
    t["reason"].as_str().unwrap().to_string()
}

#[test]
fn the_planner_process_plans_fails_clearly_and_survives_bad_input() {
    let ns = Netns::new("plsv").unwrap();
    let mut recorder = LogRecorder::start(&ns, TEST_LCM_URL);
    let (_echo, out) = echo_verified(&ns);
    let (planner, _err) = start_planner(&ns);

    // Garbage and truncated packets on every channel the planner reads.
    let good_task = signed("TASK_REQUEST", &task(100, "object2"));
    let good_scene = scene(pose(0.40, -0.15, 0.7), 0.65);
    let good_state = home_state();
    // Signed afresh for each publication (a copy sent again would be refused as replayed).
    let good_scene = || fresh_scene(&good_scene);
    let good_state = || fresh_state(&good_state);
    let mut bad = Vec::new();
    for (ch, good) in [
        ("TASK_REQUEST", &good_task),
        ("MOCAP_SCENE", &good_scene()),
        ("ROBOT_STATE", &good_state()),
    ] {
        bad.push((ch, b"not an lcm message".to_vec()));
        bad.push((ch, good[..good.len() / 2].to_vec()));
    }
    publish(&ns, &bad);
    let status = next(&out, 10, |ch, m| {
        ch == "PLANNER_STATUS" && m["bad_messages"].as_i64().unwrap_or(0) >= 6
    });
    assert_eq!(status["tasks_received"], 0);
    assert_eq!(status["insecure"], false);

    // A good request is planned, and the plan is signed by the planner.
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("ROBOT_STATE", good_state()),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(1, "object2"))),
        ],
    );
    let event = next_event(&out, 30, |ch, m| ch == "PLAN" && m["task_id"] == 1);
    assert_eq!(
        event["auth"], "ok",
        "lcmtool echo --verify: {}",
        event["auth"]
    );
    let plan = &event["msg"];
    assert_eq!(plan["auth"]["sender"], "planner");
    let labels: Vec<&str> = plan["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap())
        .collect();
    assert!(
        labels.contains(&"approach") && labels.contains(&"carry"),
        "{labels:?}"
    );

    // An unknown object.
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(2, "object9"))),
        ],
    );
    let r = failed(&out, 2);
    assert!(r.contains("unknown object 'object9'"), "{r}");

    // A scene with a NaN pose.
    let nan = fresh_scene(&scene(pose(f64::NAN, -0.15, 0.7), 0.65));
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", nan),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(3, "object2"))),
        ],
    );
    let r = failed(&out, 3);
    assert!(r.contains("object2") && r.contains("non-finite"), "{r}");

    // An object out of reach: a failure, not a hang.
    let far = fresh_scene(&scene(pose(1.6, 0.0, 0.7), 1.6));
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", far),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(4, "object2"))),
        ],
    );
    let r = failed(&out, 4);
    assert!(
        r.contains("no valid grasp") && r.contains("out of reach"),
        "{r}"
    );

    // A hand-over: the plan passes the mug from the right hand to the left, which sets it
    // down upside down; to the same hand, a failure with the reason.
    let hand_over = |id: i64, to_hand: &str| {
        let mut t = task(id, "object2");
        t.task = TaskRequest::TASK_HAND_OVER;
        t.to_hand = to_hand.into();
        t.place_pose = pose(0.38, 0.15, 0.8);
        // Half a turn about x: upside down.
        t.place_pose.orientation = [0.0, 1.0, 0.0, 0.0];
        signed("TASK_REQUEST", &t)
    };
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("ROBOT_STATE", good_state()),
            ("TASK_REQUEST", hand_over(7, "right")),
        ],
    );
    let r = failed(&out, 7);
    assert!(r.contains("needs two hands"), "{r}");
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("TASK_REQUEST", hand_over(8, "")),
        ],
    );
    let plan = next(&out, 60, |ch, m| ch == "PLAN" && m["task_id"] == 8);
    let holds: Vec<(i64, &str)> = plan["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["step"] == 3 || s["step"] == 4)
        .map(|s| (s["step"].as_i64().unwrap(), s["hand"].as_str().unwrap()))
        .collect();
    assert_eq!(
        holds,
        [(3, "right"), (3, "left"), (4, "right"), (4, "left")]
    );

    // Killed while planning, then restarted: the next request is served, the lost task is
    // reported (FAILED: "planner restarted" when it was not planned yet; adopted and then
    // failed for want of an executor when it was), the generation is new, and no plan id
    // repeats.
    let generation = next(&out, 10, |ch, _| ch == "PLANNER_STATUS")["generation"].clone();
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(5, "object2"))),
        ],
    );
    next(&out, 10, |ch, m| {
        ch == "TASK_STATUS"
            && m["tasks"]
                .as_array()
                .unwrap()
                .iter()
                .any(|t| t["task_id"] == 5 && t["state"] == TaskState::STATE_PLANNING as i64)
    });
    planner.kill();
    let (_planner, _err) = start_planner(&ns);
    let lost = failed(&out, 5);
    assert!(
        lost.contains("planner restarted") || lost.contains("the executor went silent"),
        "{lost}"
    );
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", good_scene()),
            ("ROBOT_STATE", good_state()),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(6, "object2"))),
        ],
    );
    next(&out, 30, |ch, m| ch == "PLAN" && m["task_id"] == 6);
    let status = next(&out, 10, |ch, _| ch == "PLANNER_STATUS");
    assert_ne!(
        status["generation"], generation,
        "a restart is a new generation"
    );
    // Every plan of the recorded log, replayed from the robot state and scene published before
    // it (nothing executes them here), is within the limits and collision-free.
    let jsonl = recorder.finish();
    let checked = check_log(&jsonl);
    assert!(checked.contains("check-plans: 0 problems;"), "{checked}");
    let ids = plan_ids(&jsonl);
    let mut unique = ids.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), ids.len(), "plan ids repeat: {ids:?}");
}

/// The ids of the plans of a decoded log, in order.
fn plan_ids(jsonl: &std::path::Path) -> Vec<i64> {
    std::fs::read_to_string(jsonl)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|e| e["channel"] == "PLAN")
        .map(|e| e["msg"]["plan_id"].as_i64().unwrap())
        .collect()
}

#[test]
fn a_missing_grasp_set_is_computed_at_start_up_with_progress_and_kept() {
    let ns = Netns::new("plgc").unwrap();
    let (_echo, out) = echo_lines(&ns, "PLAN|PLANNER_STATUS", TEST_LCM_URL);
    // The left hand's set is there; the right hand's is missing.
    let grasps = tempfile::tempdir().unwrap();
    let cache = tempfile::tempdir().unwrap();
    let shipped = workspace_root().join("planner/grasps");
    std::fs::copy(
        shipped.join("hrp2_left_object2.grasps"),
        grasps.path().join("hrp2_left_object2.grasps"),
    )
    .unwrap();
    let args = [
        std::ffi::OsStr::new("--grasps"),
        grasps.path().as_os_str(),
        std::ffi::OsStr::new("--grasp-cache"),
        cache.path().as_os_str(),
    ];
    let (planner, err) = start_planner_with(&ns, &args);
    // While it computes, the status says which set and why, with progress between 0 and 1.
    let loading = next(&out, 5, |ch, m| {
        let p = m["progress"].as_f64().unwrap_or(0.0);
        ch == "PLANNER_STATUS"
            && m["state"] == PlannerStatus::STATE_LOADING as i64
            && m["reason"].as_str().unwrap_or("").starts_with("computing")
            && p > 0.0
            && p < 1.0
    });
    let reason = loading["reason"].as_str().unwrap();
    assert!(
        reason.contains("grasp set of right on object2") && reason.contains("hrp2_right_object2"),
        "{reason}"
    );
    let cached: Vec<_> = std::fs::read_dir(cache.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(cached.len(), 1, "one set computed into the cache");
    // With the configured parameters it is the very set that scripts/grasp-sets ships.
    assert!(
        std::fs::read(&cached[0]).unwrap()
            == std::fs::read(shipped.join("hrp2_right_object2.grasps")).unwrap(),
        "the computed set differs from the shipped one"
    );
    // The computed set plans like the shipped one.
    publish(
        &ns,
        &[
            (
                "MOCAP_SCENE",
                fresh_scene(&scene(pose(0.40, -0.15, 0.7), 0.65)),
            ),
            ("ROBOT_STATE", fresh_state(&home_state())),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(1, "object2"))),
        ],
    );
    next(&out, 30, |ch, m| ch == "PLAN" && m["task_id"] == 1);
    drop((planner, err));
    // Started again, the planner takes the set from the cache: nothing new is written, and the
    // shipped directory is never written to.
    let (_planner, _err) = start_planner_with(&ns, &args);
    assert_eq!(std::fs::read_dir(cache.path()).unwrap().count(), 1);
    assert_eq!(std::fs::read_dir(grasps.path()).unwrap().count(), 1);
}

#[test]
fn stale_future_and_implausible_scenes_are_not_planned_in() {
    let ns = Netns::new("plst").unwrap();
    let (_echo, out) = echo_verified(&ns);
    // Scenes fresh for 2 s, a wait ends after 1 s (so that the refusal seen at its end is the
    // one of the scene sent, not its age); the robot state stays fresh.
    let config = config_with(&[
        ("scene_max_age", "2.0"),
        ("state_max_age", "3600.0"),
        ("input_timeout", "1.0"),
        ("executor_timeout", "0.3"),
    ]);
    let (_planner, _err) = start_planner_configured(&ns, &config, &[]);
    let good = scene(pose(0.40, -0.15, 0.7), 0.65);
    let stamped = |utime: i64| {
        let mut m = good.clone();
        m.utime = utime;
        signed("MOCAP_SCENE", &m)
    };
    let now = lcm::utime_now();
    let mut far = good.clone();
    let obstacle = far
        .bodies
        .iter_mut()
        .find(|b| b.kind == Body::KIND_OBSTACLE)
        .unwrap();
    obstacle.pose.position[0] = 1e300;
    let obstacle_name = obstacle.name.clone();
    let mut baseless = good.clone();
    baseless.bodies.retain(|b| b.kind != Body::KIND_ROBOT_BASE);
    baseless.num_bodies = baseless.bodies.len() as i32;
    // Each frame signed when it is sent (a signature older than the authentication window is
    // refused as stale).
    type Frame<'a> = Box<dyn Fn() -> Vec<u8> + 'a>;
    let cases: [(i64, Frame, Vec<&str>); 4] = [
        (
            21,
            Box::new(|| stamped(1_000_000)),
            vec!["the newest scene is", "s old (limit 2 s)"],
        ),
        (
            22,
            Box::new(|| stamped(now + 3_600_000_000)),
            vec!["in the future"],
        ),
        (
            23,
            Box::new(|| fresh_scene(&far)),
            vec!["implausible", &obstacle_name, "1e300"],
        ),
        (
            24,
            Box::new(|| fresh_scene(&baseless)),
            vec!["implausible", "robot base"],
        ),
    ];
    for (id, frame, needles) in cases {
        publish(
            &ns,
            &[
                ("MOCAP_SCENE", frame()),
                ("ROBOT_STATE", fresh_state(&home_state())),
                ("TASK_REQUEST", signed("TASK_REQUEST", &task(id, "object2"))),
            ],
        );
        let why = failed(&out, id);
        for n in needles {
            assert!(why.contains(n), "task {id}: {n:?} not in {why:?}");
        }
    }
    // A fresh, plausible scene again: planned.
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", fresh_scene(&good)),
            ("ROBOT_STATE", fresh_state(&home_state())),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(25, "object2"))),
        ],
    );
    next(&out, 30, |ch, m| ch == "PLAN" && m["task_id"] == 25);
}

/// The count of `reason` in a PLANNER_STATUS (as JSON).
fn refused(status: &Value, reason: &str) -> i64 {
    let reasons = status["refused_reasons"].as_array().unwrap();
    let k = reasons
        .iter()
        .position(|r| r == reason)
        .unwrap_or_else(|| panic!("no {reason:?} in {status}"));
    status["refused_counts"][k].as_i64().unwrap()
}

#[test]
fn unsigned_wrongly_keyed_and_replayed_requests_are_refused_and_counted() {
    use auth::{Key, Security, Signer};
    let ns = Netns::new("plauth").unwrap();
    let (_echo, out) = echo_lines(&ns, "PLAN|PLANNER_STATUS", TEST_LCM_URL);
    let (_planner, err) = start_planner(&ns);
    let scene = scene(pose(0.40, -0.15, 0.7), 0.65);
    // Task 11 unsigned, task 12 signed with another key, task 13 signed and sent twice (the
    // same bytes), then task 14 signed: only 13 and 14 are planned.
    let mut forger = Signer::new(&Security::Keyed(Key::generate().unwrap()), "test");
    let mut forged = task(12, "object2");
    forger.sign("TASK_REQUEST", &mut forged);
    let once = signed("TASK_REQUEST", &task(13, "object2"));
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", fresh_scene(&scene)),
            ("ROBOT_STATE", fresh_state(&home_state())),
            ("TASK_REQUEST", task(11, "object2").encode().unwrap()),
            ("TASK_REQUEST", forged.encode().unwrap()),
            ("TASK_REQUEST", once.clone()),
            ("TASK_REQUEST", once),
        ],
    );
    let status = next(&out, 30, |ch, m| {
        ch == "PLANNER_STATUS"
            && m["refused_counts"].as_array().is_some_and(|c| c.len() >= 3)
            && refused(m, "replayed") >= 1
    });
    assert_eq!(refused(&status, "unsigned"), 1, "{status}");
    assert_eq!(refused(&status, "bad tag"), 1, "{status}");
    assert_eq!(refused(&status, "replayed"), 1, "{status}");
    assert_eq!(refused(&status, "stale"), 0, "{status}");
    assert_eq!(status["num_refused"], 4, "{status}");
    assert_eq!(status["insecure"], false);
    // A scene and a robot state unsigned are refused too; the signed ones before them stay
    // the planner's newest, and task 14 is planned from them.
    publish(
        &ns,
        &[
            ("MOCAP_SCENE", scene.encode().unwrap()),
            ("ROBOT_STATE", home_state().encode().unwrap()),
            ("TASK_REQUEST", signed("TASK_REQUEST", &task(14, "object2"))),
        ],
    );
    let mut planned = Vec::new();
    let last = next(&out, 60, |ch, m| {
        if ch == "PLAN" {
            planned.push(m["task_id"].as_i64().unwrap());
        }
        ch == "PLANNER_STATUS"
            && m["plans_published"] == 2
            && m["state"] == PlannerStatus::STATE_IDLE as i64
    });
    // Task 13 may have been planned before the status the first wait stopped at.
    planned.retain(|&t| t != 13);
    assert_eq!(planned, [14], "only the authentic requests are planned");
    assert_eq!(last["tasks_received"], 2, "{last}");
    assert_eq!(refused(&last, "unsigned"), 3, "{last}");
    // (Task 13's plan has no executor to take it: its task fails after 0.3 s.)
    // The log says why, once per reason so far (at powers of two: the 1st and 2nd unsigned).
    let lines: Vec<String> = err.try_iter().collect();
    for needle in [
        "refused: TASK_REQUEST unsigned: it has no tag (1 refused as unsigned so far",
        "refused: TASK_REQUEST from test has a bad tag",
        "refused: TASK_REQUEST from test replayed: counter",
        "refused: MOCAP_SCENE unsigned: it has no tag (2 refused as unsigned so far",
    ] {
        assert!(
            lines.iter().any(|l| l.contains(needle)),
            "{needle:?} not in {lines:#?}"
        );
    }
}

#[test]
fn without_a_key_the_planner_does_not_start_and_insecure_it_says_so() {
    // No key and no --insecure: a clear error at once, before anything is loaded.
    let ran = command_fails(
        std::process::Command::new(built_bin("planner"))
            .args(["serve", "--robot", "hrp2", "--lcm-url", "memq://"])
            .env_remove(auth::KEY_ENV),
    );
    assert!(
        ran.stderr.contains(
            "planner: error: no key: give --key-file FILE, set GRASP_STACK_KEY_FILE=FILE, or run with --insecure"
        ),
        "{}",
        ran.stderr
    );
    // A key file that is not a key.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.key");
    std::fs::write(&bad, "not a key\n").unwrap();
    let ran = command_fails(
        std::process::Command::new(built_bin("planner"))
            .args([
                "serve",
                "--robot",
                "hrp2",
                "--lcm-url",
                "memq://",
                "--key-file",
            ])
            .arg(&bad)
            .env_remove(auth::KEY_ENV),
    );
    assert!(ran.stderr.contains("is not a key"), "{}", ran.stderr);

    // --insecure: it runs, warns at start, says so in every status, plans unsigned requests
    // and publishes its plans unsigned.
    let ns = Netns::new("plinsec").unwrap();
    let (_echo, out) = echo_verified(&ns);
    let mut child = ns
        .command(built_bin("planner"))
        .args([
            "serve",
            "--robot",
            "hrp2",
            "--objects",
            "object2",
            "--insecure",
        ])
        .args(["--lcm-url", TEST_LCM_URL])
        .env_remove(auth::KEY_ENV)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    let _planner = KillOnDrop(child);
    let before = wait_for_line(&err, "planner: serving", Duration::from_secs(300))
        .expect("the planner starts with --insecure");
    assert!(
        before
            .iter()
            .any(|l| l.contains("WARN") && l.contains("running without a key (--insecure)")),
        "{before:#?}"
    );
    publish(
        &ns,
        &[
            (
                "MOCAP_SCENE",
                scene(pose(0.40, -0.15, 0.7), 0.65).encode().unwrap(),
            ),
            ("ROBOT_STATE", {
                let mut state = home_state();
                state.utime = lcm::utime_now();
                state.encode().unwrap()
            }),
            ("TASK_REQUEST", task(1, "object2").encode().unwrap()),
        ],
    );
    let event = next_event(&out, 30, |ch, m| ch == "PLAN" && m["task_id"] == 1);
    assert_eq!(event["auth"], "PLAN unsigned: it has no tag");
    let plan = &event["msg"];
    assert_eq!(plan["auth"]["sender"], "planner");
    assert!(plan["auth"]["tag"]
        .as_array()
        .unwrap()
        .iter()
        .all(|b| b == 0));
    for _ in 0..3 {
        let status = next(&out, 10, |ch, _| ch == "PLANNER_STATUS");
        assert_eq!(status["insecure"], true, "{status}");
        assert_eq!(refused(&status, "unsigned"), 0, "{status}");
    }
}
