//! Helpers for the cross-process tests in `tests/tests/`: private network namespaces with
//! loopback multicast, paths to the workspace's binaries and scripts, and child processes
//! that are killed when a test ends.
//!
//! Every LCM exchange of the test suite runs inside a namespace made here, so that no
//! multicast leaves the machine (see `docs/architecture.md`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The root of the workspace.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ lives inside the workspace")
        .to_path_buf()
}

/// The `udpm` URL the tests use inside a namespace (loopback multicast, ttl 0).
pub const TEST_LCM_URL: &str = "udpm://239.255.76.67:7667?ttl=0";

/// A private network namespace whose loopback carries multicast, deleted on drop.
#[derive(Debug)]
pub struct Netns {
    name: String,
}

static NEXT_NETNS: AtomicUsize = AtomicUsize::new(0);

fn run_ok(cmd: &mut Command) -> Result<Output, String> {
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
        run_ok(Command::new("ip").args(["netns", "add", &name])).map_err(|e| {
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
        run_ok(
            Command::new("ip")
                .args(["netns", "exec", &self.name, "ip"])
                .args(args),
        )
    }

    /// A command that runs `program` inside the namespace.
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.name]).arg(program);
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

/// The Python interpreter of the tests (`python3`, or `$PYTHON`).
pub fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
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
/// JSON lines it prints, one per message.
pub fn echo_lines(
    ns: &Netns,
    channels: &str,
    url: &str,
) -> (KillOnDrop, std::sync::mpsc::Receiver<String>) {
    let mut echo = ns
        .command(built_bin("lcmtool"))
        .args(["echo", channels, "--lcm-url", url])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("lcmtool echo starts");
    let out = lines_of(echo.stdout.take().expect("piped stdout"));
    (KillOnDrop(echo), out)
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
