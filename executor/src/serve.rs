//! `executor serve`: the threads and channels around the library.
//!
//! - **lcm-rx** handles LCM (`handle_timeout`), decodes `PLAN` and `EXECUTOR_STOP`, runs the
//!   state-free plan checks ([`executor::plan_check::prepare`]) and passes the results, in
//!   arrival order, to the control thread on a crossbeam channel.
//! - **control** wakes at the control rate ([`ControlLoop`]): it advances the robot by the time
//!   since the last tick, then applies what arrived (at most [`MAX_INPUTS_PER_TICK`] per tick, so
//!   that a flood cannot stall the loop; a stop request thus halts the robot within one tick),
//!   and hands the messages to publish to the publishing thread: `ROBOT_STATE` at the state rate,
//!   `EXECUTOR_STATUS` for every status change and at least at the status rate.
//! - **lcm-tx** publishes them, so that no system call of LCM runs on the control thread.
//!
//! The process runs until it is killed (SIGTERM/SIGINT end it at once; it holds no file or
//! other state that would need a clean shutdown), or until a thread fails.

use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};
use executor::control_loop::{period_of, ControlLoop};
use executor::error::{Error, Result};
use executor::plan_check::{CheckConfig, CheckedPlan, PlanIds, Rejection};
use executor::{JointSpace, KinematicRobot, Service};
use lcmtypes::channels;
use lcmtypes::grasp::{self, ExecutorStatus, RobotState, StopRequest};

/// Inputs applied by the control thread in one tick, at most.
pub const MAX_INPUTS_PER_TICK: usize = 64;

/// Options of `executor serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
    #[arg(long)]
    lcm_url: Option<String>,
    /// The robot model.
    #[arg(long, default_value = "hrp2")]
    robot: String,
    /// Control rate (Hz): how often the robot is advanced.
    #[arg(long, default_value_t = 500.0)]
    rate: f64,
    /// ROBOT_STATE rate (Hz), at most the control rate.
    #[arg(long, default_value_t = 100.0)]
    state_rate: f64,
    /// The named pose the robot starts in ("home", "ready", "zero", …).
    #[arg(long, default_value = "home")]
    start_pose: String,
    /// How far (rad or m, per joint) a plan may start from the current state.
    #[arg(long, default_value_t = 0.01)]
    start_tolerance: f64,
    /// Least EXECUTOR_STATUS rate (Hz); it is also published on every change.
    #[arg(long, default_value_t = 2.0)]
    status_rate: f64,
    /// The control thread spins for this long (µs) before each deadline instead of sleeping.
    #[arg(long, default_value_t = 200)]
    spin_us: u64,
    /// The jitter p99 is taken over the periods of this many seconds.
    #[arg(long, default_value_t = 10.0)]
    jitter_window: f64,
}

/// What the receiving thread passes to the control thread.
enum Input {
    Plan(PlanIds, Box<std::result::Result<CheckedPlan, Rejection>>),
    BadPlan(String),
    Stop(String),
    BadStop(String),
}

/// What the control thread passes to the publishing thread.
enum Output {
    State(Box<RobotState>),
    Status(Box<ExecutorStatus>),
}

/// Runs the executor until it is killed or a thread fails.
pub fn serve(args: ServeArgs) -> Result<()> {
    let period = period_of(args.rate)?;
    if Duration::from_micros(args.spin_us) >= period {
        return Err(Error::InvalidInput(format!(
            "the spin time ({} µs) must be shorter than the control period ({:.0} µs)",
            args.spin_us,
            period.as_secs_f64() * 1e6
        )));
    }
    let state_period = period_of(args.state_rate)?;
    let status_period = period_of(args.status_rate)?;
    if args.state_rate > args.rate {
        return Err(Error::InvalidInput(format!(
            "the state rate ({} Hz) cannot exceed the control rate ({} Hz)",
            args.state_rate, args.rate
        )));
    }
    if !args.jitter_window.is_finite() || args.jitter_window <= 0.0 {
        return Err(Error::InvalidInput(format!(
            "the jitter window must be a positive number of seconds, got {}",
            args.jitter_window
        )));
    }
    let cfg = CheckConfig {
        start_tolerance: args.start_tolerance,
        ..CheckConfig::default()
    };
    cfg.validate()?;
    let window = (args.rate * args.jitter_window).ceil().min(1e7) as usize;
    let control = ControlLoop::new(args.rate, Duration::from_micros(args.spin_us), window)?;

    let model = robots::load_robot(&args.robot)?;
    let space = JointSpace::from_robot(&model)?;
    let q0 = model.named_pose(&args.start_pose)?;
    let robot = KinematicRobot::new(space.clone(), q0)?;
    let service = Service::new(robot, cfg);

    let lcm = lcm::Lcm::new(args.lcm_url.as_deref())?;
    let plans = lcm.subscribe::<grasp::Plan>(channels::PLAN)?;
    let stops = lcm.subscribe::<StopRequest>(channels::EXECUTOR_STOP)?;

    let (in_tx, in_rx) = crossbeam_channel::bounded::<Input>(1024);
    let (out_tx, out_rx) = crossbeam_channel::bounded::<Output>(1024);
    let (done_tx, done_rx) = crossbeam_channel::unbounded::<(&'static str, Result<()>)>();

    let spawn = |name: &'static str, f: Box<dyn FnOnce() -> Result<()> + Send>| {
        let done = done_tx.clone();
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let _ = done.send((name, f()));
            })
            .map_err(|e| Error::Thread {
                name,
                what: e.to_string(),
            })
    };

    let tx_lcm = lcm.clone();
    spawn("lcm-tx", Box::new(move || publish_loop(&tx_lcm, &out_rx)))?;
    let rx_space = space.clone();
    spawn(
        "lcm-rx",
        Box::new(move || receive_loop(&lcm, &plans, &stops, &rx_space, &cfg, &in_tx)),
    )?;
    spawn(
        "control",
        Box::new(move || {
            control_loop(
                control,
                service,
                state_period,
                status_period,
                &in_rx,
                &out_tx,
            )
        }),
    )?;
    drop(done_tx);

    eprintln!(
        "executor: serving {} at {} Hz (state {} Hz, status {} Hz)",
        space.robot(),
        args.rate,
        args.state_rate,
        args.status_rate
    );
    match done_rx.recv() {
        Ok((name, Ok(()))) => Err(Error::Thread {
            name,
            what: "ended".into(),
        }),
        Ok((_, Err(e))) => Err(e),
        Err(_) => Err(Error::Thread {
            name: "all",
            what: "ended".into(),
        }),
    }
}

/// What is wrong with a message that did not decode: its size and the decoder's reason.
fn describe(f: &lcm::DecodeFailure) -> String {
    format!("{} bytes, {}", f.raw.data.len(), f.error)
}

fn receive_loop(
    lcm: &lcm::Lcm,
    plans: &lcm::Subscription<grasp::Plan>,
    stops: &lcm::Subscription<StopRequest>,
    space: &JointSpace,
    cfg: &CheckConfig,
    to_control: &Sender<Input>,
) -> Result<()> {
    let send = |input: Input| {
        to_control.send(input).map_err(|_| Error::Thread {
            name: "lcm-rx",
            what: "the control thread is gone".into(),
        })
    };
    loop {
        lcm.handle_timeout(Duration::from_millis(100))?;
        for item in stops.receiver().try_iter() {
            send(match item {
                Ok(r) => Input::Stop(r.msg.reason),
                Err(f) => Input::BadStop(describe(&f)),
            })?;
        }
        for item in plans.receiver().try_iter() {
            send(match item {
                Ok(r) => {
                    let (ids, prepared) = crate::messages::prepare(&r.msg, space, cfg);
                    Input::Plan(ids, Box::new(prepared))
                }
                Err(f) => Input::BadPlan(describe(&f)),
            })?;
        }
    }
}

fn control_loop(
    mut control: ControlLoop,
    mut service: Service,
    state_period: Duration,
    status_period: Duration,
    inputs: &Receiver<Input>,
    outputs: &Sender<Output>,
) -> Result<()> {
    let period = control.period();
    let period_us = period.as_secs_f64() * 1e6;
    let mut next_state: Option<Instant> = None;
    let mut last_status: Option<Instant> = None;
    let mut next_report = Instant::now() + Duration::from_secs(10);
    let mut dropped: u64 = 0;
    let send = |out: Output, dropped: &mut u64| match outputs.try_send(out) {
        Ok(()) => Ok(()),
        Err(TrySendError::Full(_)) => {
            *dropped += 1;
            if dropped.is_power_of_two() {
                tracing::warn!("publisher behind: {dropped} messages dropped");
            }
            Ok(())
        }
        Err(TrySendError::Disconnected(_)) => Err(Error::Thread {
            name: "control",
            what: "the publishing thread is gone".into(),
        }),
    };
    loop {
        let tick = control.wait();
        // The robot's state is advanced to this instant: its messages carry this stamp, not the
        // time they are built at (which lags by the work of the tick), so that |Δq| / Δutime
        // between two ROBOT_STATEs is the robot's real speed.
        let tick_utime = lcm::utime_now();
        service.tick(tick.since_last.unwrap_or(period).as_secs_f64());
        for _ in 0..MAX_INPUTS_PER_TICK {
            match inputs.try_recv() {
                Ok(Input::Plan(ids, prepared)) => {
                    let _ = service.handle_prepared(ids, *prepared);
                }
                Ok(Input::BadPlan(what)) => service.handle_bad_plan_message(&what),
                Ok(Input::Stop(reason)) => service.handle_stop(&reason),
                Ok(Input::BadStop(what)) => service.handle_bad_stop_message(&what),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    return Err(Error::Thread {
                        name: "control",
                        what: "the receiving thread is gone".into(),
                    })
                }
            }
        }
        let now = tick.at;
        let updates = service.take_updates();
        let status_due = last_status.is_none_or(|t| now >= t + status_period);
        if !updates.is_empty() || status_due {
            let p99 = control.stats().p99_us();
            let utime = tick_utime;
            if updates.is_empty() {
                let m = crate::messages::status(service.status(), period_us, p99, utime);
                send(Output::Status(Box::new(m)), &mut dropped)?;
            }
            for u in &updates {
                let m = crate::messages::status(u, period_us, p99, utime);
                send(Output::Status(Box::new(m)), &mut dropped)?;
            }
            last_status = Some(now);
        }
        if next_state.is_none_or(|t| now >= t) {
            let m = crate::messages::robot_state(service.robot(), tick_utime);
            send(Output::State(Box::new(m)), &mut dropped)?;
            // Keep the schedule; after a stall, skip the publications it missed.
            let mut next = next_state.unwrap_or(now) + state_period;
            while next <= now {
                next += state_period;
            }
            next_state = Some(next);
        }
        if now >= next_report {
            let stats = control.stats();
            tracing::info!(
                "control loop: period {:.0} µs, jitter p99 {:.1} µs, max {:.1} µs over {} periods; {} deadlines missed",
                period_us,
                stats.p99_us(),
                stats.window_max_us(),
                stats.len(),
                control.missed()
            );
            next_report = now + Duration::from_secs(10);
        }
    }
}

fn publish_loop(lcm: &lcm::Lcm, outputs: &Receiver<Output>) -> Result<()> {
    let mut failures: u64 = 0;
    for out in outputs {
        let result = match &out {
            Output::State(m) => lcm.publish(channels::ROBOT_STATE, m.as_ref()),
            Output::Status(m) => lcm.publish(channels::EXECUTOR_STATUS, m.as_ref()),
        };
        if let Err(e) = result {
            failures += 1;
            if failures.is_power_of_two() {
                tracing::error!("publishing failed ({failures} times): {e}");
            }
        }
    }
    Ok(())
}
