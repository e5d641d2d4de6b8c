//! Two hosts: the planner in one network namespace, the executor and the sim bridge in
//! another, joined by a veth pair that carries the multicast (ttl=1). A task sent on the
//! planner's side is planned from the scene and robot state that crossed the link, and the plan
//! crosses back and is executed — to the end, although the planner is killed as soon as it has
//! published it; the planner, restarted, serves the next request. Host B's log, recorded by
//! `lcm-logger`, passes `planner check-plans`. Everything runs authenticated with the test key
//! (`$GRASP_STACK_KEY_FILE`): the planner plans only from the executor's and the sim bridge's
//! signed state and scene, and its plans, checked on host B by `lcmtool echo --verify`, are
//! signed; a plan forged on host A (unsigned, or signed with another key) is refused by host
//! B's executor and counted.

use std::process::Stdio;
use std::time::{Duration, Instant};

use integration_tests::{
    built_bin, check_log, command_ok, echo_ready, lines_of, run_ok, wait_for_line, KillOnDrop,
    LogRecorder, Netns,
};
use serde_json::Value;

const URL: &str = "udpm://239.255.76.67:7667?ttl=1";

fn ip(args: &[&str]) {
    run_ok("ip", args);
}

/// Publishes a task request (lcmtool's JSON) from `host`, signed by lcmtool with the test key.
fn publish_task(host: &Netns, task: &str) {
    command_ok(host.command(built_bin("lcmtool")).args([
        "pub",
        "--lcm-url",
        URL,
        "TASK_REQUEST",
        "task_request_t",
        task,
    ]));
}

/// Joins two namespaces by a veth pair with addresses and the multicast route on it.
fn link(a: &Netns, b: &Netns) {
    let tag = std::process::id() % 100_000;
    let (va, vb) = (format!("gpa{tag}"), format!("gpb{tag}"));
    ip(&["link", "add", &va, "type", "veth", "peer", "name", &vb]);
    ip(&["link", "set", &va, "netns", a.name()]);
    ip(&["link", "set", &vb, "netns", b.name()]);
    for (ns, dev, addr) in [(a, &va, "10.77.0.1/24"), (b, &vb, "10.77.0.2/24")] {
        ns.ip(&["addr", "add", addr, "dev", dev]).unwrap();
        ns.ip(&["link", "set", dev, "up"]).unwrap();
        ns.ip(&["link", "set", dev, "multicast", "on"]).unwrap();
        ns.ip(&["route", "replace", "224.0.0.0/4", "dev", dev])
            .unwrap();
    }
}

fn spawn(ns: &Netns, bin: &str, args: &[&str], ready: &str) -> KillOnDrop {
    let mut child = ns
        .command(built_bin(bin))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    wait_for_line(&err, ready, Duration::from_secs(60)).unwrap();
    // Keep draining stderr so that the child never blocks on a full pipe.
    std::thread::spawn(move || while err.recv().is_ok() {});
    KillOnDrop(child)
}

#[test]
fn planner_and_executor_on_two_hosts() {
    let host_a = Netns::new("hosta").unwrap();
    let host_b = Netns::new("hostb").unwrap();
    link(&host_a, &host_b);
    // Host B records every channel, as the demos do; the log is checked at the end.
    let mut recorder = LogRecorder::start(&host_b, URL);
    let scenario = integration_tests::workspace_root().join("planner/scenes/trash_can.toml");
    let scenario = scenario.to_str().unwrap();
    let _sim = spawn(
        &host_b,
        "sim_bridge",
        &["play", scenario, "--lcm-url", URL],
        "sim_bridge: playing",
    );
    // A state file of the test's own: the robot starts at home, not where another run left it.
    let state_dir = tempfile::tempdir().unwrap();
    let state_file = state_dir.path().join("executor-state.toml");
    let _executor = spawn(
        &host_b,
        "executor",
        &[
            "serve",
            "--robot",
            "hrp2",
            "--lcm-url",
            URL,
            "--state-file",
            state_file.to_str().unwrap(),
        ],
        "executor: serving",
    );
    let planner_args = [
        "serve",
        "--robot",
        "hrp2",
        "--objects",
        "object1,object2",
        "--lcm-url",
        URL,
    ];
    let mut planner = Some(spawn(&host_a, "planner", &planner_args, "planner: serving"));
    // Watch on host B: the plan arrives there, and the executor finishes it.
    let (_echo, out, _echo_err) = echo_ready(&host_b, "PLAN|EXECUTOR_STATUS", URL, &["--verify"]);
    // The planner needs a scene and a robot state from host B before the task; send the task
    // from host A until it is answered (the first copies may precede them).
    let task =
        r#"{"task_id":1,"task":1,"object":"object1","container":"trash_can","hand":"right"}"#;
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut plan_id = None;
    let mut last_sent = Instant::now() - Duration::from_secs(10);
    let mut done = false;
    while Instant::now() < deadline && !done {
        if plan_id.is_none() && last_sent.elapsed() > Duration::from_secs(5) {
            publish_task(&host_a, task);
            last_sent = Instant::now();
        }
        let Ok(line) = out.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        let Ok(v) = serde_json::from_str::<Value>(&line) else {
            continue;
        };
        match (v["channel"].as_str(), plan_id) {
            (Some("PLAN"), None) => {
                assert_eq!(
                    v["auth"], "ok",
                    "the plan that reached host B: {}",
                    v["auth"]
                );
                plan_id = v["msg"]["plan_id"].as_i64();
                // The planner dies while the executor carries out its plan.
                if let Some(p) = planner.take() {
                    p.kill();
                }
            }
            (Some("EXECUTOR_STATUS"), Some(id))
                if v["msg"]["plan_id"] == id && v["msg"]["state"] == 2 =>
            {
                done = true;
            }
            _ => {}
        }
    }
    assert!(plan_id.is_some(), "no plan crossed from host A to host B");
    assert!(
        done,
        "the executor on host B did not complete the plan after the planner died"
    );
    // Restarted, the planner serves the next request.
    let _planner = spawn(&host_a, "planner", &planner_args, "planner: serving");
    let task =
        r#"{"task_id":2,"task":1,"object":"object2","container":"trash_can","hand":"right"}"#;
    publish_task(&host_a, task);
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut served = false;
    while Instant::now() < deadline && !served {
        if let Ok(line) = out.recv_timeout(Duration::from_millis(200)) {
            let v: Value = serde_json::from_str(&line).unwrap_or(Value::Null);
            served = v["channel"] == "PLAN" && v["msg"]["task_id"] == 2;
        }
    }
    assert!(served, "the restarted planner did not plan task 2");
    // What host B saw: robot states within the limits and moving within the velocity limits,
    // both plans replayed from the state and scene before them and against the scene frames
    // of their execution.
    let checked = check_log(&recorder.finish());
    assert!(checked.contains("check-plans: 0 problems;"), "{checked}");
    // Then (after the log, whose replay of every plan would count them) a plan forged on host
    // A, unsigned and signed with another key: what any host the multicast reaches with ttl=1
    // can send. Host B's executor refuses both before it checks anything, and counts them.
    let forged = r#"{"utime":0,"plan_id":99,"task_id":99,"num_steps":1,"steps":[{"step":0,"label":"forged","trajectory":{"num_joints":1,"joint_names":["r_shoulder_pitch"],"num_points":2,"times":[0.0,1.0],"positions":[[0.2],[0.3]]},"hand":"","object":""}]}"#;
    let other_key = tempfile::tempdir().unwrap();
    let other_key = other_key.path().join("other.key");
    command_ok(host_a.command(built_bin("lcmtool")).args([
        "keygen",
        "--out",
        other_key.to_str().unwrap(),
    ]));
    for how in [
        vec!["--insecure"],
        vec!["--key-file", other_key.to_str().unwrap()],
    ] {
        command_ok(
            host_a
                .command(built_bin("lcmtool"))
                .env_remove(auth::KEY_ENV)
                .args(["pub", "--lcm-url", URL])
                .args(&how)
                .args(["PLAN", "plan_t", forged]),
        );
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut counted = false;
    while Instant::now() < deadline && !counted {
        let Ok(line) = out.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        let v: Value = serde_json::from_str(&line).unwrap_or(Value::Null);
        if v["channel"] != "EXECUTOR_STATUS" {
            continue;
        }
        assert_ne!(
            v["msg"]["plan_id"], 99,
            "the forged plan reached the executor: {v}"
        );
        let count = |reason: &str| {
            let reasons = v["msg"]["refused_reasons"]
                .as_array()
                .cloned()
                .unwrap_or_default();
            let counts = v["msg"]["refused_counts"]
                .as_array()
                .cloned()
                .unwrap_or_default();
            reasons
                .iter()
                .position(|r| r == reason)
                .and_then(|i| counts.get(i).and_then(Value::as_i64))
                .unwrap_or(0)
        };
        counted = count("unsigned") >= 1 && count("bad tag") >= 1;
    }
    assert!(
        counted,
        "host B's executor did not count the forged plans as refused"
    );
}
