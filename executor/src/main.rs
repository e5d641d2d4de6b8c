//! `executor`: the executor process.
//!
//! ```text
//! executor serve [--lcm-url URL] [--robot hrp2] [--rate 500] [--state-rate 100]
//!                [--start-pose home] [--start-tolerance 0.01] [--status-rate 2]
//!                [--spin-us 200] [--jitter-window 10]
//! ```
//!
//! `serve` drives the kinematic robot at the control rate on its own thread, receives `PLAN`
//! and `EXECUTOR_STOP` on the LCM thread, and publishes `ROBOT_STATE` at the state rate and
//! `EXECUTOR_STATUS` on every change and at the status rate (see `serve.rs`).

mod messages;
mod serve;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "executor",
    version,
    about = "Drive a kinematic robot along the planner's plans, over LCM"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the executor: PLAN and EXECUTOR_STOP in, ROBOT_STATE and EXECUTOR_STATUS out.
    Serve(serve::ServeArgs),
}

fn main() {
    cli_support::init_logging("info");
    let result = match Cli::parse().command {
        Command::Serve(args) => serve::serve(args),
    };
    if let Err(e) = result {
        eprintln!("executor: error: {e}");
        std::process::exit(1);
    }
}
