//! The cost of authentication per message: `Signer::sign` and `Verifier::check` (each encodes
//! the message once and runs HMAC-SHA256 over it) for a ROBOT_STATE, a MOCAP_SCENE of the
//! trash-can demo's size (10 bodies) and a PLAN of about 300 KB. Median of many runs, in µs.
//!
//! ```text
//! cargo run --release -p auth --example hmac_cost
//! ```
//!
//! Plain prints; nothing is asserted.

use std::time::{Duration, Instant};

use auth::{Key, Security, Signed, Signer, Verifier, DEFAULT_WINDOW};
use lcmtypes::grasp::{Body, JointTrajectory, MocapScene, Plan, PlanStep, Pose, RobotState};

const JOINTS: usize = 14;

fn joint_names() -> Vec<String> {
    (0..JOINTS).map(|i| format!("arm_joint_{i}")).collect()
}

fn robot_state() -> RobotState {
    RobotState {
        utime: 1,
        robot: "dual_arm".into(),
        num_joints: JOINTS as i32,
        joint_names: joint_names(),
        positions: vec![0.1; JOINTS],
        velocities: vec![0.0; JOINTS],
        num_hands: 2,
        hand_names: vec!["left".into(), "right".into()],
        held_objects: vec![String::new(), "can".into()],
        ..Default::default()
    }
}

fn scene() -> MocapScene {
    let bodies: Vec<Body> = (0..10)
        .map(|i| Body {
            name: format!("body_{i}"),
            kind: Body::KIND_OBSTACLE,
            pose: Pose {
                position: [0.1 * f64::from(i), 0.2, 0.3],
                orientation: [1.0, 0.0, 0.0, 0.0],
            },
            model: "package://assets/models/trash_can.obj".into(),
        })
        .collect();
    MocapScene {
        utime: 1,
        seq: 1,
        num_bodies: bodies.len() as i32,
        bodies,
        ..Default::default()
    }
}

/// A plan of `steps` trajectory steps, `points` points each, of [`JOINTS`] joints.
fn plan(steps: usize, points: usize) -> Plan {
    let step = PlanStep {
        step: PlanStep::STEP_TRAJECTORY,
        label: "move".into(),
        trajectory: JointTrajectory {
            num_joints: JOINTS as i32,
            joint_names: joint_names(),
            num_points: points as i32,
            times: (0..points).map(|i| i as f64 * 0.01).collect(),
            positions: vec![vec![0.25; JOINTS]; points],
        },
        ..Default::default()
    };
    Plan {
        utime: 1,
        plan_id: 1,
        task_id: 1,
        num_steps: steps as i32,
        steps: vec![step; steps],
        ..Default::default()
    }
}

fn median_us(mut samples: Vec<Duration>) -> f64 {
    samples.sort();
    samples[samples.len() / 2].as_secs_f64() * 1e6
}

fn measure<M: Signed>(name: &str, channel: &str, msg: &M, runs: usize) {
    let security = Security::Keyed(Key::generate().expect("a key from /dev/urandom"));
    let mut signer = Signer::new(&security, "bench");
    let size = msg.encode().expect("encodes").len();

    let mut encode = Vec::with_capacity(runs);
    let mut sign = Vec::with_capacity(runs);
    let mut verify = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        std::hint::black_box(msg.encode().expect("encodes"));
        encode.push(t.elapsed());

        let mut m = msg.clone();
        let t = Instant::now();
        signer.sign(channel, &mut m);
        sign.push(t.elapsed());

        // A fresh verifier each time, so that every check is an acceptance.
        let mut verifier = Verifier::new(&security, DEFAULT_WINDOW);
        let now = lcm::utime_now();
        let t = Instant::now();
        let r = verifier.check(channel, &m, now);
        verify.push(t.elapsed());
        assert!(r.is_ok(), "{r:?}");
    }
    println!(
        "{name:<24} {size:>9} B   encode {:>9.1} µs   sign {:>9.1} µs   verify {:>9.1} µs",
        median_us(encode),
        median_us(sign),
        median_us(verify)
    );
}

fn main() {
    println!(
        "HMAC-SHA256 cost per message (median of many runs; sign and verify each include one encode){}",
        if cfg!(debug_assertions) {
            " -- a debug build: run with --release for real figures"
        } else {
            ""
        }
    );
    measure("ROBOT_STATE", "ROBOT_STATE", &robot_state(), 20_000);
    measure("MOCAP_SCENE (10 bodies)", "MOCAP_SCENE", &scene(), 20_000);
    // 10 steps of 250 points of 14 joints: about 300 KB.
    measure("PLAN (~300 KB)", "PLAN", &plan(10, 250), 300);
}
