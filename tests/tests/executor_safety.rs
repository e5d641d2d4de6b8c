//! The executor's safety envelope tried as a hostile or unlucky user would (issue 12): forged
//! and crafted plans, paused and killed processes, and commands from whoever can reach the
//! multicast group.
//!
//! Each test runs, in its own private network namespace, `lcm-logger` (every message
//! recorded), `sim_bridge play planner/scenes/trash_can.toml` (the scene at 100 Hz) and
//! `executor serve` with a state file in a temporary directory, all with the test key
//! (`$GRASP_STACK_KEY_FILE`, set by [`Netns::command`]). The attacks are made by a second
//! implementation of the messages: `tests/peers/executor_attacks.py`, with the classes PyPI's
//! `lcm-gen -p` writes from `lcmtypes/lcm/*.lcm`, signed by `tests/peers/lcm_auth.py` and
//! published with PyPI `lcm`. The verdict comes from the recorded log, not from the executor's
//! words: `planner check-plans --motion-only` judges every recorded `ROBOT_STATE` (joint
//! limits, the speed between consecutive states, collisions), and the test reads the refusal
//! reasons and the robot's positions from the recorded `EXECUTOR_STATUS` and `ROBOT_STATE`
//! messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::Duration;

use integration_tests::{
    built_bin, check_motion, command_fails, command_ok, lcm_gen_python, lines_of, peer_script,
    pypi_lcm_gen, python, wait_for_line, workspace_root, KillOnDrop, LogRecorder, Netns,
    TEST_LCM_URL,
};
use serde_json::Value;

const SCENE: &str = "planner/scenes/trash_can.toml";
const KEY_ENV: &str = "GRASP_STACK_KEY_FILE";

// EXECUTOR_STATUS states (executor_status_t).
const IDLE: i64 = 0;
const EXECUTING: i64 = 1;
const DONE: i64 = 2;
const REJECTED: i64 = 3;
const STOPPED: i64 = 4;
const FAULT: i64 = 5;
// ROBOT_STATE modes (robot_state_t).
const MODE_EXECUTING: i64 = 1;

/// The rule the one-point-step chain is refused by (the reason's first word): on the plan's
/// one continuous path a one-point step does not move the robot, so the next step starts
/// 0.0198 rad from where the robot really is.
const CHAIN_RULE: &str = "start:";

// ---------------------------------------------------------------------------------------------
// The stack in a namespace.

/// The classes PyPI's `lcm-gen -p` writes from the contract, into `dir`.
fn python_types(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    lcm_gen_python(&pypi_lcm_gen().unwrap(), dir).unwrap();
}

/// A namespace with the logger, the sim bridge and the executor running in it.
struct Stack {
    ns: Netns,
    dir: tempfile::TempDir,
    recorder: LogRecorder,
    sim: Option<(KillOnDrop, Receiver<String>)>,
    executor: Option<(KillOnDrop, Receiver<String>)>,
}

impl Stack {
    /// Starts the logger, `sim_bridge play SCENE` and `executor serve`.
    fn start(tag: &str) -> Stack {
        let ns = Netns::new(tag).unwrap();
        let dir = tempfile::tempdir().unwrap();
        python_types(&dir.path().join("types"));
        let recorder = LogRecorder::start(&ns, TEST_LCM_URL);
        let mut stack = Stack {
            ns,
            dir,
            recorder,
            sim: None,
            executor: None,
        };
        stack.start_sim(&workspace_root().join(SCENE));
        stack.start_executor();
        stack
    }

    fn state_file(&self) -> PathBuf {
        self.dir.path().join("executor-state.toml")
    }

    /// Starts `sim_bridge play SCENE` and waits until it plays.
    fn start_sim(&mut self, scene: &Path) {
        let mut child = self
            .ns
            .command(built_bin("sim_bridge"))
            .arg("play")
            .arg(scene)
            .args(["--lcm-url", TEST_LCM_URL])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let err = lines_of(child.stderr.take().unwrap());
        let child = KillOnDrop(child);
        wait_for_line(&err, "sim_bridge: playing", Duration::from_secs(30)).unwrap();
        self.sim = Some((child, err));
    }

    fn stop_sim(&mut self) {
        if let Some((child, _)) = self.sim.take() {
            child.kill();
        }
    }

    /// Starts `executor serve` with the state file and waits until it serves: what it printed
    /// before.
    fn start_executor(&mut self) -> Vec<String> {
        let mut child = self
            .ns
            .command(built_bin("executor"))
            .args(["serve", "--lcm-url", TEST_LCM_URL, "--state-file"])
            .arg(self.state_file())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let err = lines_of(child.stderr.take().unwrap());
        let child = KillOnDrop(child);
        let before = wait_for_line(&err, "executor: serving", Duration::from_secs(30)).unwrap();
        self.executor = Some((child, err));
        before
    }

    /// Kills the executor with SIGKILL (kill -9) and reaps it.
    fn kill_executor(&mut self) {
        if let Some((child, _)) = self.executor.take() {
            child.kill();
        }
    }

    /// Runs the attack `case ARGS…` of the peer to its end: its `result:` line.
    fn peer(&self, case: &str, args: &[&str]) -> Value {
        let mut cmd = self.ns.command(python());
        cmd.arg(peer_script("executor_attacks.py"))
            .arg("--types")
            .arg(self.dir.path().join("types"))
            .args(["--lcm-url", TEST_LCM_URL, "--tmp"])
            .arg(self.dir.path());
        if let Some((child, _)) = &self.executor {
            cmd.args(["--executor-pid", &child.0.id().to_string()]);
        }
        let ran = command_ok(cmd.arg(case).args(args));
        println!("peer {case}:\n{}{}", ran.stdout, ran.stderr);
        let line = ran
            .stdout
            .lines()
            .find_map(|l| l.strip_prefix("result: "))
            .unwrap_or_else(|| panic!("peer {case} printed no result: {}", ran.stdout));
        serde_json::from_str(line).unwrap()
    }

    /// Puts a marker in the log (a stop request on `TEST_MARK`, which nobody reads), so that
    /// the test can tell what was recorded before it from what came after.
    fn mark(&self, text: &str) {
        let msg = serde_json::json!({ "utime": 0, "reason": text }).to_string();
        command_ok(
            self.ns
                .command(built_bin("lcmtool"))
                .args([
                    "pub",
                    "--lcm-url",
                    TEST_LCM_URL,
                    "TEST_MARK",
                    "grasp.stop_request_t",
                ])
                .arg(msg),
        );
    }

    /// Stops everything, decodes the log and judges the recorded motion (`planner
    /// check-plans --motion-only`: no problem).
    fn finish(self) -> Log {
        self.finish_judged_apart(&[])
    }

    /// [`Stack::finish`], the motion judged apart before and after each marker of `breaks`
    /// (where the robot's state is allowed to jump: a start at home after a corrupt state file).
    fn finish_judged_apart(mut self, breaks: &[&str]) -> Log {
        // Let the last states reach the log.
        std::thread::sleep(Duration::from_millis(300));
        let jsonl = self.recorder.finish();
        self.kill_executor();
        self.stop_sim();
        let log = Log::read(&jsonl);
        let mut cuts: Vec<usize> = breaks.iter().map(|b| log.marker(b)).collect();
        cuts.push(log.events.len());
        let mut from = 0;
        for (k, to) in cuts.into_iter().enumerate() {
            let part = self.dir.path().join(format!("part{k}.jsonl"));
            let text: String = log.events[from..to]
                .iter()
                .map(|e| format!("{e}\n"))
                .collect();
            std::fs::write(&part, text).unwrap();
            let summary = check_motion(&part);
            assert!(summary.contains("check-plans: 0 problems"), "{summary}");
            from = to;
        }
        log
    }
}

// ---------------------------------------------------------------------------------------------
// The recorded log.

/// The recorded log, decoded (`lcmtool log2json`): one JSON object per event, in the order
/// they were received.
struct Log {
    events: Vec<Value>,
}

/// A recorded robot state: its index in the log and the joints' positions by name.
#[derive(Debug, Clone)]
struct State {
    event: usize,
    utime: i64,
    mode: i64,
    joints: Vec<(String, f64)>,
    held: Vec<String>,
}

impl State {
    fn joint(&self, name: &str) -> f64 {
        self.joints
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no joint {name}"))
            .1
    }

    /// The largest |Δq| of any joint from `other`, and the joint (the first joint when none
    /// moved).
    fn distance(&self, other: &State) -> (f64, String) {
        let first = self
            .joints
            .first()
            .map(|(n, _)| n.clone())
            .unwrap_or_default();
        self.joints
            .iter()
            .map(|(n, q)| ((q - other.joint(n)).abs(), n.clone()))
            .fold((0.0, first), |a, b| if b.0 > a.0 { b } else { a })
    }
}

/// A recorded status: its index in the log and its fields.
#[derive(Debug, Clone)]
struct Status {
    event: usize,
    state: i64,
    plan_id: i64,
    reason: String,
    plans_accepted: i64,
    refused: Vec<(String, i64)>,
}

impl Status {
    fn refused(&self, reason: &str) -> i64 {
        self.refused
            .iter()
            .find(|(r, _)| r == reason)
            .map_or(0, |(_, n)| *n)
    }
}

impl Log {
    fn read(path: &Path) -> Log {
        let text = std::fs::read_to_string(path).unwrap();
        Log {
            events: text
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect(),
        }
    }

    fn messages<'a>(&'a self, channel: &'a str) -> impl Iterator<Item = (usize, &'a Value)> + 'a {
        self.events
            .iter()
            .enumerate()
            .filter(move |(_, e)| e["channel"] == channel)
            .map(move |(i, e)| {
                (
                    i,
                    e.get("msg")
                        .unwrap_or_else(|| panic!("event {i} on {channel} does not decode: {e}")),
                )
            })
    }

    fn states(&self) -> Vec<State> {
        self.messages("ROBOT_STATE")
            .map(|(event, m)| State {
                event,
                utime: m["utime"].as_i64().unwrap(),
                mode: m["mode"].as_i64().unwrap(),
                joints: m["joint_names"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(m["positions"].as_array().unwrap())
                    .map(|(n, q)| (n.as_str().unwrap().to_string(), q.as_f64().unwrap()))
                    .collect(),
                held: m["held_objects"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|h| h.as_str().unwrap().to_string())
                    .collect(),
            })
            .collect()
    }

    fn statuses(&self) -> Vec<Status> {
        self.messages("EXECUTOR_STATUS")
            .map(|(event, m)| Status {
                event,
                state: m["state"].as_i64().unwrap(),
                plan_id: m["plan_id"].as_i64().unwrap(),
                reason: m["reason"].as_str().unwrap().to_string(),
                plans_accepted: m["plans_accepted"].as_i64().unwrap(),
                refused: m["refused_reasons"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(m["refused_counts"].as_array().unwrap())
                    .map(|(r, n)| (r.as_str().unwrap().to_string(), n.as_i64().unwrap()))
                    .collect(),
            })
            .collect()
    }

    /// The statuses about plan `id`.
    fn statuses_of(&self, id: i64) -> Vec<Status> {
        self.statuses()
            .into_iter()
            .filter(|s| s.plan_id == id)
            .collect()
    }

    /// The first status about plan `id`: how the executor answered it.
    fn answer(&self, id: i64) -> Status {
        self.statuses_of(id)
            .into_iter()
            .next()
            .unwrap_or_else(|| panic!("no status about plan {id} in the log"))
    }

    /// The event index of the marker `text` ([`Stack::mark`]).
    fn marker(&self, text: &str) -> usize {
        self.messages("TEST_MARK")
            .find(|(_, m)| m["reason"] == text)
            .unwrap_or_else(|| panic!("no marker {text:?} in the log"))
            .0
    }

    /// The event indices of the PLAN messages with this id.
    fn plans(&self, id: i64) -> Vec<usize> {
        self.messages("PLAN")
            .filter(|(_, m)| m["plan_id"] == id)
            .map(|(i, _)| i)
            .collect()
    }
}

/// Checks that plan `id` was refused (its first status REJECTED) with a reason starting with
/// `rule`, and never executed.
fn assert_refused(log: &Log, id: i64, rule: &str) -> String {
    let answer = log.answer(id);
    println!("plan {id}: {}", answer.reason);
    assert_eq!(
        answer.state, REJECTED,
        "plan {id} was not refused: {answer:?}"
    );
    assert!(
        answer.reason.starts_with(rule),
        "plan {id} refused for {:?}, not by the rule {rule:?}",
        answer.reason
    );
    let ran: Vec<Status> = log
        .statuses_of(id)
        .into_iter()
        .filter(|s| s.state == EXECUTING)
        .collect();
    assert!(ran.is_empty(), "plan {id} executed: {ran:?}");
    answer.reason
}

/// Checks that plan `id` ran and ended in FAULT (its first status that is not EXECUTING) with a
/// reason starting with `reason`; that status.
fn assert_faulted(log: &Log, id: i64, reason: &str) -> Status {
    let first = log
        .statuses_of(id)
        .into_iter()
        .find(|s| s.state != EXECUTING)
        .unwrap_or_else(|| panic!("plan {id} never ended"));
    println!("plan {id}: {}", first.reason);
    assert_eq!(first.state, FAULT, "{first:?}");
    assert!(first.reason.starts_with(reason), "{:?}", first.reason);
    first
}

/// The largest motion of any joint over the recorded states from `from` (event index) on,
/// measured from the first of them.
fn largest_motion(states: &[State], from: usize) -> (f64, String) {
    let mut after = states.iter().filter(|s| s.event >= from);
    let Some(first) = after.next() else {
        return (0.0, String::new());
    };
    after
        .map(|s| s.distance(first))
        .fold((0.0, String::new()), |a, b| if b.0 > a.0 { b } else { a })
}

fn assert_still(log: &Log, tolerance: f64) {
    let states = log.states();
    assert!(states.len() > 50, "{} states recorded", states.len());
    let (moved, joint) = largest_motion(&states, 0);
    assert!(
        moved <= tolerance,
        "the robot moved: {joint} by {moved:.4} rad (at most {tolerance})"
    );
}

/// The `home` pose of hrp2 (robots/models/hrp2/hrp2.toml; joints not named are zero).
fn home() -> Vec<(String, f64)> {
    let text =
        std::fs::read_to_string(workspace_root().join("robots/models/hrp2/hrp2.toml")).unwrap();
    let config: toml::Value = toml::from_str(&text).unwrap();
    config["poses"]["home"]
        .as_table()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_float().unwrap()))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The cases.

/// 300 one-point steps, each 0.0099 rad further along r_shoulder_pitch (each within the start
/// tolerance of the last), then a 2-point step from where they end: a 2.97 rad jump in one
/// tick if the seams were not checked as one path.
#[test]
fn a_chain_of_one_point_steps_is_refused_and_the_arm_does_not_move() {
    let stack = Stack::start("safe-chain");
    stack.peer("chain", &[]);
    let log = stack.finish();
    assert_refused(&log, 101, CHAIN_RULE);
    assert_still(&log, 0.01);
}

/// The right arm driven into the chest (a configuration `robots check hrp2` reports colliding
/// with five arm links) at legal speeds and accelerations.
#[test]
fn the_arm_through_the_chest_is_refused_as_a_self_collision() {
    let stack = Stack::start("safe-chest");
    stack.peer("chest", &[]);
    let log = stack.finish();
    let reason = assert_refused(&log, 201, "self-collision:");
    assert!(reason.contains("chest"), "{reason}");
    assert_still(&log, 0.0);
}

/// A slow legal plan runs; the scene changes (the sim bridge restarted with an obstacle where
/// the right hand is going): the executor faults with the reason and the arm stops short of it.
#[test]
fn an_obstacle_moved_into_the_path_stops_the_arm_with_a_fault() {
    let mut stack = Stack::start("safe-obstacle");
    let started = stack.peer("obstacle-start", &[]);
    // Where the right hand ends: the robot's joints now, with the plan's target.
    let mut joints = started["joints"].as_object().unwrap().clone();
    joints.insert("r_shoulder_roll".into(), serde_json::json!(-1.3));
    let fk: Value = serde_json::from_str(
        &command_ok(
            Command::new(built_bin("robots"))
                .args(["fk", "hrp2", "--joints"])
                .arg(Value::Object(joints).to_string()),
        )
        .stdout,
    )
    .unwrap();
    let hand = fk["links"]["r_hand"]["position"].as_array().unwrap();
    let (x, y, z) = (
        hand[0].as_f64().unwrap(),
        hand[1].as_f64().unwrap(),
        hand[2].as_f64().unwrap(),
    );
    // obstacle_box_medium: 0.08 × 0.08 × 0.12 m, its frame at the centre of its bottom face.
    let scene = std::fs::read_to_string(workspace_root().join(SCENE)).unwrap()
        + &format!(
            "\n[[bodies]]\nname = \"intruder\"\nkind = \"obstacle\"\nmodel = \"obstacle_box_medium\"\n\
             position = [{x}, {y}, {}]\norientation = [1.0, 0.0, 0.0, 0.0]\n",
            z - 0.06
        );
    let moved = stack.dir.path().join("obstacle_moved_in.toml");
    std::fs::write(&moved, scene).unwrap();
    stack.stop_sim();
    stack.mark("obstacle");
    stack.start_sim(&moved);
    let end = stack.peer("wait", &["301", "FAULT,DONE,STOPPED", "10"]);
    let log = stack.finish();

    let first = assert_faulted(&log, 301, "obstacle in the path:");
    assert!(first.reason.contains("intruder"), "{:?}", first.reason);
    assert!(first.event > log.marker("obstacle"));
    assert_eq!(
        end["joints"], end["joints_1s_later"],
        "the arm did not stop"
    );
    // Short of the obstacle, and held from the fault on.
    let states = log.states();
    let roll = states.last().unwrap().joint("r_shoulder_roll");
    assert!(roll > -1.2, "the arm went on to {roll}");
    let (moved, joint) = largest_motion(&states, first.event + 1);
    assert!(moved <= 0.01, "{joint} moved {moved} after the fault");
}

/// r_elbow back and forth at ±3.9 rad/s (its velocity limit is 4) every 20 ms, with no ramp.
#[test]
fn an_acceleration_reversal_is_refused() {
    let stack = Stack::start("safe-accel");
    stack.peer("reversal", &[]);
    let log = stack.finish();
    assert_refused(&log, 401, "acceleration:");
    assert_still(&log, 0.0);
}

/// A plan lasting 1e9 s is refused (it would make every later plan "busy"); a normal plan
/// after it runs.
#[test]
fn an_endless_plan_is_refused_and_the_next_plan_runs() {
    let stack = Stack::start("safe-endless");
    stack.peer("endless", &[]);
    let log = stack.finish();
    assert_refused(&log, 501, "duration:");
    let normal = log.statuses_of(502);
    assert_eq!(
        normal.first().map(|s| s.state),
        Some(EXECUTING),
        "{normal:?}"
    );
    assert!(
        normal.iter().any(|s| s.state == DONE),
        "plan 502 did not finish: {normal:?}"
    );
}

/// The executor paused (SIGSTOP) for 2 s in the middle of a motion, then continued: it holds
/// the robot in FAULT instead of catching up in one tick.
#[test]
fn a_stalled_control_loop_faults_without_a_jump() {
    let stack = Stack::start("safe-stall");
    let end = stack.peer("stall", &[]);
    let log = stack.finish();

    assert_faulted(&log, 601, "control loop stalled:");
    assert_eq!(
        end["joints"], end["joints_1s_later"],
        "the robot did not hold"
    );
    // The stall is the longest gap between two recorded states; across it the robot moved no
    // more than in one state period of the plan (which peaks at 1 · π / 12 = 0.26 rad/s).
    let states = log.states();
    let (gap, at) = states
        .windows(2)
        .map(|w| (w[1].utime - w[0].utime, w[1].event))
        .max()
        .unwrap();
    assert!(
        gap > 1_500_000,
        "no stall in the states: longest gap {gap} µs"
    );
    let i = states.iter().position(|s| s.event == at).unwrap();
    let (jump, joint) = states[i].distance(&states[i - 1]);
    println!(
        "across the {:.2} s stall: {joint} moved {jump:.5} rad",
        gap as f64 * 1e-6
    );
    assert!(jump <= 0.01, "{joint} jumped {jump} rad across the stall");
}

/// A stop latches: a plan after it is refused and the status stays STOPPED (a garbage PLAN
/// included), until a signed reset; then a plan runs.
#[test]
fn a_stop_latches_until_a_signed_reset() {
    let stack = Stack::start("safe-latch");
    stack.peer("stop-latch", &[]);
    let log = stack.finish();

    let reason = assert_refused(&log, 701, "stopped");
    assert!(reason.contains("EXECUTOR_RESET"), "{reason}");
    let statuses = log.statuses();
    let stop = statuses
        .iter()
        .position(|s| s.state == STOPPED)
        .expect("no STOPPED status");
    let idle = stop
        + statuses[stop..]
            .iter()
            .position(|s| s.state == IDLE)
            .expect("no IDLE status after the stop");
    let latched = &statuses[stop..idle];
    // STOPPED throughout, but for one REJECTED per refused plan or garbage message, each
    // followed by STOPPED again.
    for (k, s) in latched.iter().enumerate() {
        match s.state {
            STOPPED => {}
            REJECTED => assert!(
                latched[k + 1..].iter().any(|t| t.state == STOPPED),
                "the status did not return to STOPPED after {s:?}"
            ),
            _ => panic!("while stopped: {s:?}"),
        }
    }
    let rejected: Vec<&Status> = latched.iter().filter(|s| s.state == REJECTED).collect();
    assert!(
        rejected
            .iter()
            .any(|s| s.reason.starts_with("bad PLAN message")),
        "the garbage PLAN was not reported: {rejected:?}"
    );
    assert_eq!(latched.last().unwrap().state, STOPPED);
    assert!(
        statuses[idle].reason.starts_with("reset"),
        "{:?}",
        statuses[idle]
    );
    // Nothing moved while stopped; then plan 702 ran to its end.
    let states = log.states();
    let during: Vec<State> = states
        .iter()
        .filter(|s| s.event > statuses[stop].event && s.event < statuses[idle].event)
        .cloned()
        .collect();
    assert!(during.len() > 50, "{} states while stopped", during.len());
    let (moved, joint) = largest_motion(&during, 0);
    assert!(moved == 0.0, "{joint} moved {moved} while stopped");
    let after = log.statuses_of(702);
    assert_eq!(after.first().map(|s| s.state), Some(EXECUTING), "{after:?}");
    assert!(after.iter().any(|s| s.state == DONE), "{after:?}");
}

/// Killed (SIGKILL) in the middle of a motion and restarted with the same state file, the
/// executor starts where the robot was; with a corrupt state file it starts at home and says
/// why.
#[test]
fn a_killed_executor_restarts_where_the_robot_was() {
    let mut stack = Stack::start("safe-kill");
    stack.peer("kill-start", &[]);
    stack.kill_executor();
    stack.mark("killed");
    let said = stack.start_executor();
    println!("restarted: {said:?}");
    assert!(
        said.iter().any(|l| l.contains("state file")),
        "the restarted executor did not say where it starts: {said:?}"
    );
    std::thread::sleep(Duration::from_secs(1));
    stack.kill_executor();
    std::fs::write(stack.state_file(), "robot = [this is not a state\n").unwrap();
    stack.mark("corrupted");
    let said = stack.start_executor();
    println!("restarted on a corrupt file: {said:?}");
    // The reason may take more than one line (a TOML parse error shows the line it failed
    // on): one line names the state file, the message says where the robot starts.
    assert!(
        said.iter()
            .any(|l| l.contains("state file") && l.contains("corrupt")),
        "nothing said about the corrupt state file: {said:?}"
    );
    assert!(
        said.join("\n").contains("starting at the home pose"),
        "{said:?}"
    );
    std::thread::sleep(Duration::from_secs(1));
    let log = stack.finish_judged_apart(&["corrupted"]);

    let states = log.states();
    let killed = log.marker("killed");
    let last = states.iter().rev().find(|s| s.event < killed).unwrap();
    let first = states.iter().find(|s| s.event > killed).unwrap();
    assert_eq!(last.mode, MODE_EXECUTING, "not killed mid-motion: {last:?}");
    let (jump, joint) = first.distance(last);
    println!(
        "restart: {joint} {:.4} → {:.4} ({jump:.4} rad)",
        last.joint(&joint),
        first.joint(&joint)
    );
    assert!(
        jump <= 0.01,
        "the restarted executor's first state is {jump:.4} rad from the last before the kill \
         ({joint}: {:.4} → {:.4})",
        last.joint(&joint),
        first.joint(&joint)
    );
    let corrupted = log.marker("corrupted");
    let first = states.iter().find(|s| s.event > corrupted).unwrap();
    for (name, q) in first.joints.clone() {
        let want = home()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map_or(0.0, |(_, v)| v);
        assert!(
            (q - want).abs() < 1e-9,
            "after a corrupt state file {name} is {q}, not its home {want}"
        );
    }
}

/// Attaches of a body that does not exist, and of the table, are refused; nothing is held.
#[test]
fn ghost_and_table_attaches_are_refused() {
    let stack = Stack::start("safe-attach");
    stack.peer("attach", &[]);
    let log = stack.finish();
    let ghost = assert_refused(&log, 901, "attach:");
    assert!(ghost.contains("ghost_object"), "{ghost}");
    let table = assert_refused(&log, 902, "attach:");
    assert!(table.contains("table"), "{table}");
    for s in log.states() {
        assert!(s.held.iter().all(String::is_empty), "{s:?}");
    }
}

/// Unsigned, wrongly keyed, replayed (recorded by lcm-logger, sent again 10 s later) and
/// reordered (counter 10, then 9) plans are not executed, and counted by reason.
#[test]
fn forged_replayed_and_reordered_plans_are_refused_and_counted() {
    let stack = Stack::start("safe-auth");
    stack.peer("auth", &[]);
    let log = stack.finish();

    for id in [1001, 1002, 1005] {
        assert!(
            log.statuses_of(id).is_empty(),
            "plan {id} was read: {:?}",
            log.statuses_of(id)
        );
    }
    // The recorded plan ran once; its replay did not: no plan accepted and nothing moved
    // from the replay until the next plan.
    let sent = log.plans(1003);
    assert_eq!(sent.len(), 2, "plan 1003 sent {} times", sent.len());
    let runs = log.statuses_of(1003);
    assert!(runs.iter().any(|s| s.state == DONE), "{runs:?}");
    let next = log.plans(1004)[0];
    let after: Vec<Status> = log
        .statuses()
        .into_iter()
        .filter(|s| s.event > sent[1] && s.event < next)
        .collect();
    assert!(
        !after.is_empty(),
        "no status between the replay and plan 1004"
    );
    for s in &after {
        assert!(
            s.state == DONE && s.plan_id == 1003 && s.plans_accepted == 1,
            "after the replay: {s:?}"
        );
    }
    let states = log.states();
    let between: Vec<State> = states
        .iter()
        .filter(|s| s.event > sent[1] && s.event < next)
        .cloned()
        .collect();
    let (moved, joint) = largest_motion(&between, 0);
    assert!(moved == 0.0, "{joint} moved {moved} after the replay");
    // Counter 10 ran, counter 9 did not.
    assert!(log.statuses_of(1004).iter().any(|s| s.state == DONE));

    let last = log.statuses().pop().unwrap();
    println!("refused: {:?}", last.refused);
    assert_eq!(last.refused("unsigned"), 1, "{:?}", last.refused);
    assert_eq!(last.refused("bad tag"), 1, "{:?}", last.refused);
    assert_eq!(
        last.refused("stale") + last.refused("replayed"),
        2,
        "{:?}",
        last.refused
    );
    assert!(last.refused("replayed") >= 1, "{:?}", last.refused);
    assert_eq!(last.plans_accepted, 2, "{last:?}");
}

/// Without a key the executor does not start unless told `--insecure`; with it, it runs and
/// says so on its status channel.
#[test]
fn without_a_key_the_executor_needs_insecure_and_reports_it() {
    let ns = Netns::new("safe-nokey").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state.toml");
    let ran = command_fails(
        ns.command(built_bin("executor"))
            .args(["serve", "--lcm-url", TEST_LCM_URL, "--state-file"])
            .arg(&state)
            .env_remove(KEY_ENV),
    );
    assert!(ran.stderr.contains("--insecure"), "{}", ran.stderr);

    let mut child = ns
        .command(built_bin("executor"))
        .args([
            "serve",
            "--insecure",
            "--lcm-url",
            TEST_LCM_URL,
            "--state-file",
        ])
        .arg(&state)
        .env_remove(KEY_ENV)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    let _child = KillOnDrop(child);
    let before = wait_for_line(&err, "executor: serving", Duration::from_secs(30)).unwrap();
    assert!(
        before.iter().any(|l| l.contains("insecure")),
        "the executor did not log --insecure: {before:?}"
    );
    python_types(&dir.path().join("types"));
    let ran = command_ok(
        ns.command(python())
            .arg(peer_script("executor_attacks.py"))
            .arg("--types")
            .arg(dir.path().join("types"))
            .args(["--lcm-url", TEST_LCM_URL, "status"]),
    );
    let line = ran
        .stdout
        .lines()
        .find_map(|l| l.strip_prefix("result: "))
        .unwrap_or_else(|| panic!("no result: {}", ran.stdout));
    let result: Value = serde_json::from_str(line).unwrap();
    assert_eq!(result["status"]["insecure"], true, "{result}");
}
