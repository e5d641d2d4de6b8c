//! `lcmtool` at a terminal: what it prints, and clear errors with a non-zero exit on bad input.

use std::io::Write;
use std::process::{Command, Stdio};

use integration_tests::{built_bin, command_fails, expect_failure, run_ok, Ran};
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
        let mut child = Command::new(built_bin("lcmtool"))
            .args(["json2log", "-"])
            .arg(&out_log)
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
        says(
            expect_failure(
                &format!("lcmtool json2log of {input:?}"),
                child.wait_with_output().unwrap(),
            ),
            needle,
        );
    }
}
