//! The safe wrapper of liblcm, in one process over LCM's `memq://` provider: typed
//! subscriptions deliver decoded messages and decode failures, raw ones every message, the
//! handler thread stops cleanly, and bad URLs are errors.

use std::process::Command;
use std::time::{Duration, Instant};

use integration_tests::{built_bin, command_ok};
use lcm::{Error, Lcm, Message};
use lcmtypes::grasp::{Pose, StopRequest};

const WAIT: Duration = Duration::from_secs(5);

#[test]
fn typed_subscription_delivers_messages_and_decode_failures() {
    let lcm = Lcm::new(Some("memq://")).unwrap();
    let poses = lcm.subscribe::<Pose>("POSE.*").unwrap();
    let raw = lcm.subscribe_raw(".*").unwrap();
    let handler = lcm.spawn_handler(Duration::from_millis(20));

    let pose = Pose {
        position: [0.1, 0.2, 0.3],
        orientation: [0.0, 1.0, 0.0, 0.0],
    };
    lcm.publish("POSE_A", &pose).unwrap();
    let stop = StopRequest {
        utime: 3,
        reason: "wrong type on this channel".into(),
    };
    lcm.publish("POSE_B", &stop).unwrap();
    lcm.publish_raw("POSE_C", &pose.encode().unwrap()[..30])
        .unwrap();
    lcm.publish("OTHER", &stop).unwrap();

    let got = poses.receiver().recv_timeout(WAIT).unwrap().unwrap();
    assert_eq!((got.channel.as_str(), &got.msg), ("POSE_A", &pose));
    assert!(got.recv_utime > 0);
    let wrong = poses.receiver().recv_timeout(WAIT).unwrap().unwrap_err();
    assert_eq!(wrong.raw.channel, "POSE_B");
    assert!(
        matches!(wrong.error, Error::WrongFingerprint { found, .. } if found == StopRequest::FINGERPRINT)
    );
    let short = poses.receiver().recv_timeout(WAIT).unwrap().unwrap_err();
    assert!(matches!(short.error, Error::Truncated { .. }), "{short}");
    assert!(short.to_string().contains("POSE_C"));
    // OTHER does not match POSE.*; the raw subscription saw all four, in order.
    let channels: Vec<String> = (0..4)
        .map(|_| raw.receiver().recv_timeout(WAIT).unwrap().channel)
        .collect();
    assert_eq!(channels, ["POSE_A", "POSE_B", "POSE_C", "OTHER"]);
    assert!(poses.receiver().try_recv().is_err());

    // Stopping joins the thread within a poll period or so.
    let t = Instant::now();
    handler.stop().unwrap();
    assert!(t.elapsed() < Duration::from_secs(2));
}

#[test]
fn dropped_subscription_stops_delivering() {
    let lcm = Lcm::new(Some("memq://")).unwrap();
    let keep = lcm.subscribe_raw("A").unwrap();
    let gone = lcm.subscribe_raw("A").unwrap();
    drop(gone);
    let _h = lcm.spawn_handler(Duration::from_millis(20));
    lcm.publish_raw("A", b"x").unwrap();
    assert_eq!(keep.receiver().recv_timeout(WAIT).unwrap().data, b"x");
}

#[test]
fn bad_urls_and_names_are_errors() {
    let err = Lcm::new(Some("nosuchprovider://x")).unwrap_err();
    assert!(matches!(err, Error::Create { .. }), "{err}");
    assert!(err.to_string().contains("nosuchprovider://x"));
    let err = Lcm::new(Some("memq://\0")).unwrap_err();
    assert!(matches!(err, Error::Nul { .. }));
    let lcm = Lcm::new(Some("memq://")).unwrap();
    assert!(matches!(
        lcm.publish_raw("A\0B", b""),
        Err(Error::Nul { .. })
    ));
    // A message that cannot be encoded is never sent.
    let bad = lcmtypes::grasp::MocapScene {
        num_bodies: 1,
        ..Default::default()
    };
    let err = lcm.publish("MOCAP_SCENE", &bad).unwrap_err();
    assert!(
        matches!(
            err,
            Error::LengthMismatch {
                field: "bodies",
                expected: 1,
                actual: 0
            }
        ),
        "{err}"
    );
}

#[test]
fn lcm_default_url_is_honoured() {
    let out = command_ok(
        Command::new(built_bin("lcmtool"))
            .args(["echo", "--timeout", "0.2"])
            .env("LCM_DEFAULT_URL", "memq://"),
    );
    assert!(out.stderr.contains("on memq://"), "{}", out.stderr);
}
