//! The generated Rust against `lcm-gen`: fingerprints of every type equal to those of
//! Debian's `lcm-gen` 1.3.1 (and of PyPI's 1.5 when installed); every type round-trips in Rust;
//! and messages pass both ways between Rust and the Python classes `lcm-gen -p` writes.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use integration_tests::samples::{json_close, sample, type_set};
use integration_tests::{
    all_type_infos, command_ok, hex, lcm_gen_python, peer_script, pypi_lcm_gen, python, unhex,
    DEBIAN_LCM_GEN,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

fn python_fingerprints(lcm_gen: &str) -> BTreeMap<String, u64> {
    let dir = tempfile::tempdir().unwrap();
    lcm_gen_python(lcm_gen, dir.path()).unwrap();
    command_ok(
        Command::new(python())
            .arg(peer_script("lcm_python_peer.py"))
            .arg(dir.path())
            .arg("fingerprints"),
    )
    .stdout
    .lines()
    .map(|l| {
        let (name, fp) = l.split_once(' ').unwrap();
        (name.to_string(), u64::from_str_radix(&fp[2..], 16).unwrap())
    })
    .collect()
}

fn rust_fingerprints() -> BTreeMap<String, u64> {
    all_type_infos()
        .into_iter()
        .map(|t| (t.name.to_string(), t.fingerprint))
        .collect()
}

#[test]
fn fingerprints_equal_debian_lcm_gen() {
    let reference = python_fingerprints(DEBIAN_LCM_GEN);
    assert!(
        reference.len() >= 11 + 8,
        "lcm-gen produced {} types",
        reference.len()
    );
    assert_eq!(rust_fingerprints(), reference);
}

#[test]
fn fingerprints_equal_pypi_lcm_gen() {
    // PyPI's lcm ships lcm-gen 1.5, a second, newer implementation of the same algorithm.
    let path = pypi_lcm_gen().unwrap();
    assert_eq!(rust_fingerprints(), python_fingerprints(&path));
}

fn samples_of_every_type(per_type: usize) -> Vec<(&'static lcm::TypeInfo, Value)> {
    let set = type_set();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut out = Vec::new();
    for t in all_type_infos() {
        for _ in 0..per_type {
            out.push((t, sample(&set, t.name, &mut rng, 2)));
        }
    }
    out
}

#[test]
fn every_type_round_trips_in_rust() {
    for (t, v) in samples_of_every_type(20) {
        let bytes = (t.encode_json)(v.clone()).unwrap_or_else(|e| panic!("{}: {e}\n{v}", t.name));
        assert_eq!(lcm::fingerprint_of(&bytes), Some(t.fingerprint));
        let back = (t.decode_json)(&bytes).unwrap_or_else(|e| panic!("{}: {e}", t.name));
        assert_eq!(back, v, "{}", t.name);
        // Every strict prefix is an error, never a panic or a wrong value.
        for cut in [0, 7, 8, bytes.len() / 2, bytes.len() - 1] {
            if cut < bytes.len() {
                assert!(
                    (t.decode_json)(&bytes[..cut]).is_err(),
                    "{} cut at {cut}",
                    t.name
                );
            }
        }
    }
}

/// Types whose lcm-gen Python classes cannot be instantiated (see tests/lcm/all_constructs.lcm).
const PYTHON_CANNOT_BUILD: &[&str] = &["lcmtest.enums_t"];

#[test]
fn rust_and_python_decode_each_others_messages() {
    let dir = tempfile::tempdir().unwrap();
    lcm_gen_python(&pypi_lcm_gen().unwrap(), dir.path()).unwrap();
    let mut peer = Command::new(python())
        .arg(peer_script("lcm_python_peer.py"))
        .arg(dir.path())
        .arg("reencode")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    let mut to_py = peer.stdin.take().unwrap();
    let mut from_py = BufReader::new(peer.stdout.take().unwrap());
    let mut checked = 0;
    for (t, v) in samples_of_every_type(10) {
        if PYTHON_CANNOT_BUILD.contains(&t.name) {
            continue;
        }
        let rust_bytes = (t.encode_json)(v.clone()).unwrap();
        writeln!(
            to_py,
            "{}",
            json!({"type": t.name, "hex": hex(&rust_bytes)})
        )
        .unwrap();
        let mut line = String::new();
        from_py.read_line(&mut line).unwrap();
        let answer: Value = serde_json::from_str(&line).unwrap();
        assert!(
            answer.get("error").is_none(),
            "{}: Python says {}",
            t.name,
            answer["error"]
        );
        // Rust -> Python: Python's reading of Rust's bytes has the same fields.
        assert!(
            json_close(&answer["json"], &v),
            "{}:\npython {}\nrust   {v}",
            t.name,
            answer["json"]
        );
        // Python -> Rust: Python's own encoding is byte for byte Rust's, and Rust decodes it.
        let py_bytes = unhex(answer["hex"].as_str().unwrap());
        assert_eq!(hex(&py_bytes), hex(&rust_bytes), "{}", t.name);
        assert_eq!((t.decode_json)(&py_bytes).unwrap(), v, "{}", t.name);
        checked += 1;
    }
    drop(to_py);
    assert!(peer.wait().unwrap().success());
    assert!(checked >= 190, "checked {checked}");
}

#[test]
fn python_rejects_what_rust_rejects_on_fingerprint() {
    // A message encoded as one type and decoded as another fails on both sides: in Rust with
    // WrongFingerprint, in the Python classes of PyPI's lcm-gen with their decode error.
    use lcm::Message;
    let pose = lcmtypes::grasp::Pose {
        position: [0.1, 0.2, 0.3],
        orientation: [1.0, 0.0, 0.0, 0.0],
    };
    let body = lcmtypes::grasp::Body {
        name: "object1".into(),
        kind: lcmtypes::grasp::Body::KIND_TARGET_OBJECT,
        pose: pose.clone(),
        model: "object1".into(),
    };
    let (pose_bytes, body_bytes) = (pose.encode().unwrap(), body.encode().unwrap());
    let err = lcmtypes::grasp::Body::decode(&pose_bytes).unwrap_err();
    assert!(matches!(err, lcm::Error::WrongFingerprint { .. }), "{err}");
    let err = lcmtypes::grasp::Pose::decode(&body_bytes).unwrap_err();
    assert!(matches!(err, lcm::Error::WrongFingerprint { .. }), "{err}");

    let dir = tempfile::tempdir().unwrap();
    lcm_gen_python(&pypi_lcm_gen().unwrap(), dir.path()).unwrap();
    // Each request: (type Python decodes as, bytes, whether Python must accept them). The
    // right types first, so that a rejection is about the fingerprint.
    let requests = [
        ("grasp.pose_t", &pose_bytes, true),
        ("grasp.body_t", &body_bytes, true),
        ("grasp.body_t", &pose_bytes, false),
        ("grasp.pose_t", &body_bytes, false),
    ];
    let input: String = requests
        .iter()
        .map(|(t, b, _)| format!("{}\n", json!({"type": t, "hex": hex(b)})))
        .collect();
    let mut peer = Command::new(python())
        .arg(peer_script("lcm_python_peer.py"))
        .arg(dir.path())
        .arg("reencode")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs");
    peer.stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let ran =
        integration_tests::expect_success("the Python peer", peer.wait_with_output().unwrap());
    let answers: Vec<Value> = ran
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), requests.len(), "{}", ran.stdout);
    for ((t, bytes, accepted), answer) in requests.iter().zip(&answers) {
        if *accepted {
            assert!(answer.get("error").is_none(), "{t}: Python says {answer}");
            assert_eq!(unhex(answer["hex"].as_str().unwrap()), **bytes, "{t}");
        } else {
            let error = answer["error"]
                .as_str()
                .unwrap_or_else(|| panic!("{t}: Python decoded bytes of another type: {answer}"));
            // lcm-gen's Python: `if buf.read(8) != _get_packed_fingerprint(): raise
            // ValueError("Decode error")`.
            assert!(error.starts_with("ValueError"), "{t}: {error}");
        }
    }
}
