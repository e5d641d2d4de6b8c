//! The demos end to end, as a user runs them (`scripts/demo trash-can` and `scripts/demo
//! regrasp`, both shipped scenarios of each), with the binaries of this build: the three
//! processes over udpm in a private network namespace, judged from the recorded log decoded
//! by `lcmtool log2json` and checked by `planner check-plans` (the log's properties). The demo
//! runs authenticated with a fresh key of its own: every task request, plan, scene frame and
//! robot state in the log is signed, by `lcmtool`, the planner, the sim bridge and the
//! executor, and neither the planner nor the executor refused anything.

use std::process::Command;

use integration_tests::{built_bin, check_log, command_ok, workspace_root};
use serde_json::Value;

/// One demo at a time: each runs three processes and a logger on two cores.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `scripts/demo DEMO --scenario SCENARIO`, checks it reported success, and returns the
/// decoded log.
fn run_demo(demo: &str, scenario: &str) -> Vec<Value> {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let out = tempfile::tempdir().unwrap();
    let bin_dir = built_bin("planner").parent().unwrap().to_path_buf();
    for b in ["executor", "sim_bridge", "lcmtool"] {
        built_bin(b);
    }
    let stdout = command_ok(
        Command::new(workspace_root().join("scripts/demo"))
            .args([demo, "--scenario", scenario, "--out"])
            .arg(out.path())
            .env("DEMO_BIN_DIR", &bin_dir)
            .current_dir(workspace_root()),
    )
    .stdout;
    assert!(
        stdout.contains(&format!("{demo} demo: SUCCESS")),
        "{stdout}"
    );
    // The log's properties, by the one checker the judges run too: robot states within the
    // joint limits, their motion within the velocity limits, every plan replayed against its
    // planning frame and the scene frames of its execution.
    let log = out.path().join("log.jsonl");
    let checked = check_log(&log);
    assert!(checked.contains("check-plans: 0 problems"), "{checked}");
    assert!(
        out.path().join("key").exists(),
        "the demo made no key in its --out directory"
    );
    let log: Vec<Value> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_authenticated(&log);
    log
}

/// Every message with `auth` in the log is signed (a tag that is not all zeros) by the process
/// that publishes that channel, and the last statuses report no refusal and no --insecure.
fn assert_authenticated(log: &[Value]) {
    for (channel, sender) in [
        ("TASK_REQUEST", "lcmtool"),
        ("PLAN", "planner"),
        ("MOCAP_SCENE", "sim_bridge"),
        ("ROBOT_STATE", "executor"),
    ] {
        let msgs: Vec<&Value> = log
            .iter()
            .filter(|e| e["channel"] == channel && e.get("msg").is_some())
            .map(|e| &e["msg"])
            .collect();
        assert!(!msgs.is_empty(), "no {channel} in the log");
        for m in msgs {
            let auth = &m["auth"];
            assert_eq!(auth["sender"], sender, "{channel}: {auth}");
            assert!(
                auth["tag"].as_array().unwrap().iter().any(|b| b != 0),
                "{channel} unsigned: {auth}"
            );
        }
    }
    for channel in ["PLANNER_STATUS", "EXECUTOR_STATUS"] {
        let last = log
            .iter()
            .rev()
            .find(|e| e["channel"] == channel && e.get("msg").is_some())
            .unwrap_or_else(|| panic!("no {channel} in the log"));
        let m = &last["msg"];
        assert_eq!(m["insecure"], false, "{channel}: {m}");
        let counts = m["refused_counts"].as_array().unwrap();
        assert!(
            counts.iter().all(|n| n == 0),
            "{channel} refused: {:?} {counts:?}",
            m["refused_reasons"]
        );
    }
}

/// A body's position and (w, x, y, z) orientation in the last scene frame of the log.
fn final_pose(log: &[Value], name: &str) -> (Vec<f64>, Vec<f64>) {
    let last = log
        .iter()
        .rev()
        .find(|e| e["channel"] == "MOCAP_SCENE" && e.get("msg").is_some())
        .expect("scene frames in the log");
    let b = last["msg"]["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == name)
        .unwrap();
    let nums = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    (
        nums(&b["pose"]["position"]),
        nums(&b["pose"]["orientation"]),
    )
}

/// Every plan of the log was completed by the executor; returns the plans.
fn completed_plans(log: &[Value]) -> Vec<&Value> {
    let plans: Vec<&Value> = log.iter().filter(|e| e["channel"] == "PLAN").collect();
    for p in &plans {
        let id = &p["msg"]["plan_id"];
        assert!(log.iter().any(|e| e["channel"] == "EXECUTOR_STATUS"
            && e["msg"]["plan_id"] == *id
            && e["msg"]["state"] == 2));
    }
    plans
}

fn run_trash_can(scenario: &str) -> Vec<Value> {
    // Judge the log again here, independently of the script's judge: the last frame has both
    // objects inside the can's footprint and below its rim.
    let log = run_demo("trash-can", scenario);
    let pos = |name: &str| final_pose(&log, name).0;
    let can = pos("trash_can");
    for object in ["object1", "object2"] {
        let p = pos(object);
        assert!(
            (p[0] - can[0]).abs() < 0.15 && (p[1] - can[1]).abs() < 0.15,
            "{object} at {p:?}, can at {can:?}"
        );
        assert!(p[2] >= can[2] && p[2] < can[2] + 0.4, "{object} at {p:?}");
    }
    assert_eq!(completed_plans(&log).len(), 2);
    log
}

fn run_regrasp(scenario: &str) {
    let log = run_demo("regrasp", scenario);
    // The hands took the object in the paper's order.
    let plans = completed_plans(&log);
    assert_eq!(plans.len(), 1);
    let order: Vec<(i64, String)> = plans[0]["msg"]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["step"] == 3 || s["step"] == 4)
        .map(|s| {
            (
                s["step"].as_i64().unwrap(),
                s["hand"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let expected: Vec<(i64, String)> = [(3, "right"), (3, "left"), (4, "right"), (4, "left")]
        .iter()
        .map(|(k, h)| (*k, h.to_string()))
        .collect();
    assert_eq!(order, expected);
    // It ends upside down inside the scenario's target rectangle, on the table.
    let text = std::fs::read_to_string(workspace_root().join(scenario)).unwrap();
    let target: toml::Value = toml::from_str(&text).unwrap();
    let t = &target["place_target"];
    let f = |v: &toml::Value, i: usize| v.as_array().unwrap()[i].as_float().unwrap();
    let (p, q) = final_pose(&log, "object2");
    assert!(
        (p[0] - f(&t["position"], 0)).abs() <= f(&t["half_size"], 0),
        "{p:?}"
    );
    assert!(
        (p[1] - f(&t["position"], 1)).abs() <= f(&t["half_size"], 1),
        "{p:?}"
    );
    assert!((p[2] - 0.8).abs() < 0.01, "{p:?}");
    let rotation = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[0], q[1], q[2], q[3],
    ));
    assert!(
        (rotation * nalgebra::Vector3::z()).z < -0.98,
        "not upside down: {q:?}"
    );
}

#[test]
fn trash_can_demo_succeeds_in_both_scenarios() {
    // One after the other: each runs three processes and a logger.
    run_trash_can("planner/scenes/trash_can.toml");
    run_trash_can("planner/scenes/trash_can_2.toml");
}

#[test]
fn regrasp_demo_succeeds_in_both_scenarios() {
    run_regrasp("planner/scenes/regrasp.toml");
    run_regrasp("planner/scenes/regrasp_2.toml");
}

#[test]
fn with_object_2_on_the_left_the_planner_hands_it_over_to_drop_it() {
    // planner/scenes/trash_can_left.toml: object 2 among obstacles on the robot's left, the can
    // on its right; the requests name no hand. Both objects end in the can (run_trash_can),
    // object 2 by a hand-over the planner chose: picked by the left hand, taken over and
    // released by the right, the plan's labels saying so. The executor re-checks the plan at
    // other samples than the planner's: before the held object kept a clearance
    // (planner::collision_world::HELD_CLEARANCE) it grazed the box 5.6 mm deep between two of
    // the planner's samples, and the executor faulted in some runs.
    let scenario = "planner/scenes/trash_can_left.toml";
    let log = run_trash_can(scenario);
    let plans = completed_plans(&log);
    let second = &plans[1]["msg"];
    assert_eq!(second["task_id"], 2);
    let steps = second["steps"].as_array().unwrap();
    assert!(
        steps.iter().any(|s| s["label"]
            .as_str()
            .unwrap()
            .starts_with("hand over from left to right")),
        "{second}"
    );
    let holds: Vec<(i64, &str)> = steps
        .iter()
        .filter(|s| s["step"] == 3 || s["step"] == 4)
        .map(|s| (s["step"].as_i64().unwrap(), s["hand"].as_str().unwrap()))
        .collect();
    assert_eq!(
        holds,
        [(3, "left"), (3, "right"), (4, "left"), (4, "right")]
    );
}
