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
/// `log2json | json2log` the log comes back byte for byte. (Non-finite numbers are not yet
/// representable in the JSON: they print as null.)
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
