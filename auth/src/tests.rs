use super::*;

use lcm::Message;
use lcmtypes::grasp::{Body, PlanStep};

fn key(b: u8) -> Security {
    Security::Keyed(Key::from_bytes([b; KEY_LEN]))
}

fn plan() -> Plan {
    Plan {
        utime: 1,
        plan_id: 7,
        task_id: 3,
        num_steps: 1,
        steps: vec![PlanStep {
            label: "close".into(),
            step: PlanStep::STEP_CLOSE_HAND,
            hand: "right".into(),
            ..Default::default()
        }],
        ..Default::default()
    }
}

fn scene() -> MocapScene {
    MocapScene {
        utime: 5,
        seq: 1,
        num_bodies: 2,
        bodies: vec![
            Body {
                name: "can".into(),
                kind: Body::KIND_TARGET_OBJECT,
                ..Default::default()
            },
            Body {
                name: "table".into(),
                kind: Body::KIND_TABLE,
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

fn now() -> i64 {
    lcm::utime_now()
}

#[test]
fn sign_then_verify() {
    let sec = key(1);
    let mut signer = Signer::new(&sec, "planner");
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    let mut p = plan();
    signer.sign("PLAN", &mut p);
    assert_eq!(p.auth.sender, "planner");
    assert_ne!(p.auth.tag, [0; 32]);
    assert!(p.auth.counter >= p.auth.utime);
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
    // Other types.
    let mut s = scene();
    signer.sign("MOCAP_SCENE", &mut s);
    assert_eq!(verifier.check("MOCAP_SCENE", &s, now()), Ok(()));
    let mut r = ResetRequest {
        reason: "test".into(),
        ..Default::default()
    };
    signer.sign("EXECUTOR_RESET", &mut r);
    assert_eq!(verifier.check("EXECUTOR_RESET", &r, now()), Ok(()));
    let mut t = TaskRequest::default();
    signer.sign("TASK_REQUEST", &mut t);
    assert_eq!(verifier.check("TASK_REQUEST", &t, now()), Ok(()));
    let mut st = RobotState::default();
    signer.sign("ROBOT_STATE", &mut st);
    assert_eq!(verifier.check("ROBOT_STATE", &st, now()), Ok(()));
    assert_eq!(verifier.counts().total(), 0);
    // Survives the wire.
    let mut p2 = plan();
    signer.sign("PLAN", &mut p2);
    let decoded = Plan::decode(&p2.encode().unwrap()).unwrap();
    assert_eq!(verifier.check("PLAN", &decoded, now()), Ok(()));
}

#[test]
fn tag_is_the_last_32_bytes_and_matches_the_definition() {
    let sec = key(9);
    let mut p = plan();
    Signer::new(&sec, "planner").sign("PLAN", &mut p);
    let wire = p.encode().unwrap();
    assert_eq!(wire[wire.len() - 32..], p.auth.tag);
    // The definition: HMAC(key, channel ‖ 0 ‖ encoding with a zero tag).
    let mut zeroed = p.clone();
    zeroed.auth.tag = [0; 32];
    let mut mac = HmacSha256::new_from_slice(&[9; 32]).unwrap();
    mac.update(b"PLAN\0");
    mac.update(&zeroed.encode().unwrap());
    assert_eq!(mac.finalize().into_bytes().as_slice(), &p.auth.tag);
}

#[test]
fn wrong_key_is_a_bad_tag() {
    let mut p = plan();
    Signer::new(&key(1), "planner").sign("PLAN", &mut p);
    let mut verifier = Verifier::new(&key(2), DEFAULT_WINDOW);
    let r = verifier.check("PLAN", &p, now()).unwrap_err();
    assert_eq!(
        r,
        Refusal::BadTag {
            sender: "planner".into()
        }
    );
    assert_eq!(r.reason(), "bad tag");
    assert_eq!(verifier.counts().total(), 1);
}

#[test]
fn flipped_byte_in_the_body_is_a_bad_tag() {
    let sec = key(1);
    let mut p = plan();
    Signer::new(&sec, "planner").sign("PLAN", &mut p);
    let mut wire = p.encode().unwrap();
    // Every byte of the body before the auth field, and one of the counter.
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    for i in 8..wire.len() - 32 {
        wire[i] ^= 0x01;
        if let Ok(m) = Plan::decode(&wire) {
            let r = verifier.check("PLAN", &m, now()).unwrap_err();
            assert!(
                matches!(r, Refusal::BadTag { .. } | Refusal::Unsigned),
                "byte {i}: {r:?}"
            );
        }
        wire[i] ^= 0x01;
    }
    // A flipped tag byte.
    let mut q = p.clone();
    q.auth.tag[31] ^= 0x80;
    assert_eq!(
        verifier.check("PLAN", &q, now()).unwrap_err().reason(),
        "bad tag"
    );
    // A changed field.
    let mut q = p.clone();
    q.plan_id += 1;
    assert_eq!(
        verifier.check("PLAN", &q, now()).unwrap_err().reason(),
        "bad tag"
    );
    // The untouched message still verifies (refusals did not move its state).
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
}

#[test]
fn another_channel_is_a_bad_tag() {
    let sec = key(1);
    let mut p = plan();
    Signer::new(&sec, "planner").sign("PLAN", &mut p);
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    assert_eq!(
        verifier.check("PLAN_B", &p, now()).unwrap_err().reason(),
        "bad tag"
    );
}

#[test]
fn unsigned_messages() {
    let mut verifier = Verifier::new(&key(1), DEFAULT_WINDOW);
    assert_eq!(
        verifier.check("PLAN", &plan(), now()),
        Err(Refusal::Unsigned)
    );
    // A sender but no tag: unsigned too.
    let mut p = plan();
    Signer::new(&Security::Insecure, "planner").sign("PLAN", &mut p);
    assert_eq!(p.auth.sender, "planner");
    assert_eq!(p.auth.tag, [0; 32]);
    assert!(p.auth.counter > 0 && p.auth.utime > 0);
    let r = verifier.check("PLAN", &p, now()).unwrap_err();
    assert_eq!(r, Refusal::Unsigned);
    assert_eq!(r.reason(), "unsigned");
    assert_eq!(
        verifier.counts().list()[0],
        ("unsigned".to_string(), 2),
        "{:?}",
        verifier.counts()
    );
}

#[test]
fn replay_is_refused() {
    let sec = key(1);
    let mut signer = Signer::new(&sec, "planner");
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    let mut p = plan();
    signer.sign("PLAN", &mut p);
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
    let r = verifier.check("PLAN", &p, now()).unwrap_err();
    assert_eq!(
        r,
        Refusal::Replayed {
            sender: "planner".into(),
            counter: p.auth.counter,
            last: p.auth.counter
        }
    );
    assert_eq!(r.reason(), "replayed");
    assert_eq!(
        r.describe("PLAN"),
        format!(
            "PLAN from planner replayed: counter {0} is not above the last seen, {0}",
            p.auth.counter
        )
    );
    // The same counter on another channel, or from another sender, is its own sequence.
    let mut s = scene();
    signer.sign("MOCAP_SCENE", &mut s);
    assert_eq!(verifier.check("MOCAP_SCENE", &s, now()), Ok(()));
    let mut other = plan();
    Signer::new(&sec, "lcmtool").sign("PLAN", &mut other);
    assert_eq!(verifier.check("PLAN", &other, now()), Ok(()));
    assert_eq!(verifier.counts().list()[2], ("replayed".to_string(), 1));
}

#[test]
fn reordered_messages_are_refused() {
    let sec = key(1);
    let mut signer = Signer::new(&sec, "planner");
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    let mut first = plan();
    let mut second = plan();
    signer.sign("PLAN", &mut first);
    signer.sign("PLAN", &mut second);
    assert!(second.auth.counter > first.auth.counter);
    assert_eq!(verifier.check("PLAN", &second, now()), Ok(()));
    assert_eq!(
        verifier.check("PLAN", &first, now()).unwrap_err().reason(),
        "replayed"
    );
}

#[test]
fn counters_rise_across_restarts() {
    let sec = key(1);
    let mut a = plan();
    let mut b = plan();
    let mut signer = Signer::new(&sec, "planner");
    for _ in 0..1000 {
        signer.sign("PLAN", &mut a);
    }
    // A new signer (a restarted process) starts from the clock, above the old one's counters
    // as long as it signed fewer than one message per microsecond.
    std::thread::sleep(Duration::from_millis(2));
    Signer::new(&sec, "planner").sign("PLAN", &mut b);
    assert!(b.auth.counter > a.auth.counter);
}

#[test]
fn stale_either_way() {
    let sec = key(1);
    let mut signer = Signer::new(&sec, "planner");
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    let mut p = plan();
    signer.sign("PLAN", &mut p);
    let t = p.auth.utime;
    // From the past.
    let r = verifier.check("PLAN", &p, t + 2_000_001).unwrap_err();
    match &r {
        Refusal::Stale { sender, skew_s } => {
            assert_eq!(sender, "planner");
            assert!((skew_s + 2.000001).abs() < 1e-9, "{skew_s}");
        }
        other => panic!("{other:?}"),
    }
    assert!(r.describe("PLAN").contains("behind"), "{r}");
    // From the future.
    let r = verifier.check("PLAN", &p, t - 2_000_001).unwrap_err();
    assert!(matches!(r, Refusal::Stale { skew_s, .. } if skew_s > 2.0));
    assert!(r.to_string().contains("ahead of"), "{r}");
    // The edges of the window are inside it; a refusal did not move the counter on.
    assert_eq!(verifier.check("PLAN", &p, t + 2_000_000), Ok(()));
    let mut q = plan();
    signer.sign("PLAN", &mut q);
    assert_eq!(verifier.check("PLAN", &q, q.auth.utime - 2_000_000), Ok(()));
    assert_eq!(verifier.counts().list()[3], ("stale".to_string(), 2));
    // A narrower window.
    let mut narrow = Verifier::new(&sec, Duration::from_millis(10));
    assert_eq!(
        narrow
            .check("PLAN", &q, q.auth.utime + 20_000)
            .unwrap_err()
            .reason(),
        "stale"
    );
}

#[test]
fn order_of_checks() {
    let sec = key(1);
    let mut verifier = Verifier::new(&sec, DEFAULT_WINDOW);
    let mut p = plan();
    Signer::new(&sec, "planner").sign("PLAN", &mut p);
    // Bad tag before stale.
    let mut q = p.clone();
    q.plan_id = 99;
    assert_eq!(
        verifier
            .check("PLAN", &q, now() + 60_000_000)
            .unwrap_err()
            .reason(),
        "bad tag"
    );
    // Stale before replayed.
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
    assert_eq!(
        verifier
            .check("PLAN", &p, now() + 60_000_000)
            .unwrap_err()
            .reason(),
        "stale"
    );
}

#[test]
fn insecure_accepts_everything() {
    let mut verifier = Verifier::new(&Security::Insecure, DEFAULT_WINDOW);
    let mut p = plan();
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
    p.auth.tag = [7; 32];
    assert_eq!(verifier.check("PLAN", &p, now()), Ok(()));
    assert_eq!(verifier.check("PLAN", &p, 0), Ok(()));
    assert_eq!(verifier.counts().total(), 0);
    assert!(Security::Insecure.is_insecure());
    assert!(!key(1).is_insecure());
}

#[test]
fn refusal_counts() {
    let mut c = RefusalCounts::default();
    assert_eq!(
        c.list(),
        vec![
            ("unsigned".to_string(), 0),
            ("bad tag".to_string(), 0),
            ("replayed".to_string(), 0),
            ("stale".to_string(), 0)
        ]
    );
    c.add("stale");
    c.add("zz other");
    c.add("aa other");
    c.add("stale");
    c.add("unsigned");
    let names: Vec<_> = c.list().into_iter().map(|(r, _)| r).collect();
    assert_eq!(
        names,
        ["unsigned", "bad tag", "replayed", "stale", "aa other", "zz other"]
    );
    assert_eq!(c.list()[3].1, 2);
    assert_eq!(c.total(), 5);
}

#[test]
fn key_file_round_trip_and_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("key");
    let k = Key::generate().unwrap();
    assert_ne!(k, Key::generate().unwrap());
    k.write_new(&path).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o600);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.len(), 65);
    assert!(text.ends_with('\n'));
    assert_eq!(Key::read(&path).unwrap(), k);
    // Never overwritten.
    let e = Key::generate().unwrap().write_new(&path).unwrap_err();
    assert!(matches!(e, Error::KeyExists { .. }), "{e}");
    assert!(e.to_string().contains(&path.display().to_string()));
    assert_eq!(Key::read(&path).unwrap(), k);
    // Without the newline, with CRLF, in upper case.
    let p2 = dir.path().join("k2");
    std::fs::write(&p2, text.trim_end().to_uppercase()).unwrap();
    assert_eq!(Key::read(&p2).unwrap(), k);
    std::fs::write(&p2, format!("{}\r\n", text.trim_end())).unwrap();
    assert_eq!(Key::read(&p2).unwrap(), k);
    // Debug hides the bytes.
    assert_eq!(format!("{k:?}"), "Key(..)");
}

#[test]
fn bad_key_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing");
    let e = Key::read(&missing).unwrap_err();
    assert!(matches!(e, Error::ReadKey { .. }));
    assert!(
        e.to_string().contains(&missing.display().to_string()),
        "{e}"
    );

    let cases: &[(&str, &str)] = &[
        ("", "empty"),
        ("\n", "empty"),
        ("abcd\n", "4 characters"),
        (&"a".repeat(66), "66 characters"),
        (
            &format!("{}\n\n", "a".repeat(64)),
            "65 characters on more than one line",
        ),
        (
            &format!("{}g", "a".repeat(63)),
            "character 64 is not a hex digit",
        ),
        (
            &format!(" {}", "a".repeat(63)),
            "character 1 is not a hex digit",
        ),
    ];
    for (i, (content, expect)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{i}"));
        std::fs::write(&p, content).unwrap();
        let e = Key::read(&p).unwrap_err();
        let s = e.to_string();
        assert!(matches!(e, Error::BadKey { .. }), "{s}");
        assert!(s.contains(&p.display().to_string()), "{s}");
        assert!(s.contains(expect), "{content:?}: {s}");
        assert!(s.contains("64 hex characters"), "{s}");
    }
}

#[test]
fn key_args() {
    use clap::Parser;
    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        key: KeyArgs,
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("key");
    let k = Key::generate().unwrap();
    k.write_new(&path).unwrap();

    // Not through the environment: the test process's environment is shared.
    let none = KeyArgs {
        key_file: None,
        insecure: false,
    };
    let e = none.security().unwrap_err();
    assert_eq!(
        e.to_string(),
        "no key: give --key-file FILE, set GRASP_STACK_KEY_FILE=FILE, or run with --insecure"
    );
    let both = KeyArgs {
        key_file: Some(path.clone()),
        insecure: true,
    };
    assert!(both
        .security()
        .unwrap_err()
        .to_string()
        .starts_with("--insecure and a key file exclude each other"));
    let cli = Cli::try_parse_from(["x", "--insecure"]).unwrap();
    assert!(cli.key.security().unwrap().is_insecure());
    let cli = Cli::try_parse_from(["x".as_ref(), "--key-file".as_ref(), path.as_os_str()]).unwrap();
    assert_eq!(cli.key.security().unwrap(), Security::Keyed(k));
    let cli = Cli::try_parse_from(["x", "--key-file", "/nonexistent/key"]).unwrap();
    assert!(cli
        .key
        .security()
        .unwrap_err()
        .to_string()
        .contains("/nonexistent/key"));
}
