//! The `planner` command: plans as PLAN messages, clear errors, logs checked, a quiet end on
//! a closed pipe.

use std::process::Command;

use integration_tests::{command_fails, run_ok, workspace_root, PICK_AND_PLACE_PLAN};
use planner::config::grasps_dir_or;

#[test]
fn the_plan_command_prints_a_plan_message() {
    let planner = env!("CARGO_BIN_EXE_planner");
    let scene = workspace_root().join("planner/scenes/pick_and_place.toml");
    let mut args: Vec<std::ffi::OsString> =
        vec!["plan".into(), "--scene".into(), scene.clone().into()];
    args.extend(PICK_AND_PLACE_PLAN.map(Into::into));
    let plan: lcmtypes::grasp::Plan = serde_json::from_str(&run_ok(planner, &args)).unwrap();
    assert_eq!(plan.num_steps as usize, plan.steps.len());
    assert_eq!(plan.steps[4].step, lcmtypes::grasp::PlanStep::STEP_ATTACH);
    // Without --hand the planner chooses, as planner serve does for a request without one:
    // here the right hand, the very plan `--hand right` gives.
    let without_hand: Vec<_> = args
        .iter()
        .filter(|a| *a != "--hand" && *a != "right")
        .collect();
    assert_eq!(run_ok(planner, &without_hand), run_ok(planner, &args));
    // An unknown object is a clear error, not a panic.
    let rank = [
        "rank", "--robot", "hrp2", "--hand", "right", "--object", "object9", "--scene",
    ];
    let ran = command_fails(Command::new(planner).args(rank).arg(&scene));
    assert_eq!(ran.status.code(), Some(1));
    assert!(
        ran.stderr.contains("unknown object 'object9'"),
        "{}",
        ran.stderr
    );
    // check-plans: a log whose plan has no scene before it fails, naming the plan; a log
    // line that is not JSON is an error with its line number.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.jsonl");
    let entry = serde_json::json!({"channel": "PLAN", "msg": plan});
    std::fs::write(&log, format!("{entry}\n")).unwrap();
    let ran = command_fails(Command::new(planner).arg("check-plans").arg(&log));
    assert_eq!(ran.status.code(), Some(1));
    assert!(
        ran.stdout.contains("plan 1: no scene or robot state"),
        "{}",
        ran.stdout
    );
    std::fs::write(&log, "{not json\n").unwrap();
    let ran = command_fails(Command::new(planner).arg("check-plans").arg(&log));
    assert_eq!(ran.status.code(), Some(1));
    assert!(ran.stderr.contains("log.jsonl:1:"), "{}", ran.stderr);
}

#[test]
fn output_into_a_reader_that_quits_early_ends_quietly() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    // `planner grasps show SET --json | head -c 16`: the reader closes the pipe after 16 bytes of
    // the set's 0.8 MB; the planner must end by SIGPIPE like other Unix tools, without a panic.
    let set = grasps_dir_or(None)
        .unwrap()
        .join("hrp2_right_object1.grasps");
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
