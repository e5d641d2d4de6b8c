// TEMPORARY (removed before the end): records frames and events for a fixed sequence of
// robot states, to compare before/after the FollowedObject change.
use std::fmt::Write;

use sim_bridge::mocap::{Mocap, MocapOptions, RobotStateInput, World, WorldOptions, FallModel};

fn state(k: usize, hands: &[(&str, &str)]) -> RobotStateInput {
    let k = k as f64;
    let joints = [
        ("r_elbow", -0.6 - 0.005 * k),
        ("r_shoulder_pitch", -0.002 * k),
        ("r_wrist_yaw", 0.004 * k),
        ("chest_yaw", 0.001 * k),
        ("l_elbow", -0.5 - 0.003 * k),
        ("l_shoulder_pitch", -0.003 * k),
    ];
    RobotStateInput {
        robot: "hrp2".into(),
        joint_names: joints.iter().map(|j| j.0.to_string()).collect(),
        positions: joints.iter().map(|j| j.1).collect(),
        hand_names: hands.iter().map(|h| h.0.to_string()).collect(),
        held_objects: hands.iter().map(|h| h.1.to_string()).collect(),
    }
}

fn run(fall: FallModel) -> String {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/scenes");
    let mut w = World::from_scene_file(
        &scenes.join("trash_can.toml"),
        WorldOptions { fall, ..Default::default() },
    )
    .unwrap();
    let noisy = Mocap::new(MocapOptions { noise_std: 0.001, drop_probability: 0.1, seed: 5 }).unwrap();
    let exact = Mocap::new(MocapOptions::default()).unwrap();
    let mut out = String::new();
    for k in 0..320 {
        let hands: Vec<(&str, &str)> = match k {
            0..=19 => vec![],
            20..=59 => vec![("right", "object1")],
            60..=79 => vec![("right", "object1"), ("left", "object1")],
            80..=99 => vec![("right", ""), ("left_hand", "object1")],
            100..=109 => vec![("left", "object1"), ("right", "object2")],
            110..=119 => vec![("right", "object1"), ("left", "")],
            120..=129 => vec![("left", "object1"), ("right_hand", "object1")],
            130..=139 => vec![("left", "object1")],
            140 => vec![("left", ""), ("right", "")],
            141..=150 => vec![("right", "object1")],
            151..=199 => vec![("right", ""), ("left", "")],
            200..=209 => vec![("left", "object2"), ("right", "object1")],
            210..=219 => vec![("left", "object2"), ("right", "object2")],
            220..=229 => vec![("right", "object2"), ("left", "object2"), ("right", "box")],
            230..=239 => vec![("left", "object2")],
            240..=249 => vec![("right", "object2"), ("left", "")],
            250 => vec![("tentacle", "object2")],
            _ => vec![("right", ""), ("left", "")],
        };
        if k == 215 {
            writeln!(out, "drop {:?}", w.drop_body("object2")).unwrap();
        }
        if k == 216 {
            writeln!(out, "drop {:?}", w.drop_body("box")).unwrap();
        }
        if k == 205 {
            writeln!(out, "set {:?}", w.set_pose("object1", robots::Pose::translation(0.1, 0.2, 0.9))).unwrap();
            writeln!(out, "set {:?}", w.set_pose("cylinder", robots::Pose::translation(0.5, 0.3, 0.9))).unwrap();
        }
        let e = w.apply_robot_state(&state(k, &hands));
        writeln!(out, "{k} apply {e:?}").unwrap();
        let e = w.step(0.01);
        writeln!(out, "{k} step {e:?} falling {}", w.is_falling()).unwrap();
        for m in [&noisy, &exact] {
            match m.capture(&w, k as u64) {
                None => writeln!(out, "{k} dropped").unwrap(),
                Some(f) => {
                    for b in &f.bodies {
                        let t = b.pose.translation.vector;
                        let q = b.pose.rotation.quaternion();
                        writeln!(out, "{k} {} {:?} {:?} {:?} {:?} {:?} {:?} {:?}", b.name, t.x, t.y, t.z, q.w, q.i, q.j, q.k).unwrap();
                    }
                }
            }
        }
    }
    out
}

#[test]
fn record() {
    let mut all = run(FallModel::default());
    all.push_str(&run(FallModel::Instant));
    let path = std::env::var("GOLDEN_OUT").unwrap_or_else(|_| "/tmp/golden_frames.txt".into());
    std::fs::write(path, all).unwrap();
}
