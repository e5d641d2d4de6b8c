//! The decoder checks shared by the fuzz target (`fuzz/fuzz_targets/decode.rs`, which includes
//! this file with `#[path]`) and the regression test (`lcmtypes/tests/fuzz_regressions.rs`),
//! and the generators of the seed corpus and of the hand-written edge cases.
//!
//! For any bytes and every type, [`check_all`] decodes the bytes as they are and with their
//! first eight bytes replaced by the type's fingerprint (so that the body decoder is reached),
//! and checks (by panicking otherwise) that:
//! - the typed decoder and the registry's JSON decoder agree (both fail with the same error,
//!   or both succeed);
//! - decoding into a value that held the type's previous input (`decode_into`) gives what a
//!   fresh decode gives, error included; `encoded_size` is the encoding's length, and
//!   `encode_into` a used buffer gives the bytes of `encode`;
//! - a decoded value encodes again, to exactly the input bytes (the wire format has one
//!   encoding per value), and decoding that gives an equal value (compared as encoded bytes
//!   too, since a NaN is not equal to itself);
//! - the JSON of a decoded value encodes to the input bytes (unless it holds a `null`: serde
//!   writes NaN and infinities as `null`, which does not read back as a number).
//!
//! - decoding holds no more heap than a small multiple of the input's size
//!   ([`decode_heap_bound`]).
//!
//! [`LimitedAlloc`], the global allocator of both, counts the heap bytes each thread holds
//! (for the last check) and makes any single allocation larger than [`ALLOC_LIMIT`] abort, so
//! that an allocation sized by an unchecked length fails loudly even where libFuzzer's
//! `-malloc_limit_mb` cannot see it (it needs a sanitizer's malloc hooks).

#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fmt::Debug;

use lcm::Message;
use lcmtypes::grasp::{
    Auth, Body, ExecutorStatus, JointTrajectory, MocapScene, Plan, PlanStep, PlannerStatus, Pose,
    ResetRequest, RobotState, StopRequest, TaskRequest, TaskState, TaskStatus,
};

/// One concrete message type, reached through its typed API.
#[derive(Clone, Copy)]
pub struct Typed {
    /// `package.name`.
    pub name: &'static str,
    /// Its fingerprint.
    pub fingerprint: u64,
    /// [`check_as`] for this type.
    pub check: fn(&[u8]) -> lcm::Result<()>,
}

const fn typed<M: Message + PartialEq + Clone + Debug + 'static>() -> Typed {
    Typed {
        name: M::TYPE_NAME,
        fingerprint: M::FINGERPRINT,
        check: check_as::<M>,
    }
}

/// Every generated type, in the order of `lcmtypes::ALL_TYPES` ([`check_setup`] checks
/// it: a new `.lcm` type must be added here).
pub static TYPES: &[Typed] = &[
    typed::<Auth>(),
    typed::<Body>(),
    typed::<ExecutorStatus>(),
    typed::<JointTrajectory>(),
    typed::<MocapScene>(),
    typed::<PlanStep>(),
    typed::<Plan>(),
    typed::<PlannerStatus>(),
    typed::<Pose>(),
    typed::<ResetRequest>(),
    typed::<RobotState>(),
    typed::<StopRequest>(),
    typed::<TaskRequest>(),
    typed::<TaskState>(),
    typed::<TaskStatus>(),
];

/// Panics unless [`TYPES`] lists exactly the types of `lcmtypes::ALL_TYPES` and
/// [`LimitedAlloc`] is the global allocator.
pub fn check_setup() {
    check_allocator();
    let ours: Vec<_> = TYPES.iter().map(|t| (t.name, t.fingerprint)).collect();
    let all: Vec<_> = lcmtypes::ALL_TYPES
        .iter()
        .map(|t| (t.name, t.fingerprint))
        .collect();
    assert_eq!(
        ours, all,
        "lcmtypes/tests/fuzz_check/mod.rs: TYPES must list every type of lcmtypes::ALL_TYPES"
    );
}

/// The type named `name` (`package.name`).
pub fn typed_by_name(name: &str) -> Option<&'static Typed> {
    TYPES.iter().find(|t| t.name == name)
}

/// `data` with its first eight bytes replaced by `fingerprint` (or, when shorter, prefixed
/// with it).
pub fn with_fingerprint(fingerprint: u64, data: &[u8]) -> Vec<u8> {
    let body = data.get(8..).unwrap_or(data);
    let mut v = Vec::with_capacity(8 + body.len());
    v.extend_from_slice(&fingerprint.to_be_bytes());
    v.extend_from_slice(body);
    v
}

/// Runs [`check_as`] for every type on `data`, as it is and with each type's fingerprint.
pub fn check_all(data: &[u8]) {
    for t in TYPES {
        let _ = (t.check)(data);
        let _ = (t.check)(&with_fingerprint(t.fingerprint, data));
    }
}

/// Decodes `data` as an `M` and checks the decoder's invariants (see the module's doc),
/// panicking if one does not hold; returns the decode error, if any.
pub fn check_as<M: Message + PartialEq + Clone + Debug + 'static>(data: &[u8]) -> lcm::Result<()> {
    let name = M::TYPE_NAME;
    let info = lcmtypes::REGISTRY
        .by_name(name)
        .unwrap_or_else(|| panic!("{name} is not in lcmtypes::REGISTRY"));

    let (decoded, heap) = heap_peak_during(|| M::decode(data));
    assert!(
        heap <= decode_heap_bound(data.len()),
        "{name}: decoding {} bytes held {heap} heap bytes (more than {})",
        data.len(),
        decode_heap_bound(data.len())
    );
    // Decoding into a value that held the previous input of this type (reusing its strings and
    // vectors) must give the same result as a fresh decode, error included.
    let reused = last_value::<M>().map(|mut v| {
        let r = v.decode_into(data);
        (v, r)
    });
    if let Some((v, r)) = &reused {
        match (&decoded, r) {
            (Ok(x), Ok(())) => assert!(
                x.encode().ok() == v.encode().ok(),
                "{name}: decode_into a used value differs from decode"
            ),
            (Err(e), Err(re)) => assert_eq!(
                e.to_string(),
                re.to_string(),
                "{name}: decode_into fails differently from decode"
            ),
            (a, b) => panic!("{name}: decode gives {a:?}, decode_into a used value {b:?}"),
        }
    }
    let json = (info.decode_json)(data);
    let (x, json) = match (decoded, json) {
        (Ok(x), Ok(json)) => (x, json),
        (Err(e), Err(je)) => {
            assert_eq!(
                e.to_string(),
                je.to_string(),
                "{name}: typed and JSON decoders fail differently"
            );
            return Err(e);
        }
        (Ok(x), Err(je)) => panic!("{name}: typed decode gives {x:?} but JSON decode fails: {je}"),
        (Err(e), Ok(_)) => panic!("{name}: typed decode fails ({e}) but JSON decode succeeds"),
    };

    let bytes = x
        .encode()
        .unwrap_or_else(|e| panic!("{name}: decoded value does not encode: {e}\n{x:?}"));
    assert_eq!(
        x.encoded_size(),
        bytes.len(),
        "{name}: encoded_size is not the encoding's length"
    );
    // Into a buffer that held something else: the same bytes, the old ones gone.
    let mut buf = vec![0xA5; 3];
    x.encode_into(&mut buf)
        .unwrap_or_else(|e| panic!("{name}: encode_into fails where encode does not: {e}"));
    assert!(buf == bytes, "{name}: encode_into differs from encode");
    remember_value(&x);
    assert!(
        bytes == data,
        "{name}: re-encoding differs from the input\n input: {}\noutput: {}\n{x:?}",
        hex(data),
        hex(&bytes)
    );
    let y = M::decode(&bytes)
        .unwrap_or_else(|e| panic!("{name}: re-encoded value does not decode: {e}\n{x:?}"));
    let again = y
        .encode()
        .unwrap_or_else(|e| panic!("{name}: value decoded twice does not encode: {e}"));
    assert!(
        again == bytes,
        "{name}: second round trip changes the bytes"
    );
    // With a NaN inside, a value is not equal to itself; the byte comparison covers it.
    if x == x.clone() {
        assert_eq!(y, x, "{name}: round trip changes the value");
    }

    if !has_null(&json) {
        let from_json = (info.encode_json)(json.clone()).unwrap_or_else(|e| {
            panic!("{name}: JSON of a decoded value does not encode: {e}\n{json}")
        });
        assert!(
            from_json == data,
            "{name}: JSON round trip changes the bytes\n{json}"
        );
    }
    Ok(())
}

thread_local! {
    /// The last value of each type that decoded, for the decode_into check.
    static LAST: std::cell::RefCell<Vec<Box<dyn std::any::Any>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

fn last_value<M: Clone + 'static>() -> Option<M> {
    LAST.with(|l| {
        l.borrow()
            .iter()
            .find_map(|v| v.downcast_ref::<M>().cloned())
    })
}

fn remember_value<M: Clone + 'static>(x: &M) {
    LAST.with(|l| {
        let mut l = l.borrow_mut();
        l.retain(|v| !v.is::<M>());
        l.push(Box::new(x.clone()));
    });
}

fn has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(has_null),
        serde_json::Value::Object(o) => o.values().any(has_null),
        _ => false,
    }
}

/// Lower-case hex, for messages.
pub fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

/// The name of an error's variant (`Truncated`, `InvalidLength`, ...).
pub fn variant(e: &lcm::Error) -> String {
    let debug = format!("{e:?}");
    debug
        .split([' ', '{', '('])
        .next()
        .unwrap_or_default()
        .to_string()
}

/// The largest single allocation [`LimitedAlloc`] allows: 64 MiB, as `-malloc_limit_mb=64`.
pub const ALLOC_LIMIT: usize = 64 << 20;

/// How many heap bytes decoding `n` input bytes may hold at its peak: a decoded value is a
/// few times larger than its encoding (a 5-byte empty string becomes a 24-byte `String`, a
/// 24-byte plan step a 160-byte `PlanStep`), never more, since every length is checked
/// against the bytes left before anything is allocated.
pub fn decode_heap_bound(n: usize) -> usize {
    16 * n + 1024
}

/// The system allocator, aborting with a backtrace on any allocation over [`ALLOC_LIMIT`],
/// and counting each thread's live heap bytes for [`heap_peak_during`].
pub struct LimitedAlloc;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

fn grew(by: usize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get().wrapping_add(by);
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

fn shrank(by: usize) {
    let _ = LIVE.try_with(|live| live.set(live.get().wrapping_sub(by)));
}

/// Runs `f` and returns its result and the most heap bytes this thread held meanwhile, above
/// what it held before (0 unless [`LimitedAlloc`] is the global allocator).
pub fn heap_peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let start = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(start));
    let r = f();
    let peak = PEAK.with(Cell::get);
    (r, peak.wrapping_sub(start))
}

/// Panics unless [`LimitedAlloc`] is the global allocator.
pub fn check_allocator() {
    let (b, peak) = heap_peak_during(|| std::hint::black_box(vec![0u8; 1000]));
    drop(b);
    assert!(
        peak >= 1000,
        "install fuzz_check::LimitedAlloc as the #[global_allocator]"
    );
}

#[cold]
fn too_big(size: usize) -> ! {
    let bt = std::backtrace::Backtrace::force_capture();
    eprintln!(
        "==LimitedAlloc== allocation of {size} bytes exceeds the limit of {ALLOC_LIMIT} \
         bytes\n{bt}"
    );
    std::process::abort()
}

// SAFETY: every call goes to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for LimitedAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > ALLOC_LIMIT {
            too_big(layout.size());
        }
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > ALLOC_LIMIT {
            too_big(layout.size());
        }
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > ALLOC_LIMIT {
            too_big(new_size);
        }
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            grew(new_size);
            shrank(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        shrank(layout.size());
    }
}

// ----- Seeds: valid messages of every type -----

fn pose(p: [f64; 3], q: [f64; 4]) -> Pose {
    Pose {
        position: p,
        orientation: q,
    }
}

fn trajectory(names: &[&str], points: usize) -> JointTrajectory {
    let times: Vec<f64> = (0..points).map(|i| i as f64 * 0.25).collect();
    let positions = (0..points)
        .map(|i| {
            (0..names.len())
                .map(|j| (i as f64 - j as f64) * 0.1)
                .collect()
        })
        .collect();
    JointTrajectory {
        num_joints: names.len() as i32,
        joint_names: names.iter().map(|s| s.to_string()).collect(),
        num_points: points as i32,
        times,
        positions,
    }
}

fn body(name: &str, kind: i8, model: &str) -> Body {
    Body {
        name: name.into(),
        kind,
        pose: pose([0.5, -0.2, 0.75], [1.0, 0.0, 0.0, 0.0]),
        model: model.into(),
    }
}

fn step(kind: i8, label: &str, trajectory: JointTrajectory, hand: &str, object: &str) -> PlanStep {
    PlanStep {
        step: kind,
        label: label.into(),
        trajectory,
        hand: hand.into(),
        object: object.into(),
    }
}

fn encoded<M: Message>(m: &M) -> (&'static str, Vec<u8>) {
    (M::TYPE_NAME, m.encode().expect("samples encode"))
}

/// Valid encodings of several messages of every type: `(type name, bytes)`.
pub fn samples() -> Vec<(&'static str, Vec<u8>)> {
    let weird = pose(
        [f64::NAN, f64::INFINITY, -0.0],
        [f64::MIN_POSITIVE / 4.0, f64::MAX, f64::NEG_INFINITY, -1.0],
    );
    let arm = ["shoulder", "elbow", "wrist"];
    let hrp2 = [
        "RLEG_JOINT0",
        "RLEG_JOINT1",
        "CHEST_JOINT0",
        "HEAD_JOINT0",
        "RARM_JOINT0",
        "RARM_JOINT1",
        "LARM_JOINT0",
    ];
    let plan = Plan {
        utime: 1_700_000_000_000_000,
        plan_id: 7,
        task_id: 3,
        num_steps: 3,
        steps: vec![
            step(
                PlanStep::STEP_TRAJECTORY,
                "approach",
                trajectory(&arm, 3),
                "",
                "",
            ),
            step(
                PlanStep::STEP_CLOSE_HAND,
                "grasp",
                JointTrajectory::default(),
                "right_hand",
                "",
            ),
            step(
                PlanStep::STEP_ATTACH,
                "attach",
                JointTrajectory::default(),
                "right_hand",
                "object1",
            ),
        ],
        ..Default::default()
    };
    let robot = RobotState {
        utime: 1_700_000_000_000_123,
        robot: "hrp2".into(),
        base_pose: pose([0.0, 0.0, 0.6], [1.0, 0.0, 0.0, 0.0]),
        num_joints: 4,
        joint_names: hrp2[..4].iter().map(|s| s.to_string()).collect(),
        positions: vec![0.0, -0.5, 1.0, 0.25],
        velocities: vec![0.0, 0.1, -0.1, 0.0],
        num_hands: 2,
        hand_names: vec!["right_hand".into(), "left_hand".into()],
        held_objects: vec!["object1".into(), String::new()],
        plan_id: 7,
        task_id: 3,
        step_index: 1,
        mode: RobotState::MODE_HOLDING,
        ..Default::default()
    };
    vec![
        encoded(&Pose::default()),
        encoded(&pose([0.4, 0.0, 0.8], [1.0, 0.0, 0.0, 0.0])),
        encoded(&weird),
        encoded(&Body::default()),
        encoded(&body("object1", Body::KIND_TARGET_OBJECT, "object_t")),
        encoded(&body("obstáculo ✓", Body::KIND_OBSTACLE, "")),
        encoded(&StopRequest::default()),
        encoded(&StopRequest {
            utime: 1_700_000_000_000_000,
            reason: "operator pressed stop".into(),
        }),
        encoded(&StopRequest {
            utime: i64::MIN,
            reason: "x".repeat(300),
        }),
        encoded(&TaskRequest::default()),
        encoded(&TaskRequest {
            utime: 1,
            task_id: 3,
            task: TaskRequest::TASK_PICK_AND_DROP,
            object: "object1".into(),
            container: "box".into(),
            ..TaskRequest::default()
        }),
        encoded(&TaskRequest {
            utime: 2,
            task_id: -4,
            task: TaskRequest::TASK_HAND_OVER,
            object: "object2".into(),
            container: String::new(),
            place_pose: pose([0.3, 0.3, 1.0], [0.0, 0.0, 0.0, 1.0]),
            hand: "right_hand".into(),
            to_hand: "left_hand".into(),
            ..Default::default()
        }),
        encoded(&TaskStatus::default()),
        encoded(&TaskStatus {
            utime: 5,
            generation: i64::MAX,
            num_tasks: 2,
            tasks: vec![
                TaskState {
                    requester: "lcmtool".into(),
                    task_id: 1,
                    state: TaskState::STATE_PLANNED,
                    plan_id: 9,
                    reason: "approach, carry".into(),
                    ..Default::default()
                },
                TaskState {
                    task_id: i64::MIN,
                    state: TaskState::STATE_CANCELLED,
                    queue_position: i32::MAX,
                    ..Default::default()
                },
            ],
            ..Default::default()
        }),
        encoded(&JointTrajectory::default()),
        encoded(&trajectory(&arm, 3)),
        encoded(&trajectory(&hrp2, 5)),
        encoded(&trajectory(&[], 4)),
        encoded(&trajectory(&arm, 0)),
        encoded(&PlanStep::default()),
        encoded(&plan.steps[0]),
        encoded(&plan.steps[2]),
        encoded(&Plan::default()),
        encoded(&plan),
        encoded(&MocapScene::default()),
        encoded(&MocapScene {
            utime: 1_700_000_000_000_000,
            seq: 42,
            num_bodies: 3,
            bodies: vec![
                body("robot", Body::KIND_ROBOT_BASE, "hrp2"),
                body("object1", Body::KIND_TARGET_OBJECT, "object_t"),
                body("table", Body::KIND_TABLE, "table_t"),
            ],
            ..Default::default()
        }),
        encoded(&RobotState::default()),
        encoded(&robot),
        encoded(&PlannerStatus::default()),
        encoded(&PlannerStatus {
            utime: 5,
            state: PlannerStatus::STATE_PLANNING,
            task_id: 3,
            plan_id: 0,
            queue_length: 2,
            progress: 0.5,
            tasks_received: 4,
            plans_published: 2,
            tasks_failed: 1,
            bad_messages: 0,
            last_rank_ms: 12.5,
            last_plan_ms: 340.25,
            grasps_tested: 17,
            reason: String::new(),
            ..Default::default()
        }),
        encoded(&PlannerStatus {
            state: PlannerStatus::STATE_FAILED,
            progress: f32::NAN,
            reason: "no valid grasp for object1".into(),
            ..PlannerStatus::default()
        }),
        encoded(&ExecutorStatus::default()),
        encoded(&ExecutorStatus {
            utime: 9,
            state: ExecutorStatus::STATE_EXECUTING,
            plan_id: 7,
            task_id: 3,
            step_index: 1,
            num_steps: 3,
            plans_accepted: 1,
            plans_rejected: 0,
            plans_completed: 0,
            bad_messages: 2,
            control_period_us: 10_000.0,
            jitter_p99_us: 85.5,
            reason: String::new(),
            ..Default::default()
        }),
        encoded(&ExecutorStatus {
            state: ExecutorStatus::STATE_FAULT,
            reason: "joint RARM_JOINT1 over its limit".into(),
            ..ExecutorStatus::default()
        }),
    ]
}

/// The seed corpus's file names and contents: `<type>-<n>` for the samples of each type.
pub fn seed_files() -> Vec<(String, Vec<u8>)> {
    let mut count = std::collections::BTreeMap::<&str, usize>::new();
    samples()
        .into_iter()
        .map(|(name, bytes)| {
            let n = count.entry(name).or_default();
            *n += 1;
            (format!("{}-{}", short(name), *n - 1), bytes)
        })
        .collect()
}

fn short(type_name: &str) -> &str {
    type_name.strip_prefix("grasp.").unwrap_or(type_name)
}

// ----- Hand-written edge cases -----

/// Bytes written by hand, in LCM's wire format.
#[derive(Default)]
struct Raw(Vec<u8>);

impl Raw {
    fn of<M: Message>() -> Raw {
        Raw::default().u64(M::FINGERPRINT)
    }
    fn u64(mut self, v: u64) -> Raw {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn i64(mut self, v: i64) -> Raw {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn i32(mut self, v: i32) -> Raw {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn f64(mut self, v: f64) -> Raw {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn bytes(mut self, v: &[u8]) -> Raw {
        self.0.extend_from_slice(v);
        self
    }
    /// A well-formed string.
    fn str(self, s: &str) -> Raw {
        self.i32(s.len() as i32 + 1).bytes(s.as_bytes()).bytes(&[0])
    }
    /// A string given by its length field and raw bytes.
    fn str_raw(self, len: i32, bytes: &[u8]) -> Raw {
        self.i32(len).bytes(bytes)
    }
}

/// A hand-written input: decoded as `type_name`, it must fail with `expected` (an
/// `lcm::Error` variant's name) or succeed (`"Ok"`). Its file is
/// `edge-<type>-<what>.<expected>`.
pub struct EdgeCase {
    pub type_name: &'static str,
    pub what: String,
    pub expected: &'static str,
    pub bytes: Vec<u8>,
}

impl EdgeCase {
    /// Its file name in `lcmtypes/tests/fuzz_regressions/`.
    pub fn file_name(&self) -> String {
        format!(
            "edge-{}-{}.{}",
            short(self.type_name),
            self.what,
            self.expected
        )
    }

    /// Parses a file name made by [`EdgeCase::file_name`]: `(type name, expected)`.
    pub fn parse_file_name(file: &str) -> Option<(String, String)> {
        let rest = file.strip_prefix("edge-")?;
        let (ty, _) = rest.split_once('-')?;
        let (_, expected) = rest.rsplit_once('.')?;
        Some((format!("grasp.{ty}"), expected.to_string()))
    }
}

fn edge<M: Message>(what: impl Into<String>, expected: &'static str, raw: Raw) -> EdgeCase {
    EdgeCase {
        type_name: M::TYPE_NAME,
        what: what.into(),
        expected,
        bytes: raw.0,
    }
}

/// The hand-written edge cases.
pub fn edge_cases() -> Vec<EdgeCase> {
    let mut v = Vec::new();

    // Every type: empty input, a short fingerprint, a wrong fingerprint.
    for (name, bytes) in samples() {
        if v.iter().any(|e: &EdgeCase| e.type_name == name) {
            continue;
        }
        let t = typed_by_name(name).expect("samples are of known types");
        let mut wrong = bytes.clone();
        wrong[7] ^= 1;
        for (what, expected, b) in [
            ("empty", "Truncated", Vec::new()),
            ("fingerprint-cut", "Truncated", bytes[..7].to_vec()),
            ("wrong-fingerprint", "WrongFingerprint", wrong),
        ] {
            v.push(EdgeCase {
                type_name: t.name,
                what: what.into(),
                expected,
                bytes: b,
            });
        }
    }

    // stop_request_t: strings.
    let stop = || Raw::of::<StopRequest>().i64(1_700_000_000_000_000);
    v.push(edge::<StopRequest>(
        "pose-bytes",
        "WrongFingerprint",
        Raw::of::<Pose>().bytes(&[0; 56]),
    ));
    let valid = stop().str("stop");
    for cut in 0..valid.0.len() {
        v.push(edge::<StopRequest>(
            format!("truncated-at-{cut:02}"),
            "Truncated",
            Raw(valid.0[..cut].to_vec()),
        ));
    }
    v.push(edge::<StopRequest>("valid", "Ok", stop().str("stop")));
    v.push(edge::<StopRequest>("string-empty", "Ok", stop().str("")));
    v.push(edge::<StopRequest>(
        "trailing-byte",
        "TrailingBytes",
        stop().str("stop").bytes(&[0]),
    ));
    v.push(edge::<StopRequest>(
        "string-length-0",
        "InvalidLength",
        stop().str_raw(0, &[]),
    ));
    v.push(edge::<StopRequest>(
        "string-length-negative",
        "InvalidLength",
        stop().str_raw(-1, b"stop\0"),
    ));
    v.push(edge::<StopRequest>(
        "string-length-min",
        "InvalidLength",
        stop().str_raw(i32::MIN, b"stop\0"),
    ));
    v.push(edge::<StopRequest>(
        "string-length-7fffffff",
        "Truncated",
        stop().str_raw(i32::MAX, b"stop\0"),
    ));
    v.push(edge::<StopRequest>(
        "string-length-one-over",
        "Truncated",
        stop().str_raw(6, b"stop\0"),
    ));
    v.push(edge::<StopRequest>(
        "string-without-nul",
        "MissingNul",
        stop().str_raw(4, b"stop"),
    ));
    v.push(edge::<StopRequest>(
        "string-nul-replaced",
        "MissingNul",
        stop().str_raw(1, b"x"),
    ));
    v.push(edge::<StopRequest>(
        "invalid-utf8",
        "InvalidUtf8",
        stop().str_raw(3, b"\xff\xfe\0"),
    ));
    v.push(edge::<StopRequest>(
        "utf8-surrogate",
        "InvalidUtf8",
        stop().str_raw(4, b"\xed\xa0\x80\0"),
    ));
    v.push(edge::<StopRequest>(
        "utf8-overlong",
        "InvalidUtf8",
        stop().str_raw(3, b"\xc0\xaf\0"),
    ));
    v.push(edge::<StopRequest>(
        "utf8-cut",
        "InvalidUtf8",
        stop().str_raw(2, b"\xc3\0"),
    ));

    // mocap_scene_t: an array of structs.
    let scene = || Raw::of::<MocapScene>().i64(1).i64(2);
    let one_body = |r: Raw| {
        (0..7)
            .fold(r.str("object1").bytes(&[1]), |r, _| r.f64(0.5))
            .str("object_t")
    };
    v.push(edge::<MocapScene>(
        "num-bodies-negative",
        "InvalidLength",
        scene().i32(-1),
    ));
    v.push(edge::<MocapScene>(
        "num-bodies-min",
        "InvalidLength",
        scene().i32(i32::MIN),
    ));
    v.push(edge::<MocapScene>(
        "num-bodies-7fffffff",
        "LengthExceedsBuffer",
        one_body(scene().i32(i32::MAX)),
    ));
    v.push(edge::<MocapScene>(
        "num-bodies-2-one-sent",
        "LengthExceedsBuffer",
        one_body(scene().i32(2)),
    ));
    // An unsigned authentication (empty sender, counter and time 0, a zero tag) ends it.
    let unsigned = |r: Raw| r.str("").i64(0).i64(0).bytes(&[0; 32]);
    v.push(edge::<MocapScene>(
        "num-bodies-1",
        "Ok",
        unsigned(one_body(scene().i32(1))),
    ));
    v.push(edge::<MocapScene>(
        "num-bodies-0-one-sent",
        "TrailingBytes",
        one_body(scene().i32(0)),
    ));
    v.push(edge::<MocapScene>(
        "body-name-length-0",
        "InvalidLength",
        scene().i32(1).i32(0).bytes(&[0; 80]),
    ));

    // joint_trajectory_t: arrays sized by members, and a 2-D array.
    let traj = Raw::of::<JointTrajectory>;
    v.push(edge::<JointTrajectory>(
        "num-joints-negative",
        "InvalidLength",
        traj().i32(-1).i32(0),
    ));
    v.push(edge::<JointTrajectory>(
        "num-joints-7fffffff",
        "LengthExceedsBuffer",
        traj().i32(i32::MAX).str("a").i32(0),
    ));
    v.push(edge::<JointTrajectory>(
        "num-points-negative",
        "InvalidLength",
        traj().i32(0).i32(-1),
    ));
    v.push(edge::<JointTrajectory>(
        "num-points-7fffffff",
        "LengthExceedsBuffer",
        traj().i32(0).i32(i32::MAX).f64(0.0),
    ));
    v.push(edge::<JointTrajectory>(
        "num-points-7fffffff-no-joints-full-times",
        "LengthExceedsBuffer",
        (0..64).fold(traj().i32(0).i32(i32::MAX), |r, _| r.f64(0.0)),
    ));
    v.push(edge::<JointTrajectory>(
        "positions-row-short",
        "LengthExceedsBuffer",
        traj().i32(2).str("a").str("b").i32(1).f64(0.0).f64(1.0),
    ));
    v.push(edge::<JointTrajectory>(
        "no-joints-three-points",
        "Ok",
        traj().i32(0).i32(3).f64(0.0).f64(0.5).f64(1.0),
    ));
    v.push(edge::<JointTrajectory>(
        "joint-name-without-nul",
        "MissingNul",
        traj().i32(1).str_raw(2, b"ab").i32(0),
    ));

    // robot_state_t: two arrays sized by one member.
    let robot = || {
        (0..7)
            .fold(Raw::of::<RobotState>().i64(1).str("hrp2"), |r, _| {
                r.f64(0.0)
            })
            .i32(0)
    };
    v.push(edge::<RobotState>(
        "num-hands-negative",
        "InvalidLength",
        robot().i32(-1),
    ));
    v.push(edge::<RobotState>(
        "held-objects-missing",
        "LengthExceedsBuffer",
        robot().i32(1).str("right_hand"),
    ));
    v.push(edge::<RobotState>(
        "held-object-invalid-utf8",
        "InvalidUtf8",
        robot()
            .i32(1)
            .str("right_hand")
            .str_raw(2, b"\x80\0")
            .i64(0)
            .i64(0)
            .i32(0)
            .bytes(&[0]),
    ));

    // pose_t: constant-size arrays.
    let pose = (0..7).fold(Raw::of::<Pose>(), |r, _| r.f64(1.0));
    v.push(edge::<Pose>(
        "truncated-in-orientation",
        "Truncated",
        Raw(pose.0[..8 + 40].to_vec()),
    ));
    v.push(edge::<Pose>("valid", "Ok", pose));

    // plan_t: an array of structs holding arrays.
    let plan = || Raw::of::<Plan>().i64(1).i64(2).i64(3);
    v.push(edge::<Plan>(
        "num-steps-negative",
        "InvalidLength",
        plan().i32(-1),
    ));
    v.push(edge::<Plan>(
        "num-steps-7fffffff",
        "LengthExceedsBuffer",
        plan().i32(i32::MAX).bytes(&[0; 64]),
    ));
    v.push(edge::<Plan>(
        "step-trajectory-num-points-7fffffff",
        "LengthExceedsBuffer",
        plan()
            .i32(1)
            .bytes(&[0])
            .str("a")
            .i32(0)
            .i32(i32::MAX)
            .bytes(&[0; 40]),
    ));

    v
}
