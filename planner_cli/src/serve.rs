//! `planner serve`: the planner process. Subscribes to the scene, the robot state and task
//! requests; publishes plans and its status. One task at a time; requests arriving meanwhile
//! wait in a queue. Every request ends in a plan or in a failure status with the reason.
//!
//! Authentication (docs/security.md): every task request, scene and robot state is checked
//! with the stack's key as soon as it is decoded; one that is unsigned, wrongly tagged,
//! replayed or stale is dropped, counted per reason in PLANNER_STATUS (`refused_reasons`,
//! `refused_counts`) and logged (the 1st, 2nd, 4th, 8th, … of each reason). Every plan is
//! signed as sender `planner`. Run `--insecure`, nothing is checked or signed, a warning says
//! so at start and every PLANNER_STATUS has `insecure` set.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::Error;
use auth::{Security, Signed, Signer, Verifier};
use crossbeam_channel::{select, tick};
use grasp::GraspSet;
use lcm::{Lcm, Received};
use lcmtypes::channels;
use lcmtypes::grasp::{MocapScene, PlannerStatus, RobotState, TaskRequest};
use planner::config::{load_grasp_set, Config};
use planner::task_plan::TaskPlan;

use crate::messages;

/// Settings of the process.
pub struct ServeOptions {
    /// LCM URL (`None`: `LCM_DEFAULT_URL`, then LCM's default).
    pub lcm_url: Option<String>,
    /// The robot model.
    pub robot: String,
    /// The configuration file (`None`: `$PLANNER_CONFIG`, else the built-in one).
    pub config: Option<PathBuf>,
    /// The grasp-set directory.
    pub grasps: PathBuf,
    /// Where grasp sets computed at start-up are kept (a set missing from `grasps` or made
    /// for other models).
    pub grasp_cache: PathBuf,
    /// The objects whose grasp sets are loaded at start-up.
    pub objects: Vec<String>,
    /// A task fails when the newest scene is older than this.
    pub scene_max_age: Duration,
    /// Status messages per second when nothing changes.
    pub status_rate: f64,
    /// The key that checks what arrives and signs the plans, or none (`--insecure`).
    pub security: Security,
    /// A message whose authentication time is further than this from the planner's clock is
    /// refused as stale.
    pub auth_window: Duration,
}

/// The sender name of the planner's plans.
const SENDER: &str = "planner";

struct Planner {
    lcm: Lcm,
    status: PlannerStatus,
    next_plan_id: i64,
    verifier: Verifier,
    signer: Signer,
}

impl Planner {
    /// Whether a received message is authentic; a refused one is counted (in the status) and
    /// logged, the first of each reason and then at powers of two.
    fn accept<M: Signed>(&mut self, r: &Received<M>) -> bool {
        self.verifier.accept(&r.channel, &r.msg, r.recv_utime)
    }

    fn publish_status(&mut self) {
        self.status.utime = lcm::utime_now();
        let refused = self.verifier.counts().list();
        self.status.num_refused = refused.len() as i32;
        self.status.refused_reasons = refused.iter().map(|(r, _)| r.clone()).collect();
        self.status.refused_counts = refused.iter().map(|(_, n)| *n).collect();
        if let Err(e) = self.lcm.publish(channels::PLANNER_STATUS, &self.status) {
            tracing::warn!("cannot publish the planner status: {e}");
        }
    }

    /// A start-up problem with a grasp set: logged, printed and put in the status's reason
    /// (published with the next status).
    fn loading_problem(&mut self, why: String) {
        tracing::warn!("{why}");
        eprintln!("planner: {why}");
        self.status.reason = why;
    }

    fn set_state(&mut self, state: i8, reason: &str) {
        self.status.state = state;
        self.status.reason = reason.to_string();
        self.publish_status();
    }
}

/// Computes the grasp set of `hand` on `object` with the robot's configured parameters, or
/// loads it from the cache if an earlier start computed it; the status reports its progress
/// (sets `done` of `total` before it) twice a second.
#[allow(clippy::too_many_arguments)]
fn compute_grasp_set(
    p: &mut Planner,
    opts: &ServeOptions,
    cfg: &Config,
    robot: &robots::Robot,
    hand: &str,
    object: &str,
    done: usize,
    total: usize,
) -> crate::Result<GraspSet> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let model = robots::load_object(object)?;
    let params = cfg.precompute_params(&opts.robot);
    let cache = grasp::GraspCache::new(&opts.grasp_cache);
    let (finished, of) = (AtomicUsize::new(0), AtomicUsize::new(1));
    let progress = |k: usize, n: usize| {
        finished.store(k, Ordering::Relaxed);
        of.store(n.max(1), Ordering::Relaxed);
    };
    std::thread::scope(|s| {
        let work =
            s.spawn(|| grasp::precompute::cached(&cache, robot, hand, &model, &params, &progress));
        while !work.is_finished() {
            let part = finished.load(Ordering::Relaxed) as f32 / of.load(Ordering::Relaxed) as f32;
            p.status.progress = ((done as f32 + part) / total.max(1) as f32).min(1.0);
            p.publish_status();
            std::thread::sleep(Duration::from_millis(500));
        }
        work.join()
            .map_err(|_| Error::WorkerPanicked("grasp-set computation".into()))?
            .map_err(Error::from)
    })
}

/// Runs the process until it is killed.
pub fn serve(opts: &ServeOptions) -> crate::Result<()> {
    let lcm = Lcm::new(opts.lcm_url.as_deref())?;
    let insecure = opts.security.is_insecure();
    if insecure {
        tracing::warn!(
            "running without a key (--insecure): task requests, scenes and robot states are not \
             checked and plans are not signed; anyone on the network can command the planner"
        );
    }
    let mut p = Planner {
        lcm: lcm.clone(),
        status: PlannerStatus {
            insecure,
            ..Default::default()
        },
        next_plan_id: 1,
        verifier: Verifier::new(&opts.security, opts.auth_window),
        signer: Signer::new(&opts.security, SENDER),
    };
    p.set_state(PlannerStatus::STATE_STARTING, "");
    let scenes = lcm.subscribe::<MocapScene>(channels::MOCAP_SCENE)?;
    let states = lcm.subscribe::<RobotState>(channels::ROBOT_STATE)?;
    let tasks = lcm.subscribe::<TaskRequest>(channels::TASK_REQUEST)?;
    let _handler = lcm.spawn_handler(Duration::from_millis(20));
    let cfg = Config::load(opts.config.as_deref())?;
    let robot = robots::load_robot(&opts.robot)?;
    // Grasp sets of every hand on every object, loaded once; one that is missing or was made for
    // other models is computed (into the cache, never over the shipped file).
    p.set_state(PlannerStatus::STATE_LOADING, "");
    let mut sets: BTreeMap<(String, String), GraspSet> = BTreeMap::new();
    let total = robot.hands.len() * opts.objects.len();
    let mut done = 0;
    for hand in &robot.hands {
        for object in &opts.objects {
            let set = match load_grasp_set(&opts.grasps, &opts.robot, &hand.name, object) {
                Ok(set) => Ok(set),
                Err(e) => {
                    p.loading_problem(format!(
                        "computing the grasp set of {} on {object}, or taking it from the cache: the shipped one cannot be used: {e}",
                        hand.name
                    ));
                    p.publish_status();
                    compute_grasp_set(&mut p, opts, &cfg, &robot, &hand.name, object, done, total)
                }
            };
            match set {
                Ok(set) => {
                    sets.insert((hand.name.clone(), object.clone()), set);
                }
                Err(e) => {
                    p.loading_problem(format!("no grasp set for {} on {object}: {e}", hand.name))
                }
            }
            done += 1;
            p.status.progress = (done as f32 / total.max(1) as f32).min(1.0);
            p.publish_status();
        }
    }
    eprintln!(
        "planner: serving {} ({} grasp sets) on {}{}",
        opts.robot,
        sets.len(),
        lcm.url(),
        if insecure { ", INSECURE (no key)" } else { "" }
    );
    p.status.progress = 1.0;
    p.set_state(PlannerStatus::STATE_IDLE, "");
    let mut scene: Option<(MocapScene, Instant)> = None;
    let mut state: Option<RobotState> = None;
    let mut queue: VecDeque<(TaskRequest, Instant)> = VecDeque::new();
    let ticker = tick(Duration::from_secs_f64(1.0 / opts.status_rate.max(0.1)));
    loop {
        select! {
            recv(scenes.receiver()) -> m => match m {
                Ok(Ok(r)) => if p.accept(&r) { scene = Some((r.msg, Instant::now())) },
                Ok(Err(bad)) => { p.status.bad_messages += 1; tracing::warn!("{bad}"); }
                Err(_) => return Err(Error::SubscriptionClosed),
            },
            recv(states.receiver()) -> m => match m {
                Ok(Ok(r)) => if p.accept(&r) { state = Some(r.msg) },
                Ok(Err(bad)) => { p.status.bad_messages += 1; tracing::warn!("{bad}"); }
                Err(_) => return Err(Error::SubscriptionClosed),
            },
            recv(tasks.receiver()) -> m => match m {
                Ok(Ok(r)) if !p.accept(&r) => p.publish_status(),
                Ok(Ok(r)) => {
                    p.status.tasks_received += 1;
                    queue.push_back((r.msg, Instant::now()));
                }
                Ok(Err(bad)) => {
                    p.status.bad_messages += 1;
                    tracing::warn!("{bad}");
                    p.publish_status();
                }
                Err(_) => return Err(Error::SubscriptionClosed),
            },
            recv(ticker) -> _ => p.publish_status(),
        }
        // Drain what arrived at the same time before planning, so that the newest scene and
        // state are used.
        while let Ok(Ok(r)) = scenes.receiver().try_recv() {
            if p.accept(&r) {
                scene = Some((r.msg, Instant::now()));
            }
        }
        while let Ok(Ok(r)) = states.receiver().try_recv() {
            if p.accept(&r) {
                state = Some(r.msg);
            }
        }
        if let Some((task, received)) = queue.pop_front() {
            p.status.task_id = task.task_id;
            p.status.queue_length = queue.len() as i32;
            p.status.progress = 0.0;
            p.set_state(PlannerStatus::STATE_PLANNING, "");
            let t = Instant::now();
            let result = plan_task(
                &robot,
                &cfg,
                &sets,
                &task,
                scene.as_ref(),
                state.as_ref(),
                opts.scene_max_age,
            );
            p.status.last_plan_ms = 1e3 * t.elapsed().as_secs_f64();
            match result {
                Ok(plan) => {
                    let plan_id = p.next_plan_id;
                    p.next_plan_id += 1;
                    let mut msg =
                        messages::plan_message(&plan, plan_id, task.task_id, lcm::utime_now());
                    p.signer.sign(channels::PLAN, &mut msg);
                    if let Err(e) = p.lcm.publish(channels::PLAN, &msg) {
                        p.status.tasks_failed += 1;
                        p.set_state(
                            PlannerStatus::STATE_FAILED,
                            &format!("cannot publish the plan: {e}"),
                        );
                        continue;
                    }
                    p.status.plans_published += 1;
                    p.status.plan_id = plan_id;
                    p.status.last_rank_ms = 1e3 * (plan.times.distance_map + plan.times.scoring);
                    p.status.grasps_tested = plan.grasp.as_ref().map_or(0, |g| g.tested as i32);
                    p.status.progress = 1.0;
                    tracing::info!(
                        "task {}: plan {plan_id} published {:.1} ms after the request",
                        task.task_id,
                        1e3 * received.elapsed().as_secs_f64()
                    );
                    p.set_state(PlannerStatus::STATE_IDLE, "");
                }
                Err(e) => {
                    p.status.tasks_failed += 1;
                    tracing::warn!("task {} failed: {e}", task.task_id);
                    p.set_state(PlannerStatus::STATE_FAILED, &e.to_string());
                }
            }
            p.status.queue_length = queue.len() as i32;
        }
    }
}

fn plan_task(
    robot: &robots::Robot,
    cfg: &Config,
    sets: &BTreeMap<(String, String), GraspSet>,
    task: &TaskRequest,
    scene: Option<&(MocapScene, Instant)>,
    state: Option<&RobotState>,
    max_age: Duration,
) -> crate::Result<TaskPlan> {
    let (scene, seen) = scene.ok_or_else(|| Error::InvalidInput("no scene received yet".into()))?;
    if seen.elapsed() > max_age {
        return Err(Error::InvalidInput(format!(
            "the newest scene is {:.1} s old (limit {:.1} s)",
            seen.elapsed().as_secs_f64(),
            max_age.as_secs_f64()
        )));
    }
    let state = state.ok_or_else(|| Error::InvalidInput("no robot state received yet".into()))?;
    let scene = messages::scene_of(scene)?;
    let start = messages::configuration_of(robot, state)?;
    let task = messages::task_of(task)?;
    Ok(task.plan(robot, cfg, sets, &scene, &start)?)
}
