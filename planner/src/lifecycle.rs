//! The task lifecycle: where every task request stands, from its arrival to its outcome.
//!
//! A task moves RECEIVED → QUEUED → PLANNING → PLANNED → EXECUTING → SUCCEEDED, or ends
//! REJECTED (refused on arrival: malformed, or the queue full), FAILED (planning failed, the
//! inputs never became fresh, the executor refused the plan, stopped or faulted) or CANCELLED
//! (docs/stack.md draws it). [`Lifecycle`] is the bookkeeping only: it knows no messages, no
//! clock (every call takes the time, microseconds since the epoch) and no planner; the
//! planner process feeds it what arrives and publishes what it reports.
//!
//! Memory is bounded: at most `queue_size` tasks wait, one is planned, one is executed, and
//! the last `history` final tasks are kept so that a duplicate request is answered with the
//! first one's outcome; older ones are forgotten.

use std::collections::{HashMap, VecDeque};
use std::fmt;

/// Where a task stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TaskState {
    /// Arrived; about to be queued or rejected.
    Received,
    /// Waiting for its turn, for the executor or for fresh inputs.
    Queued,
    /// Being planned.
    Planning,
    /// Its plan is published; the executor has not started it yet.
    Planned,
    /// The executor runs its plan.
    Executing,
    /// The executor completed its plan (final).
    Succeeded,
    /// Refused on arrival (final).
    Rejected,
    /// Could not be planned or executed (final).
    Failed,
    /// Cancelled by its requester (final).
    Cancelled,
}

impl TaskState {
    /// Whether the task has ended.
    pub fn is_final(self) -> bool {
        matches!(
            self,
            TaskState::Succeeded | TaskState::Rejected | TaskState::Failed | TaskState::Cancelled
        )
    }

    /// Every state, in lifecycle order.
    pub const ALL: [TaskState; 9] = [
        TaskState::Received,
        TaskState::Queued,
        TaskState::Planning,
        TaskState::Planned,
        TaskState::Executing,
        TaskState::Succeeded,
        TaskState::Rejected,
        TaskState::Failed,
        TaskState::Cancelled,
    ];
}

impl fmt::Display for TaskState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TaskState::Received => "RECEIVED",
            TaskState::Queued => "QUEUED",
            TaskState::Planning => "PLANNING",
            TaskState::Planned => "PLANNED",
            TaskState::Executing => "EXECUTING",
            TaskState::Succeeded => "SUCCEEDED",
            TaskState::Rejected => "REJECTED",
            TaskState::Failed => "FAILED",
            TaskState::Cancelled => "CANCELLED",
        })
    }
}

/// A task's name: who asked and the id it chose.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TaskKey {
    /// The requester (the request's authenticated sender).
    pub requester: String,
    /// The requester's id for the task.
    pub task_id: i64,
}

impl fmt::Display for TaskKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.requester.is_empty() {
            write!(f, "task {}", self.task_id)
        } else {
            write!(f, "task {} of {}", self.task_id, self.requester)
        }
    }
}

/// One task's state as reported: an entry of the task status message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskReport {
    /// The task.
    pub key: TaskKey,
    /// Where it stands.
    pub state: TaskState,
    /// Its plan (0 before [`TaskState::Planned`]).
    pub plan_id: i64,
    /// Its place in the queue, 1 = next (0 when not queued).
    pub queue_position: usize,
    /// When it arrived.
    pub received_utime: i64,
    /// When its state last changed.
    pub changed_utime: i64,
    /// Why it waits, failed, was rejected or cancelled; the plan's labels once planned.
    pub reason: String,
}

/// What the executor reported about a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExecutorEvent {
    /// It runs the plan.
    Executing,
    /// It completed the plan.
    Done,
    /// It refused the plan.
    Rejected,
    /// It was stopped while running the plan.
    Stopped,
    /// It faulted while running the plan.
    Fault,
}

/// The answer to a new request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Arrival {
    /// Queued, at this position (1 = next).
    Queued(usize),
    /// The same requester already sent this id: nothing new, its status is reported again.
    Duplicate(TaskState),
    /// Refused, with the reason (e.g. the queue is full).
    Rejected(String),
}

/// The answer to a cancel request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Cancellation {
    /// The task was waiting and is cancelled.
    Cancelled,
    /// The task is being planned: it ends CANCELLED when planning ends, its plan unpublished.
    AfterPlanning,
    /// The task's plan was handed to the executor: stop it; the task ends CANCELLED when the
    /// executor reports the stop.
    StopExecutor(i64),
    /// The task had already ended in this state; nothing changes.
    AlreadyFinal(TaskState),
    /// No such task is known (never sent, or forgotten).
    Unknown,
}

#[derive(Debug, Clone)]
struct Record<R> {
    state: TaskState,
    plan_id: i64,
    received_utime: i64,
    changed_utime: i64,
    reason: String,
    cancel_requested: bool,
    /// The request, while queued.
    request: Option<R>,
}

/// Outcome counts since start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Outcomes {
    /// Tasks that ended SUCCEEDED.
    pub succeeded: u64,
    /// Tasks that ended REJECTED.
    pub rejected: u64,
    /// Tasks that ended FAILED.
    pub failed: u64,
    /// Tasks that ended CANCELLED.
    pub cancelled: u64,
}

/// The tasks of one planner process ([module docs](self)); `R` is the request kept while a
/// task waits.
#[derive(Debug)]
pub struct Lifecycle<R> {
    queue_size: usize,
    history: usize,
    records: HashMap<TaskKey, Record<R>>,
    queue: VecDeque<TaskKey>,
    /// The task being planned.
    planning: Option<TaskKey>,
    /// The task whose plan was published and has not ended (PLANNED or EXECUTING).
    handed: Option<TaskKey>,
    /// When the last task whose plan was with the executor ended.
    handed_ended: Option<i64>,
    /// Final tasks, oldest first (at most `history`).
    finished: VecDeque<TaskKey>,
    /// Reports not yet published, in order.
    changes: Vec<TaskReport>,
    outcomes: Outcomes,
}

impl<R> Lifecycle<R> {
    /// An empty lifecycle with at most `queue_size` waiting tasks and `history` remembered
    /// final ones.
    pub fn new(queue_size: usize, history: usize) -> Self {
        Lifecycle {
            queue_size,
            history,
            records: HashMap::new(),
            queue: VecDeque::new(),
            planning: None,
            handed: None,
            handed_ended: None,
            finished: VecDeque::new(),
            changes: Vec::new(),
            outcomes: Outcomes::default(),
        }
    }

    /// A new request: queued, refused (queue full), or a duplicate of one already known. Its
    /// RECEIVED report and the next one are both reported.
    pub fn arrive(&mut self, key: TaskKey, request: R, now: i64) -> Arrival {
        if let Some(r) = self.records.get(&key) {
            let state = r.state;
            self.report(&key);
            return Arrival::Duplicate(state);
        }
        self.insert(key.clone(), now);
        if self.queue.len() >= self.queue_size {
            let why = format!("queue full ({} tasks waiting)", self.queue.len());
            self.finish(&key, TaskState::Rejected, why.clone(), now);
            return Arrival::Rejected(why);
        }
        if let Some(r) = self.records.get_mut(&key) {
            r.request = Some(request);
        }
        self.queue.push_back(key.clone());
        self.set(&key, TaskState::Queued, String::new(), now);
        Arrival::Queued(self.queue.len())
    }

    /// A request refused on arrival for `reason` (malformed): RECEIVED then REJECTED. A
    /// duplicate of a known task is reported again instead.
    pub fn reject(&mut self, key: TaskKey, reason: String, now: i64) -> Arrival {
        if let Some(r) = self.records.get(&key) {
            let state = r.state;
            self.report(&key);
            return Arrival::Duplicate(state);
        }
        self.insert(key.clone(), now);
        self.finish(&key, TaskState::Rejected, reason.clone(), now);
        Arrival::Rejected(reason)
    }

    fn insert(&mut self, key: TaskKey, now: i64) {
        self.records.insert(
            key.clone(),
            Record {
                state: TaskState::Received,
                plan_id: 0,
                received_utime: now,
                changed_utime: now,
                reason: String::new(),
                cancel_requested: false,
                request: None,
            },
        );
        self.report(&key);
    }

    /// The requester of `key` cancels it.
    pub fn cancel(&mut self, key: &TaskKey, now: i64) -> Cancellation {
        let Some(r) = self.records.get_mut(key) else {
            return Cancellation::Unknown;
        };
        match r.state {
            s if s.is_final() => {
                self.report(key);
                Cancellation::AlreadyFinal(s)
            }
            TaskState::Received | TaskState::Queued => {
                self.queue.retain(|k| k != key);
                self.finish(
                    key,
                    TaskState::Cancelled,
                    "cancelled while queued".into(),
                    now,
                );
                self.report_queue_positions();
                Cancellation::Cancelled
            }
            TaskState::Planning => {
                r.cancel_requested = true;
                Cancellation::AfterPlanning
            }
            _ => {
                r.cancel_requested = true;
                Cancellation::StopExecutor(r.plan_id)
            }
        }
    }

    /// The next task to plan and its request, without taking it.
    pub fn next(&self) -> Option<(&TaskKey, &R)> {
        let key = self.queue.front()?;
        let request = self.records.get(key)?.request.as_ref()?;
        Some((key, request))
    }

    /// The next task waits for `reason` (reported when it changes).
    pub fn wait(&mut self, reason: &str, now: i64) {
        let Some(key) = self.queue.front().cloned() else {
            return;
        };
        if self.records.get(&key).is_some_and(|r| r.reason != reason) {
            self.set(&key, TaskState::Queued, reason.to_string(), now);
        }
    }

    /// The next task fails before planning (its inputs never became fresh).
    pub fn fail_next(&mut self, reason: String, now: i64) {
        if let Some(key) = self.queue.pop_front() {
            self.finish(&key, TaskState::Failed, reason, now);
            self.report_queue_positions();
        }
    }

    /// Takes the next task for planning: PLANNING, with its request.
    pub fn start_planning(&mut self, now: i64) -> Option<(TaskKey, R)> {
        let key = self.queue.pop_front()?;
        let request = self.records.get_mut(&key)?.request.take()?;
        self.set(&key, TaskState::Planning, String::new(), now);
        self.planning = Some(key.clone());
        self.report_queue_positions();
        Some((key, request))
    }

    /// The task being planned, if any.
    pub fn planning(&self) -> Option<&TaskKey> {
        self.planning.as_ref()
    }

    /// Planning `key` produced plan `plan_id` (described by `labels`). Returns whether to
    /// publish it: `false` when the task was cancelled meanwhile (it ends CANCELLED).
    pub fn planned(&mut self, key: &TaskKey, plan_id: i64, labels: String, now: i64) -> bool {
        self.planning = None;
        let Some(r) = self.records.get_mut(key) else {
            return false;
        };
        if r.cancel_requested {
            self.finish(
                key,
                TaskState::Cancelled,
                "cancelled while planning; the plan was not published".into(),
                now,
            );
            return false;
        }
        r.plan_id = plan_id;
        self.set(key, TaskState::Planned, labels, now);
        self.handed = Some(key.clone());
        true
    }

    /// Planning `key` failed (or its plan could not be published).
    pub fn planning_failed(&mut self, key: &TaskKey, reason: String, now: i64) {
        self.planning = None;
        let cancelled = self.records.get(key).is_some_and(|r| r.cancel_requested);
        if cancelled {
            self.finish(
                key,
                TaskState::Cancelled,
                "cancelled while planning".into(),
                now,
            );
        } else {
            self.finish(key, TaskState::Failed, reason, now);
        }
    }

    /// The task whose plan is with the executor: its key, plan id, state and since when.
    pub fn handed(&self) -> Option<(&TaskKey, i64, TaskState, i64)> {
        let key = self.handed.as_ref()?;
        let r = self.records.get(key)?;
        Some((key, r.plan_id, r.state, r.changed_utime))
    }

    /// When the last task whose plan was with the executor ended, if one did.
    pub fn handed_ended(&self) -> Option<i64> {
        self.handed_ended
    }

    /// The executor reported `event` for `plan_id` (with its reason). Returns the task it
    /// moved, if the plan is the task's whose plan is with the executor.
    pub fn executor(
        &mut self,
        plan_id: i64,
        event: ExecutorEvent,
        reason: &str,
        now: i64,
    ) -> Option<TaskKey> {
        let key = self.handed.clone()?;
        let r = self.records.get(&key)?;
        let cancelled = r.cancel_requested;
        if r.plan_id != plan_id || plan_id == 0 {
            // Cancelled before the executor took the plan: the stop it reports carries the
            // plan it ran before (or none), and it will refuse ours while stopped.
            if cancelled && r.state == TaskState::Planned && event == ExecutorEvent::Stopped {
                self.finish(
                    &key,
                    TaskState::Cancelled,
                    format!("cancelled before the executor started its plan: {reason}"),
                    now,
                );
                return Some(key);
            }
            return None;
        }
        match event {
            ExecutorEvent::Executing => {
                if r.state == TaskState::Planned {
                    self.set(&key, TaskState::Executing, String::new(), now);
                    return Some(key);
                }
                return None;
            }
            ExecutorEvent::Done => self.finish(&key, TaskState::Succeeded, String::new(), now),
            ExecutorEvent::Stopped if cancelled => self.finish(
                &key,
                TaskState::Cancelled,
                format!("cancelled; the executor stopped: {reason}"),
                now,
            ),
            ExecutorEvent::Rejected => self.finish(
                &key,
                TaskState::Failed,
                format!("the executor refused plan {plan_id}: {reason}"),
                now,
            ),
            ExecutorEvent::Stopped => self.finish(
                &key,
                TaskState::Failed,
                format!("the executor stopped during plan {plan_id}: {reason}"),
                now,
            ),
            ExecutorEvent::Fault => self.finish(
                &key,
                TaskState::Failed,
                format!("the executor faulted during plan {plan_id}: {reason}"),
                now,
            ),
        }
        Some(key)
    }

    /// The task whose plan is with the executor fails for `reason` (the executor went silent
    /// or never took the plan).
    pub fn fail_handed(&mut self, reason: String, now: i64) {
        if let Some(key) = self.handed.clone() {
            self.finish(&key, TaskState::Failed, reason, now);
        }
    }

    /// Adopts a task that an earlier run of the planner handed to the executor (from its
    /// state file): followed to its outcome like the planner's own.
    pub fn adopt(&mut self, key: TaskKey, state: TaskState, plan_id: i64, received: i64, now: i64) {
        self.records.insert(
            key.clone(),
            Record {
                state,
                plan_id,
                received_utime: received,
                changed_utime: now,
                reason: "adopted after a planner restart".into(),
                cancel_requested: false,
                request: None,
            },
        );
        self.handed = Some(key.clone());
        self.report(&key);
    }

    /// Ends a task an earlier run of the planner had not planned yet (from its state file).
    pub fn lost(&mut self, key: TaskKey, received: i64, reason: String, now: i64) {
        if self.records.contains_key(&key) {
            return;
        }
        self.insert(key.clone(), received);
        self.finish(&key, TaskState::Failed, reason, now);
    }

    /// Reports not yet published, oldest first; taking them empties the list.
    pub fn take_changes(&mut self) -> Vec<TaskReport> {
        std::mem::take(&mut self.changes)
    }

    /// Whether reports wait to be published.
    pub fn has_changes(&self) -> bool {
        !self.changes.is_empty()
    }

    /// Every task not yet final, queue first.
    pub fn unfinished(&self) -> Vec<TaskReport> {
        let mut out = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for key in self
            .queue
            .iter()
            .chain(self.planning.iter())
            .chain(self.handed.iter())
        {
            if seen.insert(key.clone()) {
                if let Some(r) = self.snapshot(key) {
                    if !r.state.is_final() {
                        out.push(r);
                    }
                }
            }
        }
        out
    }

    /// Tasks waiting in the queue.
    pub fn queue_len(&self) -> usize {
        self.queue.len()
    }

    /// Outcome counts since start.
    pub fn outcomes(&self) -> Outcomes {
        self.outcomes
    }

    /// The report of `key` as it stands.
    pub fn snapshot(&self, key: &TaskKey) -> Option<TaskReport> {
        let r = self.records.get(key)?;
        let queue_position = if r.state == TaskState::Queued {
            self.queue
                .iter()
                .position(|k| k == key)
                .map_or(0, |p| p + 1)
        } else {
            0
        };
        Some(TaskReport {
            key: key.clone(),
            state: r.state,
            plan_id: r.plan_id,
            queue_position,
            received_utime: r.received_utime,
            changed_utime: r.changed_utime,
            reason: r.reason.clone(),
        })
    }

    fn report(&mut self, key: &TaskKey) {
        if let Some(s) = self.snapshot(key) {
            self.changes.push(s);
        }
    }

    /// Queued tasks moved up: their positions are reported again (at most `queue_size`).
    fn report_queue_positions(&mut self) {
        let keys: Vec<TaskKey> = self.queue.iter().cloned().collect();
        for key in keys {
            self.report(&key);
        }
    }

    fn set(&mut self, key: &TaskKey, state: TaskState, reason: String, now: i64) {
        if let Some(r) = self.records.get_mut(key) {
            r.state = state;
            r.reason = reason;
            r.changed_utime = now;
        }
        self.report(key);
    }

    fn finish(&mut self, key: &TaskKey, state: TaskState, reason: String, now: i64) {
        debug_assert!(state.is_final());
        if let Some(r) = self.records.get_mut(key) {
            r.request = None;
        }
        self.set(key, state, reason, now);
        match state {
            TaskState::Succeeded => self.outcomes.succeeded += 1,
            TaskState::Rejected => self.outcomes.rejected += 1,
            TaskState::Failed => self.outcomes.failed += 1,
            _ => self.outcomes.cancelled += 1,
        }
        if self.handed.as_ref() == Some(key) {
            self.handed = None;
            self.handed_ended = Some(now);
        }
        if self.planning.as_ref() == Some(key) {
            self.planning = None;
        }
        self.finished.push_back(key.clone());
        while self.finished.len() > self.history {
            if let Some(old) = self.finished.pop_front() {
                self.records.remove(&old);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(id: i64) -> TaskKey {
        TaskKey {
            requester: "lcmtool".into(),
            task_id: id,
        }
    }

    fn states(l: &mut Lifecycle<()>) -> Vec<(i64, TaskState)> {
        l.take_changes()
            .into_iter()
            .map(|r| (r.key.task_id, r.state))
            .collect()
    }

    #[test]
    fn a_task_goes_from_received_to_succeeded() {
        let mut l = Lifecycle::new(4, 8);
        assert_eq!(l.arrive(key(1), (), 10), Arrival::Queued(1));
        assert_eq!(
            states(&mut l),
            [(1, TaskState::Received), (1, TaskState::Queued)]
        );
        let (k, ()) = l.start_planning(11).unwrap();
        assert!(l.planned(&k, 7, "pick".into(), 12));
        assert_eq!(
            l.executor(8, ExecutorEvent::Done, "", 13),
            None,
            "not its plan"
        );
        assert_eq!(
            l.executor(7, ExecutorEvent::Executing, "", 13),
            Some(key(1))
        );
        assert_eq!(l.executor(7, ExecutorEvent::Done, "", 14), Some(key(1)));
        assert_eq!(
            states(&mut l),
            [
                (1, TaskState::Planning),
                (1, TaskState::Planned),
                (1, TaskState::Executing),
                (1, TaskState::Succeeded)
            ]
        );
        assert!(l.handed().is_none());
        assert_eq!(l.outcomes().succeeded, 1);
        assert!(l.unfinished().is_empty());
    }

    #[test]
    fn a_full_queue_refuses_and_duplicates_are_answered_not_queued() {
        let mut l = Lifecycle::new(2, 8);
        l.arrive(key(1), (), 0);
        l.arrive(key(2), (), 0);
        assert_eq!(
            l.arrive(key(3), (), 0),
            Arrival::Rejected("queue full (2 tasks waiting)".into())
        );
        assert_eq!(
            l.arrive(key(1), (), 0),
            Arrival::Duplicate(TaskState::Queued)
        );
        assert_eq!(
            l.arrive(key(3), (), 0),
            Arrival::Duplicate(TaskState::Rejected)
        );
        assert_eq!(l.queue_len(), 2);
        let other = TaskKey {
            requester: "someone else".into(),
            task_id: 1,
        };
        assert!(matches!(l.arrive(other, (), 0), Arrival::Rejected(_)));
    }

    #[test]
    fn cancel_in_every_state() {
        let mut l = Lifecycle::new(4, 8);
        l.arrive(key(1), (), 0);
        l.arrive(key(2), (), 0);
        l.arrive(key(3), (), 0);
        assert_eq!(l.cancel(&key(2), 1), Cancellation::Cancelled);
        assert_eq!(l.snapshot(&key(3)).unwrap().queue_position, 2);
        let (k1, ()) = l.start_planning(2).unwrap();
        assert_eq!(l.cancel(&k1, 3), Cancellation::AfterPlanning);
        assert!(!l.planned(&k1, 5, String::new(), 4), "not published");
        assert_eq!(l.snapshot(&k1).unwrap().state, TaskState::Cancelled);
        let (k3, ()) = l.start_planning(5).unwrap();
        assert!(l.planned(&k3, 6, String::new(), 6));
        assert_eq!(l.cancel(&k3, 7), Cancellation::StopExecutor(6));
        l.executor(6, ExecutorEvent::Stopped, "stop requested", 8);
        assert_eq!(l.snapshot(&k3).unwrap().state, TaskState::Cancelled);
        assert_eq!(
            l.cancel(&k3, 9),
            Cancellation::AlreadyFinal(TaskState::Cancelled)
        );
        assert_eq!(l.cancel(&key(99), 9), Cancellation::Unknown);
        assert_eq!(l.outcomes().cancelled, 3);
    }

    #[test]
    fn executor_refusals_and_faults_fail_the_task_with_the_reason() {
        let mut l = Lifecycle::new(4, 8);
        l.arrive(key(1), (), 0);
        let (k, ()) = l.start_planning(1).unwrap();
        l.planned(&k, 3, String::new(), 2);
        l.executor(3, ExecutorEvent::Rejected, "busy", 3);
        let r = l.snapshot(&k).unwrap();
        assert_eq!(r.state, TaskState::Failed);
        assert_eq!(r.reason, "the executor refused plan 3: busy");
    }

    #[test]
    fn history_is_bounded() {
        let mut l = Lifecycle::<()>::new(1, 3);
        for id in 0..100 {
            l.reject(key(id), "bad".into(), 0);
        }
        assert_eq!(l.records.len(), 3);
        assert_eq!(l.outcomes().rejected, 100);
        assert!(l.snapshot(&key(99)).is_some() && l.snapshot(&key(0)).is_none());
    }

    #[test]
    fn waiting_reasons_are_reported_once_per_change() {
        let mut l = Lifecycle::new(4, 8);
        l.arrive(key(1), (), 0);
        l.take_changes();
        l.wait("waiting for a fresh scene", 1);
        l.wait("waiting for a fresh scene", 2);
        assert_eq!(l.take_changes().len(), 1);
        l.fail_next("no fresh scene".into(), 3);
        assert_eq!(l.snapshot(&key(1)).unwrap().state, TaskState::Failed);
        assert!(l.next().is_none());
    }
}
