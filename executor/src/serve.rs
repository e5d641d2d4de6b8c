//! `executor serve`: the threads and channels around the library.
//!
//! - **lcm-rx** handles LCM (`handle_timeout`), decodes `PLAN`, `EXECUTOR_STOP`,
//!   `EXECUTOR_RESET` and `MOCAP_SCENE`, checks the authentication of all but the stop (a stop
//!   is always obeyed, signed or not; see docs/security.md) and passes stops, resets and
//!   undecodable messages to the control thread, plans and scenes to the checking thread.
//! - **check** builds each plan's path from where the robot is and checks it as a whole
//!   ([`executor::envelope`], [`executor::scene_check`]: velocity, acceleration, duration,
//!   collisions with the robot itself and the latest scene, attaches), off the control thread;
//!   and re-checks the rest of the running plan against each new scene at the re-check rate,
//!   with a bounded number of samples, asking the control thread to hold the robot when an
//!   obstacle moved into it.
//! - **control** wakes at the control rate ([`ControlLoop`]): it first applies what arrived (at
//!   most [`MAX_INPUTS_PER_TICK`] per tick, so that a flood cannot stall the loop; a stop thus
//!   halts the robot before it moves again), then advances the robot by the time since the last
//!   tick but never by more than one period, and when the loop was late by more than the
//!   margin, holds the robot in FAULT instead. It hands the messages to publish to the
//!   publishing thread (`ROBOT_STATE` at the state rate, `EXECUTOR_STATUS` for every status
//!   change and at least at the status rate) and the state to save to the saving thread.
//! - **lcm-tx** signs and publishes, so that no system call of LCM runs on the control thread.
//! - **save** writes the state file fifty times a second while the robot moves, and on every
//!   stop or fault.
//!
//! The process runs until it is killed (SIGTERM/SIGINT end it at once; the state file is
//! always whole, see [`executor::state_file`]), or until a thread fails.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use auth::{KeyArgs, Signer, Verifier};
use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};
use executor::control_loop::{period_of, ControlLoop};
use executor::envelope::{EnvelopeError, Path};
use executor::error::{Error, Result};
use executor::plan_check::{self, CheckConfig, CheckedPlan, PlanIds, Rejection};
use executor::scene_check::{self, Scene, SceneBuilder, SceneCheckConfig};
use executor::state_file::{self, SavedState, StateFileError};
use executor::{JointSpace, KinematicRobot, Mode, Service};
use lcmtypes::channels;
use lcmtypes::grasp::{self, ExecutorStatus, MocapScene, ResetRequest, RobotState, StopRequest};

use crate::messages::AuthReport;

/// Inputs applied by the control thread in one tick, at most.
pub const MAX_INPUTS_PER_TICK: usize = 64;

/// How often the state file is written while the robot runs: a restart after a kill goes on
/// at most this much motion behind (6 mm at the hand at 0.3 rad/s).
const SAVE_PERIOD: Duration = Duration::from_millis(20);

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
    /// The named pose the robot starts in ("home", "ready", "zero", …) when there is no
    /// usable state file.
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
    /// The longest plan accepted (s).
    #[arg(long, default_value_t = 300.0)]
    max_plan_duration: f64,
    /// Plans are refused unless a MOCAP_SCENE younger than this (s) was received.
    #[arg(long, default_value_t = 1.0)]
    scene_timeout: f64,
    /// When the control loop is late by more than this many periods, the robot is held in
    /// FAULT (it never catches up: a tick advances it by one period at most). On a virtual
    /// machine that takes its CPUs away for tens of milliseconds, raise it.
    #[arg(long, default_value_t = 5, env = "EXECUTOR_LATE_MARGIN")]
    late_margin: u32,
    /// How often (Hz) the rest of the running plan is re-checked against the latest scene.
    #[arg(long, default_value_t = 10.0)]
    recheck_rate: f64,
    /// Samples of the path checked per re-check, at most (the nearest in time first).
    #[arg(long, default_value_t = 4000)]
    recheck_samples: usize,
    /// Largest joint motion (rad or m) between two configurations checked for collisions.
    #[arg(long, default_value_t = 0.005)]
    collision_step: f64,
    /// The deepest (m) a link may reach into a scene body before it counts as a collision
    /// (collisions are checked at samples; the planner's fall elsewhere on the same path).
    #[arg(long, default_value_t = robots::GRAZE_TOLERANCE)]
    collision_tolerance: f64,
    /// How far (m) an object's bounding box may be from the palm for the hand to attach it.
    #[arg(long, default_value_t = 0.05)]
    attach_reach: f64,
    /// Real-time (SCHED_FIFO) priority of the control thread, 1–99; 0 leaves it an ordinary
    /// thread. Without it a loaded machine can stall the loop past the late margin.
    #[arg(long, default_value_t = 50)]
    realtime_priority: i32,
    /// Accepted clock difference (s) of signed messages.
    #[arg(long, default_value_t = 2.0)]
    auth_window: f64,
    /// The file the robot's state is kept in, to restart from (default:
    /// $XDG_STATE_HOME/grasp-stack/executor-ROBOT.toml, else ~/.local/state/…).
    #[arg(long)]
    state_file: Option<PathBuf>,
    #[command(flatten)]
    key: KeyArgs,
}

/// What the receiving and checking threads pass to the control thread. Plans and resets carry
/// the number of their arrival (one count for both), so that a plan that arrived before a
/// reset is not run after it.
enum Input {
    /// A plan checked by the checking thread: its path, from the robot's state then.
    Checked(u64, PlanIds, Box<CheckedResult>),
    BadPlan(String),
    Reset(u64, String),
    /// The running plan (this path) must be abandoned: an obstacle moved into it, or the scene
    /// went stale.
    Fault(Arc<Path>, String),
}

/// What the receiving thread passes to the control thread on the stop channel, which the
/// control thread empties first at every tick: no other input delays a stop.
enum StopInput {
    Stop(String),
    BadStop(String),
}

type CheckedResult = std::result::Result<(CheckedPlan, Arc<Path>, Vec<String>), Rejection>;

/// What the receiving thread passes to the checking thread.
enum ToCheck {
    Plan(u64, Box<grasp::Plan>),
    Scene(Box<MocapScene>),
}

/// What the control thread passes to the publishing thread.
enum Output {
    State(Box<RobotState>),
    Status(Box<ExecutorStatus>),
}

/// The robot as the control thread last left it, for the checking thread.
#[derive(Clone, Default)]
struct Snapshot {
    q: Vec<f64>,
    held: Vec<String>,
    /// The running plan, its path and the time on it: what the running re-check checks.
    run: Option<(Arc<CheckedPlan>, Arc<Path>, f64)>,
    /// The running plan's id.
    plan_id: Option<i64>,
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
    let recheck_period = period_of(args.recheck_rate)?;
    if args.state_rate > args.rate {
        return Err(Error::InvalidInput(format!(
            "the state rate ({} Hz) cannot exceed the control rate ({} Hz)",
            args.state_rate, args.rate
        )));
    }
    for (name, v) in [
        ("jitter window", args.jitter_window),
        ("scene timeout", args.scene_timeout),
        ("collision step", args.collision_step),
        ("authentication window", args.auth_window),
    ] {
        if !v.is_finite() || v <= 0.0 {
            return Err(Error::InvalidInput(format!(
                "the {name} must be a positive number, got {v}"
            )));
        }
    }
    for (name, v) in [
        ("attach reach", args.attach_reach),
        ("collision tolerance", args.collision_tolerance),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(Error::InvalidInput(format!(
                "the {name} must be a number of metres, got {v}"
            )));
        }
    }
    let security = args
        .key
        .security()
        .map_err(|e| Error::InvalidInput(e.to_string()))?;
    if security.is_insecure() {
        tracing::warn!(
            "running without a key (--insecure): any PLAN, EXECUTOR_RESET or MOCAP_SCENE from the network is obeyed"
        );
    }
    let cfg = CheckConfig {
        start_tolerance: args.start_tolerance,
        max_plan_duration: args.max_plan_duration,
        ..CheckConfig::default()
    };
    cfg.validate()?;
    let window = (args.rate * args.jitter_window).ceil().min(1e7) as usize;
    let control = ControlLoop::new(args.rate, Duration::from_micros(args.spin_us), window)?;

    let model = robots::load_robot(&args.robot)?;
    let space = JointSpace::from_robot(&model)?;
    let state_path = match &args.state_file {
        Some(p) => p.clone(),
        None => state_file::default_path(space.robot()).ok_or_else(|| {
            Error::InvalidInput("no state file: set --state-file, XDG_STATE_HOME or HOME".into())
        })?,
    };
    let (robot, stopped) = start_robot(&model, &space, &args.start_pose, &state_path)?;
    let mut service = Service::new(robot, cfg);
    if !stopped.is_empty() {
        eprintln!("executor: the stop before the restart still holds ({stopped}); send a signed EXECUTOR_RESET to resume");
        service.restore_stop(&stopped);
    }

    let lcm = lcm::Lcm::new(args.lcm_url.as_deref())?;
    let plans = lcm.subscribe::<grasp::Plan>(channels::PLAN)?;
    let stops = lcm.subscribe::<StopRequest>(channels::EXECUTOR_STOP)?;
    let resets = lcm.subscribe::<ResetRequest>(channels::EXECUTOR_RESET)?;
    let scenes = lcm.subscribe::<MocapScene>(channels::MOCAP_SCENE)?;

    let (in_tx, in_rx) = crossbeam_channel::bounded::<Input>(1024);
    let (stop_tx, stop_rx) = crossbeam_channel::bounded::<StopInput>(64);
    let (check_tx, check_rx) = crossbeam_channel::bounded::<ToCheck>(256);
    let (out_tx, out_rx) = crossbeam_channel::bounded::<Output>(1024);
    let (save_tx, save_rx) = crossbeam_channel::bounded::<(SavedState, bool)>(4);
    let (done_tx, done_rx) = crossbeam_channel::unbounded::<(&'static str, Result<()>)>();
    let snapshot = Arc::new(Mutex::new(Snapshot::default()));
    let report = Arc::new(Mutex::new(AuthReport {
        refused: Vec::new(),
        insecure: security.is_insecure(),
    }));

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
    let signer = Signer::new(&security, "executor");
    spawn(
        "lcm-tx",
        Box::new(move || publish_loop(&tx_lcm, signer, &out_rx)),
    )?;
    spawn("save", Box::new(move || save_loop(&state_path, &save_rx)))?;
    let window = Duration::try_from_secs_f64(args.auth_window).map_err(|_| {
        Error::InvalidInput(format!(
            "the authentication window must be a number of seconds, got {}",
            args.auth_window
        ))
    })?;
    let verifier = Verifier::new(&security, window);
    let rx_report = report.clone();
    let rx_in = in_tx.clone();
    spawn(
        "lcm-rx",
        Box::new(move || {
            let subs = Subscriptions {
                plans,
                stops,
                resets,
                scenes,
            };
            receive_loop(
                &lcm, &subs, verifier, &rx_report, &rx_in, &stop_tx, &check_tx,
            )
        }),
    )?;
    let checker = Checker {
        robot: model,
        space: space.clone(),
        cfg,
        scene_cfg: SceneCheckConfig {
            max_step: args.collision_step,
            reach: args.attach_reach,
            tolerance: args.collision_tolerance,
        },
        scene_timeout: args.scene_timeout,
        recheck_period,
        recheck_samples: args.recheck_samples,
        snapshot: snapshot.clone(),
    };
    spawn("check", Box::new(move || checker.run(&check_rx, &in_tx)))?;
    let late_margin = period * args.late_margin.max(1);
    let priority = args.realtime_priority;
    spawn(
        "control",
        Box::new(move || {
            realtime(priority);
            let io = ControlIo {
                inputs: &in_rx,
                stops: &stop_rx,
                outputs: &out_tx,
                saves: &save_tx,
                snapshot: &snapshot,
                report: &report,
            };
            control_loop(
                control,
                service,
                state_period,
                status_period,
                late_margin,
                &io,
            )
        }),
    )?;
    drop(done_tx);

    eprintln!(
        "executor: serving {} at {} Hz (state {} Hz, status {} Hz){}",
        space.robot(),
        args.rate,
        args.state_rate,
        args.status_rate,
        if security.is_insecure() {
            "; INSECURE: no key, every command is obeyed"
        } else {
            ""
        }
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

/// Makes the calling thread a real-time one (SCHED_FIFO at `priority`), so that the control
/// loop is not preempted by ordinary work on a loaded machine; says so when it cannot.
fn realtime(priority: i32) {
    if priority <= 0 {
        return;
    }
    let param = libc::sched_param {
        sched_priority: priority.min(99),
    };
    // SAFETY: pthread_self() is the calling thread, and `param` outlives the call.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    // The whole process in memory, now and later: a page fault (code run for the first time,
    // a page swapped out) would stall the loop for milliseconds.
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        tracing::warn!(
            "control thread: memory not locked ({}); page faults may stall the loop",
            std::io::Error::last_os_error()
        );
    }
    if rc == 0 {
        tracing::info!("control thread: real-time priority {priority} (SCHED_FIFO)");
    } else {
        tracing::warn!(
            "control thread: no real-time priority ({}); under load the loop may stall past the late margin",
            std::io::Error::from_raw_os_error(rc)
        );
    }
}

/// The robot as the state file left it (and the stop latched then, "" for none), else at
/// `start_pose`, saying which on stderr.
fn start_robot(
    model: &robots::Robot,
    space: &JointSpace,
    start_pose: &str,
    path: &std::path::Path,
) -> Result<(KinematicRobot, String)> {
    let home = || -> Result<(KinematicRobot, String)> {
        Ok((
            KinematicRobot::new(space.clone(), model.named_pose(start_pose)?)?,
            String::new(),
        ))
    };
    match SavedState::read(path, space) {
        Ok(saved) => {
            let q = saved.configuration(space)?;
            eprintln!(
                "executor: starting from the state file {} (saved at utime {})",
                path.display(),
                saved.utime
            );
            Ok((
                KinematicRobot::with_state(
                    space.clone(),
                    q,
                    saved.held_objects,
                    saved.hands_closed,
                )?,
                saved.stopped,
            ))
        }
        Err(e @ StateFileError::Missing(_)) => {
            eprintln!("executor: {e}; starting at the {start_pose} pose");
            home()
        }
        Err(e) => {
            eprintln!("executor: {e}; starting at the {start_pose} pose");
            home()
        }
    }
}

/// What a message that did not decode is: its size and the decoder's reason.
fn describe(f: &lcm::DecodeFailure) -> String {
    format!("{} bytes, {}", f.raw.data.len(), f.error)
}

struct Subscriptions {
    plans: lcm::Subscription<grasp::Plan>,
    stops: lcm::Subscription<StopRequest>,
    resets: lcm::Subscription<ResetRequest>,
    scenes: lcm::Subscription<MocapScene>,
}

fn receive_loop(
    lcm: &lcm::Lcm,
    subs: &Subscriptions,
    mut verifier: Verifier,
    report: &Mutex<AuthReport>,
    to_control: &Sender<Input>,
    stops_to_control: &Sender<StopInput>,
    to_check: &Sender<ToCheck>,
) -> Result<()> {
    // This thread never blocks on another: LCM must be handled on time, so that no stop waits
    // in its buffers. What a full channel cannot take is dropped and counted.
    let mut dropped: u64 = 0;
    let mut drop_one = |what: &str| {
        dropped += 1;
        if dropped.is_power_of_two() {
            tracing::warn!(
                "receiving faster than the executor handles: {dropped} inputs dropped ({what})"
            );
        }
    };
    let mut arrival: u64 = 0;
    let mut refused_total = 0;
    loop {
        lcm.handle_timeout(Duration::from_millis(100))?;
        // Stops first: they are obeyed whoever sent them.
        for item in subs.stops.receiver().try_iter() {
            let stop = match item {
                Ok(r) => StopInput::Stop(r.msg.reason),
                Err(f) => StopInput::BadStop(describe(&f)),
            };
            // A full stop channel holds stops enough: the robot halts all the same.
            let _ = stops_to_control.try_send(stop);
        }
        let now = lcm::utime_now();
        for item in subs.resets.receiver().try_iter() {
            match item {
                Ok(r) => {
                    if verifier.accept(channels::EXECUTOR_RESET, &r.msg, now) {
                        arrival += 1;
                        if to_control
                            .try_send(Input::Reset(arrival, r.msg.reason))
                            .is_err()
                        {
                            drop_one("a reset");
                        }
                    }
                }
                Err(f) => tracing::warn!("bad EXECUTOR_RESET message ignored: {}", describe(&f)),
            }
        }
        for item in subs.scenes.receiver().try_iter() {
            match item {
                Ok(r) => {
                    if verifier.accept(channels::MOCAP_SCENE, &r.msg, now) {
                        // Only the latest scene matters: when the checker is behind, drop.
                        let _ = to_check.try_send(ToCheck::Scene(Box::new(r.msg)));
                    }
                }
                Err(f) => tracing::warn!("bad MOCAP_SCENE message ignored: {}", describe(&f)),
            }
        }
        for item in subs.plans.receiver().try_iter() {
            match item {
                Ok(r) if verifier.accept(channels::PLAN, &r.msg, now) => {
                    arrival += 1;
                    let ids = crate::messages::plan_ids(&r.msg);
                    if to_check
                        .try_send(ToCheck::Plan(arrival, Box::new(r.msg)))
                        .is_err()
                    {
                        // The checker is behind: the plan is refused unchecked, and says so.
                        let refused =
                            Input::Checked(arrival, ids, Box::new(Err(Rejection::Overloaded)));
                        if to_control.try_send(refused).is_err() {
                            drop_one("a plan");
                        }
                    }
                }
                Ok(_) => {}
                Err(f) => {
                    if to_control.try_send(Input::BadPlan(describe(&f))).is_err() {
                        drop_one("an undecodable PLAN");
                    }
                }
            }
        }
        let counts = verifier.counts();
        if counts.total() != refused_total {
            refused_total = counts.total();
            if let Ok(mut r) = report.lock() {
                r.refused = counts.list();
            }
        }
    }
}

/// Logs what the running re-checks of the plan that just ended cost (µs per re-check), and
/// forgets them.
fn report_rechecks(costs: &mut Vec<f64>) {
    if costs.is_empty() {
        return;
    }
    costs.sort_by(f64::total_cmp);
    tracing::info!(
        "running re-check: {} re-checks, median {:.0} µs, max {:.0} µs",
        costs.len(),
        costs[costs.len() / 2],
        costs[costs.len() - 1]
    );
    costs.clear();
}

/// The checking thread's state: the robot model, the settings, the latest scene.
struct Checker {
    robot: robots::Robot,
    space: JointSpace,
    cfg: CheckConfig,
    scene_cfg: SceneCheckConfig,
    scene_timeout: f64,
    recheck_period: Duration,
    recheck_samples: usize,
    snapshot: Arc<Mutex<Snapshot>>,
}

impl Checker {
    fn run(self, inputs: &Receiver<ToCheck>, to_control: &Sender<Input>) -> Result<()> {
        let mut builder = SceneBuilder::new();
        let mut latest: Option<(Scene, Instant)> = None;
        let mut next_recheck = Instant::now() + self.recheck_period;
        let mut rechecked_utime = i64::MIN;
        let mut bad_scenes: u64 = 0;
        let mut recheck_costs: Vec<f64> = Vec::new();
        loop {
            let wait = next_recheck.saturating_duration_since(Instant::now());
            match inputs.recv_timeout(wait) {
                Ok(ToCheck::Scene(m)) => {
                    match scene::message::scene_of(&m)
                        .map_err(|e| e.to_string())
                        .and_then(|frame| builder.build(m.utime, &frame))
                    {
                        Ok(scene) => latest = Some((scene, Instant::now())),
                        Err(e) => {
                            bad_scenes += 1;
                            if bad_scenes.is_power_of_two() {
                                tracing::warn!("scene frame ignored ({bad_scenes} so far): {e}");
                            }
                        }
                    }
                }
                Ok(ToCheck::Plan(arrival, m)) => {
                    let started = Instant::now();
                    let (ids, prepared) = crate::messages::prepare(&m, &self.space, &self.cfg);
                    let result = prepared.and_then(|plan| self.check(plan, latest.as_ref()));
                    tracing::info!(
                        plan_id = ids.plan_id,
                        "plan checked in {:.2} ms: {}",
                        started.elapsed().as_secs_f64() * 1e3,
                        match &result {
                            Ok(_) => "passed".to_string(),
                            Err(r) => r.to_string(),
                        }
                    );
                    to_control
                        .send(Input::Checked(arrival, ids, Box::new(result)))
                        .map_err(|_| Error::Thread {
                            name: "check",
                            what: "the control thread is gone".into(),
                        })?;
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(Error::Thread {
                        name: "check",
                        what: "the receiving thread is gone".into(),
                    })
                }
            }
            if Instant::now() >= next_recheck {
                next_recheck = Instant::now() + self.recheck_period;
                // While a plan runs, the scene must stay fresh: without frames nothing could
                // see an obstacle come into the path.
                let running = self
                    .snapshot
                    .lock()
                    .ok()
                    .and_then(|s| s.run.as_ref().map(|(_, path, _)| path.clone()));
                if let Some(path) = running {
                    let age = latest.as_ref().map(|(_, at)| at.elapsed().as_secs_f64());
                    if age.is_none_or(|a| a > self.scene_timeout) {
                        let _ = to_control.send(Input::Fault(
                            path,
                            Rejection::NoFreshScene {
                                age,
                                limit: self.scene_timeout,
                            }
                            .to_string()
                                + " while executing; holding",
                        ));
                    }
                }
                let Some((scene, _)) = &latest else { continue };
                if scene.utime == rechecked_utime {
                    continue;
                }
                rechecked_utime = scene.utime;
                let snap = match self.snapshot.lock() {
                    Ok(s) => s.clone(),
                    Err(_) => continue,
                };
                let Some((plan, path, t)) = &snap.run else {
                    report_rechecks(&mut recheck_costs);
                    continue;
                };
                let started = Instant::now();
                let result = scene_check::check_plan(
                    &self.robot,
                    self.space.hands(),
                    plan,
                    path,
                    scene,
                    *t,
                    &snap.held,
                    &self.scene_cfg,
                    Some(self.recheck_samples),
                );
                recheck_costs.push(started.elapsed().as_secs_f64() * 1e6);
                if let Err(p) = result {
                    let _ = to_control.send(Input::Fault(
                        path.clone(),
                        format!("obstacle in the path: {p}"),
                    ));
                }
            }
        }
    }

    /// The checks of a plan against the robot's state and the latest scene: its path from
    /// where the robot is (envelope), then collisions and attaches along it.
    fn check(&self, plan: CheckedPlan, latest: Option<&(Scene, Instant)>) -> CheckedResult {
        let snap = self.snapshot.lock().map(|s| s.clone()).unwrap_or_default();
        if snap.q.len() != self.space.dof() {
            return Err(Rejection::StateChanged);
        }
        if let Some(plan_id) = snap.plan_id {
            return Err(Rejection::Busy { plan_id });
        }
        plan_check::check_start(&plan, &self.space, &snap.q, &snap.held, &self.cfg)?;
        let path = Path::build(&plan, &snap.q, &self.space, &self.cfg.envelope())
            .map_err(Rejection::Envelope)?;
        let Some((scene, received)) = latest else {
            return Err(Rejection::NoFreshScene {
                age: None,
                limit: self.scene_timeout,
            });
        };
        let stamp_age = lcm::utime_now().saturating_sub(scene.utime) as f64 * 1e-6;
        let age = received.elapsed().as_secs_f64().max(stamp_age.abs());
        if age > self.scene_timeout {
            return Err(Rejection::NoFreshScene {
                age: Some(age),
                limit: self.scene_timeout,
            });
        }
        scene_check::check_plan(
            &self.robot,
            self.space.hands(),
            &plan,
            &path,
            scene,
            0.0,
            &snap.held,
            &self.scene_cfg,
            None,
        )
        .map_err(|p| Rejection::Envelope(EnvelopeError::At(p)))?;
        Ok((plan, Arc::new(path), snap.held))
    }
}

struct ControlIo<'a> {
    inputs: &'a Receiver<Input>,
    stops: &'a Receiver<StopInput>,
    outputs: &'a Sender<Output>,
    saves: &'a Sender<(SavedState, bool)>,
    snapshot: &'a Mutex<Snapshot>,
    report: &'a Mutex<AuthReport>,
}

fn saved_state(service: &Service) -> SavedState {
    let robot = service.robot();
    let space = robot.space();
    SavedState {
        robot: space.robot().to_string(),
        utime: lcm::utime_now(),
        joint_names: space.names().to_vec(),
        positions: robot.positions().to_vec(),
        hand_names: space.hands().to_vec(),
        held_objects: robot.held_objects().to_vec(),
        hands_closed: robot.hands_closed().to_vec(),
        stopped: service.latched_stop().unwrap_or_default().to_string(),
    }
}

fn control_loop(
    mut control: ControlLoop,
    mut service: Service,
    state_period: Duration,
    status_period: Duration,
    late_margin: Duration,
    io: &ControlIo<'_>,
) -> Result<()> {
    let period = control.period();
    let period_us = period.as_secs_f64() * 1e6;
    let mut next_state: Option<Instant> = None;
    let mut last_status: Option<Instant> = None;
    let mut next_report = Instant::now() + Duration::from_secs(10);
    let mut next_save = Instant::now();
    let mut last_reset: u64 = 0;
    let mut pending_save: Option<bool> = None;
    let mut dropped: u64 = 0;
    let send = |out: Output, dropped: &mut u64| match io.outputs.try_send(out) {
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
        let mode_before = service.robot().mode();
        // What arrived is applied before the robot moves: a stop sent during a stall halts
        // it where it is.
        for stop in io.stops.try_iter().take(MAX_INPUTS_PER_TICK) {
            match stop {
                StopInput::Stop(reason) => service.handle_stop(&reason),
                StopInput::BadStop(what) => service.handle_bad_stop_message(&what),
            }
        }
        for _ in 0..MAX_INPUTS_PER_TICK {
            match io.inputs.try_recv() {
                Ok(Input::Checked(arrival, ids, checked)) => {
                    // A plan that arrived before the last reset does not run after it: it was
                    // sent to a stopped robot.
                    let checked = if arrival < last_reset {
                        Err(Rejection::BeforeReset)
                    } else {
                        *checked
                    };
                    let _ = service.handle_checked(ids, checked);
                }
                Ok(Input::BadPlan(what)) => service.handle_bad_plan_message(&what),
                Ok(Input::Reset(arrival, reason)) => {
                    last_reset = last_reset.max(arrival);
                    service.handle_reset(&reason);
                }
                Ok(Input::Fault(path, reason)) => {
                    let running = service
                        .robot()
                        .progress()
                        .is_some_and(|(_, p, _)| Arc::ptr_eq(p, &path));
                    if running {
                        service.handle_fault(&reason);
                    }
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    return Err(Error::Thread {
                        name: "control",
                        what: "the receiving thread is gone".into(),
                    })
                }
            }
        }
        // A tick advances the robot by one period at most: after a stall the robot does not
        // catch up (a jump), it holds in FAULT.
        let since = tick.since_last.unwrap_or(period);
        if since > period + late_margin && service.robot().is_executing() {
            service.handle_fault(&format!(
                "control loop stalled: {:.1} ms since the last tick (limit {:.1} ms, {} periods); holding",
                since.as_secs_f64() * 1e3,
                (period + late_margin).as_secs_f64() * 1e3,
                (late_margin.as_secs_f64() / period.as_secs_f64()).round()
            ));
        }
        service.tick(since.min(period).as_secs_f64());
        if let Ok(mut snap) = io.snapshot.lock() {
            let robot = service.robot();
            snap.q.clear();
            snap.q.extend_from_slice(robot.positions());
            snap.held.clone_from(&robot.held_objects().to_vec());
            snap.run = robot
                .progress()
                .map(|(plan, path, t)| (plan.clone(), path.clone(), t));
            snap.plan_id = robot.plan().map(CheckedPlan::plan_id);
        }
        let now = tick.at;
        let mode = service.robot().mode();
        let halted_now = mode != mode_before && matches!(mode, Mode::Stopped | Mode::Fault);
        let mode_changed = mode != mode_before;
        if mode_changed
            || (now >= next_save && mode == Mode::Executing)
            || now >= next_save + Duration::from_secs(5)
        {
            // Saved while the robot moves, when a plan starts or ends, on every stop or fault,
            // and now and then: at rest durably, while moving against a killed process only.
            let durable = mode != Mode::Executing;
            pending_save = Some(pending_save.unwrap_or(false) || durable);
            next_save = now + SAVE_PERIOD;
        }
        // A save the saving thread could not take yet is tried again at the next tick (a stop's
        // durable save is never dropped).
        if let Some(durable) = pending_save {
            if io.saves.try_send((saved_state(&service), durable)).is_ok() {
                pending_save = None;
            }
        }
        let updates = service.take_updates();
        let status_due = last_status.is_none_or(|t| now >= t + status_period);
        if !updates.is_empty() || status_due {
            let p99 = control.stats().p99_us();
            let auth = io.report.lock().map(|r| r.clone()).unwrap_or_default();
            let utime = tick_utime;
            if updates.is_empty() {
                let m = crate::messages::status(service.status(), period_us, p99, utime, &auth);
                send(Output::Status(Box::new(m)), &mut dropped)?;
            }
            for u in &updates {
                let m = crate::messages::status(u, period_us, p99, utime, &auth);
                send(Output::Status(Box::new(m)), &mut dropped)?;
            }
            last_status = Some(now);
        }
        // A halt is published at once, not at the next state period: the first state at rest
        // comes within a control period of the stop.
        if next_state.is_none_or(|t| now >= t) || halted_now {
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

fn save_loop(path: &std::path::Path, states: &Receiver<(SavedState, bool)>) -> Result<()> {
    let mut failures: u64 = 0;
    for (s, durable) in states {
        if let Err(e) = s.write(path, durable) {
            failures += 1;
            if failures.is_power_of_two() {
                tracing::error!("saving the state failed ({failures} times): {e}");
            }
        }
    }
    Ok(())
}

fn publish_loop(lcm: &lcm::Lcm, mut signer: Signer, outputs: &Receiver<Output>) -> Result<()> {
    let mut failures: u64 = 0;
    for out in outputs {
        let result = match out {
            Output::State(mut m) => {
                signer.sign(channels::ROBOT_STATE, m.as_mut());
                lcm.publish(channels::ROBOT_STATE, m.as_ref())
            }
            Output::Status(mut m) => {
                signer.sign(channels::EXECUTOR_STATUS, m.as_mut());
                lcm.publish(channels::EXECUTOR_STATUS, m.as_ref())
            }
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
