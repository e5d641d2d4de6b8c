//! The message authentication of docs/security.md, implemented twice, agrees: messages signed
//! by `tests/peers/lcm_auth.py` (Python's hmac, classes from PyPI's `lcm-gen -p`) verify with
//! the Rust `auth::Verifier`, and messages signed by `auth::Signer` verify in Python; both
//! refuse a flipped byte, another channel and another key. No network: the bytes pass through
//! pipes.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use auth::{Key, Refusal, Security, Signer, Verifier, DEFAULT_WINDOW};
use integration_tests::{
    all_lcm_files, expect_success, hex, peer_script, pypi_lcm_gen, python, unhex,
};
use lcm::Message;
use lcmtypes::grasp::{Body, MocapScene, Plan, PlanStep, ResetRequest, RobotState, TaskRequest};
use serde_json::Value;

/// PyPI's `lcm-gen -p` classes of the contract in `dir` (as the other Python interop tests).
fn python_types(dir: &Path) {
    let gen = pypi_lcm_gen().unwrap_or_else(|e| panic!("{e}"));
    let files: Vec<_> = all_lcm_files()
        .into_iter()
        .filter(|p| p.parent().is_some_and(|d| d.ends_with("lcmtypes/lcm")))
        .collect();
    let out = Command::new(&gen)
        .arg("-p")
        .arg("--ppath")
        .arg(dir)
        .args(&files)
        .output()
        .unwrap_or_else(|e| panic!("{gen}: {e}"));
    expect_success(&format!("{gen} -p"), out);
}

/// Runs `code` in Python with `sys.argv[1:]` = types dir, peers dir, `args`…, `input` on its
/// stdin: its stdout.
fn run_python(types: &Path, code: &str, args: &[&str], input: &str) -> String {
    let mut child = Command::new(python())
        .arg("-c")
        .arg(code)
        .arg(types)
        .arg(peer_script("lcm_auth.py").parent().unwrap())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{}: {e}", python()));
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    expect_success("the Python signer", child.wait_with_output().unwrap()).stdout
}

const PRELUDE: &str = r#"
import json, sys
types_dir, peers = sys.argv[1], sys.argv[2]
sys.path[:0] = [types_dir, peers]
import grasp, lcm_auth
"#;

/// Python signs one message of each signed type (and a few to refuse), prints JSON lines.
const PYTHON_SIGNS: &str = r#"
key = lcm_auth.read_key(sys.argv[3])
other_key = bytes(range(32))

def out(name, channel, data):
    print(json.dumps({"name": name, "channel": channel, "hex": data.hex()}))

p = grasp.plan_t()
p.plan_id, p.task_id = 7, 3
s = grasp.plan_step_t()
s.step, s.label, s.hand, s.object = grasp.plan_step_t.STEP_CLOSE_HAND, "grasp", "right", "can"
p.steps = [s]
p.num_steps = 1
out("plan", "PLAN", lcm_auth.sign(p, "PLAN", key, "python"))
# The same message again, signed anew: a later counter.
out("plan again", "PLAN", lcm_auth.sign(p, "PLAN", key, "python"))

t = grasp.task_request_t()
t.task_id, t.task, t.object, t.container = 4, grasp.task_request_t.TASK_PICK_AND_DROP, "can", "bin"
t.place_pose.orientation = [1.0, 0.0, 0.0, 0.0]
out("task", "TASK_REQUEST", lcm_auth.sign(t, "TASK_REQUEST", key, "operator"))

sc = grasp.mocap_scene_t()
sc.seq = 11
for name, kind in [("can", grasp.body_t.KIND_TARGET_OBJECT), ("table", grasp.body_t.KIND_TABLE)]:
    b = grasp.body_t()
    b.name, b.kind, b.model = name, kind, name
    sc.bodies.append(b)
sc.num_bodies = len(sc.bodies)
out("scene", "MOCAP_SCENE", lcm_auth.sign(sc, "MOCAP_SCENE", key, "mocap"))

st = grasp.robot_state_t()
st.robot = "hrp2"
st.joint_names = ["a", "b"]
st.num_joints = 2
st.positions = [0.5, -0.25]
st.velocities = [0.0, 0.0]
st.mode = grasp.robot_state_t.MODE_IDLE
out("state", "ROBOT_STATE", lcm_auth.sign(st, "ROBOT_STATE", key, "executor"))

r = grasp.reset_request_t()
r.reason = "from python"
out("reset", "EXECUTOR_RESET", lcm_auth.sign(r, "EXECUTOR_RESET", key, "python", counter=5))

# To refuse: another key, signed for another channel, unsigned, and from ten seconds ago.
out("other key", "EXECUTOR_RESET", lcm_auth.sign(r, "EXECUTOR_RESET", other_key, "python"))
out("other channel", "EXECUTOR_RESET", lcm_auth.sign(r, "PLAN", key, "python"))
out("unsigned", "EXECUTOR_RESET", lcm_auth.unsigned(r, sender="python"))
old = lcm_auth.now_utime() - 10_000_000
out("stale", "TASK_REQUEST", lcm_auth.sign(t, "TASK_REQUEST", key, "late", utime=old, counter=old))
"#;

/// Python verifies the messages of its stdin ({"channel", "hex"} lines): prints, per line,
/// whether the tag verifies, on another channel, with a flipped byte, and the decoded auth.
const PYTHON_VERIFIES: &str = r#"
key = lcm_auth.read_key(sys.argv[3])
types = {cls._get_packed_fingerprint(): cls for cls in
         [grasp.plan_t, grasp.task_request_t, grasp.mocap_scene_t, grasp.robot_state_t,
          grasp.reset_request_t]}
for line in sys.stdin:
    m = json.loads(line)
    data = bytes.fromhex(m["hex"])
    flipped = bytearray(data)
    flipped[9] ^= 1
    msg = types[data[:8]].decode(data)
    print(json.dumps({
        "ok": lcm_auth.verify(data, m["channel"], key),
        "other_channel": lcm_auth.verify(data, m["channel"] + "_X", key),
        "flipped": lcm_auth.verify(bytes(flipped), m["channel"], key),
        "other_key": lcm_auth.verify(data, m["channel"], bytes(32)),
        "sender": msg.auth.sender,
        "counter": msg.auth.counter,
        "reencoded": msg.encode() == data,
    }))
"#;

fn key_file(dir: &Path) -> (Key, std::path::PathBuf) {
    let key = Key::generate().unwrap();
    let path = dir.join("stack.key");
    key.write_new(&path).unwrap();
    (key, path)
}

/// Checks `data` (of the signed type its fingerprint names) with `verifier`.
fn check(verifier: &mut Verifier, channel: &str, data: &[u8]) -> Result<(), Refusal> {
    let now = lcm::utime_now();
    let fp = lcm::fingerprint_of(data).unwrap();
    macro_rules! by_type {
        ($($t:ty),*) => {$(
            if fp == <$t>::FINGERPRINT {
                let msg = <$t>::decode(data).unwrap_or_else(|e| panic!("{}: {e}", <$t>::TYPE_NAME));
                // The Rust encoding of what Python sent is the same bytes.
                assert_eq!(msg.encode().unwrap(), data, "{}", <$t>::TYPE_NAME);
                return verifier.check(channel, &msg, now);
            }
        )*};
    }
    by_type!(Plan, TaskRequest, MocapScene, RobotState, ResetRequest);
    panic!("not a signed type: {fp:#018x}");
}

#[test]
fn python_signed_messages_verify_in_rust() {
    let dir = tempfile::tempdir().unwrap();
    let types = dir.path().join("py");
    python_types(&types);
    let (key, path) = key_file(dir.path());
    let code = format!("{PRELUDE}{PYTHON_SIGNS}");
    let out = run_python(&types, &code, &[path.to_str().unwrap()], "");
    let mut verifier = Verifier::new(&Security::Keyed(key), DEFAULT_WINDOW);
    let mut seen = Vec::new();
    for line in out.lines() {
        let m: Value = serde_json::from_str(line).unwrap();
        let name = m["name"].as_str().unwrap();
        let channel = m["channel"].as_str().unwrap();
        let data = unhex(m["hex"].as_str().unwrap());
        let got = check(&mut verifier, channel, &data).map_err(|r| r.reason());
        let want = match name {
            "other key" | "other channel" => Err("bad tag"),
            "unsigned" => Err("unsigned"),
            "stale" => Err("stale"),
            _ => Ok(()),
        };
        assert_eq!(got, want, "{name}");
        // The same bytes again are a replay.
        if want.is_ok() {
            assert_eq!(
                check(&mut verifier, channel, &data).map_err(|r| r.reason()),
                Err("replayed"),
                "{name} again"
            );
        }
        seen.push(name.to_string());
    }
    assert_eq!(seen.len(), 10, "{out}");
    let plan = Plan::decode(&unhex(
        serde_json::from_str::<Value>(out.lines().next().unwrap()).unwrap()["hex"]
            .as_str()
            .unwrap(),
    ))
    .unwrap();
    assert_eq!(plan.auth.sender, "python");
    assert_eq!(plan.steps[0].object, "can");
    // unsigned ×1, bad tag ×2, replayed ×6, stale ×1.
    assert_eq!(
        verifier.counts().list(),
        vec![
            ("unsigned".to_string(), 1),
            ("bad tag".to_string(), 2),
            ("replayed".to_string(), 6),
            ("stale".to_string(), 1)
        ]
    );
}

#[test]
fn rust_signed_messages_verify_in_python() {
    let dir = tempfile::tempdir().unwrap();
    let types = dir.path().join("py");
    python_types(&types);
    let (key, path) = key_file(dir.path());
    let security = Security::Keyed(key);
    let mut signer = Signer::new(&security, "rust");

    let mut lines = String::new();
    let mut add = |channel: &str, data: Vec<u8>| {
        lines.push_str(&format!(
            "{}\n",
            serde_json::json!({"channel": channel, "hex": hex(&data)})
        ));
    };
    let mut plan = Plan {
        plan_id: 9,
        num_steps: 1,
        steps: vec![PlanStep {
            step: PlanStep::STEP_OPEN_HAND,
            label: "release".into(),
            hand: "left".into(),
            ..Default::default()
        }],
        ..Default::default()
    };
    signer.sign("PLAN", &mut plan);
    add("PLAN", plan.encode().unwrap());
    let mut task = TaskRequest {
        task_id: 2,
        task: TaskRequest::TASK_GO_HOME,
        ..Default::default()
    };
    signer.sign("TASK_REQUEST", &mut task);
    add("TASK_REQUEST", task.encode().unwrap());
    let mut scene = MocapScene {
        seq: 3,
        num_bodies: 1,
        bodies: vec![Body {
            name: "can".into(),
            kind: Body::KIND_TARGET_OBJECT,
            ..Default::default()
        }],
        ..Default::default()
    };
    signer.sign("MOCAP_SCENE", &mut scene);
    add("MOCAP_SCENE", scene.encode().unwrap());
    let mut state = RobotState {
        robot: "hrp2".into(),
        num_joints: 1,
        joint_names: vec!["j".into()],
        positions: vec![0.1],
        velocities: vec![0.0],
        ..Default::default()
    };
    signer.sign("ROBOT_STATE", &mut state);
    add("ROBOT_STATE", state.encode().unwrap());
    let mut reset = ResetRequest {
        reason: "from rust".into(),
        ..Default::default()
    };
    signer.sign("EXECUTOR_RESET", &mut reset);
    add("EXECUTOR_RESET", reset.encode().unwrap());
    let counters = [
        plan.auth.counter,
        task.auth.counter,
        scene.auth.counter,
        state.auth.counter,
        reset.auth.counter,
    ];

    let code = format!("{PRELUDE}{PYTHON_VERIFIES}");
    let out = run_python(&types, &code, &[path.to_str().unwrap()], &lines);
    let results: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(results.len(), 5, "{out}");
    for (r, counter) in results.iter().zip(counters) {
        assert_eq!(r["ok"], true, "{r}");
        assert_eq!(r["other_channel"], false, "{r}");
        assert_eq!(r["flipped"], false, "{r}");
        assert_eq!(r["other_key"], false, "{r}");
        assert_eq!(r["sender"], "rust", "{r}");
        assert_eq!(r["counter"], counter, "{r}");
        assert_eq!(r["reencoded"], true, "{r}");
    }
}

#[test]
fn python_reads_the_key_files_rust_writes_and_refuses_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let (key, path) = key_file(dir.path());
    let bad = dir.path().join("bad.key");
    std::fs::write(&bad, "abcd\n").unwrap();
    // Python's tag of a Rust-signed message is the tag Rust gave it.
    let mut reset = ResetRequest {
        utime: 1,
        reason: "x".into(),
        ..Default::default()
    };
    Signer::new(&Security::Keyed(key), "k").sign("EXECUTOR_RESET", &mut reset);
    let data = reset.encode().unwrap();
    let code = r#"
import sys
sys.path.insert(0, sys.argv[1])
import lcm_auth
key = lcm_auth.read_key(sys.argv[2])
print(lcm_auth.tag_of(bytes.fromhex(sys.argv[4]), "EXECUTOR_RESET", key).hex())
try:
    lcm_auth.read_key(sys.argv[3])
    print("read a bad key")
except ValueError as e:
    print(e)
"#;
    let out = Command::new(python())
        .arg("-c")
        .arg(code)
        .arg(peer_script("lcm_auth.py").parent().unwrap())
        .arg(&path)
        .arg(&bad)
        .arg(hex(&data))
        .output()
        .unwrap();
    let out = expect_success("lcm_auth.read_key", out).stdout;
    let mut lines = out.lines();
    assert_eq!(lines.next().unwrap(), hex(&reset.auth.tag));
    let err = lines.next().unwrap();
    assert!(
        err.contains(bad.to_str().unwrap()) && err.contains("4 characters"),
        "{err}"
    );
}
