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
