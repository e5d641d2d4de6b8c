//! A real LCM exchange over udpm inside a private network namespace: `lcmtool pub` and a
//! Python peer (PyPI's `lcm`) publish, `lcmtool echo` and the Python peer receive, Debian's
//! `lcm-logger` records everything, and `lcmtool log2json` decodes the log; `json2log` writes
//! it back and Debian's `lcm-logplayer` plays that to `lcmtool echo` again. The plans and the
//! task request are signed with the test key, by `lcmtool pub` and by the Python peer
//! (`tests/peers/lcm_auth.py`, a second implementation of the tag), and `lcmtool echo
//! --verify` accepts both.

use std::process::{Command, Stdio};
use std::time::Duration;

use integration_tests::{
    built_bin, command_ok, echo_ready, hex, lcm_gen_python, lines_of, peer_script, pypi_lcm_gen,
    python, test_key_file, wait_for_line, wait_until, KillOnDrop, Netns, TEST_LCM_URL,
};
use lcm::Message;
use lcmtypes::grasp::{JointTrajectory, Plan, PlanStep, Pose, TaskRequest};
use serde_json::Value;

fn plan(id: i64) -> Plan {
    let traj = JointTrajectory {
        num_joints: 2,
        joint_names: vec!["RARM_JOINT0".into(), "RARM_JOINT1".into()],
        num_points: 3,
        times: vec![0.0, 0.5, 1.0],
        positions: vec![vec![0.0, 0.0], vec![0.1, -0.2], vec![0.2, -0.4]],
    };
    Plan {
        utime: 1_000 + id,
        plan_id: id,
        task_id: 7,
        num_steps: 2,
        steps: vec![
            PlanStep {
                step: PlanStep::STEP_TRAJECTORY,
                label: "approach".into(),
                trajectory: traj,
                ..Default::default()
            },
            PlanStep {
                step: PlanStep::STEP_CLOSE_HAND,
                label: "grasp".into(),
                hand: "right_hand".into(),
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

type Lines = std::sync::mpsc::Receiver<String>;

/// `lcmtool echo` of the test's channels, four messages at most, listening (with `--verify`
/// when `verify`): the process, its stdout and its stderr lines.
fn spawn_echo(ns: &Netns, verify: bool) -> (KillOnDrop, Lines, Lines) {
    let mut args = vec!["--count", "4", "--timeout", "30"];
    if verify {
        args.push("--verify");
    }
    echo_ready(ns, "PLAN|TASK_REQUEST|MYSTERY", TEST_LCM_URL, &args)
}

/// A message's JSON without its `auth` field (which the signer fills in).
fn without_auth(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        o.remove("auth");
    }
    v
}

fn log2json(lcmtool: &std::path::Path, log: &std::path::Path) -> Vec<Value> {
    command_ok(Command::new(lcmtool).arg("log2json").arg(log))
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn udpm_exchange_recorded_by_lcm_logger_and_decoded_by_log2json() {
    let lcmtool = built_bin("lcmtool");
    let ns = Netns::new("udpm").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let pydir = dir.path().join("py");
    lcm_gen_python(&pypi_lcm_gen().unwrap(), &pydir).unwrap();
    let log = dir.path().join("exchange.lcmlog");

    let _logger = KillOnDrop(
        ns.command("/usr/bin/lcm-logger")
            .arg(format!("--lcm-url={TEST_LCM_URL}"))
            .arg("--flush-interval=10")
            .arg("-f")
            .arg(&log)
            .stdout(Stdio::null())
            .spawn()
            .expect("Debian's lcm-logger (liblcm-bin)"),
    );
    let (mut echo, echo_out, _echo_err) = spawn_echo(&ns, true);
    let mut py = ns
        .command(python())
        .arg(peer_script("lcm_python_peer.py"))
        .arg(&pydir)
        .args(["subscribe", TEST_LCM_URL, "PLAN", "2", "30"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let py_out = lines_of(py.stdout.take().unwrap());
    let _py = KillOnDrop(py);
    wait_for_line(&py_out, "READY", Duration::from_secs(10)).unwrap();
    // lcm-logger says nothing when it is ready: warm up until its file has an event.
    assert!(
        wait_until(Duration::from_secs(10), || {
            let _ = ns
                .command(&lcmtool)
                .args([
                    "pub",
                    "--lcm-url",
                    TEST_LCM_URL,
                    "WARMUP",
                    "grasp.stop_request_t",
                    "{}",
                ])
                .status();
            std::fs::metadata(&log)
                .map(|m| m.len() > 0)
                .unwrap_or(false)
        }),
        "lcm-logger recorded nothing"
    );

    // 1: a plan from lcmtool pub (JSON in), 2: a task request from lcmtool pub, both signed by
    // lcmtool with the test key ($GRASP_STACK_KEY_FILE), 3: a plan from the Python peer,
    // signed by it, 4: a message of a type nobody knows.
    let plan1 = plan(1);
    let plan1_json = serde_json::to_string(&plan1).unwrap();
    command_ok(ns.command(&lcmtool).args([
        "pub",
        "--lcm-url",
        TEST_LCM_URL,
        "PLAN",
        "grasp.plan_t",
        &plan1_json,
    ]));
    let task = TaskRequest {
        utime: 5,
        task_id: 7,
        task: TaskRequest::TASK_PICK_AND_DROP,
        object: "object1".into(),
        container: "trash_can".into(),
        place_pose: Pose {
            position: [0.5, -0.2, 0.75],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        ..Default::default()
    };
    command_ok(
        ns.command(&lcmtool)
            .args([
                "pub",
                "--lcm-url",
                TEST_LCM_URL,
                "TASK_REQUEST",
                "task_request_t",
            ])
            .arg(serde_json::to_string(&task).unwrap()),
    );
    let plan2 = plan(2);
    let hex = hex(&plan2.encode().unwrap());
    let python_peer = |args: &[&str]| {
        command_ok(
            ns.command(python())
                .arg(peer_script("lcm_python_peer.py"))
                .arg(&pydir)
                .args(args),
        )
    };
    let key = test_key_file();
    python_peer(&[
        "publish-signed",
        TEST_LCM_URL,
        "PLAN",
        "grasp.plan_t",
        &hex,
        "1",
        key.to_str().unwrap(),
        "python",
    ]);
    python_peer(&[
        "publish-raw",
        TEST_LCM_URL,
        "MYSTERY",
        "0123456789abcdef0042",
    ]);

    // lcmtool echo: the four messages, decoded, the unknown one with its fingerprint.
    let mut got = Vec::new();
    while got.len() < 4 {
        let line = echo_out
            .recv_timeout(Duration::from_secs(20))
            .expect("lcmtool echo printed four messages");
        got.push(serde_json::from_str::<Value>(&line).unwrap());
    }
    assert!(wait_until(Duration::from_secs(10), || matches!(
        echo.0.try_wait(),
        Ok(Some(_))
    )));
    assert_eq!(got[0]["channel"], "PLAN");
    assert_eq!(got[0]["type"], "grasp.plan_t");
    assert_eq!(
        without_auth(got[0]["msg"].clone()),
        without_auth(serde_json::to_value(&plan1).unwrap())
    );
    assert_eq!(got[1]["type"], "grasp.task_request_t");
    assert_eq!(got[1]["msg"]["container"], "trash_can");
    assert_eq!(
        without_auth(got[2]["msg"].clone()),
        without_auth(serde_json::to_value(&plan2).unwrap())
    );
    // Signed: by lcmtool twice, by Python once; lcmtool echo --verify accepts all three.
    for (g, sender) in got[..3].iter().zip(["lcmtool", "lcmtool", "python"]) {
        assert_eq!(g["msg"]["auth"]["sender"], sender, "{g}");
        assert_eq!(g["auth"], "ok", "{g}");
    }
    assert_eq!(
        got[3]["auth"],
        Value::Null,
        "an unknown type is not checked"
    );
    assert_eq!(got[3]["channel"], "MYSTERY");
    assert_eq!(got[3]["type"], Value::Null);
    assert_eq!(got[3]["fingerprint"], "0x0123456789abcdef");
    assert_eq!(got[3]["data_hex"], "0123456789abcdef0042");

    // The Python peer received both plans and decoded them with its own classes.
    let mut py_got = Vec::new();
    while py_got.len() < 2 {
        let line = py_out
            .recv_timeout(Duration::from_secs(20))
            .expect("Python got two plans");
        py_got.push(serde_json::from_str::<Value>(&line).unwrap());
    }
    assert_eq!(py_got[0]["json"]["plan_id"], 1);
    assert_eq!(
        py_got[1]["json"]["steps"][0]["trajectory"]["joint_names"][1],
        "RARM_JOINT1"
    );

    // The log, decoded by log2json: the same messages in order after the warm-up ones.
    std::thread::sleep(Duration::from_millis(200));
    drop(_logger);
    let events = log2json(&lcmtool, &log);
    // LCM_SELF_TEST is liblcm's own start-up check of the udpm provider.
    let real: Vec<&Value> = events
        .iter()
        .filter(|e| e["channel"] != "WARMUP" && e["channel"] != "LCM_SELF_TEST")
        .collect();
    assert_eq!(real.len(), 4, "{events:?}");
    for (e, g) in real.iter().zip(&got) {
        assert_eq!(e["channel"], g["channel"]);
        assert_eq!(e["type"], g["type"]);
        assert_eq!(e.get("msg"), g.get("msg"));
    }
    assert!(events
        .windows(2)
        .all(|w| w[0]["event"].as_i64() < w[1]["event"].as_i64()));

    // json2log writes the JSON back into a log that lcm-logplayer plays.
    let jsonl = dir.path().join("exchange.jsonl");
    let text: String = real.iter().map(|e| format!("{e}\n")).collect();
    std::fs::write(&jsonl, text).unwrap();
    let replay = dir.path().join("replay.lcmlog");
    command_ok(
        Command::new(&lcmtool)
            .arg("json2log")
            .arg(&jsonl)
            .arg(&replay),
    );
    let again = log2json(&lcmtool, &replay);
    assert_eq!(again.len(), real.len());
    for (a, b) in again.iter().zip(&real) {
        // Exactly the same JSON, event numbers (lcm-logger's, with gaps where the warm-up
        // events were) included.
        assert_eq!(a, *b);
    }
    // And the whole of lcm-logger's log, through JSON and back: the same bytes.
    let all_jsonl = dir.path().join("all.jsonl");
    let all_text: String = events.iter().map(|e| format!("{e}\n")).collect();
    std::fs::write(&all_jsonl, all_text).unwrap();
    let rewritten = dir.path().join("rewritten.lcmlog");
    command_ok(
        Command::new(&lcmtool)
            .arg("json2log")
            .arg(&all_jsonl)
            .arg(&rewritten),
    );
    assert!(
        std::fs::read(&rewritten).unwrap() == std::fs::read(&log).unwrap(),
        "lcm-logger's log -> log2json -> json2log is not the same file"
    );
    let (_echo2, echo2_out, _echo2_err) = spawn_echo(&ns, false);
    // Debian's lcm-logplayer (liblcm-bin).
    command_ok(
        ns.command("/usr/bin/lcm-logplayer")
            .arg(format!("--lcm-url={TEST_LCM_URL}"))
            .arg("--speed=100")
            .arg(&replay),
    );
    for g in &got {
        let line = echo2_out
            .recv_timeout(Duration::from_secs(20))
            .expect("replayed message");
        let v: Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["channel"], g["channel"]);
        assert_eq!(v.get("msg"), g.get("msg"));
        assert_eq!(v.get("data_hex"), g.get("data_hex"));
    }
}
