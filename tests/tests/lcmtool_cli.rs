//! `lcmtool` at a terminal: what it prints, and clear errors with a non-zero exit on bad input.

use std::io::Write;
use std::process::{Command, Stdio};

use integration_tests::{built_bin, command_fails, command_ok, expect_failure, run_ok, Ran};
use lcm::Message;

/// `lcmtool ARGS…`, which must succeed: its stdout.
fn lcmtool(args: &[&str]) -> String {
    run_ok(built_bin("lcmtool"), args)
}

/// `lcmtool ARGS…`, which must fail with `needle` in its stderr: what it printed.
fn fails_with(args: &[&str], needle: &str) -> Ran {
    says(
        command_fails(Command::new(built_bin("lcmtool")).args(args)),
        needle,
    )
}

/// The failed command's stderr contains `needle`.
fn says(ran: Ran, needle: &str) -> Ran {
    assert!(
        ran.stderr.contains(needle),
        "stderr lacks {needle:?}: {}",
        ran.stderr
    );
    ran
}

#[test]
fn types_lists_every_type_with_its_fingerprint() {
    let text = lcmtool(&["types"]);
    assert_eq!(text.lines().count(), lcmtypes::ALL_TYPES.len());
    for t in lcmtypes::ALL_TYPES {
        assert!(text.contains(&format!("{} ", t.name)), "{}", t.name);
        assert!(
            text.contains(&format!("{:#018x}", t.fingerprint)),
            "{}",
            t.name
        );
    }
    let json = lcmtool(&["types", "--json"]);
    let first: serde_json::Value = serde_json::from_str(json.lines().next().unwrap()).unwrap();
    assert!(first["fingerprint"].as_str().unwrap().starts_with("0x"));
}

#[test]
fn pub_rejects_bad_input_before_sending_anything() {
    fails_with(
        &["pub", "PLAN", "grasp.nope_t", "{}"],
        "unknown type \"grasp.nope_t\"",
    );
    fails_with(&["pub", "PLAN", "plan_t", "{not json"], "invalid JSON");
    fails_with(
        &["pub", "PLAN", "plan_t", "{\"plan_idd\": 1}"],
        "unknown field `plan_idd`",
    );
    fails_with(
        &["pub", "PLAN", "plan_t", "{\"plan_id\": \"x\"}"],
        "invalid type",
    );
    fails_with(
        &["pub", "PLAN", "plan_t", "{\"num_steps\": 2}"],
        "steps: has 0 elements but its size member says 2",
    );
    fails_with(
        &["pub", "PLAN", "plan_t", "{\"num_steps\": -1}"],
        "invalid length -1",
    );
    fails_with(
        &["pub", "POSE", "pose_t", "{\"position\": [1, 2]}"],
        "invalid length 2",
    );
    fails_with(
        &["pub", "P", "plan_t", "@/nonexistent/msg.json"],
        "/nonexistent/msg.json",
    );
}

#[test]
fn log2json_reports_missing_and_corrupt_logs() {
    fails_with(&["log2json", "/nonexistent.lcmlog"], "/nonexistent.lcmlog");
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.lcmlog");
    let mut w = lcm::log::LogWriter::create(&log).unwrap();
    let pose = lcmtypes::grasp::Pose::default().encode().unwrap();
    w.write(1, "POSE", &pose).unwrap();
    w.write(2, "POSE", &pose).unwrap();
    w.finish().unwrap();
    let mut bytes = std::fs::read(&log).unwrap();
    bytes.truncate(bytes.len() - 3);
    std::fs::write(&log, &bytes).unwrap();
    // The complete event is printed, then the error, with its offset.
    let out = fails_with(&["log2json", log.to_str().unwrap()], "truncated event");
    assert_eq!(out.stdout.lines().count(), 1);
    let garbage = dir.path().join("g.lcmlog");
    std::fs::write(&garbage, b"this is not an LCM log at all, not even close").unwrap();
    fails_with(&["log2json", garbage.to_str().unwrap()], "bad sync word");
}

#[test]
fn json2log_names_the_bad_line() {
    let dir = tempfile::tempdir().unwrap();
    let out_log = dir.path().join("o.lcmlog");
    for (input, needle) in [
        (
            "{\"channel\":\"A\",\"utime\":1,\"type\":\"pose_t\",\"msg\":{}}\nnot json\n",
            "line 2: invalid JSON",
        ),
        (
            "{\"utime\":1,\"data_hex\":\"00\"}\n",
            "line 1: missing \"channel\"",
        ),
        (
            "{\"channel\":\"A\",\"utime\":1,\"data_hex\":\"0g\"}\n",
            "not hex",
        ),
        (
            "{\"channel\":\"A\",\"utime\":1,\"type\":\"zz_t\",\"msg\":{}}\n",
            "unknown type",
        ),
    ] {
        says(
            expect_failure(
                &format!("lcmtool json2log of {input:?}"),
                run_json2log(input, &out_log),
            ),
            needle,
        );
    }
}

/// `lcmtool json2log - OUT` fed `input` on stdin, run to its end.
fn run_json2log(input: &str, out: &std::path::Path) -> std::process::Output {
    let mut child = Command::new(built_bin("lcmtool"))
        .args(["json2log", "-"])
        .arg(out)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// `lcmtool json2log - OUT` fed `input`, which must succeed.
fn json2log(input: &str, out: &std::path::Path) {
    integration_tests::expect_success(
        &format!("lcmtool json2log of {input:?}"),
        run_json2log(input, out),
    );
}

#[test]
fn log_to_json_to_log_is_byte_identical_event_numbers_included() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.lcmlog");
    // Events of known types, of a type nobody knows, and one that does not decode.
    let pose = lcmtypes::grasp::Pose {
        position: [0.25, -1.5, 3.0],
        orientation: [0.0, 0.0, 1.0, 0.0],
    }
    .encode()
    .unwrap();
    let stop = lcmtypes::grasp::StopRequest {
        utime: 77,
        reason: "halt".into(),
    }
    .encode()
    .unwrap();
    let mut w = lcm::log::LogWriter::create(&log).unwrap();
    w.write(1_000, "POSE", &pose).unwrap();
    w.write(2_000, "STOP", &stop).unwrap();
    w.write(
        2_500,
        "MYSTERY",
        b"\x01\x23\x45\x67\x89\xab\xcd\xef\x00\x42",
    )
    .unwrap();
    w.write(3_000, "POSE", &pose[..20]).unwrap();
    w.write(4_000, "POSE", &pose).unwrap();
    w.finish().unwrap();
    let original = std::fs::read(&log).unwrap();

    // The whole log: the same bytes back.
    let json = lcmtool(&["log2json", log.to_str().unwrap()]);
    let back = dir.path().join("back.lcmlog");
    json2log(&json, &back);
    assert_eq!(std::fs::read(&back).unwrap(), original);

    // Only the POSE events (numbers 0, 3, 4): they keep their numbers, not 0, 1, 2; and their
    // JSON round-trips exactly, event numbers included.
    let poses = lcmtool(&["log2json", log.to_str().unwrap(), "--channel", "POSE"]);
    let numbers = |text: &str| -> Vec<i64> {
        text.lines()
            .map(|l| {
                serde_json::from_str::<serde_json::Value>(l).unwrap()["event"]
                    .as_i64()
                    .unwrap()
            })
            .collect()
    };
    assert_eq!(numbers(&poses), [0, 3, 4]);
    let part = dir.path().join("part.lcmlog");
    json2log(&poses, &part);
    let again = lcmtool(&["log2json", part.to_str().unwrap()]);
    assert_eq!(again, poses);
    let part2 = dir.path().join("part2.lcmlog");
    json2log(&again, &part2);
    assert_eq!(
        std::fs::read(&part2).unwrap(),
        std::fs::read(&part).unwrap()
    );

    // Lines without a number (as `echo` prints them) are numbered after the previous event.
    let mixed = "{\"channel\":\"A\",\"utime\":1,\"data_hex\":\"00\"}\n\
                 {\"event\":7,\"channel\":\"A\",\"utime\":2,\"data_hex\":\"01\"}\n\
                 {\"channel\":\"A\",\"utime\":3,\"data_hex\":\"02\"}\n";
    let m = dir.path().join("mixed.lcmlog");
    json2log(mixed, &m);
    assert_eq!(
        numbers(&lcmtool(&["log2json", m.to_str().unwrap()])),
        [0, 7, 8]
    );

    // A number that is not one is an error naming the line.
    let mut child = Command::new(built_bin("lcmtool"))
        .args(["json2log", "-"])
        .arg(dir.path().join("bad.lcmlog"))
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"{\"event\":-2,\"channel\":\"A\",\"utime\":1,\"data_hex\":\"00\"}\n")
        .unwrap();
    says(
        expect_failure("lcmtool json2log", child.wait_with_output().unwrap()),
        "line 1: \"event\" must be a non-negative integer",
    );
}

/// Doubles that a float parser without exact rounding gets wrong by one unit in the last place
/// (0.1 + 0.2, 1/3, a demo's joint values), the extremes, and the extreme integers: through
/// `log2json | json2log` the log comes back byte for byte. (Non-finite numbers, and every
/// type of the contract: `every_type_and_every_awkward_number_round_trips_exactly`.)
#[test]
fn awkward_numbers_round_trip_through_json_exactly() {
    let doubles = [
        0.1 + 0.2,
        1.0 / 3.0,
        -0.6283185307179586,
        2.220446049250313e-16,
        5e-324,
        f64::MIN_POSITIVE,
        f64::MAX,
        f64::MIN,
        -0.0,
        std::f64::consts::FRAC_PI_4 * 1.1,
        1.7976931348623155e308,
        123456789.12345679,
    ];
    let names: Vec<String> = (0..doubles.len()).map(|k| format!("joint_{k}")).collect();
    let state = lcmtypes::grasp::RobotState {
        utime: i64::MAX,
        robot: "hrp2".into(),
        num_joints: doubles.len() as i32,
        joint_names: names.clone(),
        positions: doubles.to_vec(),
        velocities: doubles.iter().rev().copied().collect(),
        plan_id: i64::MIN,
        task_id: -1,
        step_index: i32::MIN,
        mode: i8::MIN,
        ..Default::default()
    };
    let status = lcmtypes::grasp::PlannerStatus {
        utime: i64::MIN,
        progress: 0.1f32 + 0.2f32,
        last_rank_ms: 1.0 / 3.0,
        last_plan_ms: 5e-324,
        grasps_tested: i32::MAX,
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("awkward.lcmlog");
    let mut w = lcm::log::LogWriter::create(&log).unwrap();
    w.write(1, "ROBOT_STATE", &state.encode().unwrap()).unwrap();
    w.write(2, "PLANNER_STATUS", &status.encode().unwrap())
        .unwrap();
    w.finish().unwrap();
    let json = lcmtool(&["log2json", log.to_str().unwrap()]);
    let back = dir.path().join("back.lcmlog");
    json2log(&json, &back);
    assert_eq!(
        std::fs::read(&back).unwrap(),
        std::fs::read(&log).unwrap(),
        "{json}"
    );
}

/// `lcmtool ARGS…` without `$GRASP_STACK_KEY_FILE` (whatever the test's environment has).
fn lcmtool_cmd(args: &[&str]) -> Command {
    let mut cmd = Command::new(built_bin("lcmtool"));
    cmd.args(args).env_remove(auth::KEY_ENV);
    cmd
}

/// An LCM URL that writes what is published into the log `path` (liblcm's file provider): no
/// network needed.
fn file_url(path: &std::path::Path) -> String {
    format!("file://{}?mode=w", path.display())
}

/// The (channel, data) of every event of an LCM log.
fn events(path: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    lcm::log::LogReader::open(path)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.channel, e.data)
        })
        .collect()
}

#[test]
fn keygen_writes_a_private_key_and_never_overwrites_one() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("stack.key");
    let ran = command_ok(&mut lcmtool_cmd(&[
        "keygen",
        "--out",
        key.to_str().unwrap(),
    ]));
    assert!(ran.stderr.contains("mode 0600"), "{}", ran.stderr);
    let meta = std::fs::metadata(&key).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o600);
    let text = std::fs::read_to_string(&key).unwrap();
    assert_eq!(text.len(), 65, "{text:?}");
    assert!(text.trim_end().bytes().all(|b| b.is_ascii_hexdigit()));
    auth::Key::read(&key).unwrap();
    // Another key is another key; an existing file is left alone.
    let other = dir.path().join("other.key");
    command_ok(&mut lcmtool_cmd(&[
        "keygen",
        "--out",
        other.to_str().unwrap(),
    ]));
    assert_ne!(std::fs::read_to_string(&other).unwrap(), text);
    says(
        command_fails(&mut lcmtool_cmd(&[
            "keygen",
            "--out",
            key.to_str().unwrap(),
        ])),
        "already exists; refusing to overwrite it",
    );
    assert_eq!(std::fs::read_to_string(&key).unwrap(), text);
    says(
        command_fails(&mut lcmtool_cmd(&["keygen", "--out", "/nonexistent/dir/k"])),
        "/nonexistent/dir/k",
    );
}

#[test]
fn pub_signs_a_type_with_auth_with_the_key_file_or_the_environment() {
    use auth::{Key, Security, Verifier, DEFAULT_WINDOW};
    use lcmtypes::grasp::{ResetRequest, StopRequest, TaskRequest};
    let dir = tempfile::tempdir().unwrap();
    let key_path = dir.path().join("stack.key");
    let key = Key::generate().unwrap();
    key.write_new(&key_path).unwrap();
    let mut verifier = Verifier::new(&Security::Keyed(key), DEFAULT_WINDOW);

    // --key-file, the JSON without `auth`.
    let log = dir.path().join("a.lcmlog");
    let ran = command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&log),
        "--key-file",
        key_path.to_str().unwrap(),
        "EXECUTOR_RESET",
        "reset_request_t",
        r#"{"reason":"after the test"}"#,
    ]));
    assert!(!ran.stderr.contains("warning"), "{}", ran.stderr);
    let ev = events(&log);
    assert_eq!(ev.len(), 1);
    assert_eq!(ev[0].0, "EXECUTOR_RESET");
    let reset = ResetRequest::decode(&ev[0].1).unwrap();
    assert_eq!(reset.reason, "after the test");
    assert_eq!(reset.auth.sender, "lcmtool");
    assert_eq!(
        verifier.check("EXECUTOR_RESET", &reset, lcm::utime_now()),
        Ok(())
    );
    // Signed for its channel: the same bytes on another channel are refused.
    assert_eq!(
        verifier
            .check("PLAN", &reset, lcm::utime_now())
            .unwrap_err()
            .reason(),
        "bad tag"
    );

    // $GRASP_STACK_KEY_FILE, another sender, and a JSON `auth` that is overwritten.
    let log = dir.path().join("b.lcmlog");
    command_ok(
        lcmtool_cmd(&[
            "pub",
            "--lcm-url",
            &file_url(&log),
            "--sender",
            "operator",
            "TASK_REQUEST",
            "grasp.task_request_t",
            r#"{"task_id": 5, "task": 4, "auth": {"sender": "x", "counter": 1}}"#,
        ])
        .env(auth::KEY_ENV, &key_path),
    );
    let task = TaskRequest::decode(&events(&log)[0].1).unwrap();
    assert_eq!((task.task_id, task.auth.sender.as_str()), (5, "operator"));
    assert!(task.auth.counter > 1);
    assert_eq!(
        verifier.check("TASK_REQUEST", &task, lcm::utime_now()),
        Ok(())
    );

    // A type without `auth` is published as it is, key or not.
    let log = dir.path().join("c.lcmlog");
    let ran = command_ok(
        lcmtool_cmd(&[
            "pub",
            "--lcm-url",
            &file_url(&log),
            "EXECUTOR_STOP",
            "stop_request_t",
            r#"{"utime": 3, "reason": "halt"}"#,
        ])
        .env(auth::KEY_ENV, &key_path),
    );
    assert!(ran.stderr.is_empty(), "{}", ran.stderr);
    assert_eq!(
        events(&log)[0].1,
        StopRequest {
            utime: 3,
            reason: "halt".into()
        }
        .encode()
        .unwrap()
    );
}

#[test]
fn pub_without_a_key_warns_and_publishes_unsigned() {
    use lcmtypes::grasp::ResetRequest;
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.lcmlog");
    let ran = command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&log),
        "EXECUTOR_RESET",
        "reset_request_t",
        "{}",
    ]));
    assert!(
        ran.stderr.contains("warning: no key")
            && ran.stderr.contains("GRASP_STACK_KEY_FILE")
            && ran.stderr.contains("unsigned"),
        "{}",
        ran.stderr
    );
    let reset = ResetRequest::decode(&events(&log)[0].1).unwrap();
    assert_eq!(reset.auth, lcmtypes::grasp::Auth::default());

    // --insecure: the same, quietly; a crafted `auth` is kept as the JSON gives it.
    let log = dir.path().join("b.lcmlog");
    let ran = command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&log),
        "--insecure",
        "EXECUTOR_RESET",
        "reset_request_t",
        r#"{"auth": {"sender": "forger", "counter": 9, "tag": [1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,24,25,26,27,28,29,30,31,32]}}"#,
    ]));
    assert!(ran.stderr.is_empty(), "{}", ran.stderr);
    let reset = ResetRequest::decode(&events(&log)[0].1).unwrap();
    assert_eq!(reset.auth.sender, "forger");
    assert_eq!(reset.auth.tag[31], 32);
}

#[test]
fn pub_with_a_bad_key_fails_before_sending_anything() {
    let dir = tempfile::tempdir().unwrap();
    let short = dir.path().join("short.key");
    std::fs::write(&short, "abcd\n").unwrap();
    let log = dir.path().join("never.lcmlog");
    let url = file_url(&log);
    for (args, needle) in [
        (
            vec!["--key-file", "/nonexistent/stack.key"],
            "cannot read key file /nonexistent/stack.key",
        ),
        (
            vec!["--key-file", short.to_str().unwrap()],
            "is not a key: it has 4 characters",
        ),
        (
            vec!["--key-file", short.to_str().unwrap(), "--insecure"],
            "--insecure and a key file exclude each other",
        ),
    ] {
        let mut all = vec!["pub", "--lcm-url", &url];
        all.extend(args);
        all.extend(["PLAN", "plan_t", "{}"]);
        says(command_fails(&mut lcmtool_cmd(&all)), needle);
    }
    assert!(!log.exists());
    // echo --verify without a key says what it needs.
    says(
        command_fails(&mut lcmtool_cmd(&["echo", "--verify", "--count", "1"])),
        "--verify needs a key",
    );
}

// ---------------------------------------------------------------------------------------------
// Logs that round-trip exactly: non-finite numbers, every type, constant names, atomic writes.

/// Writes `events` (utime, channel, data) into a new log `path` with `lcm::log::LogWriter`.
fn write_log(path: &std::path::Path, events: &[(i64, String, Vec<u8>)]) {
    let mut w = lcm::log::LogWriter::create(path).unwrap();
    for (utime, channel, data) in events {
        w.write(*utime, channel, data).unwrap();
    }
    w.finish().unwrap();
}

/// `lcmtool log2json LOG EXTRA…` piped into `lcmtool json2log - BACK`: BACK must have LOG's
/// bytes (else the first event that differs is shown). The JSON.
fn assert_round_trips(log: &std::path::Path, extra: &[&str]) -> String {
    let mut args = vec!["log2json", log.to_str().unwrap()];
    args.extend(extra);
    let json = lcmtool(&args);
    let back = log.with_extension(format!("back{}.lcmlog", extra.join("")));
    json2log(&json, &back);
    let (want, got) = (std::fs::read(log).unwrap(), std::fs::read(&back).unwrap());
    if want != got {
        let a: Vec<_> = lcm::log::LogReader::open(log)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let b: Vec<_> = lcm::log::LogReader::open(&back)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let k = (0..a.len().min(b.len())).find(|&k| a[k] != b[k]);
        panic!(
            "log2json {extra:?} | json2log changed {} ({} and {} events, {} and {} bytes); \
             first differing event {k:?}: {}",
            log.display(),
            a.len(),
            b.len(),
            want.len(),
            got.len(),
            k.map_or("", |k| json.lines().nth(k).unwrap_or(""))
        );
    }
    json
}

/// A demo-like log: two seconds of signed scene frames and robot states at 100 Hz (an HRP2's
/// 30 joints moving along smooth curves, so that every double is an awkward one), two signed
/// task requests and plans, the statuses, a stop and a reset, and the example message of every
/// channel (lcmtypes/examples).
#[test]
fn a_demo_like_log_round_trips_through_json_byte_for_byte() {
    use lcmtypes::grasp::{
        Body, ExecutorStatus, JointTrajectory, MocapScene, Plan, PlanStep, PlannerStatus, Pose,
        ResetRequest, RobotState, StopRequest, TaskRequest,
    };
    let key = auth::Key::from_bytes([7; 32]);
    let signer = |who: &str| auth::Signer::new(&auth::Security::Keyed(key.clone()), who);
    let (mut sim, mut exec, mut plan_signer, mut op) = (
        signer("sim_bridge"),
        signer("executor"),
        signer("planner"),
        signer("operator"),
    );
    let t0 = 1_765_650_000_000_000i64;
    let joints: Vec<String> = (0..30).map(|j| format!("joint_{j}")).collect();
    let q = |t: f64, j: usize| (0.3 * j as f64 + 1.7 * t).sin() * (0.1 + j as f64 / 37.0);
    let pose = |x: f64, y: f64, z: f64, a: f64| Pose {
        position: [x, y, z],
        orientation: [(a / 2.0).cos(), 0.0, 0.0, (a / 2.0).sin()],
    };
    let mut events: Vec<(i64, String, Vec<u8>)> = Vec::new();
    let mut push = |utime: i64, channel: &str, data: Vec<u8>| {
        events.push((utime, channel.to_string(), data));
    };
    for (k, task) in [TaskRequest::TASK_PICK_AND_DROP, TaskRequest::TASK_HAND_OVER]
        .into_iter()
        .enumerate()
    {
        let mut req = TaskRequest {
            utime: t0 + k as i64,
            task_id: k as i64 + 1,
            task,
            object: format!("object{}", k + 1),
            container: "trash_can".into(),
            hand: "right".into(),
            place_pose: pose(0.38, 0.15, 0.8, std::f64::consts::PI),
            ..Default::default()
        };
        op.sign(lcmtypes::channels::TASK_REQUEST, &mut req);
        push(t0 + k as i64, "TASK_REQUEST", req.encode().unwrap());
    }
    for i in 0..200i64 {
        let t = i as f64 / 100.0;
        let utime = t0 + 10_000 * i + 37;
        let bodies: Vec<Body> = [
            "hrp2",
            "table",
            "object1",
            "object2",
            "obstacle1",
            "trash_can",
        ]
        .iter()
        .enumerate()
        .map(|(b, name)| Body {
            name: name.to_string(),
            kind: [0, 3, 1, 1, 2, 4][b],
            pose: pose(
                0.4 + 0.01 * (b as f64 + t).sin(),
                -0.2 + 0.1 * b as f64 + 1e-4 * t.cos(),
                0.75 + 0.001 * ((i * 7919) % 13) as f64 / 3.0,
                0.1 * t,
            ),
            model: format!("{name}_model"),
        })
        .collect();
        let mut scene = MocapScene {
            utime,
            seq: i,
            num_bodies: bodies.len() as i32,
            bodies,
            ..Default::default()
        };
        sim.sign(lcmtypes::channels::MOCAP_SCENE, &mut scene);
        push(utime, "MOCAP_SCENE", scene.encode().unwrap());
        let mut state = RobotState {
            utime: utime + 211,
            robot: "hrp2".into(),
            base_pose: pose(0.0, 0.0, 0.6487, 0.0),
            num_joints: joints.len() as i32,
            joint_names: joints.clone(),
            positions: (0..joints.len()).map(|j| q(t, j)).collect(),
            velocities: (0..joints.len())
                .map(|j| (q(t + 1e-3, j) - q(t, j)) / 1e-3)
                .collect(),
            num_hands: 2,
            hand_names: vec!["right".into(), "left".into()],
            held_objects: vec![if i > 120 { "object1" } else { "" }.into(), "".into()],
            plan_id: 1,
            task_id: 1,
            step_index: (i / 40) as i32,
            mode: RobotState::MODE_EXECUTING,
            ..Default::default()
        };
        exec.sign(lcmtypes::channels::ROBOT_STATE, &mut state);
        push(utime + 211, "ROBOT_STATE", state.encode().unwrap());
        if i % 50 == 0 {
            let status = ExecutorStatus {
                utime: utime + 400,
                state: ExecutorStatus::STATE_EXECUTING,
                plan_id: 1,
                task_id: 1,
                step_index: (i / 40) as i32,
                num_steps: 5,
                plans_accepted: 1,
                control_period_us: 2000.0 + 0.37 * t,
                jitter_p99_us: 13.0 / 7.0 * (1.0 + t),
                ..Default::default()
            };
            push(utime + 400, "EXECUTOR_STATUS", status.encode().unwrap());
            let planner = PlannerStatus {
                utime: utime + 500,
                state: PlannerStatus::STATE_PLANNING,
                task_id: 2,
                progress: i as f32 / 199.0,
                last_rank_ms: 12.345678901234567 * t,
                last_plan_ms: 1.0 / 3.0 + t,
                grasps_tested: i as i32,
                ..Default::default()
            };
            push(utime + 500, "PLANNER_STATUS", planner.encode().unwrap());
        }
        if i == 10 || i == 150 {
            let steps: Vec<PlanStep> = (0..5i8)
                .map(|s| {
                    let n = 25;
                    PlanStep {
                        step: s,
                        label: format!("step {s}"),
                        trajectory: JointTrajectory {
                            num_joints: 6,
                            joint_names: joints[..6].to_vec(),
                            num_points: n,
                            times: (0..n).map(|p| p as f64 * 0.04).collect(),
                            positions: (0..n)
                                .map(|p| (0..6).map(|j| q(p as f64 * 0.04, j)).collect())
                                .collect(),
                        },
                        hand: "right".into(),
                        object: "object1".into(),
                    }
                })
                .collect();
            let mut plan = Plan {
                utime: utime + 9,
                plan_id: i,
                task_id: 1,
                num_steps: steps.len() as i32,
                steps,
                ..Default::default()
            };
            plan_signer.sign(lcmtypes::channels::PLAN, &mut plan);
            push(utime + 9, "PLAN", plan.encode().unwrap());
        }
    }
    push(
        t0 + 3_000_000,
        "EXECUTOR_STOP",
        StopRequest {
            utime: t0 + 3_000_000,
            reason: "operator: stop ε".into(),
        }
        .encode()
        .unwrap(),
    );
    let mut reset = ResetRequest {
        utime: t0 + 3_100_000,
        reason: "checked".into(),
        ..Default::default()
    };
    op.sign(lcmtypes::channels::EXECUTOR_RESET, &mut reset);
    push(t0 + 3_100_000, "EXECUTOR_RESET", reset.encode().unwrap());
    // The example message of every channel whose type has one.
    let examples = integration_tests::workspace_root().join("lcmtypes/examples");
    for (k, c) in lcmtypes::channels::ALL.iter().enumerate() {
        let short = c
            .type_name
            .trim_start_matches("grasp.")
            .trim_end_matches("_t");
        let Ok(text) = std::fs::read_to_string(examples.join(format!("{short}.json"))) else {
            continue;
        };
        let t = lcmtypes::REGISTRY.by_name(c.type_name).unwrap();
        let data = (t.encode_json)(serde_json::from_str(&text).unwrap()).unwrap();
        push(t0 + 4_000_000 + k as i64, c.name, data);
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("demo.lcmlog");
    write_log(&log, &events);
    let json = assert_round_trips(&log, &[]);
    assert_eq!(json.lines().count(), events.len());
    assert!(!json.contains("data_hex"), "every event decodes");
    let named = assert_round_trips(&log, &["--names"]);
    assert!(named.contains("\"state\":\"STATE_EXECUTING\""));
    assert!(named.contains("\"kind\":\"KIND_CONTAINER\""));
    assert!(named.contains("\"task\":\"TASK_HAND_OVER\""));
}

/// Doubles: NaN (the quiet one, the negative one x86 computes, one with a payload), ±∞, −0.0,
/// subnormals, the extremes and ones a parser rounds wrongly.
fn awkward_doubles() -> Vec<f64> {
    vec![
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff4_0000_dead_beef),
        f64::INFINITY,
        f64::NEG_INFINITY,
        -0.0,
        0.0,
        5e-324,
        -5e-324,
        f64::MIN_POSITIVE / 3.0,
        f64::from_bits(0x000f_ffff_ffff_ffff),
        f64::MIN_POSITIVE,
        f64::MAX,
        f64::MIN,
        0.1 + 0.2,
        1.0 / 3.0,
        -0.6283185307179586,
    ]
}

/// Floats, as [`awkward_doubles`].
fn awkward_floats() -> Vec<f32> {
    vec![
        f32::NAN,
        -f32::NAN,
        f32::from_bits(0x7fa0_0001),
        f32::INFINITY,
        f32::NEG_INFINITY,
        -0.0,
        0.0,
        f32::from_bits(1),
        -f32::from_bits(1),
        f32::from_bits(0x007f_ffff),
        f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        0.1 + 0.2,
        1.0 / 3.0,
        16_777_217.0,
    ]
}

/// A message of `schema`'s type as JSON with every member set from `schema` alone: each size
/// member gives the length of its arrays (`len`, 0 below `depth` 0 for types that contain
/// themselves), every other integer its type's minimum (`high` false) or maximum, booleans
/// `high`, and floats, doubles and strings the next of their awkward values (`k` counts).
fn extreme_json(
    schema: &lcm::schema::Schema,
    high: bool,
    len: usize,
    depth: usize,
    k: &mut usize,
) -> serde_json::Value {
    use lcm::schema::{Dim, Kind, MemberType, Primitive};
    use serde_json::{json, Value};
    if let Kind::Enum { values } = schema.kind {
        return json!(values[if high { values.len() - 1 } else { 0 }].1);
    }
    let len = if depth == 0 { 0 } else { len };
    let sizes: Vec<&str> = schema
        .members()
        .iter()
        .flat_map(|m| m.dims.iter())
        .filter_map(|d| match d {
            Dim::Var(v) => Some(*v),
            Dim::Const(_) => None,
        })
        .collect();
    let strings = ["", "hrp2", "ε=0.4 😀", "tab\tand \"quote\"\n"];
    let leaf = |ty: MemberType, k: &mut usize| -> Value {
        *k += 1;
        match ty {
            MemberType::Named(sub) => extreme_json(sub(), high, len, depth.saturating_sub(1), k),
            MemberType::Primitive(p) => match (p, high) {
                (Primitive::Int8, false) => json!(i8::MIN),
                (Primitive::Int8, true) => json!(i8::MAX),
                (Primitive::Int16, false) => json!(i16::MIN),
                (Primitive::Int16, true) => json!(i16::MAX),
                (Primitive::Int32, false) => json!(i32::MIN),
                (Primitive::Int32, true) => json!(i32::MAX),
                (Primitive::Int64, false) => json!(i64::MIN),
                (Primitive::Int64, true) => json!(i64::MAX),
                (Primitive::Byte, _) => json!(if high { 255 } else { 0 }),
                (Primitive::Boolean, _) => json!(high),
                (Primitive::String, _) => json!(strings[*k % strings.len()]),
                (Primitive::Double, _) => {
                    let d = awkward_doubles();
                    lcm::json::to_value(&d[*k % d.len()]).unwrap()
                }
                (Primitive::Float, _) => {
                    let f = awkward_floats();
                    lcm::json::to_value(&f[*k % f.len()]).unwrap()
                }
            },
        }
    };
    fn array(
        dims: &[Dim],
        len: usize,
        k: &mut usize,
        leaf: &mut dyn FnMut(&mut usize) -> Value,
    ) -> Value {
        match dims.split_first() {
            None => leaf(k),
            Some((d, rest)) => {
                let n = match d {
                    Dim::Const(n) => *n,
                    Dim::Var(_) => len,
                };
                Value::Array((0..n).map(|_| array(rest, len, k, leaf)).collect())
            }
        }
    }
    let mut o = serde_json::Map::new();
    for m in schema.members() {
        let v = if sizes.contains(&m.name) {
            json!(len)
        } else {
            array(m.dims, len, k, &mut |k| leaf(m.ty, k))
        };
        o.insert(m.name.to_string(), v);
    }
    Value::Object(o)
}

/// `log2json | json2log` gives back, byte for byte, a log of every non-finite and awkward
/// double and float, the extreme integers, and three messages of every type of the contract's
/// registry (its default, and every member at its minimum, then its maximum, built from the
/// type's schema, so that a new type is covered as soon as it is in the registry).
#[test]
fn every_type_and_every_awkward_number_round_trips_exactly() {
    use lcmtypes::grasp::{PlannerStatus, RobotState};
    let mut events: Vec<(i64, String, Vec<u8>)> = Vec::new();
    let doubles = awkward_doubles();
    for (k, mode) in [i8::MIN, i8::MAX].into_iter().enumerate() {
        let state = RobotState {
            utime: [i64::MIN, i64::MAX][k],
            robot: "hrp2".into(),
            num_joints: doubles.len() as i32,
            joint_names: (0..doubles.len()).map(|j| format!("j{j}")).collect(),
            positions: doubles.clone(),
            velocities: doubles.iter().rev().map(|d| -d).collect(),
            plan_id: [i64::MIN, i64::MAX][k],
            task_id: [i64::MAX, i64::MIN][k],
            step_index: [i32::MIN, i32::MAX][k],
            mode,
            ..Default::default()
        };
        events.push((
            [i64::MIN, i64::MAX][k],
            "ROBOT_STATE".into(),
            state.encode().unwrap(),
        ));
    }
    for (k, progress) in awkward_floats().into_iter().enumerate() {
        let status = PlannerStatus {
            utime: k as i64,
            progress,
            last_rank_ms: doubles[k % doubles.len()],
            grasps_tested: if k % 2 == 0 { i32::MIN } else { i32::MAX },
            ..Default::default()
        };
        events.push((k as i64, "PLANNER_STATUS".into(), status.encode().unwrap()));
    }
    // Every type of the registry: its default, its minimum, its maximum.
    let mut k = 0;
    for t in lcmtypes::REGISTRY.types() {
        let schema = (t.schema)();
        let mut messages = vec![serde_json::json!({})];
        for high in [false, true] {
            messages.push(extreme_json(schema, high, 2, 3, &mut k));
        }
        for msg in messages {
            let data =
                (t.encode_json)(msg.clone()).unwrap_or_else(|e| panic!("{}: {e}\n{msg}", t.name));
            if msg != serde_json::json!({}) {
                // The bytes hold what the JSON says (NaN strings compare as strings).
                assert_eq!((t.decode_json)(&data).unwrap(), msg, "{}", t.name);
            }
            events.push((events.len() as i64, t.name.to_string(), data));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("awkward.lcmlog");
    write_log(&log, &events);
    let json = assert_round_trips(&log, &[]);
    assert_round_trips(&log, &["--names"]);
    for form in [
        "\"NaN\"",
        "\"Infinity\"",
        "\"-Infinity\"",
        "\"NaN:0xfff8000000000000\"",
        "\"NaN:0xffc00000\"",
        "-0.0",
        "5e-324",
        "1.401298464324817e-45",
    ] {
        assert!(json.contains(form), "{form} not in the JSON");
    }
    assert!(!json.contains("null"), "a number printed as null");
    assert!(!json.contains("data_hex"), "every event decodes");
    // Every type's three messages are in the log.
    for t in lcmtypes::REGISTRY.types() {
        let n = json.matches(&format!("\"type\":\"{}\"", t.name)).count();
        assert!(n >= 3, "{}: {n} events", t.name);
    }
}

#[test]
fn pub_and_json2log_take_constant_names() {
    use lcmtypes::grasp::{ExecutorStatus, MocapScene, Plan, PlanStep, TaskRequest};
    let dir = tempfile::tempdir().unwrap();
    let key_path = dir.path().join("stack.key");
    auth::Key::generate().unwrap().write_new(&key_path).unwrap();

    // pub: signed, with a name and a NaN.
    let log = dir.path().join("pub.lcmlog");
    command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&log),
        "--key-file",
        key_path.to_str().unwrap(),
        "TASK_REQUEST",
        "task_request_t",
        r#"{"task_id": 3, "task": "TASK_PICK_AND_DROP", "object": "object1",
            "place_pose": {"position": ["NaN", "-Infinity", -0.0]}}"#,
    ]));
    let req = TaskRequest::decode(&events(&log)[0].1).unwrap();
    assert_eq!(req.task, TaskRequest::TASK_PICK_AND_DROP);
    assert!(req.place_pose.position[0].is_nan());
    assert_eq!(req.place_pose.position[1], f64::NEG_INFINITY);
    assert_eq!(req.place_pose.position[2].to_bits(), (-0.0f64).to_bits());
    assert_eq!(req.auth.sender, "lcmtool");
    // Unsigned, a type of another constant family; numbers still work.
    let log = dir.path().join("pub2.lcmlog");
    command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&log),
        "--insecure",
        "EXECUTOR_STATUS",
        "executor_status_t",
        r#"{"state": "STATE_DONE", "step_index": 4}"#,
    ]));
    command_ok(&mut lcmtool_cmd(&[
        "pub",
        "--lcm-url",
        &file_url(&dir.path().join("pub3.lcmlog")),
        "--insecure",
        "TASK_REQUEST",
        "task_request_t",
        r#"{"task": 4}"#,
    ]));
    let status = ExecutorStatus::decode(&events(&log)[0].1).unwrap();
    assert_eq!(
        (status.state, status.step_index),
        (ExecutorStatus::STATE_DONE, 4)
    );
    assert_eq!(
        TaskRequest::decode(&events(&dir.path().join("pub3.lcmlog"))[0].1)
            .unwrap()
            .task,
        TaskRequest::TASK_GO_HOME
    );

    // json2log: names at the top, in nested structs and in arrays of them.
    let input = concat!(
        r#"{"channel":"EXECUTOR_STATUS","utime":1,"type":"executor_status_t","msg":{"state":"STATE_FAULT"}}"#,
        "\n",
        r#"{"channel":"PLAN","utime":2,"type":"plan_t","msg":{"num_steps":2,"steps":[{"step":"STEP_CLOSE_HAND"},{"step":3}]}}"#,
        "\n",
        r#"{"channel":"MOCAP_SCENE","utime":3,"type":"mocap_scene_t","msg":{"num_bodies":1,"bodies":[{"kind":"KIND_CONTAINER"}]}}"#,
        "\n",
        r#"{"channel":"EXECUTOR_STATUS","utime":4,"type":"executor_status_t","msg":{"state":99}}"#,
        "\n",
    );
    let out = dir.path().join("names.lcmlog");
    json2log(input, &out);
    let ev = events(&out);
    assert_eq!(
        ExecutorStatus::decode(&ev[0].1).unwrap().state,
        ExecutorStatus::STATE_FAULT
    );
    let plan = Plan::decode(&ev[1].1).unwrap();
    assert_eq!(
        plan.steps.iter().map(|s| s.step).collect::<Vec<_>>(),
        [PlanStep::STEP_CLOSE_HAND, PlanStep::STEP_ATTACH]
    );
    assert_eq!(
        MocapScene::decode(&ev[2].1).unwrap().bodies[0].kind,
        lcmtypes::grasp::Body::KIND_CONTAINER
    );

    // --names prints them (a value without a constant stays a number); without, numbers.
    let named = lcmtool(&["log2json", "--names", out.to_str().unwrap()]);
    let lines: Vec<serde_json::Value> = named
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["msg"]["state"], "STATE_FAULT");
    assert_eq!(lines[1]["msg"]["steps"][0]["step"], "STEP_CLOSE_HAND");
    assert_eq!(lines[1]["msg"]["steps"][1]["step"], "STEP_ATTACH");
    assert_eq!(lines[1]["msg"]["steps"][0]["trajectory"]["num_points"], 0);
    assert_eq!(lines[2]["msg"]["bodies"][0]["kind"], "KIND_CONTAINER");
    assert_eq!(lines[3]["msg"]["state"], 99);
    // Only fields that own constants: step_index is no STEP_*, num_steps no STATE_*.
    assert_eq!(lines[0]["msg"]["step_index"], 0);
    let plain = lcmtool(&["log2json", out.to_str().unwrap()]);
    assert!(
        plain.contains("\"state\":5") && !plain.contains("STATE_"),
        "{plain}"
    );
    // And the named JSON writes the same log.
    let again = dir.path().join("again.lcmlog");
    json2log(&named, &again);
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&out).unwrap());
}

#[test]
fn an_unknown_constant_name_is_an_error_listing_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("never.lcmlog");
    let url = file_url(&log);
    let ran = says(
        command_fails(&mut lcmtool_cmd(&[
            "pub",
            "--lcm-url",
            &url,
            "--insecure",
            "TASK_REQUEST",
            "task_request_t",
            r#"{"task": "TASK_PICK_AND_DRP"}"#,
        ])),
        "task: unknown constant \"TASK_PICK_AND_DRP\"; the int8_t constants of \
         grasp.task_request_t are TASK_PICK_AND_DROP, TASK_PICK_AND_PLACE, TASK_HAND_OVER",
    );
    assert!(!ran.stderr.contains("panicked"), "{}", ran.stderr);
    // A name of another type's constants, or in a field of an integer type without
    // constants, is no constant here.
    says(
        command_fails(&mut lcmtool_cmd(&[
            "pub",
            "--lcm-url",
            &url,
            "--insecure",
            "EXECUTOR_STATUS",
            "executor_status_t",
            r#"{"state": "MODE_IDLE"}"#,
        ])),
        "state: unknown constant \"MODE_IDLE\"; the int8_t constants of grasp.executor_status_t are STATE_IDLE",
    );
    says(
        command_fails(&mut lcmtool_cmd(&[
            "pub",
            "--lcm-url",
            &url,
            "--insecure",
            "TASK_REQUEST",
            "task_request_t",
            r#"{"task_id": "TASK_GO_HOME"}"#,
        ])),
        "invalid type: string \"TASK_GO_HOME\", expected i64",
    );
    assert!(!log.exists());
    // In json2log, the line and the path in the message.
    let input = concat!(
        r#"{"channel":"PLAN","utime":1,"type":"plan_t","msg":{}}"#,
        "\n",
        r#"{"channel":"PLAN","utime":2,"type":"plan_t","msg":{"num_steps":2,"steps":[{},{"step":"STEP_GRASP"}]}}"#,
        "\n"
    );
    says(
        expect_failure(
            "json2log",
            run_json2log(input, &dir.path().join("o.lcmlog")),
        ),
        "standard input line 2: steps[1].step: unknown constant \"STEP_GRASP\"; the int8_t \
         constants of grasp.plan_step_t are STEP_TRAJECTORY, STEP_CLOSE_HAND",
    );
    // A float that is not a number, nor one of the non-finite forms.
    says(
        expect_failure(
            "json2log",
            run_json2log(
                r#"{"channel":"P","utime":1,"type":"pose_t","msg":{"position":["nan",0,0]}}"#,
                &dir.path().join("o.lcmlog"),
            ),
        ),
        "line 1: grasp.pose_t: invalid JSON: invalid value: string \"nan\", expected a number, \"NaN\"",
    );
}

#[test]
fn echo_names_constants_too() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.lcmlog");
    let status = lcmtypes::grasp::ExecutorStatus {
        state: lcmtypes::grasp::ExecutorStatus::STATE_REJECTED,
        control_period_us: f64::NAN,
        ..Default::default()
    };
    write_log(
        &log,
        &[(1, "EXECUTOR_STATUS".into(), status.encode().unwrap())],
    );
    // liblcm's file provider plays the log (and reports its end as a failure of the handler,
    // so only stdout is looked at).
    let out = lcmtool_cmd(&[
        "echo",
        "--lcm-url",
        &format!("file://{}?mode=r", log.display()),
        "--count",
        "1",
        "--timeout",
        "20",
        "--names",
    ])
    .output()
    .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let line: serde_json::Value =
        serde_json::from_str(text.lines().next().unwrap_or("null")).unwrap();
    assert_eq!(line["msg"]["state"], "STATE_REJECTED", "{text}");
    assert_eq!(line["msg"]["control_period_us"], "NaN", "{text}");
}

/// `json2log` writes the whole log or nothing: on a bad line no file (and no temporary file)
/// is left, and an existing log is left as it was.
#[test]
fn json2log_writes_all_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.lcmlog");
    let good = r#"{"channel":"A","utime":1,"data_hex":"0001"}"#;
    let bad_lines = [
        "{not json",
        r#"{"channel":"A","utime":2,"type":"pose_t","msg":{"position":[1]}}"#,
        r#"{"channel":"A","utime":2,"type":"task_request_t","msg":{"task":"NOPE"}}"#,
        r#"{"channel":"","utime":2,"data_hex":"00"}"#,
    ];
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    for bad in bad_lines {
        let input = format!("{good}\n{good}\n{bad}\n{good}\n");
        let ran = says(
            expect_failure("json2log", run_json2log(&input, &out)),
            "standard input line 3: ",
        );
        assert!(
            ran.stderr.contains("out.lcmlog not written"),
            "{}",
            ran.stderr
        );
        assert!(listing().is_empty(), "{bad}: left {:?}", listing());
    }
    // An existing log stays as it was; a good run replaces it.
    json2log(&format!("{good}\n"), &out);
    let before = std::fs::read(&out).unwrap();
    let ran = expect_failure(
        "json2log",
        run_json2log(&format!("{good}\n{good}\n{}\n", bad_lines[0]), &out),
    );
    says(ran, "line 3: invalid JSON");
    assert_eq!(std::fs::read(&out).unwrap(), before);
    assert_eq!(listing(), ["out.lcmlog"]);
    json2log(&format!("{good}\n{good}\n"), &out);
    assert_eq!(events(&out).len(), 2);
    assert_eq!(listing(), ["out.lcmlog"]);
    // A file input names its path and line; a directory that does not exist is an error.
    let jsonl = dir.path().join("in.jsonl");
    std::fs::write(&jsonl, format!("{good}\n\n{}\n", bad_lines[1])).unwrap();
    fails_with(
        &["json2log", jsonl.to_str().unwrap(), out.to_str().unwrap()],
        &format!(
            "{} line 3: grasp.pose_t: invalid JSON: invalid length 1",
            jsonl.display()
        ),
    );
    assert_eq!(std::fs::read(&out).unwrap().len(), before.len() * 2);
    fails_with(
        &[
            "json2log",
            jsonl.to_str().unwrap(),
            "/nonexistent/dir/o.lcmlog",
        ],
        "/nonexistent/dir/o.lcmlog",
    );
}
