//! The executor as a service, with no transport: plans, stop requests and undecodable messages
//! come in, the robot advances tick by tick, and statuses come out.
//!
//! The status (the `EXECUTOR_STATUS` message without its timing fields) follows these rules:
//! - at start, `Idle`;
//! - a plan is accepted when no plan runs and it passes [`crate::plan_check`]: `Executing`,
//!   with its ids, `step_index` the running step;
//! - a plan that finishes: `Done`, `step_index` = its number of steps, `plans_completed` + 1;
//! - a plan refused: a `Rejected` status with the refused plan's ids and the reason;
//!   `plans_rejected` + 1 and `bad_messages` + 1. If another plan runs (the reason is then
//!   "busy with plan N"), that rejection is reported once and the status returns at once to the
//!   running plan's `Executing`;
//! - an undecodable `PLAN` message: `bad_messages` + 1 and a `Rejected` status with plan id 0
//!   and the decoder's reason (reported once if a plan runs, as above);
//! - a stop request: the robot halts at once; `Stopped`, with the interrupted plan's ids and
//!   step, reason "stop requested: …". An undecodable message on the stop channel counts as a bad
//!   message and **also halts** the robot (fail-safe: whoever wrote on the stop channel meant
//!   to stop it); its reason says so;
//! - the stop **latches** (across a restart too, through the state file): every plan is refused ("stopped (…): send a signed EXECUTOR_RESET to
//!   resume"), each refusal reported once before the status returns to `Stopped`, until a reset
//!   ([`Service::handle_reset`], signed: the process checks that): `Idle`, reason "reset: …";
//! - a fault ([`Service::handle_fault`]: the loop stalled, an obstacle entered the path): the
//!   robot holds where it is; `Fault` with the reason; the next plan may run;
//! - after `Done`, `Rejected`, `Fault` or a reset the next plan is checked against where the
//!   robot is.
//!
//! Every change of status is queued; [`Service::take_updates`] hands them over in order, for the
//! process to publish.

use crate::joint_space::JointSpace;
use crate::kinematic_robot::{Event, KinematicRobot};
use std::sync::Arc;

use crate::envelope::Path;
use crate::plan_check::{self, CheckConfig, CheckedPlan, PlanIds, Rejection};
use plan::Plan;

/// The executor's state (the status' `state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// No plan received yet.
    Idle,
    /// A plan runs.
    Executing,
    /// The last plan finished.
    Done,
    /// The last plan (or message) was refused.
    Rejected,
    /// Halted by a stop request.
    Stopped,
    /// The running plan was abandoned (the control loop stalled, an obstacle moved into the
    /// path); the robot holds, and the next plan may run.
    Fault,
}

/// The executor's status, as published on its status channel (without the loop timing).
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    /// The state.
    pub state: State,
    /// The plan running, or last run, accepted or refused (0: none).
    pub plan_id: i64,
    /// Its task.
    pub task_id: i64,
    /// The running step (when done: the number of steps).
    pub step_index: usize,
    /// The plan's number of steps.
    pub num_steps: usize,
    /// Plans accepted since start.
    pub plans_accepted: u64,
    /// Plans refused since start.
    pub plans_rejected: u64,
    /// Plans run to their end since start.
    pub plans_completed: u64,
    /// Messages that could not be decoded, and refused plans, since start.
    pub bad_messages: u64,
    /// Why a plan was refused or the robot stopped; "" otherwise.
    pub reason: String,
}

/// The executor: the robot, the check tolerances, the status and its queued changes.
#[derive(Debug, Clone)]
pub struct Service {
    robot: KinematicRobot,
    cfg: CheckConfig,
    status: Status,
    updates: Vec<Status>,
    /// The stop that latched, until a reset.
    latched: Option<String>,
}

impl Service {
    /// A service driving `robot`, checking plans with `cfg`. Its first update is the `Idle`
    /// status.
    pub fn new(robot: KinematicRobot, cfg: CheckConfig) -> Service {
        let status = Status {
            state: State::Idle,
            plan_id: 0,
            task_id: 0,
            step_index: 0,
            num_steps: 0,
            plans_accepted: 0,
            plans_rejected: 0,
            plans_completed: 0,
            bad_messages: 0,
            reason: String::new(),
        };
        Service {
            robot,
            cfg,
            updates: vec![status.clone()],
            status,
            latched: None,
        }
    }

    /// The latched stop's reason, if the executor is stopped until a reset.
    pub fn latched_stop(&self) -> Option<&str> {
        self.latched.as_deref()
    }

    /// Latches a stop that was in force before a restart (from the state file): the executor
    /// starts stopped, and only a signed reset clears it.
    pub fn restore_stop(&mut self, reason: &str) {
        self.robot.stop();
        self.latched = Some(reason.to_string());
        let ids = PlanIds::default();
        self.set(State::Stopped, ids, 0, reason.to_string());
    }

    /// The robot.
    pub fn robot(&self) -> &KinematicRobot {
        &self.robot
    }

    /// The joint space plans are checked against.
    pub fn space(&self) -> &JointSpace {
        self.robot.space()
    }

    /// The check tolerances.
    pub fn config(&self) -> &CheckConfig {
        &self.cfg
    }

    /// The current status.
    pub fn status(&self) -> &Status {
        &self.status
    }

    /// The status changes since the last call, oldest first.
    pub fn take_updates(&mut self) -> Vec<Status> {
        std::mem::take(&mut self.updates)
    }

    /// Checks `plan` and starts it, or refuses it with the reason.
    pub fn handle_plan(&mut self, plan: &Plan) -> Result<(), Rejection> {
        let prepared = plan_check::prepare(plan, self.robot.space(), &self.cfg);
        self.handle_prepared(PlanIds::of(plan), prepared)
    }

    /// Like [`Service::handle_plan`] for a plan whose state-free checks ([`plan_check::prepare`])
    /// were done elsewhere (e.g. on the receiving thread).
    pub fn handle_prepared(
        &mut self,
        ids: PlanIds,
        prepared: Result<CheckedPlan, Rejection>,
    ) -> Result<(), Rejection> {
        let result = match self.refusal_now() {
            Some(r) => Err(r),
            None => prepared.and_then(|plan| self.robot.start(plan, &self.cfg)),
        };
        self.report(ids, result)
    }

    /// Like [`Service::handle_prepared`] for a plan whose path was built and checked against
    /// the scene elsewhere ([`crate::envelope::Path::build`], [`crate::scene_check`]), from
    /// the robot's configuration at the path's start holding `held`: it starts only if the
    /// robot is still exactly there ([`KinematicRobot::start_checked`]).
    pub fn handle_checked(
        &mut self,
        ids: PlanIds,
        checked: Result<(CheckedPlan, Arc<Path>, Vec<String>), Rejection>,
    ) -> Result<(), Rejection> {
        let result = match self.refusal_now() {
            Some(r) => Err(r),
            None => checked.and_then(|(plan, path, held)| {
                self.robot.start_checked(plan, path, &held, &self.cfg)
            }),
        };
        self.report(ids, result)
    }

    /// Why any plan would be refused now: busy, or stopped until a reset.
    fn refusal_now(&self) -> Option<Rejection> {
        if let Some(running) = self.robot.plan() {
            return Some(Rejection::Busy {
                plan_id: running.plan_id(),
            });
        }
        self.latched.as_ref().map(|reason| Rejection::Stopped {
            reason: reason.clone(),
        })
    }

    fn report(&mut self, ids: PlanIds, result: Result<(), Rejection>) -> Result<(), Rejection> {
        match &result {
            Ok(()) => {
                self.status.plans_accepted += 1;
                self.set(State::Executing, ids, 0, String::new());
                tracing::info!(
                    plan_id = ids.plan_id,
                    task_id = ids.task_id,
                    steps = ids.num_steps,
                    "plan accepted"
                );
            }
            Err(r) => {
                self.status.plans_rejected += 1;
                self.status.bad_messages += 1;
                tracing::warn!(
                    plan_id = ids.plan_id,
                    task_id = ids.task_id,
                    "plan rejected: {r}"
                );
                self.refuse(ids, r.to_string());
            }
        }
        result
    }

    /// A `PLAN` message that could not be decoded (`what`: the decoder's reason).
    pub fn handle_bad_plan_message(&mut self, what: &str) {
        self.status.bad_messages += 1;
        tracing::warn!("bad PLAN message: {what}");
        self.refuse(PlanIds::default(), format!("bad PLAN message: {what}"));
    }

    /// A stop request: halts at once.
    pub fn handle_stop(&mut self, reason: &str) {
        let reason = if reason.is_empty() {
            "stop requested".to_string()
        } else {
            format!("stop requested: {reason}")
        };
        self.halt(reason);
    }

    /// A message on the stop channel that could not be decoded: counted as bad, and halts the
    /// robot all the same (fail-safe).
    pub fn handle_bad_stop_message(&mut self, what: &str) {
        self.status.bad_messages += 1;
        tracing::warn!("bad EXECUTOR_STOP message (halting anyway): {what}");
        self.halt(format!(
            "bad EXECUTOR_STOP message, halted anyway (fail-safe): {what}"
        ));
    }

    /// Advances the robot by `dt` seconds and updates the status.
    pub fn tick(&mut self, dt: f64) {
        for e in self.robot.advance(dt) {
            match e {
                Event::StepStarted { index } => {
                    if let Some(plan) = self.robot.plan() {
                        let step = &plan.steps()[index];
                        tracing::info!(
                            plan_id = plan.plan_id(),
                            "step {index} ({}, {}) started",
                            step.kind(),
                            step.label()
                        );
                    }
                    if self.status.state == State::Executing && self.status.step_index != index {
                        self.status.step_index = index;
                        self.updates.push(self.status.clone());
                    }
                }
                Event::PlanFinished { plan_id } => {
                    self.status.plans_completed += 1;
                    let ids = PlanIds {
                        plan_id,
                        task_id: self.status.task_id,
                        num_steps: self.status.num_steps,
                    };
                    self.set(State::Done, ids, ids.num_steps, String::new());
                    tracing::info!(plan_id, "plan done");
                }
                Event::Attached { hand, object } => {
                    tracing::info!("hand {} holds {object}", self.space().hands()[hand]);
                }
                Event::Detached { hand, object } => {
                    tracing::info!("hand {} let go of {object}", self.space().hands()[hand]);
                }
                Event::HandClosed { hand } => {
                    tracing::info!("hand {} closed", self.space().hands()[hand]);
                }
                Event::HandOpened { hand } => {
                    tracing::info!("hand {} opened", self.space().hands()[hand]);
                }
                Event::StepFinished { .. } => {}
            }
        }
    }

    fn set(&mut self, state: State, ids: PlanIds, step_index: usize, reason: String) {
        self.status.state = state;
        self.status.plan_id = ids.plan_id;
        self.status.task_id = ids.task_id;
        self.status.num_steps = ids.num_steps;
        self.status.step_index = step_index;
        self.status.reason = reason;
        self.updates.push(self.status.clone());
    }

    /// Reports a refusal: sticky when nothing runs, once when a plan runs or a stop latched
    /// (whose status is then reported again, so that the status shows the stop).
    fn refuse(&mut self, ids: PlanIds, reason: String) {
        // A fault stays on the status channel too: one garbage packet must not hide it.
        if self.robot.is_executing() || self.latched.is_some() || self.status.state == State::Fault
        {
            let mut once = self.status.clone();
            once.state = State::Rejected;
            once.plan_id = ids.plan_id;
            once.task_id = ids.task_id;
            once.num_steps = ids.num_steps;
            once.step_index = 0;
            once.reason = reason;
            self.updates.push(once);
            self.updates.push(self.status.clone());
        } else {
            self.set(State::Rejected, ids, 0, reason);
        }
    }

    fn halt(&mut self, reason: String) {
        let ids = PlanIds {
            plan_id: self.status.plan_id,
            task_id: self.status.task_id,
            num_steps: self.status.num_steps,
        };
        let step = match self.robot.stop() {
            Some((plan_id, step)) => {
                tracing::warn!(plan_id, step, "halted: {reason}");
                step
            }
            None => {
                tracing::info!("halted (no plan running): {reason}");
                self.status.step_index
            }
        };
        self.latched = Some(reason.clone());
        self.set(State::Stopped, ids, step, reason);
    }

    /// A signed reset: clears a latched stop or a fault; the executor is idle again, holding
    /// where the robot is. A reset while a plan runs changes nothing.
    pub fn handle_reset(&mut self, reason: &str) {
        if self.robot.is_executing() {
            tracing::info!("reset ignored: a plan runs");
            return;
        }
        let was = self.latched.take();
        tracing::info!(
            "reset ({reason}); was: {}",
            was.as_deref().unwrap_or("not stopped")
        );
        self.robot.clear_halt();
        let ids = PlanIds {
            plan_id: self.status.plan_id,
            task_id: self.status.task_id,
            num_steps: self.status.num_steps,
        };
        let step = self.status.step_index;
        self.set(State::Idle, ids, step, format!("reset: {reason}"));
    }

    /// A fault (the control loop stalled, an obstacle moved into the path): the robot holds
    /// where it is, the status is `Fault` with the reason, and the next plan may run. Nothing
    /// happens when no plan runs.
    pub fn handle_fault(&mut self, reason: &str) {
        let Some((plan_id, step)) = self.robot.fault() else {
            return;
        };
        tracing::error!(plan_id, step, "fault: {reason}");
        let ids = PlanIds {
            plan_id: self.status.plan_id,
            task_id: self.status.task_id,
            num_steps: self.status.num_steps,
        };
        self.set(State::Fault, ids, step, reason.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::*;

    fn service() -> Service {
        let robot = KinematicRobot::new(space(), vec![0.0; 3]).unwrap();
        Service::new(robot, CheckConfig::default())
    }

    fn states(updates: &[Status]) -> Vec<State> {
        updates.iter().map(|s| s.state).collect()
    }

    #[test]
    fn a_plan_runs_to_done_with_its_status_changes() {
        let mut s = service();
        assert_eq!(states(&s.take_updates()), vec![State::Idle]);
        s.handle_plan(&pick_plan(4)).unwrap();
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Executing]);
        assert_eq!((u[0].plan_id, u[0].task_id, u[0].num_steps), (4, 14, 6));
        s.tick(0.5);
        assert!(s.take_updates().is_empty());
        s.tick(1.0);
        let u = s.take_updates();
        assert_eq!(u.len(), 1);
        assert_eq!(u[0].step_index, 1);
        s.tick(10.0);
        let u = s.take_updates();
        assert_eq!(u.last().map(|s| s.state), Some(State::Done));
        let st = s.status();
        assert_eq!(
            (st.plans_accepted, st.plans_completed, st.step_index),
            (1, 1, 6)
        );
        assert_eq!(s.robot().mode(), crate::Mode::Holding);
    }

    #[test]
    fn rejections_are_counted_and_reported() {
        let mut s = service();
        s.take_updates();
        let mut p = pick_plan(2);
        trajectory_mut(&mut p.steps[0]).joint_names[0] = "nope".into();
        let r = s.handle_plan(&p).unwrap_err();
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Rejected]);
        assert_eq!(u[0].reason, r.to_string());
        assert_eq!(u[0].plan_id, 2);
        assert_eq!((s.status().plans_rejected, s.status().bad_messages), (1, 1));
        s.handle_bad_plan_message("truncated message");
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Rejected]);
        assert_eq!(u[0].plan_id, 0);
        assert_eq!(u[0].reason, "bad PLAN message: truncated message");
        assert_eq!((s.status().plans_rejected, s.status().bad_messages), (1, 2));
        // A good plan after that is accepted.
        s.handle_plan(&pick_plan(3)).unwrap();
        assert_eq!(s.status().state, State::Executing);
    }

    #[test]
    fn busy_is_reported_once_and_the_running_plan_goes_on() {
        let mut s = service();
        s.handle_plan(&pick_plan(1)).unwrap();
        s.tick(0.1);
        s.take_updates();
        let r = s.handle_plan(&pick_plan(2)).unwrap_err();
        assert_eq!(r.to_string(), "busy with plan 1");
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Rejected, State::Executing]);
        assert_eq!(
            (u[0].plan_id, u[0].reason.as_str()),
            (2, "busy with plan 1")
        );
        assert_eq!((u[1].plan_id, u[1].reason.as_str()), (1, ""));
        assert_eq!(s.status().plans_rejected, 1);
        s.handle_bad_plan_message("garbage");
        assert_eq!(
            states(&s.take_updates()),
            vec![State::Rejected, State::Executing]
        );
        assert!(s.robot().is_executing());
    }

    #[test]
    fn stop_halts_a_running_plan() {
        let mut s = service();
        s.handle_plan(&pick_plan(1)).unwrap();
        s.tick(0.5);
        s.take_updates();
        s.handle_stop("operator");
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Stopped]);
        assert_eq!(u[0].reason, "stop requested: operator");
        assert_eq!((u[0].plan_id, u[0].step_index), (1, 0));
        assert_eq!(s.robot().velocities(), &[0.0; 3]);
        let q = s.robot().positions().to_vec();
        s.tick(1.0);
        assert_eq!(s.robot().positions(), q.as_slice());
        assert_eq!(s.status().plans_completed, 0);
    }

    #[test]
    fn a_stop_latches_until_a_reset() {
        let mut s = service();
        s.handle_stop("operator");
        s.take_updates();
        let r = s.handle_plan(&pick_plan(2)).unwrap_err();
        assert_eq!(
            r.to_string(),
            "stopped (stop requested: operator): send a signed EXECUTOR_RESET to resume"
        );
        // The refusal is reported once; the status shows the stop again.
        assert_eq!(
            states(&s.take_updates()),
            vec![State::Rejected, State::Stopped]
        );
        s.handle_bad_plan_message("garbage");
        assert_eq!(
            states(&s.take_updates()),
            vec![State::Rejected, State::Stopped]
        );
        assert_eq!(s.status().reason, "stop requested: operator");
        assert_eq!(s.latched_stop(), Some("stop requested: operator"));
        s.handle_reset("operator checked the cell");
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Idle]);
        assert_eq!(u[0].reason, "reset: operator checked the cell");
        assert_eq!(s.latched_stop(), None);
        s.handle_plan(&pick_plan(3)).unwrap();
        assert_eq!(s.status().state, State::Executing);
        // A reset while a plan runs changes nothing.
        s.handle_reset("now");
        assert!(s.take_updates().iter().all(|u| u.state != State::Idle));
        assert!(s.robot().is_executing());
    }

    #[test]
    fn a_fault_holds_and_the_next_plan_may_run() {
        let mut s = service();
        s.handle_plan(&pick_plan(1)).unwrap();
        s.tick(0.5);
        let q = s.robot().positions().to_vec();
        s.take_updates();
        s.handle_fault("control loop stalled: 30 ms");
        let u = s.take_updates();
        assert_eq!(states(&u), vec![State::Fault]);
        assert_eq!(u[0].reason, "control loop stalled: 30 ms");
        s.tick(1.0);
        assert_eq!(s.robot().positions(), q.as_slice());
        assert_eq!(s.robot().mode(), crate::Mode::Fault);
        // Not latched: a plan from where the robot is runs.
        let back = plan(
            2,
            vec![motion(
                "back",
                traj(&["a"], &[0.0, 1.0], &[&[q[0]], &[0.0]]),
            )],
        );
        s.handle_plan(&back).unwrap();
        assert_eq!(s.status().state, State::Executing);
        // No plan runs: nothing to fault.
        s.tick(5.0);
        s.take_updates();
        s.handle_fault("late");
        assert!(s.take_updates().is_empty());
    }

    #[test]
    fn an_undecodable_stop_message_halts_too() {
        let mut s = service();
        s.handle_plan(&pick_plan(1)).unwrap();
        s.tick(0.5);
        s.take_updates();
        s.handle_bad_stop_message("wrong fingerprint");
        assert_eq!(s.status().state, State::Stopped);
        assert_eq!(s.status().bad_messages, 1);
        assert!(s.status().reason.contains("wrong fingerprint"));
        assert!(!s.robot().is_executing());
    }
}
