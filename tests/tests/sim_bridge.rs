//! `sim_bridge` over real LCM in private network namespaces: `play` publishes MOCAP_SCENE at
//! its rate with every body of the scenario; a ROBOT_STATE (from `lcmtool pub`) with a hand
//! holding an object moves it with the palm (checked against `robots fk`), and releasing it
//! drops it onto the table; a robot state whose hand "holds" an unknown name or a fixed body
//! is applied without that hold, with a warning, and the scene goes on; garbage and truncated
//! packets on ROBOT_STATE (played by Debian's `lcm-logplayer`) are counted and survived, and
//! unsigned, wrongly keyed and replayed ones refused and counted; `replay` of a log sends its
//! MOCAP_SCENE events again, twice as fast with `--speed 2`, and keeps counting up when
//! looping. Every frame either sends is signed (checked by `lcmtool echo --verify`); without a
//! key neither starts.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use integration_tests::{
    built_bin, command_fails, command_ok, echo_ready, lines_of, run_ok, signed, wait_for_line,
    workspace_root, KillOnDrop, Netns, TEST_LCM_URL,
};
use lcm::Message;
use lcmtypes::grasp::{Body, MocapScene, Pose, RobotState};
use scene::Scene;
use serde_json::{json, Value};

type Lines = Receiver<String>;

/// The scenario of these tests: the shipped trash-can scene (`planner/scenes/trash_can.toml`)
/// without the cylinder, with the can and the box out of the way of the arm moves below.
fn trash_can_scenario() -> Scene {
    let mut scene = Scene::read(&workspace_root().join("planner/scenes/trash_can.toml")).unwrap();
    scene.bodies.retain(|b| b.name != "cylinder");
    for (name, position) in [
        ("box", [0.55, 0.30, 0.7]),
        ("trash_can", [0.55, -0.45, 0.7]),
    ] {
        let body = scene.bodies.iter_mut().find(|b| b.name == name).unwrap();
        body.position = position;
    }
    scene
}

/// (name, kind, model) of every body of [`trash_can_scenario`].
const BODIES: [(&str, i8, &str); 6] = [
    ("hrp2", Body::KIND_ROBOT_BASE, "hrp2"),
    ("table", Body::KIND_TABLE, "table"),
    ("object1", Body::KIND_TARGET_OBJECT, "object1"),
    ("object2", Body::KIND_TARGET_OBJECT, "object2"),
    ("box", Body::KIND_OBSTACLE, "obstacle_box_medium"),
    ("trash_can", Body::KIND_CONTAINER, "trash_can"),
];

/// Writes [`trash_can_scenario`] into `dir`.
fn scenario(dir: &Path) -> PathBuf {
    let p = dir.join("scenario.toml");
    trash_can_scenario().write(&p).unwrap();
    p
}

/// `lcmtool echo --verify CHANNEL` in the namespace, listening: its stdout lines, and the
/// process with its stderr lines (kept while it runs).
fn echo(ns: &Netns, channel: &str) -> (Lines, (KillOnDrop, Lines)) {
    let (child, out, err) = echo_ready(ns, channel, TEST_LCM_URL, &["--timeout", "40", "--verify"]);
    (out, (child, err))
}

/// `sim_bridge play` of the trash-can scenario in the namespace, ready: its stderr lines.
fn play(ns: &Netns, scenario: &Path, extra: &[&str]) -> (Lines, KillOnDrop) {
    let mut child = ns
        .command(built_bin("sim_bridge"))
        .arg("play")
        .arg(scenario)
        .args(["--lcm-url", TEST_LCM_URL])
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    let child = KillOnDrop(child);
    wait_for_line(&err, "sim_bridge: playing", Duration::from_secs(20)).unwrap();
    (err, child)
}

/// The next MOCAP_SCENE message printed by `lcmtool echo`, with its receive time (µs); every
/// frame is signed by the sim bridge with the test key (`lcmtool echo --verify` says "ok").
fn next_frame(out: &Lines, timeout: Duration) -> Option<(i64, Value)> {
    let end = Instant::now() + timeout;
    loop {
        let left = end.checked_duration_since(Instant::now())?;
        let line = out.recv_timeout(left).ok()?;
        let v: Value = serde_json::from_str(&line).unwrap();
        if v["channel"] == "MOCAP_SCENE" {
            assert_eq!(v["auth"], "ok", "a frame that does not verify: {v}");
            assert_eq!(v["msg"]["auth"]["sender"], "sim_bridge");
            return Some((v["utime"].as_i64().unwrap(), v["msg"].clone()));
        }
    }
}

/// Frames until one satisfies `pred` (which sees every frame); panics after `timeout`.
fn frame_where(out: &Lines, timeout: Duration, mut pred: impl FnMut(&Value) -> bool) -> Value {
    let end = Instant::now() + timeout;
    loop {
        let left = end.saturating_duration_since(Instant::now());
        let (_, f) = next_frame(out, left).expect("no frame satisfying the condition in time");
        if pred(&f) {
            return f;
        }
    }
}

fn body<'a>(frame: &'a Value, name: &str) -> &'a Value {
    frame["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["name"] == name)
        .unwrap_or_else(|| panic!("no body {name} in {frame}"))
}

fn arr<const N: usize>(v: &Value) -> [f64; N] {
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), N);
    std::array::from_fn(|i| a[i].as_f64().unwrap())
}

/// A rigid transform: position and quaternion (w, x, y, z).
type Tf = ([f64; 3], [f64; 4]);

fn pose_of(frame: &Value, name: &str) -> Tf {
    let p = &body(frame, name)["pose"];
    (arr(&p["position"]), arr(&p["orientation"]))
}

fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let r = qmul(
        qmul(q, [0.0, v[0], v[1], v[2]]),
        [q[0], -q[1], -q[2], -q[3]],
    );
    [r[1], r[2], r[3]]
}

fn compose(a: &Tf, b: &Tf) -> Tf {
    let r = rotate(a.1, b.0);
    (
        [a.0[0] + r[0], a.0[1] + r[1], a.0[2] + r[2]],
        qmul(a.1, b.1),
    )
}

fn inverse(a: &Tf) -> Tf {
    let q = [a.1[0], -a.1[1], -a.1[2], -a.1[3]];
    let p = rotate(q, a.0);
    ([-p[0], -p[1], -p[2]], q)
}

fn tf_close(a: &Tf, b: &Tf, tol: f64) -> bool {
    let dp = (0..3)
        .map(|i| (a.0[i] - b.0[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let dot: f64 = (0..4).map(|i| a.1[i] * b.1[i]).sum();
    dp < tol && 1.0 - dot.abs() < tol
}

/// The height of the lowest corner of object 1 (two boxes: the bar 0.05 × 0.20 × 0.04 m at
/// x = 0.075, the stem 0.15 × 0.05 × 0.04 m at x = −0.025, frame on the underside) at `pose`.
fn lowest_point(pose: &Tf) -> f64 {
    let mut corners = Vec::new();
    for (x0, x1, hy) in [(0.05, 0.1, 0.1), (-0.1, 0.05, 0.025)] {
        for x in [x0, x1] {
            for y in [-hy, hy] {
                for z in [0.0, 0.04] {
                    corners.push([x, y, z]);
                }
            }
        }
    }
    corners
        .iter()
        .map(|c| compose(pose, &(*c, [1.0, 0.0, 0.0, 0.0])).0[2])
        .fold(f64::INFINITY, f64::min)
}

/// The pose of HRP2's right-hand link (root frame) at `joints`, from `robots fk`.
fn r_hand_link(joints: &Value) -> Tf {
    let out = run_ok(
        built_bin("robots"),
        ["fk", "hrp2", "--joints", &joints.to_string()],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let l = &v["links"]["r_hand"];
    (arr(&l["position"]), arr(&l["quaternion"]))
}

/// A robot state of HRP2 as lcmtool's JSON, the right hand holding `held`, the left nothing.
fn state_json(joints: &Value, held: &str) -> String {
    hands_state_json(joints, [held, ""])
}

/// A robot state of HRP2 as lcmtool's JSON, the right and the left hand holding `held`.
fn hands_state_json(joints: &Value, held: [&str; 2]) -> String {
    let joints = joints.as_object().unwrap();
    let names: Vec<&String> = joints.keys().collect();
    let positions: Vec<f64> = joints.values().map(|v| v.as_f64().unwrap()).collect();
    json!({
        "robot": "hrp2",
        "base_pose": {"position": [0, 0, 0], "orientation": [1, 0, 0, 0]},
        "num_joints": names.len(),
        "joint_names": names,
        "positions": positions,
        "velocities": vec![0.0; names.len()],
        "num_hands": 2,
        "hand_names": ["right_hand", "left_hand"],
        "held_objects": held,
        "mode": 2,
    })
    .to_string()
}

/// Publishes a robot state (lcmtool's JSON) with `lcmtool pub`, which signs it with the test
/// key.
fn publish_state_json(ns: &Netns, state: String) {
    command_ok(
        ns.command(built_bin("lcmtool"))
            .args([
                "pub",
                "--lcm-url",
                TEST_LCM_URL,
                "ROBOT_STATE",
                "robot_state_t",
            ])
            .arg(state),
    );
}

fn publish_state(ns: &Netns, joints: &Value, held: &str) {
    publish_state_json(ns, state_json(joints, held));
}

/// The rate (frames per second) at which frames numbered `n` were stamped `t` (µs), for a
/// sender that sends frame n at its start time plus n periods, or later on a busy machine
/// (late frames go at once; far behind, frames are skipped): the slope between the most
/// punctual frame of the first quarter and that of the last quarter, punctual meaning with the
/// least `t - n·nominal_period_us`. A loaded machine delays frames but cannot send them early,
/// so the earliest frames of a quarter of a second or more show the sender's clock, and the
/// receiver's delays (which a rate from receive times would count) do not enter at all.
fn paced_rate(frames: &[(i64, i64)], nominal_period_us: f64) -> f64 {
    assert!(frames.len() >= 8, "{} frames", frames.len());
    let quarter = frames.len() / 4;
    let punctual = |part: &[(i64, i64)]| {
        *part
            .iter()
            .min_by(|a, b| {
                let lateness = |f: &(i64, i64)| f.1 as f64 - f.0 as f64 * nominal_period_us;
                lateness(a).total_cmp(&lateness(b))
            })
            .unwrap()
    };
    let (n0, t0) = punctual(&frames[..quarter]);
    let (n1, t1) = punctual(&frames[frames.len() - quarter..]);
    (n1 - n0) as f64 / ((t1 - t0) as f64 / 1e6)
}

#[test]
fn play_publishes_every_body_of_the_scenario_at_the_rate() {
    let ns = Netns::new("simplay").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (out, _echo) = echo(&ns, "MOCAP_SCENE");
    // 3 s at 100 Hz, then the summary.
    let (err, mut sim) = play(&ns, &scenario(dir.path()), &["--duration", "3"]);
    let status = sim.0.wait().unwrap();
    assert!(status.success(), "{status}");
    let lines: Vec<String> = err.iter().collect();
    let summary = lines
        .iter()
        .find(|l| l.contains("frames published"))
        .unwrap_or_else(|| panic!("no summary in {lines:?}"));
    // "sim_bridge: N frames published, D dropped, L skipped late, E publish errors; …"
    let count = |what: &str| -> u64 {
        let before = summary.split(what).next().unwrap();
        before
            .trim_end()
            .rsplit([' ', ','])
            .next()
            .unwrap()
            .parse()
            .unwrap_or_else(|e| panic!("{what} in {summary:?}: {e}"))
    };
    let (published, dropped, late) = (
        count(" frames published"),
        count(" dropped"),
        count(" skipped late"),
    );
    assert_eq!(dropped, 0, "no drops without --drop: {summary}");
    assert_eq!(count(" publish errors"), 0, "{summary}");
    // Every frame published arrives (loopback multicast, a reader that was listening).
    let mut frames = Vec::new();
    while let Some(f) = next_frame(&out, Duration::from_secs(2)) {
        frames.push(f);
        if frames.len() as u64 == published {
            break;
        }
    }
    assert_eq!(frames.len() as u64, published, "{summary}");
    // The frames are numbered from 0 up; the only numbers missing are those of the frames
    // the sim says it skipped because it was late (a loaded machine), none on an idle one.
    let seqs: Vec<i64> = frames
        .iter()
        .map(|f| f.1["seq"].as_i64().unwrap())
        .collect();
    assert_eq!(seqs[0], 0);
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");
    let missing: i64 = seqs.windows(2).map(|w| w[1] - w[0] - 1).sum();
    assert!(
        missing as u64 <= late,
        "{missing} frames missing: {summary}"
    );
    // 3 s at 100 Hz: frames 0 to 299, whatever was skipped (exactly 300 when none was).
    assert!(*seqs.last().unwrap() < 300, "{summary}");
    assert!(published + late >= 300, "{summary}");
    if late == 0 {
        assert_eq!(published, 300, "{summary}");
    }
    // The rate from the messages' own stamps (the sim's clock when it sent each frame) and
    // their numbers: 100 Hz. Receive times would also count the receiver's delays.
    let stamps: Vec<(i64, i64)> = frames
        .iter()
        .map(|f| (f.1["seq"].as_i64().unwrap(), f.1["utime"].as_i64().unwrap()))
        .collect();
    // On a machine so loaded that the sim skipped most frames, the few left say little
    // about its clock: the rate is then not judged (the other checks still are).
    if published >= 100 {
        let rate = paced_rate(&stamps, 10_000.0);
        eprintln!("play: {rate} Hz from the stamps, {late} frames skipped late");
        assert!((92.0..108.0).contains(&rate), "{rate} Hz ({summary})");
    } else {
        eprintln!("play: rate not judged, the machine is too loaded ({summary})");
    }
    assert!(
        stamps.windows(2).all(|w| w[1].1 >= w[0].1),
        "stamps go forward"
    );
    for (_, f) in &frames {
        assert_eq!(f["num_bodies"], BODIES.len());
        for (name, kind, model) in BODIES {
            assert_eq!(body(f, name)["kind"], kind);
            assert_eq!(body(f, name)["model"], model);
        }
        // No noise by default: the scenario's poses exactly.
        assert_eq!(
            pose_of(f, "trash_can"),
            ([0.55, -0.45, 0.7], [1.0, 0.0, 0.0, 0.0])
        );
    }
}

#[test]
fn a_held_object_follows_the_palm_and_falls_onto_the_table_when_released() {
    let ns = Netns::new("simhold").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (out, _echo) = echo(&ns, "MOCAP_SCENE");
    let (err, _sim) = play(&ns, &scenario(dir.path()), &[]);
    let first = next_frame(&out, Duration::from_secs(5)).unwrap().1;
    let object0 = pose_of(&first, "object1");

    // The right hand takes object 1 where it is (the sim does not check contact), then the
    // arm moves; object 1 keeps its pose relative to the hand.
    let qa = json!({"r_shoulder_pitch": -0.6, "r_elbow": -1.0});
    let qb = json!({"r_shoulder_pitch": -0.8, "r_elbow": -1.2});
    publish_state(&ns, &qa, "object1");
    wait_for_line(&err, "object1 taken by hand right", Duration::from_secs(5)).unwrap();
    let held = frame_where(&out, Duration::from_secs(2), |_| true);
    assert!(tf_close(&pose_of(&held, "object1"), &object0, 1e-9));

    publish_state(&ns, &qb, "object1");
    let (la, lb) = (r_hand_link(&qa), r_hand_link(&qb));
    let want = compose(&compose(&lb, &inverse(&la)), &object0);
    let moved = frame_where(&out, Duration::from_secs(5), |f| {
        !tf_close(&pose_of(f, "object1"), &object0, 1e-6)
    });
    let got = pose_of(&moved, "object1");
    assert!(tf_close(&got, &want, 1e-6), "{got:?} vs {want:?}");
    assert!(lowest_point(&got) > 0.8, "lifted above the table: {got:?}");
    // The others stay.
    assert_eq!(pose_of(&moved, "object2"), pose_of(&first, "object2"));

    // Released: it falls straight down (tilted as the hand held it) and comes to rest with
    // its lowest point on the table top (z = 0.70).
    publish_state(&ns, &qb, "");
    let mut heights = Vec::new();
    let landed = frame_where(&out, Duration::from_secs(5), |f| {
        let p = pose_of(f, "object1");
        heights.push(p.0[2]);
        (lowest_point(&p) - 0.70).abs() < 1e-3
    });
    let rest = pose_of(&landed, "object1");
    assert!((rest.0[0] - got.0[0]).abs() < 1e-9 && (rest.0[1] - got.0[1]).abs() < 1e-9);
    assert!(
        tf_close(&(got.0, rest.1), &got, 1e-9),
        "no rotation while falling"
    );
    assert!(
        heights.iter().filter(|z| **z < got.0[2] - 1e-6).count() >= 3,
        "it fell over several frames: {heights:?}"
    );
    wait_for_line(
        &err,
        "object1 came to rest on table",
        Duration::from_secs(5),
    )
    .unwrap();
    // And stays there.
    let later = frame_where(&out, Duration::from_secs(2), |_| true);
    assert_eq!(pose_of(&later, "object1"), rest);
}

#[test]
fn garbage_on_robot_state_is_counted_and_survived() {
    use auth::{Key, Security, Signer};
    let ns = Netns::new("simbad").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenario(dir.path());
    let (out, _echo) = echo(&ns, "MOCAP_SCENE");
    let (err, mut sim) = play(&ns, &scenario, &["--duration", "4"]);
    // Five bad packets: random bytes, an empty one, a truncated state, NaN joints, a hand the
    // robot does not have; then three refused: unsigned, signed with another key, and a
    // signed state sent twice (the copy is a replay). Signed now, played at once.
    let good = |joints: &[(&str, f64)], hand: &str, held: &str| RobotState {
        robot: "hrp2".into(),
        num_joints: joints.len() as i32,
        joint_names: joints.iter().map(|j| j.0.to_string()).collect(),
        positions: joints.iter().map(|j| j.1).collect(),
        velocities: vec![0.0; joints.len()],
        num_hands: 1,
        hand_names: vec![hand.into()],
        held_objects: vec![held.into()],
        base_pose: Pose {
            position: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        ..Default::default()
    };
    let full = signed(
        "ROBOT_STATE",
        &good(&[("r_elbow", -0.5)], "right_hand", "object2"),
    );
    let idle = good(&[("r_elbow", -0.3)], "right_hand", "");
    let mut forged = idle.clone();
    Signer::new(&Security::Keyed(Key::generate().unwrap()), "test")
        .sign("ROBOT_STATE", &mut forged);
    // Signed in the order they are sent: a counter below the last accepted is a replay.
    let mut packets: Vec<Vec<u8>> = vec![
        b"\xde\xad\xbe\xef not a robot state at all".to_vec(),
        Vec::new(),
        full[..full.len() / 2].to_vec(),
        signed(
            "ROBOT_STATE",
            &good(&[("r_elbow", f64::NAN)], "right_hand", "object2"),
        ),
        signed(
            "ROBOT_STATE",
            &good(&[("r_elbow", -0.5)], "tentacle", "object2"),
        ),
        idle.encode().unwrap(),
        forged.encode().unwrap(),
    ];
    let twice = signed("ROBOT_STATE", &idle);
    packets.extend([twice.clone(), twice]);
    let log = dir.path().join("garbage.lcmlog");
    let mut w = lcm::log::LogWriter::create(&log).unwrap();
    for (i, p) in packets.iter().enumerate() {
        w.write(1_000_000 + 10_000 * i as i64, "ROBOT_STATE", p)
            .unwrap();
    }
    w.finish().unwrap();
    // Debian's lcm-logplayer (liblcm-bin).
    command_ok(
        ns.command("/usr/bin/lcm-logplayer")
            .arg(format!("--lcm-url={TEST_LCM_URL}"))
            .arg(&log),
    );
    // Still running, still publishing, and a good state still works: object 2 is taken and
    // follows the arm.
    let object2 = pose_of(
        &next_frame(&out, Duration::from_secs(2)).unwrap().1,
        "object2",
    );
    publish_state(&ns, &json!({"r_elbow": -0.5}), "object2");
    let mut lines =
        wait_for_line(&err, "object2 taken by hand right", Duration::from_secs(3)).unwrap();
    publish_state(&ns, &json!({"r_elbow": -1.2}), "object2");
    frame_where(&out, Duration::from_secs(3), |f| {
        !tf_close(&pose_of(f, "object2"), &object2, 1e-6)
    });
    let status = sim.0.wait().unwrap();
    assert!(status.success(), "{status}");
    lines.extend(err.try_iter());
    let summary = lines
        .iter()
        .find(|l| l.contains("robot states applied"))
        .unwrap_or_else(|| panic!("no summary in {lines:?}"));
    assert!(
        summary.contains(
            "3 robot states applied, 5 bad, 3 refused (unsigned 1, bad tag 1, replayed 1, stale 0); 0 attaches refused"
        ),
        "{summary}"
    );
    assert!(lines.iter().any(|l| l.contains("non-finite")), "{lines:?}");
    assert!(
        lines.iter().any(|l| l.contains("unknown hand 'tentacle'")),
        "{lines:?}"
    );
    for needle in [
        "refused: ROBOT_STATE unsigned: it has no tag (1 refused as unsigned so far",
        "refused: ROBOT_STATE from test has a bad tag",
        "refused: ROBOT_STATE from test replayed: counter",
    ] {
        assert!(
            lines.iter().any(|l| l.contains(needle)),
            "{needle:?} not in {lines:#?}"
        );
    }
}

#[test]
fn attaches_of_unknown_or_fixed_bodies_are_refused_and_the_scene_goes_on() {
    let ns = Netns::new("simattach").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (out, _echo) = echo(&ns, "MOCAP_SCENE");
    let (err, mut sim) = play(&ns, &scenario(dir.path()), &["--duration", "6"]);
    let first = next_frame(&out, Duration::from_secs(5)).unwrap().1;
    let table = pose_of(&first, "table");
    let object2 = pose_of(&first, "object2");

    // The right hand "holds" ghost_object, which the scene does not have, while the left hand
    // takes object 2: the ghost is refused, the rest of the state applies.
    let left = |a: f64| json!({"l_shoulder_pitch": -0.6 - a, "l_elbow": -1.0 - a});
    publish_state_json(
        &ns,
        hands_state_json(&left(0.0), ["ghost_object", "object2"]),
    );
    let mut lines = wait_for_line(
        &err,
        "refusing the attach of 'ghost_object' to hand right: no such body",
        Duration::from_secs(5),
    )
    .unwrap();
    lines
        .extend(wait_for_line(&err, "object2 taken by hand left", Duration::from_secs(5)).unwrap());
    // The following states, still claiming the ghost, are applied: object 2 follows the left
    // arm (before, the bridge ignored every state while the ghost was "held").
    publish_state_json(
        &ns,
        hands_state_json(&left(0.2), ["ghost_object", "object2"]),
    );
    let moved = frame_where(&out, Duration::from_secs(5), |f| {
        !tf_close(&pose_of(f, "object2"), &object2, 1e-6)
    });
    assert_eq!(pose_of(&moved, "table"), table);

    // The right hand "holds" the table and moves: refused, and the table stays.
    let qa = json!({"r_shoulder_pitch": -0.6, "r_elbow": -1.0});
    let qb = json!({"r_shoulder_pitch": -0.8, "r_elbow": -1.2});
    publish_state(&ns, &qa, "table");
    lines.extend(
        wait_for_line(
            &err,
            "refusing the attach of 'table' to hand right: a table is fixed",
            Duration::from_secs(5),
        )
        .unwrap(),
    );
    publish_state(&ns, &qb, "table");
    // Frames keep coming, numbered up, with the table where it was.
    let mut seqs = Vec::new();
    for _ in 0..20 {
        let (_, f) = next_frame(&out, Duration::from_secs(2)).expect("frames keep coming");
        assert_eq!(pose_of(&f, "table"), table, "the table moved");
        seqs.push(f["seq"].as_i64().unwrap());
    }
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");
    // A target object is still taken and carried by that hand.
    let object1 = pose_of(&first, "object1");
    publish_state(&ns, &qa, "object1");
    lines.extend(
        wait_for_line(&err, "object1 taken by hand right", Duration::from_secs(5)).unwrap(),
    );
    publish_state(&ns, &qb, "object1");
    frame_where(&out, Duration::from_secs(5), |f| {
        !tf_close(&pose_of(f, "object1"), &object1, 1e-6)
    });
    let status = sim.0.wait().unwrap();
    assert!(status.success(), "{status}");
    lines.extend(err.try_iter());
    let summary = lines
        .iter()
        .find(|l| l.contains("robot states applied"))
        .unwrap_or_else(|| panic!("no summary in {lines:?}"));
    assert!(
        summary.contains("6 robot states applied, 0 bad, 0 refused")
            && summary.contains("; 2 attaches refused"),
        "{summary}"
    );
}

/// A log of `n` scene frames 20 ms apart (seq from 100), with other traffic between them.
fn scene_log(path: &Path, n: usize) {
    let mut w = lcm::log::LogWriter::create(path).unwrap();
    for i in 0..n {
        let t = 1_700_000_000_000_000 + 20_000 * i as i64;
        let frame = MocapScene {
            utime: t,
            seq: 100 + i as i64,
            num_bodies: 1,
            bodies: vec![Body {
                name: "object1".into(),
                kind: Body::KIND_TARGET_OBJECT,
                pose: Pose {
                    position: [0.4, 0.0, 0.7 + 0.001 * i as f64],
                    orientation: [1.0, 0.0, 0.0, 0.0],
                },
                model: "object1".into(),
            }],
            ..Default::default()
        };
        w.write(t, "MOCAP_SCENE", &frame.encode().unwrap()).unwrap();
        w.write(
            t + 5_000,
            "ROBOT_STATE",
            &RobotState::default().encode().unwrap(),
        )
        .unwrap();
    }
    w.finish().unwrap();
}

/// Runs `sim_bridge replay LOG ARGS` to its end; the frames seen and their receive times.
fn replay_frames(ns: &Netns, log: &Path, args: &[&str], n: usize) -> Vec<(i64, Value)> {
    let (out, _echo) = echo(ns, "MOCAP_SCENE|ROBOT_STATE");
    let mut child = ns
        .command(built_bin("sim_bridge"))
        .arg("replay")
        .arg(log)
        .args(["--lcm-url", TEST_LCM_URL])
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(child.stderr.take().unwrap());
    let mut child = KillOnDrop(child);
    wait_for_line(&err, "sim_bridge: replaying", Duration::from_secs(10)).unwrap();
    let mut frames = Vec::new();
    while frames.len() < n {
        let line = out
            .recv_timeout(Duration::from_secs(5))
            .expect("replayed frames");
        let v: Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["channel"], "MOCAP_SCENE", "only MOCAP_SCENE by default");
        frames.push((v["utime"].as_i64().unwrap(), v["msg"].clone()));
    }
    if !args.contains(&"--loop") {
        let st = child.0.wait().unwrap();
        assert!(st.success());
        wait_for_line(
            &err,
            &format!("replayed {n} events"),
            Duration::from_secs(2),
        )
        .unwrap();
    }
    frames
}

#[test]
fn replay_republishes_logged_frames_with_their_spacing_faster_with_speed_2() {
    let ns = Netns::new("simreplay").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("scene.lcmlog");
    scene_log(&log, 40);

    // 100 frames 20 ms apart (2 s): 50 Hz as logged, 100 Hz at speed 2.
    let long_log = dir.path().join("long.lcmlog");
    scene_log(&long_log, 100);
    for (args, period_us) in [(&[][..], 20_000.0), (&["--speed", "2"][..], 10_000.0)] {
        let frames = replay_frames(&ns, &long_log, args, 100);
        for (i, (_, f)) in frames.iter().enumerate() {
            assert_eq!(f["seq"], 100 + i as i64);
            let z = pose_of(f, "object1").0[2];
            assert!((z - (0.7 + 0.001 * i as f64)).abs() < 1e-12);
            // Restamped with the time it was sent.
            assert!(f["utime"].as_i64().unwrap() > 1_700_000_000_000_000 + 10_000_000);
        }
        // The spacing from the messages' own stamps (the replayer's clock when it sent
        // each), not from receive times.
        let stamps: Vec<(i64, i64)> = frames
            .iter()
            .map(|(_, f)| (f["seq"].as_i64().unwrap(), f["utime"].as_i64().unwrap()))
            .collect();
        let rate = paced_rate(&stamps, period_us);
        let want = 1e6 / period_us;
        eprintln!("replay {args:?}: {rate} Hz from the stamps (logged: {want} Hz)");
        assert!(
            (rate - want).abs() < 0.05 * want,
            "{args:?}: {rate} Hz, not {want}"
        );
    }

    // Looping: it starts again, and the sequence numbers keep counting up.
    let frames = replay_frames(&ns, &log, &["--speed", "4", "--loop"], 100);
    let seqs: Vec<i64> = frames
        .iter()
        .map(|f| f.1["seq"].as_i64().unwrap())
        .collect();
    assert_eq!(seqs, (100..200).collect::<Vec<_>>());
    assert_eq!(
        pose_of(&frames[40].1, "object1"),
        pose_of(&frames[0].1, "object1")
    );
}

#[test]
fn play_and_replay_reject_bad_arguments() {
    let fails = |args: &[&str], needle: &str| {
        let err = command_fails(
            std::process::Command::new(built_bin("sim_bridge"))
                .args(args)
                .env_remove(auth::KEY_ENV),
        )
        .stderr;
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    let dir = tempfile::tempdir().unwrap();
    let scene = scenario(dir.path());
    let s = scene.to_str().unwrap();
    fails(&["play", "/nonexistent.toml"], "/nonexistent.toml");
    fails(&["play", s, "--rate", "0"], "--rate");
    fails(&["play", s, "--drop", "1.5"], "drop probability");
    fails(&["play", s, "--noise=-1"], "noise");
    fails(&["replay", "/nonexistent.lcmlog"], "/nonexistent.lcmlog");
    let log = dir.path().join("scene.lcmlog");
    scene_log(&log, 2);
    let l = log.to_str().unwrap();
    fails(&["replay", l, "--speed", "0"], "speed");
    fails(&["replay", l, "--channel", "NOPE"], "no events on NOPE");
    // Without a key, and without --insecure, neither starts.
    let no_key = "sim_bridge: no key: give --key-file FILE, set GRASP_STACK_KEY_FILE=FILE, or run with --insecure";
    fails(&["play", s, "--lcm-url", "memq://"], no_key);
    fails(&["replay", l, "--lcm-url", "memq://"], no_key);
    fails(
        &["play", s, "--auth-window", "0", "--insecure"],
        "--auth-window",
    );
}

#[test]
fn insecure_play_says_so_and_sends_unsigned_frames() {
    let ns = Netns::new("siminsec").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (child, out, _err) = echo_ready(
        &ns,
        "MOCAP_SCENE",
        TEST_LCM_URL,
        &["--verify", "--count", "3"],
    );
    let _echo = child;
    let mut sim = ns
        .command(built_bin("sim_bridge"))
        .arg("play")
        .arg(scenario(dir.path()))
        .args(["--lcm-url", TEST_LCM_URL, "--insecure", "--duration", "1"])
        .env_remove(auth::KEY_ENV)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = lines_of(sim.stderr.take().unwrap());
    let mut sim = KillOnDrop(sim);
    let before = wait_for_line(&err, "sim_bridge: playing", Duration::from_secs(20)).unwrap();
    assert!(
        before
            .iter()
            .any(|l| l.contains("WARN") && l.contains("running without a key (--insecure)")),
        "{before:?}"
    );
    for _ in 0..3 {
        let line = out.recv_timeout(Duration::from_secs(5)).expect("frames");
        let v: Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["auth"], "MOCAP_SCENE unsigned: it has no tag", "{v}");
    }
    assert!(sim.0.wait().unwrap().success());
}
