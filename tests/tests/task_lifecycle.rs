//! The task lifecycle against the real processes (issue 13): `lcm-logger`, `sim_bridge play`,
//! `executor serve` and `planner serve` in a private network namespace, tasks sent with
//! `lcmtool pub` (signed with the test key) and by a Python flood peer
//! (`tests/peers/flood_tasks.py`). What a task went through is read from TASK_STATUS (live, by
//! `lcmtool echo`, and from the recorded log); what the robot did, from the recorded
//! ROBOT_STATE (`planner check-plans`).

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use integration_tests::{
    built_bin, check_log, check_motion, command_ok, echo_ready, lcm_gen_python, peer_script,
    pypi_lcm_gen, python, spawn_ready, test_key_file, workspace_root, write_planner_config,
    KillOnDrop, LogRecorder, Netns, TEST_LCM_URL,
};
use serde_json::Value;

// task_state_t states.
const QUEUED: i64 = 1;
const PLANNED: i64 = 3;
const EXECUTING: i64 = 4;
const SUCCEEDED: i64 = 5;
const REJECTED: i64 = 6;
const FAILED: i64 = 7;
const CANCELLED: i64 = 8;
const FINAL: &[i64] = &[SUCCEEDED, REJECTED, FAILED, CANCELLED];

/// The shipped configuration with `[serve]` settings replaced, in `dir`.
fn config(dir: &Path, serve: &[(&str, &str)]) -> PathBuf {
    let path = dir.join("planner.toml");
    write_planner_config(&path, serve);
    path
}

/// The stack in a namespace, with what `lcmtool echo` saw of TASK_STATUS and PLAN so far.
struct Stack {
    ns: Netns,
    dir: tempfile::TempDir,
    recorder: LogRecorder,
    _sim: KillOnDrop,
    sim_err: Receiver<String>,
    executor: Option<KillOnDrop>,
    executor_err: Option<Receiver<String>>,
    planner: Option<(KillOnDrop, Receiver<String>)>,
    _echo: KillOnDrop,
    echo: Receiver<String>,
    seen: RefCell<Vec<Value>>,
    /// The newest PLANNER_STATUS seen.
    planner_status: RefCell<Value>,
}

impl Stack {
    fn start(tag: &str, scene: &str, serve: &[(&str, &str)]) -> Stack {
        let ns = Netns::new(tag).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // The tests run debug builds, in which the executor's check of a whole pick plan
        // (collisions sampled every 0.005 rad) takes seconds, not milliseconds.
        let mut serve = serve.to_vec();
        serve.push(("plan_ack_timeout", "120.0"));
        config(dir.path(), &serve);
        let recorder = LogRecorder::start(&ns, TEST_LCM_URL);
        let (echo_child, echo, _err) =
            echo_ready(&ns, "TASK_STATUS|PLAN|PLANNER_STATUS", TEST_LCM_URL, &[]);
        let (sim, sim_err) = spawn_ready(
            ns.command(built_bin("sim_bridge"))
                .arg("play")
                .arg(workspace_root().join(scene))
                .args(["--lcm-url", TEST_LCM_URL]),
            "sim_bridge: playing",
            Duration::from_secs(30),
        );
        let mut stack = Stack {
            ns,
            dir,
            recorder,
            _sim: sim,
            sim_err,
            executor: None,
            executor_err: None,
            planner: None,
            _echo: echo_child,
            echo,
            seen: RefCell::new(Vec::new()),
            planner_status: RefCell::new(Value::Null),
        };
        stack.start_executor();
        stack.start_planner();
        stack
    }

    fn start_executor(&mut self) {
        let (child, err) = spawn_ready(
            self.ns
                .command(built_bin("executor"))
                .args(["serve", "--lcm-url", TEST_LCM_URL, "--state-file"])
                .arg(self.dir.path().join("executor-state.toml")),
            "executor: serving",
            Duration::from_secs(30),
        );
        self.executor = Some(child);
        self.executor_err = Some(err);
    }

    fn start_planner(&mut self) {
        self.planner = Some(spawn_ready(
            self.ns
                .command(built_bin("planner"))
                .args(["serve", "--robot", "hrp2", "--objects", "object1,object2"])
                .args(["--lcm-url", TEST_LCM_URL, "--config"])
                .arg(self.dir.path().join("planner.toml"))
                .arg("--state-file")
                .arg(self.dir.path().join("planner-state.toml")),
            "planner: serving",
            Duration::from_secs(300),
        ));
    }

    fn planner_pid(&self) -> u32 {
        self.planner.as_ref().unwrap().0 .0.id()
    }

    /// Publishes a task request (JSON of task_request_t), signed by lcmtool.
    fn send(&self, json: &str) {
        command_ok(
            self.ns
                .command(built_bin("lcmtool"))
                .args([
                    "pub",
                    "--lcm-url",
                    TEST_LCM_URL,
                    "TASK_REQUEST",
                    "task_request_t",
                ])
                .arg(json),
        );
    }

    /// Reads what the echo printed (TASK_STATUS entries into `seen`, the newest
    /// PLANNER_STATUS) until `done` holds or `within` passes; whether `done` held.
    fn read_until(&self, within: Duration, done: impl Fn(&Self) -> bool) -> bool {
        let deadline = Instant::now() + within;
        while !done(self) {
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                return false;
            };
            let Ok(line) = self.echo.recv_timeout(left) else {
                return done(self);
            };
            let Ok(v) = serde_json::from_str::<Value>(&line) else {
                continue;
            };
            if v["channel"] == "PLANNER_STATUS" {
                *self.planner_status.borrow_mut() = v["msg"].clone();
            } else if v["channel"] == "TASK_STATUS" {
                let tasks = v["msg"]["tasks"].as_array().unwrap();
                self.seen.borrow_mut().extend(tasks.iter().cloned());
            }
        }
        true
    }

    /// The first TASK_STATUS entry of task `id` (from `requester`) in one of `states`, seen
    /// so far or within `secs`.
    fn wait_task(&self, requester: &str, id: i64, states: &[i64], secs: u64) -> Value {
        let find = |s: &Self| {
            s.seen
                .borrow()
                .iter()
                .find(|t| {
                    t["task_id"] == id
                        && t["requester"] == requester
                        && states.contains(&t["state"].as_i64().unwrap_or(-1))
                })
                .cloned()
        };
        if self.read_until(Duration::from_secs(secs), |s| find(s).is_some()) {
            return find(self).unwrap();
        }
        let said = |r: &Option<Receiver<String>>| {
            r.as_ref()
                .map(|r| r.try_iter().collect::<Vec<_>>().join("\n"))
                .unwrap_or_default()
        };
        panic!(
            "task {id} of {requester:?} reached none of {states:?} within {secs} s; seen: {:#?}\nsim_bridge said:\n{}\nexecutor said:\n{}\nplanner said:\n{}",
            self.seen.borrow(),
            self.sim_err.try_iter().collect::<Vec<_>>().join("\n"),
            said(&self.executor_err),
            self.planner
                .as_ref()
                .map(|p| p.1.try_iter().collect::<Vec<_>>().join("\n"))
                .unwrap_or_default()
        );
    }

    /// The first PLANNER_STATUS (from now on) that satisfies `pred`, within `secs`.
    fn wait_planner(&self, secs: u64, pred: impl Fn(&Value) -> bool) -> Value {
        let ok = self.read_until(Duration::from_secs(secs), |s| {
            pred(&s.planner_status.borrow())
        });
        assert!(
            ok,
            "no such PLANNER_STATUS within {secs} s: {}",
            self.planner_status.borrow()
        );
        self.planner_status.borrow().clone()
    }

    /// Stops the log and decodes it.
    fn finish(&mut self) -> PathBuf {
        std::thread::sleep(Duration::from_millis(300));
        self.recorder.finish()
    }
}

/// The events of a decoded log.
fn events(jsonl: &Path) -> Vec<Value> {
    std::fs::read_to_string(jsonl)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// (index in the log, task id) of every PLAN.
fn plans(events: &[Value]) -> Vec<(usize, i64)> {
    events
        .iter()
        .enumerate()
        .filter(|(_, e)| e["channel"] == "PLAN")
        .map(|(k, e)| (k, e["msg"]["task_id"].as_i64().unwrap()))
        .collect()
}

fn drop_task(id: i64, object: &str) -> String {
    format!(
        r#"{{"task_id":{id},"task":"TASK_PICK_AND_DROP","object":"{object}","container":"trash_can","hand":""}}"#
    )
}

#[test]
fn a_task_sent_during_motion_waits_then_runs_and_a_duplicate_is_not_planned_twice() {
    let mut s = Stack::start("tlq", "planner/scenes/trash_can.toml", &[]);
    s.send(&drop_task(1, "object1"));
    let planned = s.wait_task("lcmtool", 1, &[PLANNED], 60);
    assert!(
        planned["reason"].as_str().unwrap().contains("carry"),
        "{planned}"
    );
    s.wait_task("lcmtool", 1, &[EXECUTING], 30);
    s.send(&drop_task(2, "object2"));
    s.send(&drop_task(1, "object1"));
    let waiting = s.wait_task("lcmtool", 2, &[QUEUED], 30);
    let _ = waiting;
    let t1 = s.wait_task("lcmtool", 1, FINAL, 120);
    assert_eq!(t1["state"], SUCCEEDED, "{t1}");
    let t2 = s.wait_task("lcmtool", 2, FINAL, 120);
    assert_eq!(t2["state"], SUCCEEDED, "{t2}");
    // While task 1's plan ran, task 2 said what it waited for.
    let said_why = s.seen.borrow().iter().any(|t| {
        t["task_id"] == 2
            && t["state"] == QUEUED
            && t["reason"]
                .as_str()
                .unwrap()
                .contains("the executor is running plan")
    });
    assert!(said_why, "{:#?}", s.seen.borrow());
    let jsonl = s.finish();
    let log = events(&jsonl);
    let p = plans(&log);
    assert_eq!(
        p.iter().map(|(_, t)| *t).collect::<Vec<_>>(),
        [1, 2],
        "one plan per task, the duplicate not planned"
    );
    // Task 2 was planned after the executor completed task 1's plan, from where the robot was
    // then.
    let done1 = log
        .iter()
        .position(|e| {
            e["channel"] == "EXECUTOR_STATUS" && e["msg"]["state"] == 2 && e["msg"]["task_id"] == 1
        })
        .expect("plan 1 done");
    assert!(p[1].0 > done1, "plan 2 published before plan 1 was done");
    let checked = check_log(&jsonl);
    assert!(checked.contains("check-plans: 0 problems;"), "{checked}");
}

#[test]
fn a_full_queue_refuses_and_tasks_are_cancelled_in_every_state() {
    let mut s = Stack::start(
        "tlc",
        "planner/scenes/trash_can.toml",
        &[("queue_size", "2"), ("input_timeout", "2.0")],
    );
    s.send(&drop_task(1, "object1"));
    s.wait_task("lcmtool", 1, &[EXECUTING], 60);
    for id in [2, 3, 4] {
        s.send(&drop_task(id, "object2"));
    }
    let full = s.wait_task("lcmtool", 4, FINAL, 30);
    assert_eq!(full["state"], REJECTED, "{full}");
    assert!(
        full["reason"].as_str().unwrap().contains("queue full"),
        "{full}"
    );
    // Cancelled while queued, then while executing: the planner stops the executor.
    s.send(r#"{"task_id":3,"task":"TASK_CANCEL"}"#);
    let t3 = s.wait_task("lcmtool", 3, FINAL, 30);
    assert_eq!(t3["state"], CANCELLED, "{t3}");
    s.send(r#"{"task_id":1,"task":"TASK_CANCEL"}"#);
    let t1 = s.wait_task("lcmtool", 1, FINAL, 30);
    assert_eq!(t1["state"], CANCELLED, "{t1}");
    assert!(
        t1["reason"]
            .as_str()
            .unwrap()
            .contains("the executor stopped"),
        "{t1}"
    );
    // The stop latches: task 2 waits for a reset, then fails with the reason.
    let t2 = s.wait_task("lcmtool", 2, FINAL, 30);
    assert_eq!(t2["state"], FAILED, "{t2}");
    assert!(
        t2["reason"]
            .as_str()
            .unwrap()
            .contains("the executor is stopped"),
        "{t2}"
    );
    // Cancelling what is unknown is answered too.
    s.send(r#"{"task_id":99,"task":"TASK_CANCEL"}"#);
    let t99 = s.wait_task("lcmtool", 99, &[REJECTED], 30);
    assert!(
        t99["reason"].as_str().unwrap().contains("no such task"),
        "{t99}"
    );
    let jsonl = s.finish();
    let log = events(&jsonl);
    assert_eq!(plans(&log).iter().map(|(_, t)| *t).collect::<Vec<_>>(), [1]);
    assert!(log.iter().any(|e| e["channel"] == "EXECUTOR_STOP"
        && e["msg"]["reason"].as_str().unwrap().contains("cancelled")));
    // The robot stopped where it was: every recorded state within the limits, no jump.
    let motion = check_motion(&jsonl);
    assert!(motion.contains("check-plans: 0 problems"), "{motion}");
}

#[test]
fn with_the_executor_gone_a_task_fails_with_the_reason_and_no_plan_is_sent() {
    let mut s = Stack::start(
        "tlx",
        "planner/scenes/trash_can.toml",
        &[("input_timeout", "2.0")],
    );
    if let Some(e) = s.executor.take() {
        e.kill();
    }
    std::thread::sleep(Duration::from_millis(700));
    s.send(&drop_task(1, "object1"));
    let t = s.wait_task("lcmtool", 1, FINAL, 30);
    assert_eq!(t["state"], FAILED, "{t}");
    let why = t["reason"].as_str().unwrap();
    assert!(
        why.contains("robot state") && why.contains("is the executor running?"),
        "{why}"
    );
    let jsonl = s.finish();
    assert!(
        plans(&events(&jsonl)).is_empty(),
        "a PLAN was published to nobody"
    );
}

/// The tasks a PLANNER_STATUS (JSON) says the planner received.
fn received_of(status: &Value) -> i64 {
    status["tasks_received"].as_i64().unwrap_or(-1)
}

/// The tasks a PLANNER_STATUS (JSON) says ended, by any outcome.
fn ended_of(status: &Value) -> i64 {
    [
        "tasks_succeeded",
        "tasks_rejected",
        "tasks_failed",
        "tasks_cancelled",
    ]
    .iter()
    .map(|k| status[*k].as_i64().unwrap_or(0))
    .sum()
}

/// The planner's peak resident memory (VmHWM), kB.
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

#[test]
fn a_flood_of_valid_tasks_keeps_memory_bounded_and_every_task_gets_an_outcome() {
    let count: u64 = std::env::var("FLOOD_TASKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5000);
    let rate: u64 = std::env::var("FLOOD_RATE")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5000);
    let mut s = Stack::start("tlf", "planner/scenes/trash_can.toml", &[]);
    let before = peak_rss_kb(s.planner_pid());
    let types = s.dir.path().join("types");
    std::fs::create_dir_all(&types).unwrap();
    lcm_gen_python(&pypi_lcm_gen().unwrap(), &types).unwrap();
    let flood = command_ok(
        s.ns.command(python())
            .arg(peer_script("flood_tasks.py"))
            .arg("--types")
            .arg(&types)
            .args(["--lcm-url", TEST_LCM_URL, "--key"])
            .arg(test_key_file())
            .args(["--count", &count.to_string(), "--rate", &rate.to_string()])
            .args(["--first-id", "1000"]),
    );
    println!("flood: {}", flood.stdout);
    // Every flooded task ends: most refused at once (queue full), the queued ones planned and
    // run (the robot is home already); then a real task is served.
    let last = 1000 + count as i64 - 1;
    // The queued ones are repeated at 1 Hz until they end: wait for the first (the rest were
    // refused at once, or queued as the queue drained; the log shows their outcome).
    for id in 1000..1016 {
        s.wait_task("flood", id, FINAL, 120);
    }
    // The queue refilled from the flood as it drained: wait until it is empty.
    s.wait_planner(300, |m| {
        m["queue_length"] == 0 && received_of(m) >= count as i64 && received_of(m) == ended_of(m)
    });
    let peak_flood = peak_rss_kb(s.planner_pid());
    let served = Instant::now();
    s.send(&drop_task(1, "object1"));
    let planned = s.wait_task("lcmtool", 1, &[PLANNED], 60);
    let to_plan_ms = (planned["changed_utime"].as_i64().unwrap()
        - planned["received_utime"].as_i64().unwrap()) as f64
        * 1e-3;
    let t = s.wait_task("lcmtool", 1, FINAL, 180);
    assert_eq!(t["state"], SUCCEEDED, "{t}");
    let peak = peak_rss_kb(s.planner_pid());
    let real_task_s = served.elapsed().as_secs_f64();
    let jsonl = s.finish();
    let log = events(&jsonl);
    let mut ended = std::collections::HashSet::new();
    let mut statuses = 0;
    let mut task_statuses = 0;
    let mut logged_requests = 0;
    let mut last_status = Value::Null;
    for e in &log {
        if e["channel"] == "TASK_REQUEST" {
            logged_requests += 1;
        }
        if e["channel"] == "TASK_STATUS" {
            task_statuses += 1;
            for t in e["msg"]["tasks"].as_array().unwrap() {
                if t["requester"] == "flood" && FINAL.contains(&t["state"].as_i64().unwrap()) {
                    ended.insert(t["task_id"].as_i64().unwrap());
                }
            }
        }
        if e["channel"] == "PLANNER_STATUS" {
            statuses += 1;
            last_status = e["msg"].clone();
        }
    }
    let missing: Vec<i64> = (1000..=last).filter(|i| !ended.contains(i)).collect();
    let flood_seconds: f64 = flood
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("result: "))
        .and_then(|j| serde_json::from_str::<Value>(j).ok())
        .and_then(|v| v["seconds"].as_f64())
        .unwrap_or(f64::NAN);
    // One line for scripts/flood-benchmark.
    println!(
        "flood-figures: {}",
        serde_json::json!({
            "tasks": count,
            "rate": rate,
            "flood_seconds": flood_seconds,
            "rss_kb_before": before,
            "rss_kb_peak_flood": peak_flood,
            "rss_kb_peak_end": peak,
            "with_outcome": count as usize - missing.len(),
            "planner_statuses": statuses,
            "task_statuses": task_statuses,
            "real_task_seconds": real_task_s,
            "real_task_to_plan_ms": to_plan_ms,
            "planner_received": received_of(&last_status),
            "planner_ended": ended_of(&last_status),
            "logged_requests": logged_requests,
        })
    );
    // Every task the planner received ended (its own counters, in its last status) ...
    assert_eq!(
        received_of(&last_status),
        ended_of(&last_status),
        "received tasks without an outcome: {last_status}"
    );
    // ... and, as long as the logger kept up with the flood (it records every request too),
    // every outcome is in the log.
    if logged_requests == count as usize + 1 {
        assert!(
            missing.is_empty(),
            "{} tasks without an outcome, e.g. {:?}",
            missing.len(),
            &missing[..missing.len().min(10)]
        );
    }
    // At most 20 planner statuses a second (and 1 Hz besides), not one per request.
    assert!(
        statuses < count as usize / 10,
        "{statuses} PLANNER_STATUS for {count} requests"
    );
    assert!(peak < 200_000, "the planner grew to {peak} kB");
}
