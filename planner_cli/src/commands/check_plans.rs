//! `planner check-plans`: the properties of a whole recorded log (`lcmtool log2json` output)
//! checked in one place, for the demos' judges and the integration tests.
//!
//! - **Robot states.** Every `ROBOT_STATE` names the robot's joints with finite positions
//!   within the joint limits (± [`POSITION_EPSILON`]) and reported velocities within the
//!   velocity limits (× (1 + [`VELOCITY_EPSILON`])).
//! - **Motion between robot states.** For each pair of consecutive `ROBOT_STATE`s and each
//!   joint, |Δq| ≤ v_max · (Δt + [`STAMP_RESOLUTION_US`]) · (1 + [`VELOCITY_EPSILON`]), with Δt
//!   from the messages' `utime` stamps: the only slack is the stamps' resolution (1 µs) and
//!   rounding. A joint that moves while the stamp does not advance (or goes back) is a problem.
//!   The largest |Δq|/Δt as a fraction of the joint's limit is reported.
//! - **Collisions of robot states.** Every `ROBOT_STATE` is checked with the `robots` crate
//!   ([`planner::plan_replay::check_recorded_configuration`]): no self-collision, and, against
//!   the `MOCAP_SCENE` frame nearest in time (the logger's receive times), no fixed body hit and
//!   no target object touched except by the links of a hand that a `PLAN` received before the
//!   state attaches it to (the allowance of the plan replays: the hand closing on its target,
//!   or holding it). A log without scene frames is checked for self-collision only. This holds
//!   with `--motion-only` too.
//! - **Plans.** Every `PLAN` is replayed ([`planner::plan_replay::replay_plan`]) from the
//!   robot state and the scene frame received last before it; then again against every scene
//!   frame received while it executes (after the `PLAN`, until the executor's `DONE`,
//!   `REJECTED`, `STOPPED` or `FAULT` for its `plan_id`, or the next `PLAN`; only when the
//!   executor reported it executing or done). In those replays the robot base and the fixed
//!   bodies (table, obstacles, containers) are the frame's, while the target objects are the
//!   planning frame's, carried over relative to the robot base: during execution the sim
//!   bridge moves a held object with the palm, so the frame's object poses are where the plan
//!   has put them, not where the replay starts them (taken as the start, they would collide
//!   with the hand, or be picked from mid-air); the replay itself moves them with the hands as
//!   the sim bridge does. Frames whose robot base and fixed bodies are bit-identical to the
//!   planning frame's (or to a frame already replayed) give the same replay and are skipped;
//!   of the distinct others at most [`MAX_FRAMES_PER_PLAN`] are replayed, spread evenly over the
//!   execution. A plan the executor refused as busy (another plan ran) was never run and is not
//!   replayed; any other refusal is a problem.
//!
//! One line per problem on stdout, then a summary line; exit status 1 when there is a problem.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::Path;

use lcmtypes::grasp::{Body, ExecutorStatus, MocapScene, Plan, RobotState};
use scene::scene::{BodyKind, Scene, SceneBody};
use serde_json::Value;

use super::io_error_on;
use crate::messages;

/// How far (rad or m) a robot state's position may be beyond a joint limit: rounding only.
pub const POSITION_EPSILON: f64 = 1e-9;
/// Relative slack over a velocity limit: rounding only.
pub const VELOCITY_EPSILON: f64 = 1e-9;
/// The resolution of the `utime` stamps (µs): a Δt measured from them may be short by this.
pub const STAMP_RESOLUTION_US: f64 = 1.0;
/// Scene frames (other than the planning frame) a plan is replayed against, at most.
pub const MAX_FRAMES_PER_PLAN: usize = 16;
/// Problem lines printed per kind (robot states, motion); the rest are counted.
const MAX_LINES_PER_KIND: usize = 50;

/// One decoded entry of the log.
#[derive(Clone)]
struct Entry {
    line: usize,
    channel: String,
    /// When the logger received it (µs), if the log says.
    utime: Option<i64>,
    msg: Value,
}

impl Entry {
    /// When it happened (µs): the logger's receive time, which puts the messages of every
    /// process on one clock, else the message's own stamp.
    fn time(&self) -> Option<i64> {
        self.utime.or_else(|| self.msg["utime"].as_i64())
    }
}

/// Problems, printed as they are found (at most [`MAX_LINES_PER_KIND`] of a kind).
#[derive(Default)]
struct Problems {
    count: usize,
    state_lines: usize,
    motion_lines: usize,
    collision_lines: usize,
}

#[derive(Clone, Copy)]
enum Kind {
    State,
    Motion,
    Collision,
    Plan,
}

impl Problems {
    fn report(&mut self, kind: Kind, line: String) {
        self.count += 1;
        let printed = match kind {
            Kind::State => &mut self.state_lines,
            Kind::Motion => &mut self.motion_lines,
            Kind::Collision => &mut self.collision_lines,
            Kind::Plan => {
                println!("{line}");
                return;
            }
        };
        *printed += 1;
        if *printed <= MAX_LINES_PER_KIND {
            println!("{line}");
        } else if *printed == MAX_LINES_PER_KIND + 1 {
            println!("(further problems of this kind counted, not printed)");
        }
    }
}

/// The fastest joint motion between two robot states, as a fraction of its limit.
struct Fastest {
    ratio: f64,
    joint: String,
    speed: f64,
    limit: f64,
    from_utime: i64,
    dt_us: i64,
}

/// What the robot states showed.
#[derive(Default)]
struct StateSummary {
    states: usize,
    pairs: usize,
    min_dt_us: Option<i64>,
    max_dt_us: Option<i64>,
    fastest: Option<Fastest>,
}

/// `planner check-plans`: see the module documentation.
pub fn check_plans(
    log: &Path,
    robot_name: &str,
    resolution: f64,
    motion_only: bool,
) -> crate::Result<()> {
    let robot = robots::load_robot(robot_name)?;
    let text = std::fs::read_to_string(log).map_err(io_error_on(log))?;
    let bad_line = |n: usize, what: String| {
        crate::Error::InvalidInput(format!("{}:{}: {what}", log.display(), n + 1))
    };
    let mut entries = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let entry: Value = serde_json::from_str(line).map_err(|e| bad_line(n, e.to_string()))?;
        // Entries that did not decode carry no "msg".
        let Some(msg) = entry.get("msg") else {
            continue;
        };
        entries.push(Entry {
            line: n,
            channel: entry["channel"].as_str().unwrap_or("").to_string(),
            utime: entry["utime"].as_i64(),
            msg: msg.clone(),
        });
    }
    let mut problems = Problems::default();
    let states = check_states(&robot, &entries, &mut problems);
    let collisions = check_state_collisions(&robot, &entries, &mut problems)?;

    let (mut scene, mut state): (Option<MocapScene>, Option<RobotState>) = (None, None);
    let (mut checked, mut failed) = (0, 0);
    let (mut during, mut replayed_frames) = (0, 0);
    // --motion-only: the robot's recorded motion is judged, the plans are not replayed (a log
    // with no scene, such as the executor's own tests).
    let replayed = if motion_only {
        &entries[..0]
    } else {
        &entries[..]
    };
    for (i, e) in replayed.iter().enumerate() {
        match e.channel.as_str() {
            "MOCAP_SCENE" => scene = serde_json::from_value(e.msg.clone()).ok(),
            "ROBOT_STATE" => state = serde_json::from_value(e.msg.clone()).ok(),
            "PLAN" => {
                let plan: Plan = serde_json::from_value(e.msg.clone())
                    .map_err(|err| bad_line(e.line, err.to_string()))?;
                checked += 1;
                let before = problems.count;
                let execution = execution_of(&entries, i, plan.plan_id);
                if let Some(reason) = &execution.rejected {
                    if reason.starts_with("busy") {
                        println!(
                            "plan {}: refused by the executor ({reason}); never run, not replayed",
                            plan.plan_id
                        );
                        continue;
                    }
                    problems.report(
                        Kind::Plan,
                        format!("plan {}: refused by the executor: {reason}", plan.plan_id),
                    );
                }
                let (Some(sc), Some(st)) = (&scene, &state) else {
                    problems.report(
                        Kind::Plan,
                        format!(
                            "plan {}: no scene or robot state before it in the log",
                            plan.plan_id
                        ),
                    );
                    failed += 1;
                    continue;
                };
                let steps = messages::steps_of(&plan).map_err(|err| bad_line(e.line, err))?;
                let start = messages::configuration_of(&robot, st)?;
                let planning_scene = messages::scene_of(sc)?;
                let report = planner::plan_replay::replay_plan(
                    &robot,
                    &planning_scene,
                    &steps,
                    &start,
                    resolution,
                )?;
                for p in &report.problems {
                    problems.report(Kind::Plan, format!("plan {}: {p}", plan.plan_id));
                }
                // The scene frames received while it executed.
                let mut seen = HashSet::from([fixed_signature(sc)]);
                let mut distinct: Vec<MocapScene> = Vec::new();
                for f in entries[i + 1..execution.end]
                    .iter()
                    .filter(|f| f.channel == "MOCAP_SCENE")
                {
                    if !execution.executed {
                        break;
                    }
                    during += 1;
                    match serde_json::from_value::<MocapScene>(f.msg.clone()) {
                        Ok(m) => {
                            if seen.insert(fixed_signature(&m)) {
                                distinct.push(m);
                            }
                        }
                        Err(err) => problems.report(
                            Kind::Plan,
                            format!(
                                "plan {}: the scene frame of log line {} during its execution \
                                 cannot be read: {err}",
                                plan.plan_id,
                                f.line + 1
                            ),
                        ),
                    }
                }
                for frame in spread(&distinct, MAX_FRAMES_PER_PLAN) {
                    replayed_frames += 1;
                    let what = format!(
                        "plan {} against the scene frame seq {} ({:+.3} s after the planning frame)",
                        plan.plan_id,
                        frame.seq,
                        (frame.utime - sc.utime) as f64 * 1e-6
                    );
                    let against = match messages::scene_of(frame)
                        .and_then(|s| with_planned_objects(&s, &planning_scene))
                    {
                        Ok(s) => s,
                        Err(err) => {
                            problems.report(Kind::Plan, format!("{what}: {err}"));
                            continue;
                        }
                    };
                    let r = planner::plan_replay::replay_plan(
                        &robot, &against, &steps, &start, resolution,
                    )?;
                    for p in &r.problems {
                        problems.report(Kind::Plan, format!("{what}: {p}"));
                    }
                }
                if problems.count == before {
                    println!(
                        "plan {}: {} steps, {} configurations replayed: within the limits, \
                         collision-free, objects held as planned; {}",
                        plan.plan_id,
                        steps.len(),
                        report.configurations,
                        if !execution.executed {
                            "not executed in the log".to_string()
                        } else if distinct.is_empty() {
                            "the fixed bodies of every scene frame during its execution are \
                             the planning frame's"
                                .to_string()
                        } else {
                            format!(
                                "also against {} of the {} scene frames during its execution \
                                 whose fixed bodies differ",
                                distinct.len().min(MAX_FRAMES_PER_PLAN),
                                distinct.len()
                            )
                        }
                    );
                } else {
                    failed += 1;
                }
            }
            _ => {}
        }
    }
    if motion_only && states.pairs == 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{}: fewer than two robot states in the log",
            log.display()
        )));
    }
    if checked == 0 && !motion_only {
        return Err(crate::Error::InvalidInput(format!(
            "{}: no plan in the log",
            log.display()
        )));
    }
    let ms = |us: Option<i64>| us.map_or("-".to_string(), |u| format!("{:.1}", u as f64 * 1e-3));
    let fastest = states.fastest.as_ref().map_or_else(
        || "no joint moved between robot states".to_string(),
        |f| {
            format!(
                "largest |dq|/dt {:.4} of the limit (joint {}, {:.4} rad/s of {:.4}, {:.1} ms \
                 after the state of utime {})",
                f.ratio,
                f.joint,
                f.speed,
                f.limit,
                f.dt_us as f64 * 1e-3,
                f.from_utime
            )
        },
    );
    println!(
        "check-plans: {} problems; {checked} plans replayed ({failed} with problems), {during} \
         scene frames during their execution, {replayed_frames} replayed besides the planning \
         frames; {} robot states, {} consecutive pairs (dt {}..{} ms), {fastest}; {} robot \
         states checked for collisions, {} of them against the nearest of {} scene frames",
        problems.count,
        states.states,
        states.pairs,
        ms(states.min_dt_us),
        ms(states.max_dt_us),
        collisions.states,
        collisions.against_scene,
        collisions.frames,
    );
    if problems.count > 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{} problems in the log ({failed} of {checked} plans)",
            problems.count
        )));
    }
    Ok(())
}

/// Every robot state within the limits, and the motion between consecutive ones.
fn check_states(robot: &robots::Robot, entries: &[Entry], problems: &mut Problems) -> StateSummary {
    let limits = robot.model.dof_limits();
    let names = robot.model.dof_names();
    let mut summary = StateSummary::default();
    let mut previous: Option<(i64, Vec<f64>)> = None;
    for e in entries.iter().filter(|e| e.channel == "ROBOT_STATE") {
        let at = format!("ROBOT_STATE (log line {})", e.line + 1);
        let state: RobotState = match serde_json::from_value(e.msg.clone()) {
            Ok(s) => s,
            Err(err) => {
                problems.report(Kind::State, format!("{at}: cannot be read: {err}"));
                previous = None;
                continue;
            }
        };
        summary.states += 1;
        let at = format!("ROBOT_STATE utime {}", state.utime);
        let q = match messages::configuration_of(robot, &state) {
            Ok(q) => q,
            Err(err) => {
                problems.report(Kind::State, format!("{at}: {err}"));
                previous = None;
                continue;
            }
        };
        for (d, (&v, l)) in q.iter().zip(&limits).enumerate() {
            if v < l.lower - POSITION_EPSILON || v > l.upper + POSITION_EPSILON {
                problems.report(
                    Kind::State,
                    format!(
                        "{at}: joint {} at {v:.6} is outside its limits [{:.6}, {:.6}]",
                        names[d], l.lower, l.upper
                    ),
                );
            }
        }
        for (k, name) in state.joint_names.iter().enumerate() {
            let (Ok(d), Some(&v)) = (robot.model.dof_id(name), state.velocities.get(k)) else {
                continue;
            };
            let limit = limits[d].velocity;
            if !v.is_finite() || v.abs() > limit * (1.0 + VELOCITY_EPSILON) {
                problems.report(
                    Kind::State,
                    format!("{at}: joint {name}'s velocity {v:.6} exceeds its limit {limit:.6}"),
                );
            }
        }
        if let Some((u0, q0)) = &previous {
            summary.pairs += 1;
            let dt_us = state.utime - u0;
            summary.min_dt_us = Some(summary.min_dt_us.map_or(dt_us, |m| m.min(dt_us)));
            summary.max_dt_us = Some(summary.max_dt_us.map_or(dt_us, |m| m.max(dt_us)));
            for (d, (&a, &b)) in q0.iter().zip(&q).enumerate() {
                let dq = (b - a).abs();
                let limit = limits[d].velocity;
                if dq == 0.0 || !(limit.is_finite() && limit > 0.0) {
                    continue;
                }
                if dt_us <= 0 {
                    problems.report(
                        Kind::Motion,
                        format!(
                            "{at}: joint {} moved {dq:.6} since the state before, stamped {dt_us} µs \
                             earlier",
                            names[d],
                            dt_us = -dt_us
                        ),
                    );
                    continue;
                }
                let dt = dt_us as f64 * 1e-6;
                let speed = dq / dt;
                let ratio = speed / limit;
                if summary.fastest.as_ref().is_none_or(|f| ratio > f.ratio) {
                    summary.fastest = Some(Fastest {
                        ratio,
                        joint: names[d].to_string(),
                        speed,
                        limit,
                        from_utime: *u0,
                        dt_us,
                    });
                }
                let allowed = limit * (dt + STAMP_RESOLUTION_US * 1e-6) * (1.0 + VELOCITY_EPSILON);
                if dq > allowed {
                    problems.report(
                        Kind::Motion,
                        format!(
                            "{at}: joint {} moved {dq:.6} in {:.3} ms since the state before: \
                             {speed:.4} rad/s, {ratio:.4} times its limit {limit:.4}",
                            names[d],
                            dt_us as f64 * 1e-3
                        ),
                    );
                }
            }
        }
        previous = Some((state.utime, q));
    }
    summary
}

/// What the collision check of the robot states covered.
#[derive(Default)]
struct CollisionSummary {
    /// Robot states checked (those that could be read).
    states: usize,
    /// Of them, checked against a scene frame too.
    against_scene: usize,
    /// Scene frames in the log.
    frames: usize,
}

/// Every robot state free of self-collision, and of collision with the scene frame nearest
/// in time (see the module documentation).
fn check_state_collisions(
    robot: &robots::Robot,
    entries: &[Entry],
    problems: &mut Problems,
) -> crate::Result<CollisionSummary> {
    use planner::plan_replay::{check_recorded_configuration, grasps_of, FrameBodies};
    let mut frames: Vec<(i64, &Entry)> = entries
        .iter()
        .filter(|e| e.channel == "MOCAP_SCENE")
        .filter_map(|e| Some((e.time()?, e)))
        .collect();
    // Stable: frames received at the same time keep their order in the log.
    frames.sort_by_key(|(t, _)| *t);
    let mut summary = CollisionSummary {
        frames: frames.len(),
        ..CollisionSummary::default()
    };
    let mut shapes = HashMap::new();
    let no_scene = FrameBodies::default();
    // The frame whose bodies are built (its index in `frames`), or the frame that could not be
    // read (reported once, then the states near it are checked for self-collision only).
    let mut built: Option<(usize, Option<FrameBodies>)> = None;
    let mut grasps: BTreeSet<(String, String)> = BTreeSet::new();
    for e in entries {
        if e.channel == "PLAN" {
            // A plan that cannot be read is the plan replay's to report.
            if let Ok(steps) = serde_json::from_value::<Plan>(e.msg.clone())
                .map_err(|err| err.to_string())
                .and_then(|p| messages::steps_of(&p))
            {
                grasps.extend(grasps_of(&steps));
            }
            continue;
        }
        if e.channel != "ROBOT_STATE" {
            continue;
        }
        // States that cannot be read are check_states' to report.
        let Ok(state) = serde_json::from_value::<RobotState>(e.msg.clone()) else {
            continue;
        };
        let Ok(q) = messages::configuration_of(robot, &state) else {
            continue;
        };
        summary.states += 1;
        let at = format!("ROBOT_STATE utime {}", state.utime);
        let nearest = e.time().and_then(|t| nearest_frame(&frames, t));
        let (bodies, frame_note) = match nearest {
            None => (&no_scene, String::new()),
            Some(k) => {
                if built.as_ref().is_none_or(|(b, _)| *b != k) {
                    let bodies = serde_json::from_value::<MocapScene>(frames[k].1.msg.clone())
                        .map_err(|err| err.to_string())
                        .and_then(|m| messages::scene_of(&m).map_err(|err| err.to_string()))
                        .and_then(|sc| {
                            FrameBodies::new(&sc, &mut shapes).map_err(|err| err.to_string())
                        });
                    let bodies = match bodies {
                        Ok(b) => Some(b),
                        Err(err) => {
                            problems.report(
                                Kind::Collision,
                                format!(
                                    "MOCAP_SCENE (log line {}): cannot be checked against: {err}",
                                    frames[k].1.line + 1
                                ),
                            );
                            None
                        }
                    };
                    built = Some((k, bodies));
                }
                match built.as_ref().and_then(|(_, b)| b.as_ref()) {
                    Some(b) => {
                        summary.against_scene += 1;
                        let (t, f) = frames[k];
                        let dt = e.time().map_or(0, |s| t - s) as f64 * 1e-6;
                        let seq = f.msg["seq"].as_i64().unwrap_or(-1);
                        (
                            b,
                            format!(" (scene frame seq {seq}, {dt:+.3} s from the state)"),
                        )
                    }
                    None => (&no_scene, String::new()),
                }
            }
        };
        if let Some(p) = check_recorded_configuration(robot, bodies, &q, &grasps)? {
            problems.report(Kind::Collision, format!("{at}: {p}{frame_note}"));
        }
    }
    Ok(summary)
}

/// The index in `frames` (sorted by time) of the frame nearest to `t`; the earlier on a tie.
fn nearest_frame(frames: &[(i64, &Entry)], t: i64) -> Option<usize> {
    let after = frames.partition_point(|(ft, _)| *ft < t);
    let candidates = [
        after.checked_sub(1),
        (after < frames.len()).then_some(after),
    ];
    candidates
        .into_iter()
        .flatten()
        .min_by_key(|&k| (frames[k].0 - t).unsigned_abs())
}

/// How the executor took a plan: the log index where its execution window ends (exclusive),
/// whether it ran, and the reason if it was refused.
struct Execution {
    end: usize,
    executed: bool,
    rejected: Option<String>,
}

fn execution_of(entries: &[Entry], at: usize, plan_id: i64) -> Execution {
    let mut x = Execution {
        end: entries.len(),
        executed: false,
        rejected: None,
    };
    for (k, e) in entries.iter().enumerate().skip(at + 1) {
        if e.channel == "PLAN" {
            x.end = k;
            break;
        }
        if e.channel != "EXECUTOR_STATUS" || e.msg["plan_id"].as_i64() != Some(plan_id) {
            continue;
        }
        let Ok(s) = serde_json::from_value::<ExecutorStatus>(e.msg.clone()) else {
            continue;
        };
        match s.state {
            ExecutorStatus::STATE_EXECUTING => x.executed = true,
            ExecutorStatus::STATE_DONE
            | ExecutorStatus::STATE_STOPPED
            | ExecutorStatus::STATE_FAULT => {
                x.executed = true;
                x.end = k;
                break;
            }
            ExecutorStatus::STATE_REJECTED => {
                x.rejected = Some(s.reason);
                x.end = k;
                break;
            }
            _ => {}
        }
    }
    x
}

/// The robot base and the fixed bodies of a frame, exactly (the bits of every number): two
/// frames with the same signature give the same replay.
fn fixed_signature(m: &MocapScene) -> Vec<(String, i8, String, [u64; 7])> {
    let mut s: Vec<_> = m
        .bodies
        .iter()
        .filter(|b| b.kind != Body::KIND_TARGET_OBJECT)
        .map(|b| {
            let p = &b.pose;
            let mut bits = [0u64; 7];
            for (x, v) in bits.iter_mut().zip(p.position.iter().chain(&p.orientation)) {
                *x = v.to_bits();
            }
            (b.name.clone(), b.kind, b.model.clone(), bits)
        })
        .collect();
    s.sort();
    s
}

/// At most `n` of `items`, spread evenly from the first to the last.
fn spread<T>(items: &[T], n: usize) -> Vec<&T> {
    if items.len() <= n {
        return items.iter().collect();
    }
    let last = items.len() - 1;
    let mut picked: Vec<usize> = (0..n)
        .map(|k| (k * last + (n - 1) / 2) / (n - 1).max(1))
        .collect();
    picked.dedup();
    picked.into_iter().map(|k| &items[k]).collect()
}

/// `frame` with its target objects replaced by those of `planned`, at the same poses relative
/// to the robot base.
fn with_planned_objects(frame: &Scene, planned: &Scene) -> crate::Result<Scene> {
    let (new_base, old_base) = (frame.robot_base()?, planned.robot_base()?);
    let carry = new_base * old_base.inverse();
    let mut bodies: Vec<SceneBody> = frame
        .bodies
        .iter()
        .filter(|b| b.kind != BodyKind::TargetObject)
        .cloned()
        .collect();
    for b in planned
        .bodies
        .iter()
        .filter(|b| b.kind == BodyKind::TargetObject)
    {
        bodies.push(if new_base == old_base {
            b.clone()
        } else {
            SceneBody::new(&b.name, b.kind, &b.model, &(carry * b.pose()?))
        });
    }
    let scene = Scene {
        bodies,
        place_target: None,
    };
    scene.check()?;
    Ok(scene)
}

pub fn plan_steps_of(path: &Path) -> crate::Result<Vec<plan::Step>> {
    let bad = |what: String| crate::Error::InvalidInput(format!("{}: {what}", path.display()));
    let text = std::fs::read_to_string(path).map_err(io_error_on(path))?;
    let plan: lcmtypes::grasp::Plan =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a plan: {e}")))?;
    messages::steps_of(&plan).map_err(bad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state_entry(robot: &robots::Robot, utime: i64, q: &[f64]) -> Entry {
        let names: Vec<String> = robot
            .model
            .dof_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let m = RobotState {
            utime,
            robot: robot.name().into(),
            num_joints: names.len() as i32,
            joint_names: names,
            positions: q.to_vec(),
            velocities: vec![0.0; q.len()],
            ..Default::default()
        };
        Entry {
            line: 0,
            channel: "ROBOT_STATE".into(),
            utime: Some(utime),
            msg: serde_json::to_value(m).unwrap(),
        }
    }

    #[test]
    fn robot_states_beyond_the_limits_or_moving_too_fast_are_problems() {
        let robot = robots::load_robot("hrp2").unwrap();
        let limits = robot.model.dof_limits();
        let q0 = robot.named_pose("home").unwrap();
        // Joint 0 at exactly its velocity limit over 10 ms, then 1 % over it, then still
        // and beyond its upper limit (a jump, too).
        let v = limits[0].velocity;
        let mut q1 = q0.clone();
        q1[0] += v * 0.010;
        let mut q2 = q1.clone();
        q2[0] += v * 0.010 * 1.01;
        let mut q3 = q2.clone();
        q3[0] = limits[0].upper + 1e-3;
        let at_limit = [
            state_entry(&robot, 0, &q0),
            state_entry(&robot, 10_000, &q1),
        ];
        let mut problems = Problems::default();
        let s = check_states(&robot, &at_limit, &mut problems);
        assert_eq!(problems.count, 0);
        assert_eq!(s.pairs, 1);
        assert!((s.fastest.unwrap().ratio - 1.0).abs() < 1e-6);
        let too_fast = [
            state_entry(&robot, 0, &q0),
            state_entry(&robot, 10_000, &q1),
            state_entry(&robot, 20_000, &q2),
            state_entry(&robot, 20_000, &q3),
        ];
        let mut problems = Problems::default();
        check_states(&robot, &too_fast, &mut problems);
        // 1 % over the limit; beyond the upper limit; a jump with no time between the stamps.
        assert_eq!(problems.count, 3);
    }

    /// A scene frame with the robot base at the origin and `bodies` (name, kind, model, pose),
    /// received at `utime`.
    fn frame_entry(utime: i64, seq: i64, bodies: &[(&str, i8, &str, robots::Pose)]) -> Entry {
        let pose = |p: &robots::Pose| {
            let (t, q) = (p.translation.vector, p.rotation.quaternion());
            lcmtypes::grasp::Pose {
                position: [t.x, t.y, t.z],
                orientation: [q.w, q.i, q.j, q.k],
            }
        };
        let mut all = vec![Body {
            name: "robot".into(),
            kind: Body::KIND_ROBOT_BASE,
            pose: pose(&robots::Pose::identity()),
            model: "hrp2".into(),
        }];
        all.extend(bodies.iter().map(|(name, kind, model, p)| Body {
            name: name.to_string(),
            kind: *kind,
            pose: pose(p),
            model: model.to_string(),
        }));
        let m = MocapScene {
            utime,
            seq,
            num_bodies: all.len() as i32,
            bodies: all,
            ..Default::default()
        };
        Entry {
            line: 0,
            channel: "MOCAP_SCENE".into(),
            utime: Some(utime),
            msg: serde_json::to_value(m).unwrap(),
        }
    }

    /// A plan whose one step attaches `object` to `hand`, received at `utime`.
    fn attach_entry(utime: i64, hand: &str, object: &str) -> Entry {
        let step = plan::Step::of_kind(plan::Action::Attach {
            hand: hand.into(),
            object: object.into(),
        });
        let m = Plan {
            utime,
            plan_id: 1,
            num_steps: 1,
            steps: vec![lcmtypes::plan_message::step_message(&step)],
            ..Default::default()
        };
        Entry {
            line: 0,
            channel: "PLAN".into(),
            utime: Some(utime),
            msg: serde_json::to_value(m).unwrap(),
        }
    }

    fn collisions(robot: &robots::Robot, entries: &[Entry]) -> (usize, CollisionSummary) {
        let mut problems = Problems::default();
        let s = check_state_collisions(robot, entries, &mut problems).unwrap();
        (problems.count, s)
    }

    #[test]
    fn robot_states_in_collision_with_themselves_or_the_scene_are_problems() {
        let robot = robots::load_robot("hrp2").unwrap();
        let home = robot.named_pose("home").unwrap();
        // The right arm through the chest (five of its links hit the chest).
        let mut through = home.clone();
        for (joint, v) in [
            ("r_shoulder_yaw", 1.5),
            ("r_elbow", -2.0),
            ("r_shoulder_roll", 0.1),
        ] {
            through[robot.model.dof_id(joint).unwrap()] = v;
        }
        // No scene frame in the log: self-collision only.
        let (count, s) = collisions(
            &robot,
            &[
                state_entry(&robot, 0, &home),
                state_entry(&robot, 10_000, &through),
            ],
        );
        assert_eq!((count, s.states, s.against_scene, s.frames), (1, 2, 0, 0));

        // object2 in the right hand at home, a box in the left from 0.1 s on.
        let right = robot.palm_pose("right", &home).unwrap();
        // The box at the left hand link's frame: well into the hand, not a graze at its palm.
        let left = robot.model.fk(&home).unwrap()[robot.model.link_id("l_hand").unwrap()];
        let object = ("object2", Body::KIND_TARGET_OBJECT, "object2", right);
        let frames = [
            frame_entry(0, 1, &[object]),
            frame_entry(
                100_000,
                2,
                &[
                    object,
                    ("box", Body::KIND_OBSTACLE, "obstacle_box_small", left),
                ],
            ),
        ];
        let state = |t: i64| state_entry(&robot, t, &home);
        // Before any plan grasps it, the hand touching the object is a collision.
        let (count, s) = collisions(&robot, &[frames[0].clone(), state(1_000)]);
        assert_eq!((count, s.states, s.against_scene, s.frames), (1, 1, 1, 1));
        // A plan attaching it to the right hand allows it; not to the left one.
        let (count, _) = collisions(
            &robot,
            &[
                frames[0].clone(),
                attach_entry(500, "right", "object2"),
                state(1_000),
            ],
        );
        assert_eq!(count, 0);
        let (count, _) = collisions(
            &robot,
            &[
                frames[0].clone(),
                attach_entry(500, "left", "object2"),
                state(1_000),
            ],
        );
        assert_eq!(count, 1);
        // The box is in the frame nearest to 0.06 s and 0.2 s, not to 0.04 s.
        let (count, s) = collisions(
            &robot,
            &[
                attach_entry(0, "right", "object2"),
                frames[0].clone(),
                state(40_000),
                state(60_000),
                frames[1].clone(),
                state(200_000),
            ],
        );
        assert_eq!((count, s.states, s.against_scene, s.frames), (2, 3, 3, 2));
    }

    #[test]
    fn frames_are_spread_evenly() {
        let items: Vec<usize> = (0..100).collect();
        let picked: Vec<usize> = spread(&items, 16).into_iter().copied().collect();
        assert_eq!(picked.len(), 16);
        assert_eq!((picked[0], picked[15]), (0, 99));
        assert_eq!(spread(&items[..3], 16).len(), 3);
    }
}
