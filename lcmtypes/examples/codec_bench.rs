//! Times our codec's encode + decode of `robot_state_t` and `mocap_scene_t`, for
//! `peers/codec/run`, which times lcm-gen's C and Python code on the same messages beside it.
//!
//! The messages are the contract's examples (`lcmtypes/examples/*.json`). Each repetition is
//! a timed loop of encode into one reused buffer, then decode of that buffer; it prints one
//! JSON object per message on stdout:
//! `{"message": "robot_state_t", "bytes": 493, "ns": [...], "ns_decode_into": [...]}`, with
//! the nanoseconds per encode + decode of each repetition: `ns` decoding a new value each
//! time (`Message::decode`, as lcm-gen's C decoder fills a new struct: what the peers are
//! compared with), `ns_decode_into` decoding into one value kept across the loop
//! (`Message::decode_into`, which reuses its strings and vectors).
//!
//! `codec_bench --dump DIR` writes the encoded messages to `DIR/<message>.bin` instead, so
//! that the peers decode (and check that they re-encode to) the very bytes timed here.
//!
//! Options: `--reps N` (default 7), `--target-ms MS` (the length of one repetition, default
//! 200), `--iters N` (N operations per repetition instead, with no calibration: for counting
//! instructions under valgrind, where time is no guide).

use std::hint::black_box;
use std::time::{Duration, Instant};

use lcm::Message;
use lcmtypes::grasp::{MocapScene, RobotState};

/// The command line, parsed.
struct Args {
    reps: usize,
    target: Duration,
    iters: Option<u64>,
    dump: Option<std::path::PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        reps: 7,
        target: Duration::from_millis(200),
        iters: None,
        dump: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--reps" => args.reps = value()?.parse().map_err(|e| format!("--reps: {e}"))?,
            "--target-ms" => {
                let ms: u64 = value()?.parse().map_err(|e| format!("--target-ms: {e}"))?;
                args.target = Duration::from_millis(ms);
            }
            "--iters" => args.iters = Some(value()?.parse().map_err(|e| format!("--iters: {e}"))?),
            "--dump" => args.dump = Some(value()?.into()),
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    Ok(args)
}

fn example<M: serde::de::DeserializeOwned>(json: &str) -> M {
    serde_json::from_str(json).expect("the contract's examples parse")
}

/// How the timed loop decodes.
#[derive(Clone, Copy)]
enum Decode {
    /// `Message::decode`: a new value each time, as lcm-gen's C decoder fills a new struct
    /// (what the peers are compared with).
    Fresh,
    /// `Message::decode_into` one value kept across the loop, reusing its allocations.
    Into,
}

/// Encodes into `buf` and decodes it again, `iters` times; the time taken.
fn run<M: Message + Default>(msg: &M, buf: &mut Vec<u8>, iters: u64, how: Decode) -> Duration {
    let mut into = M::default();
    let start = Instant::now();
    for _ in 0..iters {
        black_box(msg).encode_into(buf).expect("encodes");
        match how {
            Decode::Fresh => {
                let back = M::decode(black_box(buf)).expect("decodes");
                black_box(&back);
            }
            Decode::Into => {
                into.decode_into(black_box(buf)).expect("decodes");
                black_box(&into);
            }
        }
    }
    start.elapsed()
}

/// The nanoseconds per encode + decode of each of the repetitions `args` asks for.
fn time<M: Message + Default>(msg: &M, args: &Args, how: Decode) -> Vec<f64> {
    let mut buf = Vec::new();
    let iters = match args.iters {
        Some(iters) => iters,
        None => {
            // Calibrate: double the loop until it takes a tenth of the target (this warms up
            // too).
            let mut iters = 1_u64;
            let per_op = loop {
                let t = run(msg, &mut buf, iters, how);
                if t >= args.target / 10 {
                    break t.as_secs_f64() / iters as f64;
                }
                iters *= 2;
            };
            ((args.target.as_secs_f64() / per_op) as u64).max(1)
        }
    };
    (0..args.reps)
        .map(|_| run(msg, &mut buf, iters, how).as_nanos() as f64 / iters as f64)
        .collect()
}

/// Checks what the timed loop relies on, and returns the encoded size: the size computed up
/// front is exact, and both ways of decoding give the message back (`decode_into` both into
/// an empty value, pushing every element, and into one that holds the message already,
/// decoding into every element in place).
fn check_message<M: Message + Default + PartialEq + std::fmt::Debug>(msg: &M) -> usize {
    let bytes = msg.encode().expect("the examples encode");
    assert_eq!(msg.encoded_size(), bytes.len(), "{}", M::TYPE_NAME);
    assert_eq!(
        &M::decode(&bytes).expect("decodes"),
        msg,
        "{}",
        M::TYPE_NAME
    );
    let mut into = M::default();
    for _ in 0..2 {
        into.decode_into(&bytes).expect("decodes");
        assert_eq!(&into, msg, "{}", M::TYPE_NAME);
    }
    bytes.len()
}

fn format_ns(ns: &[f64]) -> String {
    let ns: Vec<String> = ns.iter().map(|n| format!("{n:.1}")).collect();
    format!("[{}]", ns.join(", "))
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("codec_bench: {e}");
            std::process::exit(2);
        }
    };
    let state: RobotState = example(include_str!("robot_state.json"));
    let scene: MocapScene = example(include_str!("mocap_scene.json"));
    if let Some(dir) = &args.dump {
        for (name, bytes) in [
            ("robot_state_t", state.encode()),
            ("mocap_scene_t", scene.encode()),
        ] {
            let path = dir.join(format!("{name}.bin"));
            let bytes = bytes.expect("the examples encode");
            if let Err(e) = std::fs::write(&path, bytes) {
                eprintln!("codec_bench: {}: {e}", path.display());
                std::process::exit(1);
            }
        }
        return;
    }
    let rows = [
        (
            "robot_state_t",
            check_message(&state),
            time(&state, &args, Decode::Fresh),
            time(&state, &args, Decode::Into),
        ),
        (
            "mocap_scene_t",
            check_message(&scene),
            time(&scene, &args, Decode::Fresh),
            time(&scene, &args, Decode::Into),
        ),
    ];
    for (name, bytes, ns, ns_into) in rows {
        println!(
            "{{\"message\": \"{name}\", \"bytes\": {bytes}, \"ns\": {}, \"ns_decode_into\": {}}}",
            format_ns(&ns),
            format_ns(&ns_into)
        );
    }
}
