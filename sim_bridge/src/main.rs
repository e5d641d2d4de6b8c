//! `sim_bridge`: the motion-capture system and the world, in place of real hardware.
//!
//! ```text
//! sim_bridge play SCENARIO [--rate 100] [--noise 0.0] [--drop 0.0] [--seed 0]
//!                          [--instant-fall] [--duration SECONDS] [--lcm-url URL]
//!                          [--key-file FILE | --insecure] [--auth-window SECONDS]
//! sim_bridge replay LOG [--speed 1.0] [--loop] [--channel MOCAP_SCENE]... [--raw]
//!                       [--lcm-url URL] [--key-file FILE | --insecure]
//! ```
//!
//! `play` publishes `MOCAP_SCENE` frames of the scenario at the rate (frame `k` at
//! start + k / rate on a steady clock, so no drift; frames a little late go out at once,
//! more than 0.5 s behind they are skipped) and applies every `ROBOT_STATE` as it arrives:
//! held objects follow the palm, released ones fall. A robot state that does not decode or
//! cannot be applied is counted, logged and ignored; a summary of the counts is printed when
//! `--duration` ends the run. Only target objects can be carried: a state whose hand "holds" an
//! unknown name or a fixed body is applied without that hold, and a warning names the hand, the
//! body and why. `replay` sends the events of an `lcm-logger` log again with their recorded
//! spacing (divided by the speed), restamped with the time they are sent.
//!
//! Both need the stack's key (`--key-file FILE` or `$GRASP_STACK_KEY_FILE`; docs/security.md),
//! or `--insecure`, which they log at start. Every `MOCAP_SCENE` they send is signed as sender
//! `sim_bridge` (`replay` vouches for what it plays: it signs each recorded frame afresh, except
//! with `--raw`, and sends other channels' events with the tags they were recorded with).
//! `play` checks every `ROBOT_STATE`: one that is unsigned, wrongly tagged, replayed or stale
//! is dropped, counted (in the summary) and logged (the 1st, 2nd, 4th, 8th, … of each reason).

mod messages;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use auth::{KeyArgs, Security, Signer, Verifier};
use clap::{Parser, Subcommand};
use crossbeam_channel::RecvTimeoutError;
use lcm::Message;
use lcmtypes::channels;
use lcmtypes::grasp::{MocapScene, RobotState};
use sim_bridge::mocap::{FallModel, Mocap, MocapOptions, SimWorld, WorldEvent, WorldOptions};
use sim_bridge::replay::{looped_seq, ReplaySchedule};
use sim_bridge::{Error, Result};

#[derive(Parser, Debug)]
#[command(
    name = "sim_bridge",
    version,
    about = "Motion-capture frames of a simulated scene, or replayed from an LCM log"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Publish MOCAP_SCENE frames of a scenario; objects follow the hands of ROBOT_STATE.
    Play {
        /// The scenario: a scene file in the planner's TOML format.
        scenario: PathBuf,
        /// Frames per second.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Standard deviation (m) of the Gaussian noise on each position coordinate.
        #[arg(long, default_value_t = 0.0)]
        noise: f64,
        /// Probability that a frame is dropped (its sequence number is skipped).
        #[arg(long, default_value_t = 0.0)]
        drop: f64,
        /// Seed of the noise and of the drops.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Released objects land at once instead of falling at 9.81 m/s².
        #[arg(long)]
        instant_fall: bool,
        /// Stop after this many seconds (default: run until killed).
        #[arg(long)]
        duration: Option<f64>,
        /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
        #[arg(long)]
        lcm_url: Option<String>,
        /// A robot state whose authentication time is further than this from the sim
        /// bridge's clock is refused as stale, seconds.
        #[arg(long, value_name = "SECONDS", default_value_t = auth::DEFAULT_WINDOW.as_secs_f64())]
        auth_window: f64,
        #[command(flatten)]
        key: KeyArgs,
    },
    /// Play the scene messages of an lcm-logger log again, as a recording.
    Replay {
        /// The log file.
        log: PathBuf,
        /// Speed factor: 2 plays twice as fast.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Start again after the last event, forever.
        #[arg(long = "loop")]
        looping: bool,
        /// Channel to replay (repeat the option for several).
        #[arg(long = "channel", default_value = channels::MOCAP_SCENE)]
        channels: Vec<String>,
        /// Send the recorded bytes unchanged, with the tags they were recorded with (by
        /// default MOCAP_SCENE frames are restamped with the time they are sent and signed
        /// afresh, and their sequence numbers keep increasing across loops).
        #[arg(long)]
        raw: bool,
        /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
        #[arg(long)]
        lcm_url: Option<String>,
        #[command(flatten)]
        key: KeyArgs,
    },
}

fn main() {
    cli_support::init_logging("info");
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Play {
            scenario,
            rate,
            noise,
            drop,
            seed,
            instant_fall,
            duration,
            lcm_url,
            auth_window,
            key,
        } => play(&PlayArgs {
            scenario,
            rate,
            mocap: MocapOptions {
                noise_std: noise,
                drop_probability: drop,
                seed,
            },
            fall: if instant_fall {
                FallModel::Instant
            } else {
                FallModel::default()
            },
            duration,
            lcm_url,
            auth_window,
            key,
        }),
        Command::Replay {
            log,
            speed,
            looping,
            channels,
            raw,
            lcm_url,
            key,
        } => replay(&ReplayArgs {
            log,
            speed,
            looping,
            channels,
            raw,
            lcm_url,
            key,
        }),
    };
    if let Err(e) = result {
        eprintln!("sim_bridge: {e}");
        std::process::exit(1);
    }
}

fn url_text(lcm: &lcm::Lcm) -> &str {
    if lcm.url().is_empty() {
        "LCM's default URL"
    } else {
        lcm.url()
    }
}

/// Logs the first bad inputs, then every 100th, so that a flood cannot flood the log.
fn worth_logging(count: u64) -> bool {
    count <= 10 || count.is_multiple_of(100)
}

/// The sender name of the sim bridge's scene frames.
const SENDER: &str = "sim_bridge";

/// The key options resolved, and a warning at start when there is no key.
fn security(key: &KeyArgs) -> Result<Security> {
    let security = key.security()?;
    if security.is_insecure() {
        tracing::warn!(
            "running without a key (--insecure): scene frames are not signed and robot states \
             are not checked"
        );
    }
    Ok(security)
}

/// ", INSECURE (no key)" for the start-up line of a process run `--insecure`.
fn insecure_text(security: &Security) -> &'static str {
    if security.is_insecure() {
        ", INSECURE (no key)"
    } else {
        ""
    }
}

/// How far behind its schedule (s) `play` sends the missed frames late rather than skipping
/// them.
const MAX_CATCH_UP_S: f64 = 0.5;

struct PlayArgs {
    scenario: PathBuf,
    rate: f64,
    mocap: MocapOptions,
    fall: FallModel,
    duration: Option<f64>,
    lcm_url: Option<String>,
    auth_window: f64,
    key: KeyArgs,
}

#[derive(Default, Debug)]
struct PlayStats {
    published: u64,
    dropped: u64,
    late: u64,
    states: u64,
    bad_states: u64,
    attaches_refused: u64,
    publish_errors: u64,
}

fn log_events(events: &[WorldEvent]) {
    for e in events {
        match e {
            WorldEvent::Grasped { object, hand } => {
                tracing::info!("{object} taken by hand {hand}")
            }
            WorldEvent::HandedOver { object, from, to } => {
                tracing::info!("{object} handed over from hand {from} to hand {to}")
            }
            WorldEvent::Released { object, hand } => {
                tracing::info!("{object} released by hand {hand}; falling")
            }
            WorldEvent::AttachRefused { hand, object, why } => tracing::warn!(
                "refusing the attach of '{object}' to hand {hand}: {why}; only target objects \
                 of the scene can be carried (the rest of the robot state applies)"
            ),
            WorldEvent::Landed { object, on, z } => tracing::info!(
                "{object} came to rest on {} (z = {z:.4} m)",
                on.as_deref().unwrap_or("the floor")
            ),
        }
    }
}

/// Whether a received robot state is authentic; a refused one is counted by the verifier and
/// logged, the first of each reason and then at powers of two.
fn authentic(verifier: &mut Verifier, r: &lcm::Received<RobotState>) -> bool {
    verifier.accept(&r.channel, &r.msg, r.recv_utime)
}

fn handle_state(
    world: &mut SimWorld,
    item: std::result::Result<lcm::Received<RobotState>, lcm::DecodeFailure>,
    verifier: &mut Verifier,
    stats: &mut PlayStats,
) {
    let outcome = match item {
        Ok(r) if !authentic(verifier, &r) => return,
        Ok(r) => world
            .apply_robot_state(&messages::state_input(&r.msg))
            .map_err(|e| e.to_string()),
        Err(failure) => Err(failure.to_string()),
    };
    match outcome {
        Ok(events) => {
            stats.states += 1;
            stats.attaches_refused += events
                .iter()
                .filter(|e| matches!(e, WorldEvent::AttachRefused { .. }))
                .count() as u64;
            log_events(&events);
        }
        Err(reason) => {
            stats.bad_states += 1;
            if worth_logging(stats.bad_states) {
                tracing::warn!(
                    "ignoring bad robot state ({} so far): {reason}",
                    stats.bad_states
                );
            }
        }
    }
}

fn play(args: &PlayArgs) -> Result<()> {
    let rate = args.rate;
    if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
        return Err(Error::InvalidOption(format!(
            "--rate must be in (0, 10000] Hz (got {rate})"
        )));
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d >= 0.0) {
            return Err(Error::InvalidOption(format!(
                "--duration must be a finite number of seconds >= 0 (got {d})"
            )));
        }
    }
    let window = args.auth_window;
    if !(window.is_finite() && window > 0.0) {
        return Err(Error::InvalidOption(format!(
            "--auth-window must be a positive number of seconds (got {window})"
        )));
    }
    let mocap = Mocap::new(args.mocap)?;
    let mut world = SimWorld::from_scene_file(
        &args.scenario,
        WorldOptions {
            fall: args.fall,
            ..Default::default()
        },
    )?;
    let security = security(&args.key)?;
    let mut verifier = Verifier::new(&security, Duration::from_secs_f64(window));
    let mut signer = Signer::new(&security, SENDER);
    let lcm = lcm::Lcm::new(args.lcm_url.as_deref())?;
    let sub = lcm.subscribe::<RobotState>(channels::ROBOT_STATE)?;
    let handler = lcm.spawn_handler(Duration::from_millis(50));
    eprintln!(
        "sim_bridge: playing {} at {rate} Hz ({} bodies, noise {} m, drop {}, seed {}, on {}{})",
        args.scenario.display(),
        world.bodies().len(),
        args.mocap.noise_std,
        args.mocap.drop_probability,
        args.mocap.seed,
        url_text(&lcm),
        insecure_text(&security)
    );

    let mut stats = PlayStats::default();
    let start = Instant::now();
    let end = args.duration.map(|d| start + Duration::from_secs_f64(d));
    let at = |k: u64| start + Duration::from_secs_f64(k as f64 / rate);
    let mut k: u64 = 0;
    let mut last_k: Option<u64> = None;
    let mut handler_down = false;
    loop {
        let deadline = at(k);
        if end.is_some_and(|e| deadline >= e) {
            break;
        }
        // Apply robot states as they arrive until the frame is due (a flood of them cannot
        // hold the frame back).
        loop {
            match sub.receiver().recv_deadline(deadline) {
                Ok(item) => {
                    handle_state(&mut world, item, &mut verifier, &mut stats);
                    if Instant::now() >= deadline {
                        break;
                    }
                }
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => {
                    sleep_until(deadline);
                    break;
                }
            }
        }
        if !handler_down && handler.is_finished() {
            handler_down = true;
            tracing::error!("the LCM handler thread stopped: robot states are no longer received");
        }
        let dt = last_k.map_or(0.0, |l| (k - l) as f64 / rate);
        log_events(&world.step(dt)?);
        match mocap.capture(&world, k) {
            Some(frame) => {
                let mut msg = messages::scene_message(&frame, lcm::utime_now());
                signer.sign(channels::MOCAP_SCENE, &mut msg);
                match lcm.publish(channels::MOCAP_SCENE, &msg) {
                    Ok(()) => stats.published += 1,
                    Err(e) => {
                        stats.publish_errors += 1;
                        if worth_logging(stats.publish_errors) {
                            tracing::warn!("cannot publish frame {k}: {e}");
                        }
                    }
                }
            }
            None => stats.dropped += 1,
        }
        last_k = Some(k);
        k += 1;
        // Frames a little late (a busy machine) go out at once, in order; far behind (the
        // process was stopped), the frames missed are skipped rather than sent in a burst,
        // and their numbers stay unused.
        let due = (start.elapsed().as_secs_f64() * rate).floor() as u64;
        if due > k && (due - k) as f64 / rate >= MAX_CATCH_UP_S {
            stats.late += due - k;
            tracing::warn!("{} frames late; skipping to frame {due}", due - k);
            k = due;
        }
    }
    let refused = verifier.counts();
    eprintln!(
        "sim_bridge: {} frames published, {} dropped, {} skipped late, {} publish errors; {} robot states applied, {} bad, {} refused ({}); {} attaches refused",
        stats.published,
        stats.dropped,
        stats.late,
        stats.publish_errors,
        stats.states,
        stats.bad_states,
        refused.total(),
        refused
            .list()
            .iter()
            .map(|(reason, n)| format!("{reason} {n}"))
            .collect::<Vec<_>>()
            .join(", "),
        stats.attaches_refused
    );
    handler.stop()?;
    Ok(())
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

struct ReplayArgs {
    log: PathBuf,
    speed: f64,
    looping: bool,
    channels: Vec<String>,
    raw: bool,
    lcm_url: Option<String>,
    key: KeyArgs,
}

/// An event to send again.
enum Payload {
    /// A scene frame, restamped and signed when sent.
    Scene(MocapScene),
    /// Bytes sent as they were recorded.
    Raw(Vec<u8>),
}

struct Prepared {
    utime: i64,
    channel: String,
    payload: Payload,
}

/// The events of `log` on `channels`, in order. A log that ends in a corrupt or truncated
/// event (a logger killed while writing) is replayed up to it.
fn read_log(log: &Path, channels: &[String], raw: bool) -> Result<Vec<Prepared>> {
    let mut out = Vec::new();
    let mut bad = 0u64;
    for event in lcm::log::LogReader::open(log)? {
        let event = match event {
            Ok(e) => e,
            Err(e) if !out.is_empty() => {
                tracing::warn!("{e}; replaying the {} events before it", out.len());
                break;
            }
            Err(e) => return Err(e.into()),
        };
        if !channels.contains(&event.channel) {
            continue;
        }
        let payload = if !raw && event.channel == lcmtypes::channels::MOCAP_SCENE {
            match MocapScene::decode(&event.data) {
                Ok(m) => Payload::Scene(m),
                Err(e) => {
                    bad += 1;
                    if worth_logging(bad) {
                        tracing::warn!(
                            "skipping event {} on {}: not a scene ({e})",
                            event.event_number,
                            event.channel
                        );
                    }
                    continue;
                }
            }
        } else {
            Payload::Raw(event.data)
        };
        out.push(Prepared {
            utime: event.utime,
            channel: event.channel,
            payload,
        });
    }
    if out.is_empty() {
        return Err(Error::NothingToReplay {
            path: log.to_path_buf(),
            channels: channels.join(", "),
        });
    }
    Ok(out)
}

fn replay(args: &ReplayArgs) -> Result<()> {
    let events = read_log(&args.log, &args.channels, args.raw)?;
    let utimes: Vec<i64> = events.iter().map(|e| e.utime).collect();
    let schedule = ReplaySchedule::new(&utimes, args.speed, args.looping)?;
    let seqs = events.iter().filter_map(|e| match &e.payload {
        Payload::Scene(m) => Some(m.seq),
        Payload::Raw(_) => None,
    });
    let (first_seq, last_seq) =
        seqs.fold((i64::MAX, i64::MIN), |(lo, hi), s| (lo.min(s), hi.max(s)));
    let security = security(&args.key)?;
    let mut signer = Signer::new(&security, SENDER);
    let lcm = lcm::Lcm::new(args.lcm_url.as_deref())?;
    eprintln!(
        "sim_bridge: replaying {} ({} events on {}, {:.3} s) at speed {}{}, on {}{}",
        args.log.display(),
        events.len(),
        args.channels.join(", "),
        schedule.span().as_secs_f64(),
        args.speed,
        if args.looping { ", looping" } else { "" },
        url_text(&lcm),
        insecure_text(&security)
    );
    let start = Instant::now();
    let (mut sent, mut errors) = (0u64, 0u64);
    for s in schedule.iter() {
        sleep_until(start + s.offset);
        let e = &events[s.index];
        let result = match &e.payload {
            Payload::Scene(m) => {
                let mut m = m.clone();
                m.utime = lcm::utime_now();
                m.seq = looped_seq(m.seq, s.pass, first_seq, last_seq);
                signer.sign(&e.channel, &mut m);
                lcm.publish(&e.channel, &m)
            }
            Payload::Raw(data) => lcm.publish_raw(&e.channel, data),
        };
        match result {
            Ok(()) => sent += 1,
            Err(err) => {
                errors += 1;
                if worth_logging(errors) {
                    tracing::warn!("cannot publish on {}: {err}", e.channel);
                }
            }
        }
    }
    eprintln!("sim_bridge: replayed {sent} events ({errors} publish errors)");
    Ok(())
}
