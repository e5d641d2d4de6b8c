//! The `planner` command: plans as PLAN messages, clear errors, logs checked, a quiet end on
//! a closed pipe.

use planner::config::grasps_dir;

#[test]
fn the_plan_command_prints_a_plan_message() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/scenes");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_planner"))
        .args([
            "plan", "--robot", "hrp2", "--hand", "right", "--object", "object2",
        ])
        .args([
            "--task",
            "pick-and-place",
            "--place",
            "0.38,0,0.7",
            "--scene",
        ])
        .arg(scenes.join("pick_and_place.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: lcmtypes::grasp::Plan = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(plan.num_steps as usize, plan.steps.len());
    assert_eq!(plan.steps[4].step, lcmtypes::grasp::PlanStep::STEP_ATTACH);
    // An unknown object is a clear error, not a panic.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_planner"))
        .args([
            "rank", "--robot", "hrp2", "--hand", "right", "--object", "object9", "--scene",
        ])
        .arg(scenes.join("pick_and_place.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown object 'object9'"));
    // check-plans: a log whose plan has no scene before it fails, naming the plan; a log
    // line that is not JSON is an error with its line number.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.jsonl");
    let entry = serde_json::json!({"channel": "PLAN", "msg": plan});
    std::fs::write(&log, format!("{entry}\n")).unwrap();
    let check = |log: &std::path::Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_planner"))
            .arg("check-plans")
            .arg(log)
            .output()
            .unwrap()
    };
    let out = check(&log);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("plan 1: no scene or robot state"));
    std::fs::write(&log, "{not json\n").unwrap();
    let out = check(&log);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("log.jsonl:1:"));
}

#[test]
fn output_into_a_reader_that_quits_early_ends_quietly() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    // `planner grasps show SET --json | head -c 16`: the reader closes the pipe after 16 bytes of
    // the set's 0.8 MB; the planner must end by SIGPIPE like other Unix tools, without a panic.
    let set = grasps_dir().join("hrp2_right_object1.grasps");
    let mut child = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["grasps", "show", "--json"])
        .arg(&set)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    // The read end was dropped with the statement above: the pipe is closed while the planner
    // still has most of the set to print.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
}
