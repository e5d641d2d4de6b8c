//! Large messages over udpm in a private network namespace: a `grasp.plan_t` of about 600 KB
//! (a dozen UDP datagrams), published 20 times at 100 Hz (the scene's rate: 60 MB/s) by one
//! process, arrives 20 times intact in another, and the receiving socket has the receive
//! buffer `lcm::Lcm::new` asks for by default (docs/stack.md, "Receive buffers"). With the
//! kernel's default buffer (208 KiB) only a few of the 20 arrive (1 to 6 in our runs).
//!
//! The test runs this test binary twice inside the namespace (the `peer_*` tests, ignored in a
//! normal run and run only with `LARGE_MESSAGES_PEER` set): a receiver, started first, and a
//! publisher.

use std::process::Stdio;
use std::time::{Duration, Instant};

use integration_tests::{command_ok, lines_of, wait_for_line, KillOnDrop, Netns, TEST_LCM_URL};
use lcm::Message;
use lcmtypes::grasp::{JointTrajectory, Plan, PlanStep};

const PEER_ENV: &str = "LARGE_MESSAGES_PEER";
const CHANNEL: &str = "LARGE_PLAN";
const COUNT: i64 = 20;
/// The publishing period: 100 Hz, the rate of the scene frames.
const PERIOD: Duration = Duration::from_millis(10);
/// The smallest encoded size of the plans sent.
const MIN_SIZE: usize = 600_000;
/// What `Lcm::new` asks for on a udpm URL without `recv_buf_size` (lcm/src/transport.rs).
const DEFAULT_RECV_BUF_SIZE: u64 = 4 * 1024 * 1024;

/// The 18 joints of hrp2, as the executor names them (only their number matters here).
const JOINTS: [&str; 18] = [
    "chest_yaw",
    "chest_pitch",
    "neck_yaw",
    "neck_pitch",
    "r_shoulder_pitch",
    "r_shoulder_roll",
    "r_shoulder_yaw",
    "r_elbow",
    "r_wrist_yaw",
    "r_wrist_pitch",
    "r_hand_joint",
    "l_shoulder_pitch",
    "l_shoulder_roll",
    "l_shoulder_yaw",
    "l_elbow",
    "l_wrist_yaw",
    "l_wrist_pitch",
    "l_hand_joint",
];

/// Plan `id`: 20 trajectory steps of 200 points of the 18 joints, every value different (so
/// that a fragment put in the wrong place cannot go unnoticed): about 610 KB encoded.
fn big_plan(id: i64) -> Plan {
    let points = 200;
    let steps: Vec<PlanStep> = (0..20)
        .map(|s| PlanStep {
            step: PlanStep::STEP_TRAJECTORY,
            label: format!("segment {s}"),
            trajectory: JointTrajectory {
                num_joints: JOINTS.len() as i32,
                joint_names: JOINTS.iter().map(|j| j.to_string()).collect(),
                num_points: points as i32,
                times: (0..points).map(|k| k as f64 * 0.01).collect(),
                positions: (0..points)
                    .map(|k| {
                        (0..JOINTS.len())
                            .map(|j| {
                                let x = (id * 1_000_000 + s * 10_000 + k * 100 + j as i64) as f64;
                                (x * 1e-3).sin()
                            })
                            .collect()
                    })
                    .collect(),
            },
            ..Default::default()
        })
        .collect();
    Plan {
        utime: 1_000 + id,
        plan_id: id,
        task_id: 100 + id,
        num_steps: steps.len() as i32,
        steps,
        ..Default::default()
    }
}

fn peer_command(ns: &Netns, name: &str) -> std::process::Command {
    let mut cmd = ns.command(std::env::current_exe().unwrap());
    cmd.args([
        name,
        "--exact",
        "--ignored",
        "--nocapture",
        "--test-threads",
        "1",
    ])
    .env(PEER_ENV, "1");
    cmd
}

/// The receive buffers (`skmem` `rb`, bytes as the kernel counts them) of the UDP sockets bound
/// to port 7667 in `ns`, from `ss`.
fn receive_buffers(ns: &Netns) -> Vec<u64> {
    let out = command_ok(ns.command("ss").args(["-uamn"])).stdout;
    let mut rbs = Vec::new();
    let mut lines = out.lines();
    while let Some(line) = lines.next() {
        if !line.contains(":7667") {
            continue;
        }
        let Some(mem) = lines.next() else { break };
        if let Some(rb) = mem
            .split(['(', ',', ')'])
            .find_map(|f| f.trim().strip_prefix("rb"))
        {
            rbs.push(rb.parse().unwrap_or_else(|e| panic!("rb in {mem:?}: {e}")));
        }
    }
    rbs
}

fn rmem_max() -> u64 {
    std::fs::read_to_string("/proc/sys/net/core/rmem_max")
        .expect("/proc/sys/net/core/rmem_max")
        .trim()
        .parse()
        .expect("a number in rmem_max")
}

#[test]
fn a_600_kb_plan_sent_20_times_at_100_hz_arrives_20_times_intact() {
    let size = big_plan(1).encode().unwrap().len();
    assert!(size >= MIN_SIZE, "the plan is only {size} bytes");
    let ns = Netns::new("large").unwrap();

    let mut receiver = peer_command(&ns, "peer_receive_large_plans")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = lines_of(receiver.stdout.take().unwrap());
    let err = lines_of(receiver.stderr.take().unwrap());
    let mut receiver = KillOnDrop(receiver);
    wait_for_line(&out, "receiver: listening", Duration::from_secs(20)).unwrap();

    // The receiving socket has the default buffer: 4 MiB asked for, capped at rmem_max, and
    // doubled by the kernel.
    let max = rmem_max();
    let expected = 2 * DEFAULT_RECV_BUF_SIZE.min(max);
    assert_eq!(
        receive_buffers(&ns),
        [expected],
        "the receiver's socket on port 7667 (net.core.rmem_max = {max})"
    );

    let publisher = command_ok(&mut peer_command(&ns, "peer_publish_large_plans"));
    assert!(
        publisher.stdout.contains("1 passed"),
        "the publisher did not run: {}",
        publisher.stdout
    );

    let end = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(status) = receiver.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < end, "the receiver did not end");
        std::thread::sleep(Duration::from_millis(50));
    };
    let stdout: Vec<String> = out.try_iter().collect();
    let stderr: Vec<String> = err.try_iter().collect();
    assert!(
        status.success() && stdout.iter().any(|l| l.contains("1 passed")),
        "the receiver failed ({status}); net.core.rmem_max is {max} (docs/stack.md says how to \
         raise it):\n--- stdout\n{}\n--- stderr\n{}",
        stdout.join("\n"),
        stderr.join("\n")
    );
    let line = stdout
        .iter()
        .find(|l| l.starts_with("received"))
        .expect("the receiver's count");
    eprintln!("{line}");
}

// ---------------------------------------------------------------------------------------------
// The peers, run inside the namespace.

fn is_peer() -> bool {
    std::env::var_os(PEER_ENV).is_some()
}

#[test]
#[ignore = "the receiving peer of a_600_kb_plan_sent_20_times_at_100_hz_arrives_20_times_intact"]
fn peer_receive_large_plans() {
    if !is_peer() {
        return;
    }
    let lcm = lcm::Lcm::new(Some(TEST_LCM_URL)).unwrap();
    let plans = lcm.subscribe::<Plan>(CHANNEL).unwrap();
    let _handler = lcm.spawn_handler(Duration::from_millis(20));
    println!("receiver: listening");
    let mut ids = Vec::new();
    let end = Instant::now() + Duration::from_secs(30);
    while ids.len() < COUNT as usize {
        let left = end.saturating_duration_since(Instant::now());
        match plans.receiver().recv_timeout(left) {
            Ok(Ok(r)) => {
                let id = r.msg.plan_id;
                assert!(
                    r.msg == big_plan(id),
                    "plan {id} arrived with other contents"
                );
                ids.push(id);
            }
            Ok(Err(e)) => panic!("a message that does not decode: {e}"),
            Err(_) => panic!(
                "{} of {COUNT} plans received within 30 s: {ids:?}",
                ids.len()
            ),
        }
    }
    ids.sort();
    assert_eq!(ids, (1..=COUNT).collect::<Vec<_>>());
    println!("received {COUNT} of {COUNT} plans intact");
}

#[test]
#[ignore = "the publishing peer of a_600_kb_plan_sent_20_times_at_100_hz_arrives_20_times_intact"]
fn peer_publish_large_plans() {
    if !is_peer() {
        return;
    }
    let lcm = lcm::Lcm::new(Some(TEST_LCM_URL)).unwrap();
    // Encoded first, so that they leave on time.
    let encoded: Vec<Vec<u8>> = (1..=COUNT)
        .map(|id| big_plan(id).encode().unwrap())
        .collect();
    let t0 = Instant::now();
    for (i, data) in encoded.iter().enumerate() {
        let at = t0 + PERIOD * i as u32;
        std::thread::sleep(at.saturating_duration_since(Instant::now()));
        lcm.publish_raw(CHANNEL, data).unwrap();
    }
    println!(
        "published {COUNT} plans of {} bytes in {:?}",
        encoded[0].len(),
        t0.elapsed()
    );
}
