//! Start-up of the workspace's commands (`planner`, `executor`, `sim_bridge`, `lcmtool`,
//! `robots`), done one way: logs through `tracing` to stderr, and Unix behaviour when the
//! output's reader goes away.

use std::io::IsTerminal;

/// Sends `tracing` events to stderr (coloured only on a terminal), filtered by `RUST_LOG`, else
/// at `default_level` (`"warn"` for commands, `"info"` for long-running processes).
pub fn init_logging(default_level: &str) {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level)),
        )
        .init();
}

/// Output piped into a reader that quits early (`| head`) ends the process quietly, as with
/// other Unix tools, instead of a panic in `println!` (Rust ignores SIGPIPE by default). Not
/// for servers, which keep running whatever happens to their output.
pub fn end_quietly_on_broken_pipe() {
    // SAFETY: restoring the default disposition of a signal has no memory-safety conditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// The default path of a process's state file `NAME.toml`: `$XDG_STATE_HOME/grasp-stack/`,
/// else `~/.local/state/grasp-stack/`; `None` when neither variable is set.
pub fn state_file(name: &str) -> Option<std::path::PathBuf> {
    let base = match std::env::var_os("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(dir) => std::path::PathBuf::from(dir),
        None => std::path::PathBuf::from(std::env::var_os("HOME").filter(|v| !v.is_empty())?)
            .join(".local/state"),
    };
    Some(base.join("grasp-stack").join(format!("{name}.toml")))
}

/// Writes `bytes` to `path` atomically: into `PATH.tmp` beside it (its directory made if
/// missing), flushed to disk when `durable`, then renamed over `path`, so that a reader (or a
/// restart after a crash) sees the old content or the new, never a part. On an error the
/// temporary file is removed and `path` is untouched.
///
/// # Errors
///
/// The directory, the temporary file, the write or the rename failing.
pub fn write_atomically(
    path: &std::path::Path,
    bytes: &[u8],
    durable: bool,
) -> std::io::Result<()> {
    use std::io::Write;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.sync_all()?;
        }
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
