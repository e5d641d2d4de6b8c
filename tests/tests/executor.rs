//! `executor serve` as a process, over udpm in a private network namespace: it publishes the
//! robot state and its status at their rates, executes a valid plan (trajectory, close hand,
//! attach), rejects bad plans with reasons, counts garbage and truncated packets and keeps
//! running, and halts a running plan on a stop request.
//!
//! Each test starts an executor in its own namespace, then runs this test binary again inside
//! the same namespace as the LCM peer (the `peer_*` tests, ignored in a normal run and run only
//! with `EXECUTOR_TEST_PEER` set), so that the peer can publish any bytes and decode every
//! message with the Rust types.

use std::process::Stdio;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use integration_tests::{
    built_bin, check_motion, command_ok, lines_of, signed, wait_for_line, KillOnDrop, LogRecorder,
    Netns, Ran, TEST_LCM_URL,
};
use lcm::Message;
use lcmtypes::channels;
use lcmtypes::grasp::{
    ExecutorStatus, JointTrajectory, Plan, PlanStep, ResetRequest, RobotState, StopRequest,
};

const PEER_ENV: &str = "EXECUTOR_TEST_PEER";

// ---------------------------------------------------------------------------------------------
// The process side: a namespace, an executor in it, and the peer run inside it.

struct Executor {
    ns: Netns,
    child: KillOnDrop,
    stderr: Receiver<String>,
    _scene: KillOnDrop,
}

/// An executor in a new namespace, with the trash-can scene played beside it (the executor
/// checks every plan against the latest scene and refuses plans without one).
fn start_executor(tag: &str, args: &[&str]) -> Executor {
    let ns = Netns::new(tag).unwrap();
    let scene = KillOnDrop(
        ns.command(built_bin("sim_bridge"))
            .current_dir(integration_tests::workspace_root())
            .args([
                "play",
                "planner/scenes/trash_can.toml",
                "--lcm-url",
                TEST_LCM_URL,
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut child = ns
        .command(built_bin("executor"))
        .args(["serve", "--lcm-url", TEST_LCM_URL])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = lines_of(child.stderr.take().unwrap());
    let child = KillOnDrop(child);
    wait_for_line(
        &stderr,
        "executor: serving hrp2 at 500 Hz",
        Duration::from_secs(20),
    )
    .unwrap();
    Executor {
        ns,
        child,
        stderr,
        _scene: scene,
    }
}

impl Executor {
    /// Runs the peer test `name` inside the namespace and checks that it passed.
    fn run_peer(&self, name: &str) -> Ran {
        let out = command_ok(
            self.ns
                .command(std::env::current_exe().unwrap())
                .args([
                    name,
                    "--exact",
                    "--ignored",
                    "--nocapture",
                    "--test-threads",
                    "1",
                ])
                .env(PEER_ENV, "1"),
        );
        println!("peer {name}:\n{}\n{}", out.stdout, out.stderr);
        assert!(
            out.stdout.contains("1 passed"),
            "peer {name} did not run: {}",
            out.stdout
        );
        out
    }

    /// Runs the peer test `name` with every message recorded, and judges the robot's recorded
    /// motion (`planner check-plans --motion-only`): within the joint limits, and no faster
    /// than the velocity limits between two published robot states.
    fn run_peer_recorded(&self, name: &str) -> Ran {
        let mut recorder = LogRecorder::start(&self.ns, TEST_LCM_URL);
        let out = self.run_peer(name);
        let summary = check_motion(&recorder.finish());
        assert!(summary.contains("check-plans: 0 problems"), "{summary}");
        out
    }

    /// Checks the executor still runs, and returns what it logged so far.
    fn still_running(&mut self) -> Vec<String> {
        assert!(
            self.child.0.try_wait().unwrap().is_none(),
            "the executor exited"
        );
        self.stderr.try_iter().collect()
    }
}

#[test]
fn executor_publishes_state_and_status_at_their_rates() {
    let mut ex = start_executor("exec-rates", &[]);
    let out = ex.run_peer("peer_rates");
    let line = out
        .stdout
        .lines()
        .find(|l| l.contains("jitter p99"))
        .unwrap_or("no jitter line");
    eprintln!("executor in the test namespace: {line}");
    ex.still_running();
}

#[test]
fn executor_runs_a_valid_plan_to_the_end() {
    let mut ex = start_executor("exec-plan", &[]);
    ex.run_peer_recorded("peer_valid_plan");
    let log = ex.still_running();
    assert!(log.iter().any(|l| l.contains("plan accepted")), "{log:?}");
}

#[test]
fn executor_rejects_bad_plans_with_reasons() {
    let mut ex = start_executor("exec-reject", &[]);
    ex.run_peer_recorded("peer_rejections");
    let log = ex.still_running();
    assert!(log.iter().any(|l| l.contains("plan rejected")), "{log:?}");
}

#[test]
fn executor_counts_garbage_and_truncated_packets_and_keeps_running() {
    let mut ex = start_executor("exec-garbage", &[]);
    ex.run_peer_recorded("peer_garbage");
    let log = ex.still_running();
    assert!(
        log.iter().any(|l| l.contains("bad PLAN message")),
        "{log:?}"
    );
    assert!(
        log.iter().any(|l| l.contains("bad EXECUTOR_STOP message")),
        "{log:?}"
    );
}

#[test]
fn executor_halts_a_running_plan_on_a_stop_request() {
    let mut ex = start_executor("exec-stop", &[]);
    ex.run_peer_recorded("peer_stop");
    ex.still_running();
}

// ---------------------------------------------------------------------------------------------
// The peer side, run inside the namespace.

fn is_peer() -> bool {
    std::env::var_os(PEER_ENV).is_some()
}

struct Peer {
    lcm: lcm::Lcm,
    states: lcm::Subscription<RobotState>,
    statuses: lcm::Subscription<ExecutorStatus>,
    _handler: lcm::HandlerThread,
}

const WAIT: Duration = Duration::from_secs(5);

impl Peer {
    fn new() -> Peer {
        let lcm = lcm::Lcm::new(Some(TEST_LCM_URL)).unwrap();
        let states = lcm.subscribe::<RobotState>(channels::ROBOT_STATE).unwrap();
        let statuses = lcm
            .subscribe::<ExecutorStatus>(channels::EXECUTOR_STATUS)
            .unwrap();
        let handler = lcm.spawn_handler(Duration::from_millis(20));
        let peer = Peer {
            lcm,
            states,
            statuses,
            _handler: handler,
        };
        // The executor is up and we hear it.
        peer.state();
        peer
    }

    /// The next robot state.
    fn state(&self) -> RobotState {
        self.states
            .receiver()
            .recv_timeout(WAIT)
            .expect("no ROBOT_STATE")
            .expect("ROBOT_STATE decodes")
            .msg
    }

    /// A robot state received after every one queued now.
    fn fresh_state(&self) -> RobotState {
        while self.states.receiver().try_recv().is_ok() {}
        self.state()
    }

    /// The first status satisfying `pred` within `timeout`.
    fn status_until(
        &self,
        what: &str,
        timeout: Duration,
        pred: impl Fn(&ExecutorStatus) -> bool,
    ) -> ExecutorStatus {
        let end = Instant::now() + timeout;
        let mut seen = Vec::new();
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.statuses.receiver().recv_timeout(left) {
                Ok(Ok(r)) if pred(&r.msg) => return r.msg,
                Ok(Ok(r)) => seen.push(r.msg),
                Ok(Err(e)) => panic!("EXECUTOR_STATUS does not decode: {e}"),
                Err(_) => panic!(
                    "no status {what} within {timeout:?}; last seen: {:?}",
                    seen.iter().rev().take(5).collect::<Vec<_>>()
                ),
            }
        }
    }

    /// Publishes `plan`, signed with the test key.
    fn publish_plan(&self, plan: &Plan) {
        self.lcm
            .publish_raw(channels::PLAN, &signed(channels::PLAN, plan))
            .unwrap();
    }

    /// Publishes a signed reset, which clears a latched stop.
    fn publish_reset(&self, reason: &str) {
        let reset = ResetRequest {
            utime: 1,
            reason: reason.into(),
            ..Default::default()
        };
        self.lcm
            .publish_raw(
                channels::EXECUTOR_RESET,
                &signed(channels::EXECUTOR_RESET, &reset),
            )
            .unwrap();
    }
}

fn joint(state: &RobotState, name: &str) -> f64 {
    let i = state
        .joint_names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no joint {name} in {:?}", state.joint_names));
    state.positions[i]
}

fn held_by(state: &RobotState, hand: &str) -> String {
    let i = state
        .hand_names
        .iter()
        .position(|n| n == hand)
        .unwrap_or_else(|| panic!("no hand {hand} in {:?}", state.hand_names));
    state.held_objects[i].clone()
}

fn trajectory(joints: &[&str], times: &[f64], positions: &[&[f64]]) -> JointTrajectory {
    JointTrajectory {
        num_joints: joints.len() as i32,
        joint_names: joints.iter().map(|s| s.to_string()).collect(),
        num_points: times.len() as i32,
        times: times.to_vec(),
        positions: positions.iter().map(|p| p.to_vec()).collect(),
    }
}

fn motion(label: &str, t: JointTrajectory) -> PlanStep {
    PlanStep {
        step: PlanStep::STEP_TRAJECTORY,
        label: label.into(),
        trajectory: t,
        ..Default::default()
    }
}

fn plan(id: i64, steps: Vec<PlanStep>) -> Plan {
    Plan {
        utime: 1,
        plan_id: id,
        task_id: 100 + id,
        num_steps: steps.len() as i32,
        steps,
        ..Default::default()
    }
}

/// From home (r_shoulder_pitch 0.2, r_elbow -0.6): the right arm moves back, away from the
/// table, in 1 s through a midpoint, the right hand closes (r_hand_joint 0 → 0.5 in 1 s). (No attach: the hand is
/// far from every object, and the executor allows only attaches within the hand's reach.)
fn pick(id: i64) -> Plan {
    plan(
        id,
        vec![
            motion(
                "reach",
                trajectory(
                    &["r_shoulder_pitch", "r_elbow"],
                    &[0.0, 0.5, 1.0],
                    &[&[0.2, -0.6], &[0.3, -0.45], &[0.4, -0.3]],
                ),
            ),
            PlanStep {
                step: PlanStep::STEP_CLOSE_HAND,
                label: "close hand".into(),
                trajectory: trajectory(&["r_hand_joint"], &[0.0, 1.0], &[&[0.0], &[0.5]]),
                hand: "right".into(),
                ..Default::default()
            },
        ],
    )
}

#[test]
#[ignore = "the LCM peer of executor_publishes_state_and_status_at_their_rates"]
fn peer_rates() {
    if !is_peer() {
        return;
    }
    let peer = Peer::new();
    // ROBOT_STATE at about 100 Hz, measured over 2 s of receive times.
    let first = peer.states.receiver().recv_timeout(WAIT).unwrap().unwrap();
    let mut last = first.clone();
    let mut n = 1;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) {
        last = peer.states.receiver().recv_timeout(WAIT).unwrap().unwrap();
        n += 1;
    }
    let rate = (n - 1) as f64 / ((last.recv_utime - first.recv_utime) as f64 * 1e-6);
    println!("ROBOT_STATE: {n} messages, {rate:.1} Hz");
    assert!((80.0..=120.0).contains(&rate), "state rate {rate:.1} Hz");
    let s = last.msg;
    assert_eq!(s.robot, "hrp2");
    assert_eq!((s.num_joints, s.joint_names.len()), (18, 18));
    assert_eq!(s.positions.len(), 18);
    assert!(s.velocities.iter().all(|&v| v == 0.0));
    assert_eq!(joint(&s, "r_shoulder_pitch"), 0.2);
    assert_eq!(joint(&s, "l_elbow"), -0.6);
    assert_eq!(s.mode, RobotState::MODE_IDLE);
    assert_eq!(s.plan_id, 0);
    let mut hands = s.hand_names.clone();
    hands.sort();
    assert_eq!(hands, ["left", "right"]);
    assert!(s.held_objects.iter().all(String::is_empty));

    // EXECUTOR_STATUS at least at 2 Hz: the statuses of the last 2 s (all queued by now).
    let statuses: Vec<ExecutorStatus> = peer
        .statuses
        .receiver()
        .try_iter()
        .map(|r| r.unwrap().msg)
        .collect();
    println!("EXECUTOR_STATUS: {} messages in ~2 s", statuses.len());
    assert!(
        (3..=8).contains(&statuses.len()),
        "{} statuses",
        statuses.len()
    );
    let st = peer.status_until("idle", WAIT, |s| s.state == ExecutorStatus::STATE_IDLE);
    assert_eq!(st.control_period_us, 2000.0);
    assert_eq!(st.bad_messages, 0);
    // Let the jitter window fill for a few seconds more, then report it.
    std::thread::sleep(Duration::from_secs(3));
    while peer.statuses.receiver().try_recv().is_ok() {}
    let st = peer.status_until("idle", WAIT, |_| true);
    println!(
        "jitter p99 {:.1} µs at a period of {:.0} µs",
        st.jitter_p99_us, st.control_period_us
    );
    assert!(
        st.jitter_p99_us > 0.0 && st.jitter_p99_us < 20_000.0,
        "{}",
        st.jitter_p99_us
    );
}

#[test]
#[ignore = "the LCM peer of executor_runs_a_valid_plan_to_the_end"]
fn peer_valid_plan() {
    if !is_peer() {
        return;
    }
    let peer = Peer::new();
    peer.publish_plan(&pick(11));
    let st = peer.status_until("executing plan 11", WAIT, |s| {
        s.state == ExecutorStatus::STATE_EXECUTING && s.plan_id == 11
    });
    assert_eq!((st.task_id, st.num_steps, st.plans_accepted), (111, 2, 1));
    let s = peer.fresh_state();
    assert_eq!(s.mode, RobotState::MODE_EXECUTING);
    assert_eq!((s.plan_id, s.task_id), (11, 111));
    let st = peer.status_until("done", WAIT, |s| s.state == ExecutorStatus::STATE_DONE);
    assert_eq!(
        (st.plan_id, st.plans_completed, st.plans_rejected),
        (11, 1, 0)
    );
    assert_eq!(st.reason, "");
    let s = peer.fresh_state();
    assert_eq!(s.mode, RobotState::MODE_HOLDING);
    assert_eq!(joint(&s, "r_shoulder_pitch"), 0.4);
    assert_eq!(joint(&s, "r_elbow"), -0.3);
    assert_eq!(joint(&s, "r_hand_joint"), 0.5);
    assert_eq!(joint(&s, "l_elbow"), -0.6);
    assert!(s.velocities.iter().all(|&v| v == 0.0));
    assert_eq!(held_by(&s, "right"), "");
    assert_eq!(held_by(&s, "left"), "");
}

#[test]
#[ignore = "the LCM peer of executor_rejects_bad_plans_with_reasons"]
fn peer_rejections() {
    if !is_peer() {
        return;
    }
    let peer = Peer::new();
    let rejected = |id: i64, needle: &str| {
        let st = peer.status_until(&format!("rejecting plan {id}"), WAIT, |s| {
            s.state == ExecutorStatus::STATE_REJECTED && s.plan_id == id
        });
        println!("plan {id}: {}", st.reason);
        assert!(
            st.reason.contains(needle),
            "{:?} lacks {needle:?}",
            st.reason
        );
        st
    };

    // Outside the joint limits (r_elbow's upper limit is 0.035 rad).
    let mut p = pick(21);
    p.steps[0].trajectory = trajectory(&["r_elbow"], &[0.0, 1.0], &[&[-0.6], &[0.5]]);
    peer.publish_plan(&p);
    rejected(21, "joint r_elbow at point 1 is 0.5000, outside its limits");

    // Not starting at the current state.
    let mut p = pick(22);
    p.steps[0].trajectory = trajectory(&["r_elbow"], &[0.0, 1.0], &[&[-1.0], &[-0.9]]);
    peer.publish_plan(&p);
    rejected(22, "plan does not start at the current state");

    // An unknown joint, an unknown hand, a NaN (binary only: JSON cannot carry one).
    let mut p = pick(23);
    p.steps[0].trajectory.joint_names[0] = "RARM_JOINT0".into();
    peer.publish_plan(&p);
    rejected(23, "unknown joint 'RARM_JOINT0'");
    let mut p = pick(24);
    p.steps[1].hand = "right_hand".into();
    peer.publish_plan(&p);
    rejected(24, "unknown hand 'right_hand'");
    let mut p = pick(25);
    p.steps[0].trajectory.positions[1][1] = f64::NAN;
    peer.publish_plan(&p);
    rejected(25, "is NaN, not a finite number");
    // Too fast: r_elbow 0.3 rad in 0.05 s is 6 rad/s, its limit 4.
    let mut p = pick(26);
    p.steps[0].trajectory = trajectory(&["r_elbow"], &[0.0, 0.05], &[&[-0.6], &[-0.9]]);
    peer.publish_plan(&p);
    rejected(26, "above its velocity limit");
    // Times not increasing.
    let mut p = pick(27);
    p.steps[0].trajectory.times = vec![0.0, 0.5, 0.5];
    peer.publish_plan(&p);
    let st = rejected(27, "times not strictly increasing");
    assert_eq!(
        (st.plans_rejected, st.bad_messages, st.plans_accepted),
        (7, 7, 0)
    );

    // Nothing moved.
    let s = peer.fresh_state();
    assert_eq!(s.mode, RobotState::MODE_IDLE);
    assert_eq!(joint(&s, "r_elbow"), -0.6);
}

#[test]
#[ignore = "the LCM peer of executor_counts_garbage_and_truncated_packets_and_keeps_running"]
fn peer_garbage() {
    if !is_peer() {
        return;
    }
    let peer = Peer::new();
    let bad = |n: i64| {
        peer.status_until(&format!("with {n} bad messages"), WAIT, |s| {
            s.bad_messages == n
        })
    };
    let good_plan = pick(31).encode().unwrap();
    let stop = StopRequest {
        utime: 1,
        reason: "x".into(),
    }
    .encode()
    .unwrap();

    peer.lcm.publish_raw(channels::PLAN, b"garbage").unwrap();
    let st = bad(1);
    assert_eq!(st.state, ExecutorStatus::STATE_REJECTED);
    assert!(st.reason.starts_with("bad PLAN message"), "{}", st.reason);
    peer.lcm
        .publish_raw(channels::PLAN, &good_plan[..good_plan.len() / 2])
        .unwrap();
    let st = bad(2);
    assert!(
        st.reason.starts_with(&format!(
            "bad PLAN message: {} bytes, ",
            good_plan.len() / 2
        )),
        "{}",
        st.reason
    );
    peer.lcm.publish_raw(channels::PLAN, &stop).unwrap();
    let st = bad(3);
    assert!(st.reason.contains("wrong fingerprint"), "{}", st.reason);
    peer.lcm.publish_raw(channels::PLAN, &[]).unwrap();
    bad(4);

    // On the stop channel: counted, and the executor halts all the same (fail-safe).
    peer.lcm
        .publish_raw(channels::EXECUTOR_STOP, b"\x00\x01garbage")
        .unwrap();
    let st = bad(5);
    assert_eq!(st.state, ExecutorStatus::STATE_STOPPED);
    assert!(
        st.reason.contains("bad EXECUTOR_STOP message"),
        "{}",
        st.reason
    );
    peer.lcm
        .publish_raw(channels::EXECUTOR_STOP, &stop[..stop.len() - 3])
        .unwrap();
    bad(6);
    assert_eq!(peer.fresh_state().mode, RobotState::MODE_STOPPED);

    // Still serving: after a signed reset (the stop latched), a valid plan runs to the end.
    peer.publish_reset("garbage test");
    peer.status_until("reset", WAIT, |s| s.state == ExecutorStatus::STATE_IDLE);
    peer.publish_plan(&pick(31));
    let st = peer.status_until("done", WAIT, |s| {
        s.state == ExecutorStatus::STATE_DONE && s.plan_id == 31
    });
    assert_eq!((st.bad_messages, st.plans_completed), (6, 1));
}

#[test]
#[ignore = "the LCM peer of executor_halts_a_running_plan_on_a_stop_request"]
fn peer_stop() {
    if !is_peer() {
        return;
    }
    let peer = Peer::new();
    // r_shoulder_pitch from 0.2 to 1.0 in 3 s (0.27 rad/s): the arm swings back, away from
    // the table.
    let long = plan(
        41,
        vec![motion(
            "slow",
            trajectory(&["r_shoulder_pitch"], &[0.0, 3.0], &[&[0.2], &[1.0]]),
        )],
    );
    peer.publish_plan(&long);
    peer.status_until("executing", WAIT, |s| {
        s.state == ExecutorStatus::STATE_EXECUTING && s.plan_id == 41
    });

    // A second plan while one runs: "busy", and the first goes on.
    peer.publish_plan(&pick(42));
    let st = peer.status_until("busy", WAIT, |s| s.state == ExecutorStatus::STATE_REJECTED);
    assert_eq!((st.plan_id, st.reason.as_str()), (42, "busy with plan 41"));
    let st = peer.status_until("executing again", WAIT, |s| {
        s.state == ExecutorStatus::STATE_EXECUTING
    });
    assert_eq!(st.plan_id, 41);

    std::thread::sleep(Duration::from_millis(500));
    let moving = peer.fresh_state();
    assert_eq!(moving.mode, RobotState::MODE_EXECUTING);
    assert!(moving.velocities.iter().any(|&v| v != 0.0));
    peer.lcm
        .publish(
            channels::EXECUTOR_STOP,
            &StopRequest {
                utime: 2,
                reason: "test stop".into(),
            },
        )
        .unwrap();
    let st = peer.status_until("stopped", Duration::from_secs(2), |s| {
        s.state == ExecutorStatus::STATE_STOPPED
    });
    assert_eq!(st.reason, "stop requested: test stop");
    assert_eq!((st.plan_id, st.plans_completed), (41, 0));
    let a = peer.fresh_state();
    assert_eq!(a.mode, RobotState::MODE_STOPPED);
    assert_eq!(a.plan_id, 0);
    assert!(a.velocities.iter().all(|&v| v == 0.0));
    let shoulder = joint(&a, "r_shoulder_pitch");
    assert!(
        shoulder > 0.2 && shoulder < 1.0,
        "halted midway: {shoulder}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(joint(&peer.fresh_state(), "r_shoulder_pitch"), shoulder);

    // The stop latches: a plan is refused, and the status goes back to STOPPED.
    let back = plan(
        43,
        vec![motion(
            "back",
            trajectory(&["r_shoulder_pitch"], &[0.0, 1.0], &[&[shoulder], &[0.2]]),
        )],
    );
    peer.publish_plan(&back);
    let st = peer.status_until("refused while stopped", WAIT, |s| {
        s.state == ExecutorStatus::STATE_REJECTED && s.plan_id == 43
    });
    assert!(
        st.reason.starts_with("stopped (stop requested: test stop)"),
        "{}",
        st.reason
    );
    peer.status_until("stopped again", WAIT, |s| {
        s.state == ExecutorStatus::STATE_STOPPED
    });
    assert_eq!(joint(&peer.fresh_state(), "r_shoulder_pitch"), shoulder);

    // After a signed reset, the next plan starts from where it stopped.
    peer.publish_reset("test resumes");
    let st = peer.status_until("reset", WAIT, |s| s.state == ExecutorStatus::STATE_IDLE);
    assert_eq!(st.reason, "reset: test resumes");
    peer.publish_plan(&back);
    let st = peer.status_until("done", WAIT, |s| {
        s.state == ExecutorStatus::STATE_DONE && s.plan_id == 43
    });
    assert_eq!((st.plans_accepted, st.plans_completed), (2, 1));
    assert_eq!(joint(&peer.fresh_state(), "r_shoulder_pitch"), 0.2);
}
