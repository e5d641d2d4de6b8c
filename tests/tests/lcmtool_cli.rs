//! `lcmtool` at a terminal: what it prints, and clear errors with a non-zero exit on bad input.

use std::io::Write;
use std::process::{Command, Output, Stdio};

use integration_tests::built_bin;
use lcm::Message;

fn lcmtool(args: &[&str]) -> Output {
    Command::new(built_bin("lcmtool"))
        .args(args)
        .output()
        .unwrap()
}

fn fails_with(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "succeeded; stderr: {err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}: {err}");
}

#[test]
fn types_lists_every_type_with_its_fingerprint() {
    let out = lcmtool(&["types"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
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
    let first: serde_json::Value = serde_json::from_str(
        String::from_utf8(json.stdout)
            .unwrap()
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    assert!(first["fingerprint"].as_str().unwrap().starts_with("0x"));
}

#[test]
fn pub_rejects_bad_input_before_sending_anything() {
    fails_with(
        &lcmtool(&["pub", "PLAN", "grasp.nope_t", "{}"]),
        "unknown type \"grasp.nope_t\"",
    );
    fails_with(
        &lcmtool(&["pub", "PLAN", "plan_t", "{not json"]),
        "invalid JSON",
    );
    fails_with(
        &lcmtool(&["pub", "PLAN", "plan_t", "{\"plan_idd\": 1}"]),
        "unknown field `plan_idd`",
    );
    fails_with(
        &lcmtool(&["pub", "PLAN", "plan_t", "{\"plan_id\": \"x\"}"]),
        "invalid type",
    );
    fails_with(
        &lcmtool(&["pub", "PLAN", "plan_t", "{\"num_steps\": 2}"]),
        "steps: has 0 elements but its size member says 2",
    );
    fails_with(
        &lcmtool(&["pub", "PLAN", "plan_t", "{\"num_steps\": -1}"]),
        "invalid length -1",
    );
    fails_with(
        &lcmtool(&["pub", "POSE", "pose_t", "{\"position\": [1, 2]}"]),
        "invalid length 2",
    );
    fails_with(
        &lcmtool(&["pub", "P", "plan_t", "@/nonexistent/msg.json"]),
        "/nonexistent/msg.json",
    );
}

#[test]
fn log2json_reports_missing_and_corrupt_logs() {
    fails_with(
        &lcmtool(&["log2json", "/nonexistent.lcmlog"]),
        "/nonexistent.lcmlog",
    );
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
    let out = lcmtool(&["log2json", log.to_str().unwrap()]);
    // The complete event is printed, then the error, with its offset.
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
    fails_with(&out, "truncated event");
    let garbage = dir.path().join("g.lcmlog");
    std::fs::write(&garbage, b"this is not an LCM log at all, not even close").unwrap();
    fails_with(
        &lcmtool(&["log2json", garbage.to_str().unwrap()]),
        "bad sync word",
    );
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
        let out = child.wait_with_output().unwrap();
        fails_with(&out, needle);
    }
}
