//! `planner serve`: the planner process. Subscribes to the scene, the robot state, the
//! executor's status and task requests; publishes plans, the tasks' lifecycle (TASK_STATUS)
//! and its own status. Every request gets a final status (docs/stack.md, the task lifecycle,
//! kept by [`planner::lifecycle`]): it waits in a bounded queue until the executor is ready
//! and the robot state and a plausible scene are fresh, is planned on a thread of its own (the
//! process keeps answering meanwhile), and is followed through the executor's status to its
//! outcome. Plan ids and the tasks in flight survive restarts in a state file.
//!
//! Authentication (docs/security.md): every task request, scene and robot state is checked
//! with the stack's key as soon as it is decoded; one that is unsigned, wrongly tagged,
//! replayed or stale is dropped, counted per reason in PLANNER_STATUS (`refused_reasons`,
//! `refused_counts`) and logged (the 1st, 2nd, 4th, 8th, … of each reason). Every plan is
//! signed as sender `planner`. Run `--insecure`, nothing is checked or signed, a warning says
//! so at start and every PLANNER_STATUS has `insecure` set.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::state_file::{SavedPlanner, SavedTask};
use crate::Error;
use auth::{Security, Signed, Signer, Verifier};
use crossbeam_channel::{bounded, select, tick, Receiver, Sender};
use grasp::GraspSet;
use lcm::{Lcm, Received};
use lcmtypes::channels;
use lcmtypes::grasp::{
    ExecutorStatus, MocapScene, PlannerStatus, RobotState, StopRequest, TaskRequest, TaskStatus,
};
use planner::config::{load_grasp_set, Config, ServeSettings};
use planner::lifecycle::{
    Arrival, Cancellation, ExecutorEvent, Lifecycle, TaskKey, TaskReport, TaskState,
};
use planner::task::Task;
use planner::task_plan::TaskPlan;
use scene::scene::Scene;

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
    /// A scene older (or stamped further in the future) than this is stale (`None`: the
    /// configuration's `[serve] scene_max_age`).
    pub scene_max_age: Option<Duration>,
    /// Status messages per second when nothing changes.
    pub status_rate: f64,
    /// The key that checks what arrives and signs the plans, or none (`--insecure`).
    pub security: Security,
    /// A message whose authentication time is further than this from the planner's clock is
    /// refused as stale.
    pub auth_window: Duration,
    /// The state file (plan ids and tasks in flight across restarts); `None`: none kept.
    pub state_file: Option<PathBuf>,
}

/// A scene's time stamp, the objects the hands held, and whether the scene was plausible.
type PlausibilityVerdict = (i64, Vec<String>, Result<(), String>);

/// The sender name of the planner's plans.
const SENDER: &str = "planner";

struct Planner {
    lcm: Lcm,
    status: PlannerStatus,
    verifier: Verifier,
    signer: Signer,
    settings: ServeSettings,
    tasks: Lifecycle<Task>,
    /// Reports to publish that are no task's change (periodic repeats, refused cancels).
    extra_reports: Vec<TaskReport>,
    generation: i64,
    next_plan_id: i64,
    state_path: Option<PathBuf>,
    /// What the state file holds.
    saved: SavedPlanner,
    plausibility: scene::plausibility::Plausibility,
    /// The newest plausible scene and its time stamp.
    scene: Option<(Scene, i64)>,
    /// Why the newest scene was refused, when it was.
    scene_refusal: Option<String>,
    /// The plausibility of the scene stamped `.0` with the hands holding `.1`: checked once.
    plausible: Option<PlausibilityVerdict>,
    malformed_scenes: u64,
    robot_state: Option<RobotState>,
    /// The queue's head and since when it waits for inputs that can time out.
    head_waiting: Option<(TaskKey, i64)>,
    status_dirty: bool,
    last_task_status: Option<Instant>,
    last_planner_status: Option<Instant>,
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
///
/// # Errors
///
/// LCM that cannot be opened or subscribed to, a configuration or robot that cannot be
/// loaded, a subscription that closes; everything a message brings is reported on the status
/// channels instead.
pub fn serve(opts: &ServeOptions) -> crate::Result<()> {
    let lcm = Lcm::new(opts.lcm_url.as_deref())?;
    let insecure = opts.security.is_insecure();
    if insecure {
        tracing::warn!(
            "running without a key (--insecure): task requests, scenes, robot states and \
             executor statuses are not checked and plans are not signed; anyone on the network \
             can command the planner"
        );
    }
    let cfg = Config::load(opts.config.as_deref())?;
    let mut settings = cfg.serve.clone();
    if let Some(age) = opts.scene_max_age {
        settings.scene_max_age = age.as_secs_f64();
    }
    let generation = lcm::utime_now();
    let mut p = Planner {
        lcm: lcm.clone(),
        status: PlannerStatus {
            insecure,
            generation,
            ..Default::default()
        },
        verifier: Verifier::new(&opts.security, opts.auth_window),
        signer: Signer::new(&opts.security, SENDER),
        tasks: Lifecycle::new(settings.queue_size, settings.history),
        extra_reports: Vec::new(),
        generation,
        next_plan_id: 1,
        state_path: opts.state_file.clone(),
        saved: SavedPlanner::default(),
        plausibility: scene::plausibility::Plausibility {
            workspace_radius: settings.workspace_radius,
            ..Default::default()
        },
        settings,
        scene: None,
        scene_refusal: None,
        plausible: None,
        malformed_scenes: 0,
        robot_state: None,
        head_waiting: None,
        status_dirty: false,
        last_task_status: None,
        last_planner_status: None,
    };
    p.restore();
    p.set_state(PlannerStatus::STATE_STARTING, "");
    let scenes = lcm.subscribe::<MocapScene>(channels::MOCAP_SCENE)?;
    let states = lcm.subscribe::<RobotState>(channels::ROBOT_STATE)?;
    let executor = lcm.subscribe::<ExecutorStatus>(channels::EXECUTOR_STATUS)?;
    let requests = lcm.subscribe::<TaskRequest>(channels::TASK_REQUEST)?;
    let _handler = lcm.spawn_handler(Duration::from_millis(20));
    let robot = robots::load_robot(&opts.robot)?;
    let sets = load_grasp_sets(&mut p, opts, &cfg, &robot);
    eprintln!(
        "planner: serving {} ({} grasp sets) on {}{}; generation {generation}, next plan id {}",
        opts.robot,
        sets.len(),
        lcm.url(),
        if insecure { ", INSECURE (no key)" } else { "" },
        p.next_plan_id
    );
    let worker = Worker::start(robot.clone(), cfg, sets);
    p.status.progress = 1.0;
    p.set_state(PlannerStatus::STATE_IDLE, "");
    let periodic = tick(Duration::from_secs_f64(1.0 / opts.status_rate.max(0.1)));
    let flush = tick(Duration::from_secs_f64(1.0 / p.settings.max_status_rate));
    let closed = |_| Error::SubscriptionClosed;
    loop {
        select! {
            recv(scenes.receiver()) -> m => p.on_scene(m.map_err(closed)?),
            recv(states.receiver()) -> m => p.on_robot_state(m.map_err(closed)?),
            recv(executor.receiver()) -> m => p.on_executor_status(m.map_err(closed)?),
            recv(requests.receiver()) -> m => p.on_request(m.map_err(closed)?),
            recv(worker.done) -> d => {
                let d = d.map_err(|_| Error::WorkerPanicked("the planning worker ended".into()))?;
                p.on_planned(d);
            }
            recv(periodic) -> _ => p.periodic(),
            recv(flush) -> _ => p.check_handed(),
        }
        let busy = match (p.tasks.planning(), p.tasks.handed()) {
            (Some(k), _) => Some(format!("waiting: {k} is being planned")),
            (None, Some((k, plan_id, _, _))) => Some(format!(
                "waiting: the executor is running plan {plan_id} ({k})"
            )),
            (None, None) => None,
        };
        if let (Some(why), true) = (&busy, p.tasks.next().is_some()) {
            p.tasks.wait(why, lcm::utime_now());
        } else if p.tasks.next().is_some() {
            // Plan from the newest scene and robot state: take what arrived meanwhile first.
            while let Ok(m) = scenes.receiver().try_recv() {
                p.on_scene(m);
            }
            while let Ok(m) = states.receiver().try_recv() {
                p.on_robot_state(m);
            }
            if let Some(job) = p.next_job(&robot) {
                worker
                    .jobs
                    .send(job)
                    .map_err(|_| Error::WorkerPanicked("the planning worker ended".into()))?;
            }
        }
        p.save(false);
        p.flush();
    }
}

/// Loads (or computes) the grasp set of every hand on every object.
fn load_grasp_sets(
    p: &mut Planner,
    opts: &ServeOptions,
    cfg: &Config,
    robot: &robots::Robot,
) -> BTreeMap<(String, String), GraspSet> {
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
                    compute_grasp_set(p, opts, cfg, robot, &hand.name, object, done, total)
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
    sets
}

/// A task to plan, with the inputs it is planned from.
struct Job {
    key: TaskKey,
    task: Task,
    scene: Scene,
    start: Vec<f64>,
}

/// What planning a job gave.
struct Planned {
    key: TaskKey,
    result: Result<TaskPlan, String>,
    seconds: f64,
}

/// The planning thread: plans one job at a time, so that the process keeps receiving,
/// answering and counting messages meanwhile.
struct Worker {
    jobs: Sender<Job>,
    done: Receiver<Planned>,
}

impl Worker {
    fn start(
        robot: robots::Robot,
        cfg: Config,
        sets: BTreeMap<(String, String), GraspSet>,
    ) -> Worker {
        let (jobs, job_rx) = bounded::<Job>(1);
        let (done_tx, done) = bounded::<Planned>(1);
        std::thread::Builder::new()
            .name("planning".into())
            .spawn(move || {
                for job in job_rx {
                    let t = Instant::now();
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        job.task.plan(&robot, &cfg, &sets, &job.scene, &job.start)
                    }));
                    let result = match result {
                        Ok(r) => r.map_err(|e| e.to_string()),
                        Err(_) => Err("planning panicked (a bug; please report it)".into()),
                    };
                    let planned = Planned {
                        key: job.key,
                        result,
                        seconds: t.elapsed().as_secs_f64(),
                    };
                    if done_tx.send(planned).is_err() {
                        return;
                    }
                }
            })
            .expect("the planning thread starts");
        Worker { jobs, done }
    }
}

/// How long before `now` `utime` is, seconds (negative when it is in the future).
fn age(utime: i64, now: i64) -> f64 {
    (now - utime) as f64 * 1e-6
}

/// Why inputs stamped `utime` are not fresh (`None` when they are).
fn staleness(what: &str, utime: i64, now: i64, max_age: f64) -> Option<String> {
    let a = age(utime, now);
    if a > max_age {
        Some(format!(
            "the newest {what} is {a:.1} s old (limit {max_age} s)"
        ))
    } else if -a > max_age {
        Some(format!(
            "the newest {what} is stamped {:.1} s in the future (limit {max_age} s)",
            -a
        ))
    } else {
        None
    }
}

/// Why the next task cannot be planned yet, and whether that wait times out.
struct Wait {
    reason: String,
    times_out: bool,
}

impl Planner {
    /// Whether a received message is authentic; a refused one is counted (in the status) and
    /// logged, the first of each reason and then at powers of two.
    fn accept<M: Signed>(&mut self, r: &Received<M>) -> bool {
        let ok = self.verifier.accept(&r.channel, &r.msg, r.recv_utime);
        if !ok {
            self.status_dirty = true;
        }
        ok
    }

    /// An undecodable packet: counted, logged at powers of two.
    fn bad(&mut self, bad: &lcm::DecodeFailure) {
        self.status.bad_messages += 1;
        self.status_dirty = true;
        let n = self.status.bad_messages as u64;
        if n.is_power_of_two() {
            tracing::warn!("{bad} ({n} undecodable messages so far; logged at powers of two)");
        }
    }

    fn on_scene(&mut self, m: Result<Received<MocapScene>, lcm::DecodeFailure>) {
        let r = match m {
            Ok(r) => r,
            Err(bad) => return self.bad(&bad),
        };
        if !self.accept(&r) {
            return;
        }
        match messages::scene_of(&r.msg) {
            Ok(s) => {
                self.scene = Some((s, r.msg.utime));
                self.scene_refusal = None;
            }
            Err(e) => {
                let why = e.to_string();
                self.malformed_scenes += 1;
                if self.malformed_scenes.is_power_of_two() {
                    tracing::warn!(
                        "scene refused: {why} ({} refused so far; logged at powers of two)",
                        self.malformed_scenes
                    );
                }
                self.status_dirty = true;
                self.scene_refusal = Some(why);
            }
        }
    }

    fn on_robot_state(&mut self, m: Result<Received<RobotState>, lcm::DecodeFailure>) {
        let r = match m {
            Ok(r) => r,
            Err(bad) => return self.bad(&bad),
        };
        if !self.accept(&r) {
            return;
        }
        if r.msg.mode == RobotState::MODE_EXECUTING {
            let now = lcm::utime_now();
            self.tasks
                .executor(r.msg.plan_id, ExecutorEvent::Executing, "", now);
        }
        self.robot_state = Some(r.msg);
    }

    fn on_executor_status(&mut self, m: Result<Received<ExecutorStatus>, lcm::DecodeFailure>) {
        let r = match m {
            Ok(r) => r,
            Err(bad) => return self.bad(&bad),
        };
        if !self.accept(&r) {
            return;
        }
        let event = match r.msg.state {
            ExecutorStatus::STATE_EXECUTING => ExecutorEvent::Executing,
            ExecutorStatus::STATE_DONE => ExecutorEvent::Done,
            ExecutorStatus::STATE_REJECTED => ExecutorEvent::Rejected,
            ExecutorStatus::STATE_STOPPED => ExecutorEvent::Stopped,
            ExecutorStatus::STATE_FAULT => ExecutorEvent::Fault,
            _ => return,
        };
        let now = lcm::utime_now();
        if let Some(key) = self
            .tasks
            .executor(r.msg.plan_id, event, &r.msg.reason, now)
        {
            self.log_outcome(&key);
        }
    }

    fn on_request(&mut self, m: Result<Received<TaskRequest>, lcm::DecodeFailure>) {
        let r = match m {
            Ok(r) => r,
            Err(bad) => return self.bad(&bad),
        };
        if !self.accept(&r) {
            return;
        }
        let now = lcm::utime_now();
        let key = TaskKey {
            requester: r.msg.auth.sender.clone(),
            task_id: r.msg.task_id,
        };
        if r.msg.task == TaskRequest::TASK_CANCEL {
            return self.cancel(key, now);
        }
        self.status.tasks_received += 1;
        self.status_dirty = true;
        let arrival = match messages::task_of(&r.msg) {
            Ok(task) => self.tasks.arrive(key.clone(), task, now),
            Err(e) => self.tasks.reject(key.clone(), e.to_string(), now),
        };
        match arrival {
            Arrival::Queued(at) => tracing::info!("{key} queued at position {at}"),
            Arrival::Duplicate(state) => {
                tracing::info!("{key} again: it is {state}; not planned twice")
            }
            Arrival::Rejected(why) => tracing::debug!("{key} rejected: {why}"),
        }
    }

    fn cancel(&mut self, key: TaskKey, now: i64) {
        match self.tasks.cancel(&key, now) {
            Cancellation::StopExecutor(plan_id) => {
                let stop = StopRequest {
                    utime: now,
                    reason: format!("{key} cancelled (plan {plan_id})"),
                };
                tracing::info!("{key} cancelled while executing: stopping the executor");
                if let Err(e) = self.lcm.publish(channels::EXECUTOR_STOP, &stop) {
                    tracing::error!("cannot publish the stop of a cancelled task: {e}");
                }
            }
            Cancellation::Unknown => self.extra_reports.push(TaskReport {
                key,
                state: TaskState::Rejected,
                plan_id: 0,
                queue_position: 0,
                received_utime: now,
                changed_utime: now,
                reason: "cannot cancel: no such task (never received, or forgotten)".into(),
            }),
            c => tracing::info!("{key}: cancel: {c:?}"),
        }
    }

    /// The job of the next task, when its inputs are ready; otherwise the task waits (and
    /// fails after the input timeout when the wait can time out).
    fn next_job(&mut self, robot: &robots::Robot) -> Option<Job> {
        let now = lcm::utime_now();
        let key = self.tasks.next()?.0.clone();
        match self.ready(now) {
            Ok(scene) => {
                let start = match messages::configuration_of(robot, self.robot_state.as_ref()?) {
                    Ok(q) => q,
                    Err(e) => {
                        self.tasks.fail_next(e.to_string(), now);
                        return None;
                    }
                };
                self.head_waiting = None;
                let (key, task) = self.tasks.start_planning(now)?;
                self.status.task_id = key.task_id;
                self.status.progress = 0.0;
                self.set_state(PlannerStatus::STATE_PLANNING, "");
                Some(Job {
                    key,
                    task,
                    scene,
                    start,
                })
            }
            Err(wait) => {
                self.tasks.wait(&format!("waiting: {}", wait.reason), now);
                if !wait.times_out {
                    self.head_waiting = None;
                    return None;
                }
                let since = match &self.head_waiting {
                    Some((k, since)) if *k == key => *since,
                    _ => {
                        self.head_waiting = Some((key, now));
                        now
                    }
                };
                if age(since, now) > self.settings.input_timeout {
                    self.head_waiting = None;
                    let why = format!(
                        "not planned: {} (waited {} s)",
                        wait.reason, self.settings.input_timeout
                    );
                    tracing::warn!("{why}");
                    self.tasks.fail_next(why, now);
                    self.status_dirty = true;
                }
                None
            }
        }
    }

    /// The scene to plan the next task in, when the robot state and the scene are fresh and
    /// the executor is ready.
    fn ready(&mut self, now: i64) -> Result<Scene, Wait> {
        let wait = |reason: String| Wait {
            reason,
            times_out: true,
        };
        let state = self
            .robot_state
            .as_ref()
            .ok_or_else(|| wait("no robot state received yet (is the executor running?)".into()))?;
        if let Some(why) = staleness("robot state", state.utime, now, self.settings.state_max_age) {
            return Err(wait(format!("{why} (is the executor running?)")));
        }
        match state.mode {
            RobotState::MODE_EXECUTING => {
                return Err(Wait {
                    reason: format!("the executor is running plan {}", state.plan_id),
                    times_out: false,
                })
            }
            RobotState::MODE_STOPPED => {
                return Err(wait(
                    "the executor is stopped (an EXECUTOR_RESET clears it)".into(),
                ))
            }
            // After a fault the robot holds where it is and the next plan may run (a stop
            // latches; a fault does not).
            _ => {}
        }
        if let Some(end) = self.tasks.handed_ended() {
            if age(end, now) < self.settings.settle_time {
                return Err(Wait {
                    reason: "the scene settles after the last plan".into(),
                    times_out: false,
                });
            }
        }
        let (scene, stamp) = match (&self.scene, &self.scene_refusal) {
            (_, Some(why)) => return Err(wait(format!("the newest scene was refused: {why}"))),
            (None, None) => return Err(wait("no scene received yet".into())),
            (Some(s), None) => s,
        };
        if let Some(why) = staleness("scene", *stamp, now, self.settings.scene_max_age) {
            return Err(wait(why));
        }
        let held = &state.held_objects;
        let verdict = match &self.plausible {
            Some((at, h, v)) if at == stamp && h == held => v.clone(),
            _ => {
                let v = scene::plausibility::check_holding(scene, &self.plausibility, held)
                    .map_err(|e| e.to_string());
                self.plausible = Some((*stamp, held.clone(), v.clone()));
                v
            }
        };
        verdict.map_err(|why| wait(format!("the newest scene is implausible: {why}")))?;
        Ok(scene.clone())
    }

    fn on_planned(&mut self, d: Planned) {
        let now = lcm::utime_now();
        self.status.last_plan_ms = 1e3 * d.seconds;
        match d.result {
            Ok(plan) => {
                let plan_id = self.next_plan_id;
                let labels = plan_labels(&plan);
                if !self.tasks.planned(&d.key, plan_id, labels, now) {
                    tracing::info!("{}: planned, but cancelled meanwhile", d.key);
                    self.set_state(PlannerStatus::STATE_IDLE, "");
                    return;
                }
                self.next_plan_id += 1;
                // The id is on disk before the plan is on the network: a restart never
                // publishes it again.
                self.save(true);
                let mut msg = messages::plan_message(&plan, plan_id, d.key.task_id, now);
                self.signer.sign(channels::PLAN, &mut msg);
                if let Err(e) = self.lcm.publish(channels::PLAN, &msg) {
                    let why = format!("cannot publish the plan: {e}");
                    self.tasks.fail_handed(why.clone(), now);
                    self.set_state(PlannerStatus::STATE_FAILED, &why);
                    return;
                }
                self.status.plans_published += 1;
                self.status.plan_id = plan_id;
                self.status.last_rank_ms = 1e3 * (plan.times.distance_map + plan.times.scoring);
                self.status.grasps_tested = plan.grasp.as_ref().map_or(0, |g| g.tested as i32);
                self.status.progress = 1.0;
                tracing::info!("{}: plan {plan_id} published", d.key);
                self.set_state(PlannerStatus::STATE_IDLE, "");
            }
            Err(why) => {
                tracing::warn!("{} failed: {why}", d.key);
                self.tasks.planning_failed(&d.key, why.clone(), now);
                self.set_state(PlannerStatus::STATE_FAILED, &why);
            }
        }
    }

    /// The task whose plan is with the executor fails when the executor neither starts nor
    /// refuses it, or goes silent while running it.
    fn check_handed(&mut self) {
        let now = lcm::utime_now();
        let Some((_, plan_id, state, since)) = self.tasks.handed() else {
            return;
        };
        let limit = self.settings.executor_timeout;
        let last = self
            .robot_state
            .as_ref()
            .map_or(since, |s| s.utime.max(since));
        let why = match state {
            TaskState::Planned | TaskState::Executing if age(last, now) > limit => {
                let doing = if state == TaskState::Planned {
                    "before it started"
                } else {
                    "while running"
                };
                format!(
                    "the executor went silent for {limit} s (no ROBOT_STATE) {doing} plan {plan_id} (is it running?)"
                )
            }
            TaskState::Planned if age(since, now) > self.settings.plan_ack_timeout => format!(
                "the executor neither started nor refused plan {plan_id} within {} s",
                self.settings.plan_ack_timeout
            ),
            _ => return,
        };
        tracing::warn!("{why}");
        self.tasks.fail_handed(why, now);
    }

    fn log_outcome(&self, key: &TaskKey) {
        if let Some(r) = self.tasks.snapshot(key) {
            if r.state.is_final() {
                tracing::info!("{key}: {} {}", r.state, r.reason);
            }
        }
    }

    /// At the status rate: the planner's status, and every task not final, again.
    fn periodic(&mut self) {
        self.status_dirty = true;
        self.last_planner_status = None;
        let unfinished = self.tasks.unfinished();
        if !unfinished.is_empty() {
            self.extra_reports.extend(unfinished);
        }
        self.check_handed();
    }

    /// Publishes what changed, at most `max_status_rate` messages a second per channel.
    fn flush(&mut self) {
        let min = Duration::from_secs_f64(1.0 / self.settings.max_status_rate);
        let due = |last: Option<Instant>| last.is_none_or(|t| t.elapsed() >= min);
        if (self.tasks.has_changes() || !self.extra_reports.is_empty())
            && due(self.last_task_status)
        {
            let mut reports = self.tasks.take_changes();
            reports.append(&mut self.extra_reports);
            let utime = lcm::utime_now();
            let mut msg = TaskStatus {
                utime,
                generation: self.generation,
                num_tasks: reports.len() as i32,
                tasks: reports.iter().map(messages::task_state_message).collect(),
                ..Default::default()
            };
            self.signer.sign(channels::TASK_STATUS, &mut msg);
            if let Err(e) = self.lcm.publish(channels::TASK_STATUS, &msg) {
                tracing::warn!("cannot publish the task status: {e}");
            }
            self.last_task_status = Some(Instant::now());
            self.status_dirty = true;
        }
        if self.status_dirty && due(self.last_planner_status) {
            self.publish_status();
        }
    }

    fn publish_status(&mut self) {
        self.status.utime = lcm::utime_now();
        let mut refused = self.verifier.counts().list();
        if self.malformed_scenes > 0 {
            refused.push(("malformed scene".into(), self.malformed_scenes as i64));
        }
        self.status.num_refused = refused.len() as i32;
        self.status.refused_reasons = refused.iter().map(|(r, _)| r.clone()).collect();
        self.status.refused_counts = refused.iter().map(|(_, n)| *n).collect();
        let o = self.tasks.outcomes();
        self.status.tasks_failed = o.failed as i64;
        self.status.tasks_succeeded = o.succeeded as i64;
        self.status.tasks_rejected = o.rejected as i64;
        self.status.tasks_cancelled = o.cancelled as i64;
        self.status.queue_length = self.tasks.queue_len() as i32;
        if let Err(e) = self.lcm.publish(channels::PLANNER_STATUS, &self.status) {
            tracing::warn!("cannot publish the planner status: {e}");
        }
        self.status_dirty = false;
        self.last_planner_status = Some(Instant::now());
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
        self.status_dirty = true;
        self.flush();
    }

    /// Reads the state file at start: the next plan id, the tasks lost (reported FAILED) and
    /// the ones handed to the executor (followed to their end).
    fn restore(&mut self) {
        let Some(path) = self.state_path.clone() else {
            return;
        };
        let now = lcm::utime_now();
        let saved = match SavedPlanner::read(&path) {
            Ok(Some(s)) => s,
            Ok(None) => return,
            Err(e) => {
                // Ids from the clock cannot repeat an earlier run's (that counted from 1).
                self.next_plan_id = now;
                let why = format!("{e}; starting with plan id {now}");
                tracing::error!("{why}");
                eprintln!("planner: {why}");
                return;
            }
        };
        self.next_plan_id = saved.next_plan_id;
        for t in &saved.tasks {
            let key = TaskKey {
                requester: t.requester.clone(),
                task_id: t.task_id,
            };
            match t.task_state() {
                Some(s @ (TaskState::Planned | TaskState::Executing)) => {
                    tracing::warn!(
                        "{key}: plan {} handed to the executor before a restart; following it",
                        t.plan_id
                    );
                    self.tasks.adopt(key, s, t.plan_id, t.received_utime, now);
                }
                _ => {
                    tracing::warn!("{key}: lost in a restart");
                    self.tasks.lost(
                        key,
                        t.received_utime,
                        "planner restarted before planning it; send it again".into(),
                        now,
                    );
                }
            }
        }
        self.saved = saved;
        self.save(true);
    }

    /// Writes the state file when what it holds changed (to disk when `durable`).
    fn save(&mut self, durable: bool) {
        let Some(path) = self.state_path.clone() else {
            return;
        };
        let now = SavedPlanner {
            next_plan_id: self.next_plan_id,
            tasks: self
                .tasks
                .unfinished()
                .into_iter()
                .map(|r| SavedTask {
                    requester: r.key.requester,
                    task_id: r.key.task_id,
                    state: r.state.to_string(),
                    plan_id: r.plan_id,
                    received_utime: r.received_utime,
                })
                .collect(),
        };
        if now == self.saved && !durable {
            return;
        }
        match now.write(&path, durable) {
            Ok(()) => self.saved = now,
            Err(e) => {
                tracing::error!("cannot save the planner's state: {e}");
                self.status.reason = format!("cannot save the planner's state: {e}");
                self.status_dirty = true;
            }
        }
    }
}

/// The plan's step labels, as TASK_STATUS reports them once planned.
fn plan_labels(plan: &TaskPlan) -> String {
    let labels: Vec<&str> = plan
        .steps
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    labels.join(", ")
}
