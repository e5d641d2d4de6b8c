//! The kinematic robot: joint positions and velocities, what each hand holds and whether it is
//! closed, and the plan it runs.
//!
//! [`KinematicRobot::advance`] moves time forward by `dt` along the plan's one continuous path
//! ([`crate::envelope::Path`]: the steps joined from where the robot was, each step's first
//! point replaced by where the path is), interpolated linearly between its knots (the velocity
//! is the slope of the segment); when a step's time is up the time left over runs the next
//! step, so a plan takes exactly the sum of its steps' durations whatever the tick, and the
//! robot never jumps at a step's seam. Close-hand and
//! open-hand steps move the fingers like trajectories and then mark the hand closed or open;
//! attach and detach steps take no time and change what the hand holds. Without a plan the
//! robot holds its position with zero velocity; [`KinematicRobot::stop`] halts it at once.

use crate::error::{Error, Result};
use crate::joint_space::JointSpace;
use std::sync::Arc;

use crate::envelope::Path;
use crate::plan_check::{self, CheckConfig, CheckedPlan, Rejection};
use plan::Kind;

/// What the robot is doing (the robot state's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No plan has run yet; holding the start pose.
    Idle,
    /// Running a plan.
    Executing,
    /// A plan finished; holding where it ended.
    Holding,
    /// Halted by a stop request; holding where it stopped.
    Stopped,
    /// A fault abandoned the plan; holding where it was.
    Fault,
}

/// Something that happened during [`KinematicRobot::advance`].
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A step began.
    StepStarted {
        /// Its index.
        index: usize,
    },
    /// A step ended.
    StepFinished {
        /// Its index.
        index: usize,
    },
    /// A hand was closed (after its finger motion).
    HandClosed {
        /// The hand's index.
        hand: usize,
    },
    /// A hand was opened (after its finger motion).
    HandOpened {
        /// The hand's index.
        hand: usize,
    },
    /// A hand now holds an object.
    Attached {
        /// The hand's index.
        hand: usize,
        /// The object.
        object: String,
    },
    /// A hand let go of an object.
    Detached {
        /// The hand's index.
        hand: usize,
        /// The object it held.
        object: String,
    },
    /// The plan's last step ended.
    PlanFinished {
        /// The plan's id.
        plan_id: i64,
    },
}

#[derive(Debug, Clone)]
struct Run {
    plan: Arc<CheckedPlan>,
    path: Arc<Path>,
    step: usize,
    /// Time on the path (s).
    t: f64,
    started: bool,
}

/// The robot's state and the plan it runs.
#[derive(Debug, Clone)]
pub struct KinematicRobot {
    space: JointSpace,
    q: Vec<f64>,
    qd: Vec<f64>,
    held: Vec<String>,
    closed: Vec<bool>,
    mode: Mode,
    run: Option<Run>,
}

impl KinematicRobot {
    /// A robot at configuration `q0` (one finite value per joint, within the limits), hands
    /// open and empty, idle.
    pub fn new(space: JointSpace, q0: Vec<f64>) -> Result<KinematicRobot> {
        let hands = space.hands().len();
        KinematicRobot::with_state(space, q0, vec![String::new(); hands], vec![false; hands])
    }

    /// A robot at configuration `q0` whose hands hold `held` and are closed as `closed` (in the
    /// joint space's hand order; e.g. as saved before a restart), idle.
    pub fn with_state(
        space: JointSpace,
        q0: Vec<f64>,
        held: Vec<String>,
        closed: Vec<bool>,
    ) -> Result<KinematicRobot> {
        space
            .check_config(&q0, 1e-9)
            .map_err(|e| Error::InvalidInput(format!("start configuration: {e}")))?;
        let hands = space.hands().len();
        if held.len() != hands || closed.len() != hands {
            return Err(Error::InvalidInput(format!(
                "{} held objects and {} hand states for the {hands} hands",
                held.len(),
                closed.len()
            )));
        }
        let n = space.dof();
        Ok(KinematicRobot {
            space,
            q: q0,
            qd: vec![0.0; n],
            held,
            closed,
            mode: Mode::Idle,
            run: None,
        })
    }

    /// The joints and hands.
    pub fn space(&self) -> &JointSpace {
        &self.space
    }

    /// Joint positions, in the joint space's order.
    pub fn positions(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities, in the same order.
    pub fn velocities(&self) -> &[f64] {
        &self.qd
    }

    /// What each hand holds ("" for nothing), in the joint space's hand order.
    pub fn held_objects(&self) -> &[String] {
        &self.held
    }

    /// Whether each hand is closed.
    pub fn hands_closed(&self) -> &[bool] {
        &self.closed
    }

    /// What the robot is doing.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The plan being run, if any.
    pub fn plan(&self) -> Option<&CheckedPlan> {
        self.run.as_ref().map(|r| r.plan.as_ref())
    }

    /// The running plan, its path and the time on it, if a plan runs.
    pub fn progress(&self) -> Option<(&Arc<CheckedPlan>, &Arc<Path>, f64)> {
        self.run.as_ref().map(|r| (&r.plan, &r.path, r.t))
    }

    /// The index of the running step, if a plan runs.
    pub fn step_index(&self) -> Option<usize> {
        self.run.as_ref().map(|r| r.step)
    }

    /// Whether a plan runs.
    pub fn is_executing(&self) -> bool {
        self.run.is_some()
    }

    /// Checks a prepared plan against the current state (start and held objects), and that no
    /// plan runs.
    pub fn check(
        &self,
        plan: &CheckedPlan,
        cfg: &CheckConfig,
    ) -> std::result::Result<(), Rejection> {
        if let Some(r) = &self.run {
            return Err(Rejection::Busy {
                plan_id: r.plan.plan_id(),
            });
        }
        plan_check::check_start(plan, &self.space, &self.q, &self.held, cfg)
    }

    /// Checks `plan` ([`KinematicRobot::check`]), joins it into its path from where the robot
    /// is ([`Path::build`]: the envelope's velocity, acceleration and duration rules) and
    /// starts it: the first [`advance`] runs its first step from time 0. No collision is
    /// checked here (there is no scene): the process starts plans with
    /// [`KinematicRobot::start_checked`], after [`crate::scene_check`].
    ///
    /// [`advance`]: KinematicRobot::advance
    pub fn start(
        &mut self,
        plan: CheckedPlan,
        cfg: &CheckConfig,
    ) -> std::result::Result<(), Rejection> {
        self.check(&plan, cfg)?;
        let path = Path::build(&plan, &self.q, &self.space, &cfg.envelope())
            .map_err(Rejection::Envelope)?;
        self.begin(plan, Arc::new(path));
        Ok(())
    }

    /// Starts `plan` along `path`, built and checked elsewhere (off the control thread) from
    /// `held` and the path's first configuration: refused unless no plan runs, the robot is
    /// exactly there and holds what it held then, and the plan passes
    /// [`KinematicRobot::check`].
    pub fn start_checked(
        &mut self,
        plan: CheckedPlan,
        path: Arc<Path>,
        held: &[String],
        cfg: &CheckConfig,
    ) -> std::result::Result<(), Rejection> {
        self.check(&plan, cfg)?;
        if path.positions().first().map(Vec::as_slice) != Some(&self.q[..]) || held != self.held {
            return Err(Rejection::StateChanged);
        }
        self.begin(plan, path);
        Ok(())
    }

    fn begin(&mut self, plan: CheckedPlan, path: Arc<Path>) {
        self.run = Some(Run {
            plan: Arc::new(plan),
            path,
            step: 0,
            t: 0.0,
            started: false,
        });
        self.mode = Mode::Executing;
    }

    /// Halts at once: the plan is dropped, velocities are zero, the robot holds where it is.
    /// Returns the id of the plan that was running and the index of its step, if one was.
    pub fn stop(&mut self) -> Option<(i64, usize)> {
        self.halt(Mode::Stopped)
    }

    /// Like [`KinematicRobot::stop`], for a fault: the robot holds where it is, in
    /// [`Mode::Fault`].
    pub fn fault(&mut self) -> Option<(i64, usize)> {
        self.halt(Mode::Fault)
    }

    /// Leaves [`Mode::Stopped`] or [`Mode::Fault`] for [`Mode::Holding`] (after a reset);
    /// nothing else changes.
    pub fn clear_halt(&mut self) {
        if matches!(self.mode, Mode::Stopped | Mode::Fault) {
            self.mode = Mode::Holding;
        }
    }

    fn halt(&mut self, mode: Mode) -> Option<(i64, usize)> {
        self.qd.fill(0.0);
        self.mode = mode;
        self.run.take().map(|r| (r.plan.plan_id(), r.step))
    }

    /// Moves time forward by `dt` seconds (NaN or negative counts as 0) along the running
    /// plan's path and says what happened.
    pub fn advance(&mut self, dt: f64) -> Vec<Event> {
        let mut events = Vec::new();
        self.qd.fill(0.0);
        let dt = if dt.is_finite() && dt > 0.0 { dt } else { 0.0 };
        let KinematicRobot {
            q,
            qd,
            held,
            closed,
            mode,
            run,
            ..
        } = self;
        let Some(r) = run.as_mut() else {
            return events;
        };
        r.t += dt;
        r.path.at(r.t, q, qd);
        loop {
            let (Some(step), Some(span)) = (r.plan.steps().get(r.step), r.path.spans().get(r.step))
            else {
                events.push(Event::PlanFinished {
                    plan_id: r.plan.plan_id(),
                });
                q.copy_from_slice(r.path.end());
                qd.fill(0.0);
                *run = None;
                *mode = Mode::Holding;
                break;
            };
            if !r.started {
                r.started = true;
                events.push(Event::StepStarted { index: r.step });
            }
            if span.end > r.t {
                break;
            }
            if let Some(h) = step.hand() {
                match step.kind() {
                    Kind::CloseHand => {
                        closed[h] = true;
                        events.push(Event::HandClosed { hand: h });
                    }
                    Kind::OpenHand => {
                        closed[h] = false;
                        events.push(Event::HandOpened { hand: h });
                    }
                    Kind::Attach => {
                        held[h] = step.object().to_string();
                        events.push(Event::Attached {
                            hand: h,
                            object: step.object().to_string(),
                        });
                    }
                    Kind::Detach => {
                        let object = std::mem::take(&mut held[h]);
                        events.push(Event::Detached { hand: h, object });
                    }
                    Kind::Move => {}
                }
            }
            events.push(Event::StepFinished { index: r.step });
            r.step += 1;
            r.started = false;
        }
        events
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::*;
    use plan::Plan;

    fn robot() -> KinematicRobot {
        KinematicRobot::new(space(), vec![0.0; 3]).unwrap()
    }

    fn prepared(p: &Plan) -> CheckedPlan {
        plan_check::prepare(p, &space(), &CheckConfig::default()).unwrap()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn start_configuration_is_checked() {
        assert!(KinematicRobot::new(space(), vec![0.0; 2]).is_err());
        assert!(KinematicRobot::new(space(), vec![0.0, 3.0, 0.0]).is_err());
        assert!(KinematicRobot::new(space(), vec![f64::NAN, 0.0, 0.0]).is_err());
    }

    #[test]
    fn holds_its_position_without_a_plan() {
        let mut r = KinematicRobot::new(space(), vec![0.3, -1.0, 0.2]).unwrap();
        for _ in 0..100 {
            assert!(r.advance(0.002).is_empty());
        }
        assert_eq!(r.positions(), &[0.3, -1.0, 0.2]);
        assert_eq!(r.velocities(), &[0.0; 3]);
        assert_eq!(r.mode(), Mode::Idle);
    }

    #[test]
    fn trajectories_are_interpolated_linearly() {
        let mut r = robot();
        let p = plan(
            1,
            vec![motion(
                "m",
                traj(
                    &["a", "b"],
                    &[0.0, 1.0, 3.0],
                    &[&[0.0, 0.0], &[0.5, 1.0], &[0.0, 1.0]],
                ),
            )],
        );
        r.start(prepared(&p), &CheckConfig::default()).unwrap();
        assert_eq!(r.mode(), Mode::Executing);
        r.advance(0.5);
        assert!(close(r.positions()[0], 0.25) && close(r.positions()[1], 0.5));
        assert!(close(r.velocities()[0], 0.5) && close(r.velocities()[1], 1.0));
        assert_eq!(r.positions()[2], 0.0);
        r.advance(1.5); // t = 2: midway through the second segment
        assert!(close(r.positions()[0], 0.25) && close(r.positions()[1], 1.0));
        assert!(close(r.velocities()[0], -0.25) && close(r.velocities()[1], 0.0));
        let events = r.advance(1.0); // t = 3: the end
        assert_eq!(r.positions(), &[0.0, 1.0, 0.0]);
        assert_eq!(r.velocities(), &[0.0; 3]);
        assert_eq!(
            events,
            vec![
                Event::StepFinished { index: 0 },
                Event::PlanFinished { plan_id: 1 }
            ]
        );
        assert_eq!(r.mode(), Mode::Holding);
        assert!(!r.is_executing());
    }

    #[test]
    fn steps_run_in_order_with_hands_and_objects() {
        let mut r = robot();
        r.start(prepared(&pick_plan(7)), &CheckConfig::default())
            .unwrap();
        let mut events = Vec::new();
        // 0.5 s: reaching.
        events.extend(r.advance(0.5));
        assert!(close(r.positions()[0], 0.25));
        assert_eq!(r.step_index(), Some(0));
        // 2.0 s: closing, f halfway.
        events.extend(r.advance(1.5));
        assert_eq!(r.step_index(), Some(1));
        assert!(close(r.positions()[2], 0.5) && close(r.velocities()[2], 0.5));
        assert_eq!(r.hands_closed(), &[false, false]);
        // 3.5 s: closed, cup attached, going back (a from 0.5 to 0 in 1 s: 0.25).
        events.extend(r.advance(1.5));
        assert_eq!(r.step_index(), Some(3));
        assert_eq!(r.hands_closed(), &[true, false]);
        assert_eq!(r.held_objects(), &["cup".to_string(), String::new()]);
        assert!(close(r.positions()[0], 0.25) && close(r.velocities()[0], -0.5));
        // 10 s: all done.
        events.extend(r.advance(6.5));
        assert_eq!(r.positions(), &[0.0, 0.0, 0.0]);
        assert_eq!(r.hands_closed(), &[false, false]);
        assert_eq!(r.held_objects(), &[String::new(), String::new()]);
        let order: Vec<Event> = events
            .into_iter()
            .filter(|e| !matches!(e, Event::StepFinished { .. }))
            .collect();
        assert_eq!(
            order,
            vec![
                Event::StepStarted { index: 0 },
                Event::StepStarted { index: 1 },
                Event::HandClosed { hand: 0 },
                Event::StepStarted { index: 2 },
                Event::Attached {
                    hand: 0,
                    object: "cup".into()
                },
                Event::StepStarted { index: 3 },
                Event::StepStarted { index: 4 },
                Event::HandOpened { hand: 0 },
                Event::StepStarted { index: 5 },
                Event::Detached {
                    hand: 0,
                    object: "cup".into()
                },
                Event::PlanFinished { plan_id: 7 },
            ]
        );
    }

    #[test]
    fn time_left_over_at_a_step_end_runs_the_next_step() {
        let mut r = robot();
        let p = plan(
            1,
            vec![
                motion("one", traj(&["a"], &[0.0, 1.0], &[&[0.0], &[0.5]])),
                motion("two", traj(&["b"], &[0.0, 1.0], &[&[0.0], &[1.0]])),
            ],
        );
        r.start(prepared(&p), &CheckConfig::default()).unwrap();
        r.advance(1.5);
        assert_eq!(r.step_index(), Some(1));
        assert!(close(r.positions()[0], 0.5) && close(r.positions()[1], 0.5));
        // Many small ticks add up to the plan's duration.
        let mut r = robot();
        r.start(prepared(&p), &CheckConfig::default()).unwrap();
        let mut ticks = 0;
        while r.is_executing() {
            r.advance(0.002);
            ticks += 1;
        }
        assert!((999..=1001).contains(&ticks), "{ticks}");
        assert_eq!(r.positions(), &[0.5, 1.0, 0.0]);
    }

    #[test]
    fn stop_halts_at_once_and_the_next_plan_starts_from_there() {
        let mut r = robot();
        r.start(prepared(&pick_plan(3)), &CheckConfig::default())
            .unwrap();
        r.advance(0.5);
        let q = r.positions().to_vec();
        assert!(r.velocities()[0] > 0.0);
        assert_eq!(r.stop(), Some((3, 0)));
        assert_eq!(r.velocities(), &[0.0; 3]);
        assert_eq!(r.positions(), q.as_slice());
        assert_eq!(r.mode(), Mode::Stopped);
        for _ in 0..10 {
            assert!(r.advance(0.1).is_empty());
        }
        assert_eq!(r.positions(), q.as_slice());
        // The same plan no longer starts where the robot is; one from here does.
        let again = prepared(&pick_plan(4));
        assert!(matches!(
            r.start(again, &CheckConfig::default()),
            Err(Rejection::Start(plan::StartProblem::Mismatch { .. }))
        ));
        let from_here = plan(
            5,
            vec![motion(
                "back",
                traj(&["a"], &[0.0, 1.0], &[&[0.25], &[0.0]]),
            )],
        );
        r.start(prepared(&from_here), &CheckConfig::default())
            .unwrap();
        assert_eq!(r.mode(), Mode::Executing);
        r.advance(2.0);
        assert_eq!(r.positions()[0], 0.0);
    }

    #[test]
    fn a_second_plan_while_one_runs_is_refused() {
        let mut r = robot();
        r.start(prepared(&pick_plan(1)), &CheckConfig::default())
            .unwrap();
        r.advance(0.1);
        let e = r
            .start(prepared(&pick_plan(2)), &CheckConfig::default())
            .unwrap_err();
        assert_eq!(e, Rejection::Busy { plan_id: 1 });
        assert_eq!(e.to_string(), "busy with plan 1");
        assert_eq!(r.plan().map(|p| p.plan_id()), Some(1));
    }

    #[test]
    fn bad_time_steps_do_not_move_the_robot() {
        let mut r = robot();
        r.start(prepared(&pick_plan(1)), &CheckConfig::default())
            .unwrap();
        r.advance(f64::NAN);
        r.advance(-1.0);
        assert_eq!(r.positions(), &[0.0; 3]);
        assert_eq!(r.step_index(), Some(0));
    }
}
