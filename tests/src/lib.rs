//! Helpers for the cross-process tests in `tests/tests/`: private network namespaces with
//! loopback multicast, paths to the workspace's binaries and scripts, commands run to their
//! end and checked ([`run_ok`], [`run_fails`], [`command_ok`], [`command_fails`]), and child
//! processes that are killed when a test ends.
//!
//! Every LCM exchange of the test suite runs inside a namespace made here, so that no
//! multicast leaves the machine (see `docs/architecture.md`), and authenticated: every process
//! started there gets the test binary's key ([`test_key_file`], through
//! `$GRASP_STACK_KEY_FILE`), and Rust peers sign with it ([`signed`], [`test_signer`]).

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

/// Whether the process runs as root (effective user id 0, from /proc/self/status): tests that
/// make network or mount namespaces need it.
pub fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .and_then(|l| l.split_whitespace().nth(2).map(|u| u == "0"))
        })
        .unwrap_or(false)
}

/// The arguments of `planner plan` for the pick-and-place of the shipped
/// `planner/scenes/pick_and_place.toml` (after `plan --scene FILE`): the mug picked with the
/// right hand and set down at (0.38, 0, 0.7), as scripts/check-outputs plans it.
pub const PICK_AND_PLACE_PLAN: [&str; 10] = [
    "--robot",
    "hrp2",
    "--hand",
    "right",
    "--object",
    "object2",
    "--task",
    "pick-and-place",
    "--place",
    "0.38,0,0.7",
];

/// The root of the workspace.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lives inside the workspace")
        .to_path_buf()
}

/// The `udpm` URL the tests use inside a namespace (loopback multicast, ttl 0).
pub const TEST_LCM_URL: &str = "udpm://239.255.76.67:7667?ttl=0";

/// The directory of the test binary's key, removed when the process exits.
static KEY_DIR: OnceLock<PathBuf> = OnceLock::new();

extern "C" fn remove_key_dir() {
    if let Some(dir) = KEY_DIR.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// The stack's key for this test binary: a fresh random key (`auth::Key::generate`) written,
/// mode 0600, into a temporary directory the first time it is asked for, and removed when the
/// process exits. Every command of [`Netns::command`] gets it as `$GRASP_STACK_KEY_FILE`.
pub fn test_key_file() -> PathBuf {
    // A peer (this test binary run again inside a namespace) uses the key it was given.
    if let Some(inherited) = std::env::var_os(auth::KEY_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(inherited);
    }
    KEY_DIR
        .get_or_init(|| {
            let dir = tempfile::Builder::new()
                .prefix("grasp-test-key-")
                .tempdir()
                .expect("a temporary directory for the test key")
                .keep();
            auth::Key::generate()
                .and_then(|k| k.write_new(&dir.join("stack.key")))
                .unwrap_or_else(|e| panic!("the test key: {e}"));
            // SAFETY: registers a function without arguments that only removes a directory.
            unsafe {
                libc::atexit(remove_key_dir);
            }
            dir
        })
        .join("stack.key")
}

/// The `$XDG_STATE_HOME` of the processes of the namespace `netns`: a directory beside the
/// test key, removed with it.
fn state_home(netns: &str) -> PathBuf {
    let key = test_key_file();
    key.parent()
        .unwrap_or(std::path::Path::new("/tmp"))
        .join(format!("state-{netns}"))
}

/// The test binary's key ([`test_key_file`]) as the processes use it.
pub fn test_security() -> auth::Security {
    auth::Security::Keyed(auth::Key::read(&test_key_file()).expect("the test key reads back"))
}

/// A signer with the test key that signs as `sender`.
pub fn test_signer(sender: &str) -> auth::Signer {
    auth::Signer::new(&test_security(), sender)
}

/// `msg` signed for `channel` with the test key (as sender `test`, one counter per channel
/// for the whole test binary), encoded: bytes to publish at once (a receiver refuses them as
/// stale after 2 s, and as replayed when sent twice).
pub fn signed<M: auth::Signed>(channel: &str, msg: &M) -> Vec<u8> {
    static SIGNER: Mutex<Option<auth::Signer>> = Mutex::new(None);
    let mut msg = msg.clone();
    let mut signer = SIGNER.lock().unwrap_or_else(|e| e.into_inner());
    signer
        .get_or_insert_with(|| test_signer("test"))
        .sign(channel, &mut msg);
    msg.encode().expect("a signed message encodes")
}

/// A private network namespace whose loopback carries multicast, deleted on drop.
#[derive(Debug)]
pub struct Netns {
    name: String,
}

static NEXT_NETNS: AtomicUsize = AtomicUsize::new(0);

/// Runs `cmd` to its end; an error naming it, with its stderr, when it fails.
fn run_checked(cmd: &mut Command) -> Result<Output, String> {
    let out = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(out)
}

impl Netns {
    /// Creates a namespace named after `tag`, the process id and a counter, with `lo` up,
    /// multicast on and a route for 224.0.0.0/4 through it.
    ///
    /// Needs root (CI and the README's test command run as root); the error says so.
    pub fn new(tag: &str) -> Result<Netns, String> {
        let n = NEXT_NETNS.fetch_add(1, Ordering::SeqCst);
        let name = format!("gp-{tag}-{}-{n}", std::process::id());
        run_checked(Command::new("ip").args(["netns", "add", &name])).map_err(|e| {
            format!("cannot create a network namespace (the tests need root and iproute2): {e}")
        })?;
        let ns = Netns { name };
        ns.ip(&["link", "set", "lo", "up"])?;
        ns.ip(&["link", "set", "lo", "multicast", "on"])?;
        ns.ip(&["route", "add", "224.0.0.0/4", "dev", "lo"])?;
        Ok(ns)
    }

    /// The namespace's name, as `ip netns` knows it.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Runs `ip ARGS…` inside the namespace.
    pub fn ip(&self, args: &[&str]) -> Result<Output, String> {
        run_checked(
            Command::new("ip")
                .args(["netns", "exec", &self.name, "ip"])
                .args(args),
        )
    }

    /// A command that runs `program` inside the namespace, with the test key
    /// ([`test_key_file`]) in `$GRASP_STACK_KEY_FILE` (remove it for a process that must run
    /// without a key).
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.name])
            .arg(program)
            .env(auth::KEY_ENV, test_key_file())
            // The executor keeps its state file under $XDG_STATE_HOME: one per namespace, so
            // that tests running at once do not restart from each other's robot.
            .env("XDG_STATE_HOME", state_home(&self.name))
            // This virtual machine takes its CPUs away for up to ~100 ms at times: an executor
            // under test holds in FAULT only after 100 periods (200 ms) late, not the default
            // 5. It never jumps either way (a tick advances one period at most), and the
            // stall test pauses it for 2 s.
            .env("EXECUTOR_LATE_MARGIN", "100");
        cmd
    }
}

impl Drop for Netns {
    fn drop(&mut self) {
        let _ = Command::new("ip")
            .args(["netns", "delete", &self.name])
            .output();
    }
}

/// A child process killed and reaped when dropped, so a failing test leaves nothing running.
#[derive(Debug)]
pub struct KillOnDrop(pub Child);

impl KillOnDrop {
    /// Kills the child now and returns its output streams' remains through `wait`.
    pub fn kill(mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The path of a binary built by this workspace (`lcmtool`, `planner`, …), from the same
/// target directory as the running test.
pub fn workspace_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    // target/<profile>/deps/<test> → target/<profile>/<name>
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test binary lives in target/<profile>/deps");
    profile_dir.join(name)
}

/// What a command that ran to its end printed, as text (bytes that are not UTF-8 replaced).
#[derive(Debug, Clone)]
pub struct Ran {
    /// How it ended.
    pub status: ExitStatus,
    /// Its standard output.
    pub stdout: String,
    /// Its standard error.
    pub stderr: String,
}

impl Ran {
    fn of(out: Output) -> Ran {
        Ran {
            status: out.status,
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// The panic message for `what`, which `went` (ended in a way the test did not expect).
    fn report(&self, what: &str, went: &str) -> String {
        format!(
            "{what} {went} ({}):\n--- stdout\n{}\n--- stderr\n{}",
            self.status, self.stdout, self.stderr
        )
    }
}

/// Checks that the command `what` (as the panic message names it), which ended with `out`,
/// succeeded: what it printed. Panics with its status, stdout and stderr otherwise. For
/// commands run some other way than [`command_ok`] (stdin fed, a time limit).
pub fn expect_success(what: &str, out: Output) -> Ran {
    let ran = Ran::of(out);
    assert!(ran.status.success(), "{}", ran.report(what, "failed"));
    ran
}

/// Checks that the command `what`, which ended with `out`, failed (a status other than
/// success): what it printed. Panics with its status, stdout and stderr otherwise.
pub fn expect_failure(what: &str, out: Output) -> Ran {
    let ran = Ran::of(out);
    assert!(
        !ran.status.success(),
        "{}",
        ran.report(what, "succeeded but should have failed")
    );
    ran
}

/// Runs `cmd` to its end (stdin closed, stdout and stderr captured).
fn output_of(cmd: &mut Command) -> (String, Output) {
    let what = format!("{cmd:?}");
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {what}: {e}"));
    (what, out)
}

/// Runs `cmd` to its end (stdin closed, stdout and stderr captured) and checks that it
/// succeeded: what it printed. Panics, naming the command, if it cannot start or fails (with
/// its status, stdout and stderr).
pub fn command_ok(cmd: &mut Command) -> Ran {
    let (what, out) = output_of(cmd);
    expect_success(&what, out)
}

/// Runs `cmd` to its end (stdin closed, stdout and stderr captured) and checks that it failed:
/// what it printed. Panics, naming the command, if it cannot start or succeeds.
pub fn command_fails(cmd: &mut Command) -> Ran {
    let (what, out) = output_of(cmd);
    expect_failure(&what, out)
}

/// Runs `program ARGS…` to its end and checks that it succeeded: its stdout (see
/// [`command_ok`]).
pub fn run_ok(
    program: impl AsRef<OsStr>,
    args: impl IntoIterator<Item = impl AsRef<OsStr>>,
) -> String {
    command_ok(Command::new(program).args(args)).stdout
}

/// Runs `program ARGS…` to its end and checks that it failed: its stderr, for the test to
/// look for its message in (see [`command_fails`]).
pub fn run_fails(
    program: impl AsRef<OsStr>,
    args: impl IntoIterator<Item = impl AsRef<OsStr>>,
) -> String {
    command_fails(Command::new(program).args(args)).stderr
}

/// The test-only LCM types of `tests/lcm/*.lcm`: every construct of the language.
#[allow(missing_docs)]
pub mod testtypes {
    include!(concat!(env!("OUT_DIR"), "/testtypes.rs"));
}

pub mod samples;

/// The `.lcm` files of the contract (`lcmtypes/lcm`) and of the test types (`tests/lcm`).
pub fn all_lcm_files() -> Vec<PathBuf> {
    let root = workspace_root();
    let mut files =
        lcmgen::TypeSet::lcm_files_in(&root.join("lcmtypes/lcm")).expect("lcmtypes/lcm");
    files.extend(lcmgen::TypeSet::lcm_files_in(&root.join("tests/lcm")).expect("tests/lcm"));
    files
}

/// Every generated type, of the contract and of the tests.
pub fn all_type_infos() -> Vec<&'static lcm::TypeInfo> {
    lcmtypes::ALL_TYPES
        .iter()
        .chain(testtypes::ALL_TYPES.iter())
        .collect()
}

/// Debian's `lcm-gen` (LCM 1.3.1), the reference for fingerprints and the Python peer.
pub const DEBIAN_LCM_GEN: &str = "/usr/bin/lcm-gen";

/// Runs `lcm_gen -p` on every `.lcm` file into `dir`, failing with what to install.
pub fn lcm_gen_python(lcm_gen: &str, dir: &Path) -> Result<(), String> {
    let out = Command::new(lcm_gen)
        .arg("-p")
        .arg("--ppath")
        .arg(dir)
        .args(all_lcm_files())
        .output()
        .map_err(|e| {
            format!("{lcm_gen}: {e} (install Debian's liblcm-bin, or `pip install lcm`)")
        })?;
    if !out.status.success() {
        return Err(format!(
            "{lcm_gen} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(())
}

/// PyPI's `lcm-gen` (LCM 1.5, from `pip install lcm`), which writes the Python classes that
/// match PyPI's `lcm` binding. (Debian's 1.3.1 writes Python 2 `map()` calls for boolean
/// arrays, which fail on Python 3, so the Python peer uses these.)
pub fn pypi_lcm_gen() -> Result<String, String> {
    let out = Command::new(python())
        .args([
            "-c",
            "import shutil,sys,os; print(shutil.which('lcm-gen', path=os.path.join(sys.prefix, 'bin')) or '')",
        ])
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if path.is_empty() {
        return Err(
            "PyPI's lcm-gen not found: `pip install lcm` (scripts/install-deps does)".into(),
        );
    }
    Ok(path)
}

/// The Python interpreter of the tests, by the one rule every test of the workspace follows
/// (the same rule is written out in `robots/tests/common/mod.rs` and
/// `grasp/tests/force_closure.rs`, which cannot depend on this crate): `$PYTHON` when it is set
/// and not empty (scripts/test sets it to the project's venv), else the venv
/// `build/venv/bin/python` of the workspace when it exists (scripts/install-deps makes it),
/// else `python3` from `PATH`.
pub fn python() -> String {
    if let Some(p) = std::env::var_os("PYTHON").filter(|p| !p.is_empty()) {
        return p.to_string_lossy().into_owned();
    }
    let venv = workspace_root().join("build/venv/bin/python");
    if venv.exists() {
        return venv.to_string_lossy().into_owned();
    }
    "python3".into()
}

/// Bytes as lower-case hex, two digits a byte (as `lcmtool` prints `data_hex`).
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The reverse of [`hex`]; panics on text that is not an even number of hex digits.
pub fn unhex(text: &str) -> Vec<u8> {
    assert!(
        text.len().is_multiple_of(2),
        "odd number of hex digits: {text:?}"
    );
    (0..text.len())
        .step_by(2)
        .map(|i| {
            u8::from_str_radix(&text[i..i + 2], 16)
                .unwrap_or_else(|e| panic!("not hex: {text:?}: {e}"))
        })
        .collect()
}

/// The path of a peer script in `tests/peers/`.
pub fn peer_script(name: &str) -> PathBuf {
    workspace_root().join("tests/peers").join(name)
}

/// The lines a child writes to a pipe, read on a thread so that tests can wait with a timeout.
pub fn lines_of(pipe: impl std::io::Read + Send + 'static) -> std::sync::mpsc::Receiver<String> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::BufRead;
        for line in std::io::BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// `lcmtool echo CHANNELS` running in `ns` on `url`: the process (killed when dropped) and the
/// JSON lines it prints, one per message. (Its stderr is not read; [`echo_ready`] waits for
/// it to listen.)
pub fn echo_lines(
    ns: &Netns,
    channels: &str,
    url: &str,
) -> (KillOnDrop, std::sync::mpsc::Receiver<String>) {
    let (echo, out, _) = spawn_echo(ns, channels, url, &[], false);
    (echo, out)
}

/// `lcmtool echo CHANNELS --lcm-url URL ARGS…` (e.g. `--count 4`, `--timeout 30`) running in
/// `ns`, waited for until it says it is listening (10 s at most): the process (killed when
/// dropped), its stdout lines (one JSON message each) and the rest of its stderr lines (keep
/// that receiver as long as the process runs: dropping it closes the pipe).
pub fn echo_ready(
    ns: &Netns,
    channels: &str,
    url: &str,
    args: &[&str],
) -> (
    KillOnDrop,
    std::sync::mpsc::Receiver<String>,
    std::sync::mpsc::Receiver<String>,
) {
    let (echo, out, err) = spawn_echo(ns, channels, url, args, true);
    let err = err.expect("piped stderr");
    wait_for_line(&err, "listening", std::time::Duration::from_secs(10))
        .unwrap_or_else(|e| panic!("lcmtool echo {channels}: {e}"));
    (echo, out, err)
}

/// The one starter of `lcmtool echo` in a namespace, for [`echo_lines`] and [`echo_ready`].
fn spawn_echo(
    ns: &Netns,
    channels: &str,
    url: &str,
    args: &[&str],
    read_stderr: bool,
) -> (
    KillOnDrop,
    std::sync::mpsc::Receiver<String>,
    Option<std::sync::mpsc::Receiver<String>>,
) {
    let mut echo = ns
        .command(built_bin("lcmtool"))
        .args(["echo", channels, "--lcm-url", url])
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(if read_stderr {
            std::process::Stdio::piped()
        } else {
            std::process::Stdio::null()
        })
        .spawn()
        .expect("lcmtool echo starts");
    let out = lines_of(echo.stdout.take().expect("piped stdout"));
    let err = echo.stderr.take().map(lines_of);
    (KillOnDrop(echo), out, err)
}

/// Waits up to `timeout` for a line containing `needle`; returns the lines seen before it.
pub fn wait_for_line(
    rx: &std::sync::mpsc::Receiver<String>,
    needle: &str,
    timeout: std::time::Duration,
) -> Result<Vec<String>, String> {
    let end = std::time::Instant::now() + timeout;
    let mut seen = Vec::new();
    loop {
        let left = end.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(l) if l.contains(needle) => return Ok(seen),
            Ok(l) => seen.push(l),
            Err(_) => {
                return Err(format!(
                    "no line with {needle:?} within {timeout:?}; saw {seen:?}"
                ))
            }
        }
    }
}

/// Polls `cond` every 20 ms until it holds or `timeout` passes.
pub fn wait_until(timeout: std::time::Duration, mut cond: impl FnMut() -> bool) -> bool {
    let end = std::time::Instant::now() + timeout;
    while std::time::Instant::now() < end {
        if cond() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    cond()
}

/// The path of a workspace binary, checked to exist (the README's test command builds them
/// all before the tests run).
pub fn built_bin(name: &str) -> PathBuf {
    let p = workspace_bin(name);
    assert!(
        p.exists(),
        "{} is not built: run `cargo build --workspace --bins` first (scripts/test does)",
        p.display()
    );
    p
}

/// Runs `planner check-plans LOG` (the log's properties: robot states within the joint and
/// velocity limits, the motion between them within the velocity limits, every plan replayed
/// against its planning frame and the scene frames of its execution) on a log decoded by
/// `lcmtool log2json`, and checks that it found no problem: its stdout (ending in its summary
/// line). Panics with its output otherwise.
pub fn check_log(jsonl: &Path) -> String {
    let ran = command_ok(
        Command::new(built_bin("planner"))
            .arg("check-plans")
            .arg(jsonl),
    );
    eprintln!("{}", ran.stdout);
    ran.stdout
}

/// [`check_log`] for a log without scene frames (`planner check-plans --motion-only`): the
/// robot's recorded motion alone, every state within the joint limits and the motion between
/// consecutive states within the velocity limits.
pub fn check_motion(jsonl: &Path) -> String {
    let ran = command_ok(
        Command::new(built_bin("planner"))
            .arg("check-plans")
            .arg("--motion-only")
            .arg(jsonl),
    );
    eprintln!("{}", ran.stdout);
    ran.stdout
}

/// `lcm-logger` recording every channel in a namespace into a temporary file, as the demos
/// record; [`LogRecorder::finish`] stops it and decodes the log with `lcmtool log2json`.
#[derive(Debug)]
pub struct LogRecorder {
    logger: Option<Child>,
    dir: tempfile::TempDir,
}

impl LogRecorder {
    /// Starts `lcm-logger` in `ns` on `url`, and publishes a stop request with the reason
    /// "log warm-up" on the channel `LOG_WARMUP` until the log has an event (lcm-logger says
    /// nothing when it is ready).
    pub fn start(ns: &Netns, url: &str) -> LogRecorder {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let log = dir.path().join("run.lcmlog");
        let logger = ns
            .command("/usr/bin/lcm-logger")
            .arg(format!("--lcm-url={url}"))
            .arg("--flush-interval=10")
            .arg("-f")
            .arg(&log)
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("Debian's lcm-logger (liblcm-bin)");
        let rec = LogRecorder {
            logger: Some(logger),
            dir,
        };
        let ready = wait_until(std::time::Duration::from_secs(30), || {
            let _ = ns
                .command(built_bin("lcmtool"))
                .args([
                    "pub",
                    "--lcm-url",
                    url,
                    "LOG_WARMUP",
                    "grasp.stop_request_t",
                ])
                .arg(r#"{"reason":"log warm-up"}"#)
                .output();
            std::fs::metadata(&log)
                .map(|m| m.len() > 0)
                .unwrap_or(false)
        });
        assert!(ready, "lcm-logger recorded nothing");
        rec
    }

    /// Stops the logger (SIGTERM, so that it closes the file) and decodes the log: the path
    /// of the JSON lines, inside this recorder's directory.
    pub fn finish(&mut self) -> PathBuf {
        if let Some(mut logger) = self.logger.take() {
            let _ = Command::new("kill")
                .args(["-TERM", &logger.id().to_string()])
                .status();
            let _ = logger.wait();
        }
        let jsonl = self.dir.path().join("run.jsonl");
        let out = command_ok(
            Command::new(built_bin("lcmtool"))
                .arg("log2json")
                .arg(self.dir.path().join("run.lcmlog")),
        );
        std::fs::write(&jsonl, out.stdout).expect("the decoded log written");
        jsonl
    }
}

impl Drop for LogRecorder {
    fn drop(&mut self) {
        if let Some(mut logger) = self.logger.take() {
            let _ = logger.kill();
            let _ = logger.wait();
        }
    }
}

/// Writes to `path` the shipped planner configuration (`planner/planner.toml`) with these
/// `[serve]` settings (key, TOML value) replaced: how a test gives `planner serve` its own
/// timings.
pub fn write_planner_config(path: &Path, serve: &[(&str, &str)]) {
    let shipped = std::fs::read_to_string(workspace_root().join("planner/planner.toml"))
        .expect("the shipped planner.toml");
    let mut text = String::new();
    for line in shipped.lines() {
        let key = line.split(" = ").next().unwrap_or("");
        match serve.iter().find(|(k, _)| *k == key) {
            Some((k, v)) => text.push_str(&format!("{k} = {v}")),
            None => text.push_str(line),
        }
        text.push('\n');
    }
    std::fs::write(path, text).expect("the test's planner configuration written");
}

/// Starts `cmd` (stdout discarded, stderr read line by line) and waits up to `timeout` for
/// the stderr line containing `ready`: the process, killed on drop, and its stderr lines.
/// Panics when it does not get ready.
pub fn spawn_ready(
    cmd: &mut Command,
    ready: &str,
    timeout: std::time::Duration,
) -> (KillOnDrop, std::sync::mpsc::Receiver<String>) {
    let mut child = cmd
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{cmd:?} does not start: {e}"));
    let err = lines_of(child.stderr.take().expect("a piped stderr"));
    let child = KillOnDrop(child);
    if let Err(e) = wait_for_line(&err, ready, timeout) {
        panic!("{cmd:?} never said {ready:?}: {e:?}");
    }
    (child, err)
}
