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
