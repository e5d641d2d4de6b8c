//! Whether a plan may run, and if not, why.
//!
//! A plan is checked in two parts:
//! - [`prepare`] checks what does not depend on the robot's state: at least one step, known
//!   hands, an object to attach, and each step's motion by the plan crate's trajectory check
//!   ([`plan::check_motion`]: known joints, none named twice, one value per joint at every
//!   point, every number finite, times starting at 0 and strictly increasing, positions within
//!   the joint limits and the speed between consecutive points within the velocity limits, with
//!   the executor's tolerances, [`plan::Tolerances::EXECUTOR`]). It resolves names to indices
//!   and gives a [`CheckedPlan`].
//! - [`check_start`] checks the plan against the robot's state: the first point of each motion
//!   step within [`CheckConfig::start_tolerance`] of where the robot is (for its first motion
//!   of a joint: the current state; for later ones: where the earlier steps leave the joint;
//!   [`plan::StartCheck`]), and attach/detach steps consistent with what the hands hold (a hand
//!   holding one object cannot attach another; a detach must name the object the hand holds,
//!   or no object).
//!
//! Every refusal is a [`Rejection`], whose `Display` is the reason sent back to the planner.
//! Step kinds are typed in [`plan::Action`]: a message step of an unknown kind never becomes a
//! plan; the process refuses it where it reads the message ([`reject_unreadable`]).

use plan::{Action, Kind, Plan, StartCheck, StartProblem, Step, Tolerances, Trajectory};
pub use plan::{StepRef, TrajectoryProblem};

use crate::envelope::{EnvelopeConfig, EnvelopeError};
use crate::error::{Error, Result};
use crate::joint_space::JointSpace;

/// Tolerances of the checks (the settings of `executor serve`); the others are
/// [`Tolerances::EXECUTOR`]'s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckConfig {
    /// Largest distance (rad or m), per joint, between a motion step's first point and where
    /// the robot is (or where the previous steps leave it). Default 0.01.
    pub start_tolerance: f64,
    /// Allowed excess over a joint's velocity limit, relative (0.01: 1 % above). Default 0.01.
    pub velocity_tolerance: f64,
    /// Allowed excess over a joint's position limits (rad or m). Default 1e-6.
    pub position_tolerance: f64,
    /// The longest plan accepted (s). Default 300.
    pub max_plan_duration: f64,
}

impl Default for CheckConfig {
    fn default() -> Self {
        let t = Tolerances::EXECUTOR;
        CheckConfig {
            start_tolerance: t.start,
            velocity_tolerance: t.velocity,
            position_tolerance: t.position,
            max_plan_duration: EnvelopeConfig::default().max_duration,
        }
    }
}

impl CheckConfig {
    /// The tolerances of the plan crate's check: these, and [`Tolerances::EXECUTOR`]'s for the
    /// rest (absolute velocity excess 1e-9, first time within 1e-9 of 0).
    pub fn tolerances(&self) -> Tolerances {
        Tolerances {
            position: self.position_tolerance,
            velocity: self.velocity_tolerance,
            start: self.start_tolerance,
            ..Tolerances::EXECUTOR
        }
    }

    /// The settings of the plan's envelope ([`crate::envelope`]): the same start and
    /// relative velocity tolerances (also used for accelerations), and the longest plan.
    pub fn envelope(&self) -> EnvelopeConfig {
        EnvelopeConfig {
            start_tolerance: self.start_tolerance,
            relative_tolerance: self.velocity_tolerance,
            max_duration: self.max_plan_duration,
        }
    }

    /// Checks that every tolerance is finite and not negative, and the longest plan positive.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidInput`] naming the first that is not.
    pub fn validate(&self) -> Result<()> {
        self.tolerances()
            .validate()
            .map_err(|e| Error::InvalidInput(e.to_string()))?;
        if self.max_plan_duration.is_nan() || self.max_plan_duration <= 0.0 {
            return Err(Error::InvalidInput(format!(
                "the longest plan must be a positive number of seconds, got {}",
                self.max_plan_duration
            )));
        }
        Ok(())
    }
}

/// Why a plan is refused. `Display` gives the reason as reported on the status channel.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The plan has no steps.
    NoSteps,
    /// A message step's kind code is none of the known kinds (refused where the message is
    /// read: such a step is no [`plan::Step`]).
    UnknownStepKind {
        /// The step.
        step: StepRef,
        /// Its code.
        code: i8,
    },
    /// A step's motion fails the trajectory check.
    Trajectory {
        /// The step.
        step: StepRef,
        /// What is wrong with its trajectory.
        problem: TrajectoryProblem,
    },
    /// A hand the robot does not have.
    UnknownHand {
        /// The step.
        step: StepRef,
        /// The name given.
        hand: String,
        /// The robot's hands, comma-separated.
        known: String,
    },
    /// An attach step without an object.
    NoObject {
        /// The step.
        step: StepRef,
    },
    /// An attach to a hand that holds another object.
    HandHoldsOther {
        /// The step.
        step: StepRef,
        /// The hand.
        hand: String,
        /// What it holds.
        held: String,
        /// What the step attaches.
        object: String,
    },
    /// A detach of an object the hand does not hold.
    NotHeld {
        /// The step.
        step: StepRef,
        /// The hand.
        hand: String,
        /// What the step detaches ("" for whatever it holds).
        object: String,
        /// What the hand holds ("" for nothing).
        held: String,
    },
    /// A motion does not start where the robot is, or where an earlier step leaves it.
    Start(StartProblem),
    /// Another plan is being executed.
    Busy {
        /// The plan being executed.
        plan_id: i64,
    },
    /// The plan's path breaks a rule of the envelope: start, velocity, acceleration,
    /// duration, collision or attach ([`crate::envelope`], [`crate::scene_check`]).
    Envelope(EnvelopeError),
    /// No scene frame recent enough to check the plan's collisions against.
    NoFreshScene {
        /// The age of the last frame (s), `None` when none was received.
        age: Option<f64>,
        /// The largest age accepted (s).
        limit: f64,
    },
    /// The executor is stopped (a stop request latched) until a signed reset.
    Stopped {
        /// The stop's reason.
        reason: String,
    },
    /// The robot moved, or its hands changed, between the plan's check and its start.
    StateChanged,
    /// More plans arrived than the executor checks at once: refused unchecked.
    Overloaded,
    /// The plan arrived before the last reset: it was sent to a stopped robot.
    BeforeReset,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use Rejection::*;
        match self {
            NoSteps => write!(f, "plan has no steps"),
            UnknownStepKind { step, code } => write!(
                f,
                "{step}: unknown step kind {code} (0 trajectory, 1 close hand, 2 open hand, 3 attach, 4 detach)"
            ),
            Trajectory { step, problem } => write!(f, "{step}: {problem}"),
            UnknownHand { step, hand, known } => {
                write!(f, "{step}: unknown hand '{hand}' (hands: {known})")
            }
            NoObject { step } => write!(f, "{step}: attach names no object"),
            HandHoldsOther {
                step,
                hand,
                held,
                object,
            } => write!(
                f,
                "{step}: hand {hand} already holds '{held}', cannot attach '{object}'"
            ),
            NotHeld {
                step,
                hand,
                object,
                held,
            } => {
                let holds = if held.is_empty() {
                    "nothing".to_string()
                } else {
                    format!("'{held}'")
                };
                if object.is_empty() {
                    write!(f, "{step}: cannot detach, hand {hand} holds nothing")
                } else {
                    write!(
                        f,
                        "{step}: cannot detach '{object}', hand {hand} holds {holds}"
                    )
                }
            }
            Start(problem) => write!(f, "{problem}"),
            Busy { plan_id } => write!(f, "busy with plan {plan_id}"),
            Envelope(e) => write!(f, "{e}"),
            NoFreshScene { age: None, limit } => write!(
                f,
                "no fresh scene: no MOCAP_SCENE received (plans are checked against a scene at most {limit} s old)"
            ),
            NoFreshScene {
                age: Some(age),
                limit,
            } => write!(
                f,
                "no fresh scene: the last MOCAP_SCENE is {age:.1} s old (limit {limit} s)"
            ),
            Stopped { reason } => write!(
                f,
                "stopped ({reason}): send a signed EXECUTOR_RESET to resume"
            ),
            StateChanged => write!(
                f,
                "the robot's state changed while the plan was checked; plan again from the new state"
            ),
            Overloaded => write!(
                f,
                "too many plans at once: refused unchecked; send one plan at a time"
            ),
            BeforeReset => write!(
                f,
                "the plan arrived before the last reset, while the robot was stopped; send it again"
            ),
        }
    }
}

/// The ids of a plan and its size, for reports about it whether or not it is accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlanIds {
    /// The plan's id.
    pub plan_id: i64,
    /// Its task's id.
    pub task_id: i64,
    /// Its number of steps.
    pub num_steps: usize,
}

impl PlanIds {
    /// The ids of `plan`.
    pub fn of(plan: &Plan) -> PlanIds {
        PlanIds {
            plan_id: plan.plan_id,
            task_id: plan.task_id,
            num_steps: plan.steps.len(),
        }
    }
}

/// A step that passed [`prepare`]: joints and hand resolved to indices.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedStep {
    kind: Kind,
    label: String,
    /// Empty for attach and detach.
    trajectory: Trajectory,
    joints: Vec<usize>,
    hand: Option<usize>,
    object: String,
}

impl CheckedStep {
    /// Its kind.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// Its label.
    pub fn label(&self) -> &str {
        &self.label
    }

    /// Its trajectory (empty for attach and detach).
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// Indices of the joints its trajectory moves (empty for attach and detach).
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// The trajectory's times (s from the step's start).
    pub fn times(&self) -> &[f64] {
        &self.trajectory.times
    }

    /// The trajectory's points, values in [`CheckedStep::joints`] order.
    pub fn positions(&self) -> &[Vec<f64>] {
        &self.trajectory.positions
    }

    /// The hand's index, for close, open, attach and detach.
    pub fn hand(&self) -> Option<usize> {
        self.hand
    }

    /// The object attached or detached ("" for none, and for the motions).
    pub fn object(&self) -> &str {
        &self.object
    }

    /// How long the step takes (s): its last time, 0 for attach, detach and empty
    /// trajectories.
    pub fn duration(&self) -> f64 {
        self.trajectory.duration()
    }
}

/// A plan that passed [`prepare`]. Only [`check_start`] remains before it may run.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedPlan {
    ids: PlanIds,
    steps: Vec<CheckedStep>,
}

impl CheckedPlan {
    /// The plan's ids.
    pub fn ids(&self) -> PlanIds {
        self.ids
    }

    /// The plan's id.
    pub fn plan_id(&self) -> i64 {
        self.ids.plan_id
    }

    /// Its task's id.
    pub fn task_id(&self) -> i64 {
        self.ids.task_id
    }

    /// Its steps.
    pub fn steps(&self) -> &[CheckedStep] {
        &self.steps
    }

    /// The total duration of its motions (s).
    pub fn duration(&self) -> f64 {
        self.steps.iter().map(CheckedStep::duration).sum()
    }

    fn step_ref(&self, index: usize) -> StepRef {
        StepRef {
            index,
            label: self.steps[index].label.clone(),
        }
    }
}

/// The checks of a plan that do not depend on the robot's state (see the module's
/// documentation); on success the plan with names resolved.
///
/// # Errors
///
/// The first problem found, step by step in order (hand, object, then motion of each step).
pub fn prepare(
    plan: &Plan,
    space: &JointSpace,
    cfg: &CheckConfig,
) -> std::result::Result<CheckedPlan, Rejection> {
    if plan.steps.is_empty() {
        return Err(Rejection::NoSteps);
    }
    Ok(CheckedPlan {
        ids: PlanIds::of(plan),
        steps: prepare_steps(&plan.steps, space, &cfg.tolerances())?,
    })
}

/// The reason to refuse a plan message whose step `before.len()` could not be read into a
/// [`plan::Step`] (`at`, e.g. [`Rejection::UnknownStepKind`]): the first problem of the steps
/// before it, as [`prepare`] finds them, else `at`. A message is so refused for its first
/// faulty step, as when every step was read and checked in one pass.
pub fn reject_unreadable(
    before: &[Step],
    at: Rejection,
    space: &JointSpace,
    cfg: &CheckConfig,
) -> Rejection {
    match prepare_steps(before, space, &cfg.tolerances()) {
        Err(r) => r,
        Ok(_) => at,
    }
}

fn prepare_steps(
    steps: &[Step],
    space: &JointSpace,
    tol: &Tolerances,
) -> std::result::Result<Vec<CheckedStep>, Rejection> {
    steps
        .iter()
        .enumerate()
        .map(|(index, s)| prepare_step(index, s, space, tol))
        .collect()
}

fn prepare_step(
    index: usize,
    s: &Step,
    space: &JointSpace,
    tol: &Tolerances,
) -> std::result::Result<CheckedStep, Rejection> {
    let hand = match s.action.hand() {
        Some(name) => Some(space.hand(name).ok_or_else(|| Rejection::UnknownHand {
            step: s.reference(index),
            hand: name.to_string(),
            known: space.hands().join(", "),
        })?),
        None => None,
    };
    if let Action::Attach { object, .. } = &s.action {
        if object.is_empty() {
            return Err(Rejection::NoObject {
                step: s.reference(index),
            });
        }
    }
    let joints =
        plan::check_motion(&s.action, space, tol).map_err(|problem| Rejection::Trajectory {
            step: s.reference(index),
            problem,
        })?;
    Ok(CheckedStep {
        kind: s.kind(),
        label: s.label.clone(),
        trajectory: s.action.trajectory().cloned().unwrap_or_default(),
        joints,
        hand,
        object: s.action.object().unwrap_or_default().to_string(),
    })
}

/// The checks of a prepared plan against the robot's state: joint positions `q` (in the joint
/// space's order) and the object each hand holds (see the module's documentation).
///
/// # Errors
///
/// The first problem found, step by step in order.
pub fn check_start(
    plan: &CheckedPlan,
    space: &JointSpace,
    q: &[f64],
    held: &[String],
    cfg: &CheckConfig,
) -> std::result::Result<(), Rejection> {
    let mut start = StartCheck::new(q, cfg.start_tolerance);
    let mut held = held.to_vec();
    for (i, s) in plan.steps.iter().enumerate() {
        match s.kind {
            Kind::Move | Kind::CloseHand | Kind::OpenHand => {
                start
                    .follow(&plan.step_ref(i), &s.trajectory, &s.joints)
                    .map_err(Rejection::Start)?;
            }
            Kind::Attach | Kind::Detach => {
                let Some(h) = s.hand else { continue };
                let (Some(slot), Some(hand)) = (held.get_mut(h), space.hands().get(h)) else {
                    continue;
                };
                let hand = hand.clone();
                if s.kind == Kind::Attach {
                    if !slot.is_empty() && *slot != s.object {
                        return Err(Rejection::HandHoldsOther {
                            step: plan.step_ref(i),
                            hand,
                            held: slot.clone(),
                            object: s.object.clone(),
                        });
                    }
                    *slot = s.object.clone();
                } else {
                    if slot.is_empty() || (!s.object.is_empty() && *slot != s.object) {
                        return Err(Rejection::NotHeld {
                            step: plan.step_ref(i),
                            hand,
                            object: s.object.clone(),
                            held: slot.clone(),
                        });
                    }
                    slot.clear();
                }
            }
        }
    }
    Ok(())
}

/// Both checks: [`prepare`] then [`check_start`].
///
/// # Errors
///
/// The first problem found by [`prepare`], else by [`check_start`].
pub fn check(
    plan: &Plan,
    space: &JointSpace,
    q: &[f64],
    held: &[String],
    cfg: &CheckConfig,
) -> std::result::Result<CheckedPlan, Rejection> {
    let checked = prepare(plan, space, cfg)?;
    check_start(&checked, space, q, held, cfg)?;
    Ok(checked)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::*;
    use plan::Trajectory;
    use TrajectoryProblem as P;

    const Q0: [f64; 3] = [0.0, 0.0, 0.0];

    fn empty() -> Vec<String> {
        vec![String::new(), String::new()]
    }

    fn reject(plan: &Plan) -> Rejection {
        check(plan, &space(), &Q0, &empty(), &CheckConfig::default()).unwrap_err()
    }

    fn one(t: Trajectory) -> Plan {
        plan(1, vec![motion("m", t)])
    }

    #[test]
    fn a_valid_plan_is_accepted_with_names_resolved() {
        let p = check(
            &pick_plan(1),
            &space(),
            &Q0,
            &empty(),
            &CheckConfig::default(),
        )
        .unwrap();
        assert_eq!(p.steps().len(), 6);
        assert_eq!(p.steps()[0].joints(), &[0]);
        assert_eq!(p.steps()[1].joints(), &[2]);
        assert_eq!(p.steps()[1].hand(), Some(0));
        assert_eq!(p.steps()[2].object(), "cup");
        assert!((p.duration() - 6.0).abs() < 1e-12);
        assert_eq!(p.ids().num_steps, 6);
    }

    #[test]
    fn empty_plan_and_unknown_step_kind() {
        assert_eq!(reject(&plan(1, vec![])), Rejection::NoSteps);
        // A step of an unknown kind is no plan step: the process refuses it where it reads the
        // message (messages.rs, whose tests send step 2 of this plan with kind 9). The reason
        // is the first faulty step's, so a fault before it comes first.
        let p = pick_plan(1);
        let r = reject_unreadable(
            &p.steps[..2],
            Rejection::UnknownStepKind {
                step: p.steps[2].reference(2),
                code: 9,
            },
            &space(),
            &CheckConfig::default(),
        );
        assert!(matches!(r, Rejection::UnknownStepKind { code: 9, ref step } if step.index == 2));
        assert!(
            r.to_string()
                .starts_with("step 2 (attach): unknown step kind 9"),
            "{r}"
        );
        let mut before = p.steps[..2].to_vec();
        *hand_mut(&mut before[1]) = "right_hand".into();
        let r = reject_unreadable(&before, r, &space(), &CheckConfig::default());
        assert!(matches!(r, Rejection::UnknownHand { ref step, .. } if step.index == 1));
    }

    #[test]
    fn trajectory_shape_errors() {
        assert!(matches!(
            reject(&one(traj(&["a"], &[], &[]))),
            Rejection::Trajectory {
                problem: P::NoPoints,
                ..
            }
        ));
        assert!(matches!(
            reject(&one(traj(&["a"], &[0.0, 1.0], &[&[0.0]]))),
            Rejection::Trajectory {
                problem: P::PointCount {
                    times: 2,
                    points: 1,
                },
                ..
            }
        ));
        assert!(matches!(
            reject(&one(traj(&["a", "b"], &[0.0], &[&[0.0]]))),
            Rejection::Trajectory {
                problem: P::PointLength {
                    point: 0,
                    values: 1,
                    joints: 2,
                },
                ..
            }
        ));
        let r = reject(&one(traj(&["a", "a"], &[0.0], &[&[0.0, 0.0]])));
        assert_eq!(
            r.to_string(),
            "step 0 (m): joint 'a' named twice in the trajectory"
        );
    }

    #[test]
    fn unknown_joint_is_named() {
        let r = reject(&one(traj(&["a", "elbow"], &[0.0], &[&[0.0, 0.0]])));
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::UnknownJoint { ref joint, .. }, .. } if joint == "elbow")
        );
        assert_eq!(
            r.to_string(),
            "step 0 (m): unknown joint 'elbow' (not an actuated joint of toy)"
        );
    }

    #[test]
    fn nan_and_infinity_anywhere_are_rejected() {
        let r = reject(&one(traj(&["a"], &[0.0, f64::NAN], &[&[0.0], &[0.1]])));
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::NotFinite { ref what, .. }, .. } if what == "the time of point 1")
        );
        let r = reject(&one(traj(
            &["a", "b"],
            &[0.0, 1.0],
            &[&[0.0, 0.0], &[0.1, f64::INFINITY]],
        )));
        assert!(r.to_string().contains("joint b at point 1 is inf"), "{r}");
        let r = reject(&one(traj(&["a"], &[0.0], &[&[f64::NAN]])));
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::NotFinite { value, .. }, .. } if value.is_nan())
        );
    }

    #[test]
    fn times_must_start_at_zero_and_increase_strictly() {
        let r = reject(&one(traj(&["a"], &[0.5, 1.0], &[&[0.0], &[0.1]])));
        assert_eq!(
            r,
            Rejection::Trajectory {
                step: StepRef {
                    index: 0,
                    label: "m".into()
                },
                problem: P::FirstTimeNotZero { time: 0.5 }
            }
        );
        let r = reject(&one(traj(
            &["a"],
            &[0.0, 1.0, 1.0],
            &[&[0.0], &[0.1], &[0.2]],
        )));
        assert!(
            matches!(
                r,
                Rejection::Trajectory {
                    problem: P::TimesNotIncreasing { point: 2, .. },
                    ..
                }
            ),
            "{r}"
        );
        let r = reject(&one(traj(
            &["a"],
            &[0.0, 1.0, 0.5],
            &[&[0.0], &[0.1], &[0.2]],
        )));
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::TimesNotIncreasing { point: 2, time, previous }, .. } if time == 0.5 && previous == 1.0)
        );
    }

    #[test]
    fn positions_outside_the_limits_name_the_joint() {
        let r = reject(&one(traj(
            &["b"],
            &[0.0, 2.0, 4.0],
            &[&[0.0], &[2.0], &[2.5]],
        )));
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::OutOfLimits { ref joint, point: 2, value, .. }, .. } if joint == "b" && value == 2.5)
        );
        assert_eq!(
            r.to_string(),
            "step 0 (m): joint b at point 2 is 2.5000, outside its limits [-2.0000, 2.0000]"
        );
        // On the limit (and within the position tolerance) is fine.
        assert!(check(
            &one(traj(&["b"], &[0.0, 1.0], &[&[0.0], &[2.0 + 5e-7]])),
            &space(),
            &Q0,
            &empty(),
            &CheckConfig::default()
        )
        .is_ok());
    }

    #[test]
    fn speed_between_points_is_checked_with_a_small_tolerance() {
        // b's limit is 2 /s: 1.0 in 0.5 s is on the limit, 1 % above passes, 2 % above fails.
        let at = |d: f64| one(traj(&["b"], &[0.0, 0.5], &[&[0.0], &[d]]));
        let cfg = CheckConfig::default();
        assert!(check(&at(1.0), &space(), &Q0, &empty(), &cfg).is_ok());
        assert!(check(&at(1.0099), &space(), &Q0, &empty(), &cfg).is_ok());
        let r = check(&at(1.02), &space(), &Q0, &empty(), &cfg).unwrap_err();
        assert!(
            matches!(r, Rejection::Trajectory { problem: P::TooFast { ref joint, point: 0, speed, limit }, .. } if joint == "b" && (speed - 2.04).abs() < 1e-9 && limit == 2.0),
            "{r}"
        );
        assert!(r.to_string().contains("between points 0 and 1"), "{r}");
        // Moving backwards counts the same.
        assert!(check(&at(-1.02), &space(), &Q0, &empty(), &cfg).is_err());
    }

    #[test]
    fn hands_and_objects() {
        let mut p = pick_plan(1);
        *hand_mut(&mut p.steps[1]) = "right_hand".into();
        let r = reject(&p);
        assert_eq!(
            r.to_string(),
            "step 1 (close hand): unknown hand 'right_hand' (hands: right, left)"
        );
        let mut p = pick_plan(1);
        object_mut(&mut p.steps[2]).clear();
        assert!(matches!(reject(&p), Rejection::NoObject { .. }));
        // Attach to a hand holding something else; detach what it does not hold.
        let held = vec!["plate".to_string(), String::new()];
        let r = check(&pick_plan(1), &space(), &Q0, &held, &CheckConfig::default()).unwrap_err();
        assert!(
            matches!(r, Rejection::HandHoldsOther { ref held, ref object, .. } if held == "plate" && object == "cup")
        );
        let mut p = pick_plan(1);
        *object_mut(&mut p.steps[5]) = "bowl".into();
        let r = reject(&p);
        assert_eq!(
            r.to_string(),
            "step 5 (detach): cannot detach 'bowl', hand right holds 'cup'"
        );
        let detach_only = plan(2, vec![detach("left", "")]);
        assert!(matches!(reject(&detach_only), Rejection::NotHeld { .. }));
        // Detaching with no object named lets go of whatever the hand holds.
        let held = vec![String::new(), "cup".to_string()];
        assert!(check(&detach_only, &space(), &Q0, &held, &CheckConfig::default()).is_ok());
    }

    #[test]
    fn the_plan_must_start_at_the_current_state() {
        let q = [0.2, 0.0, 0.0];
        let cfg = CheckConfig::default();
        let r = check(&pick_plan(1), &space(), &q, &empty(), &cfg).unwrap_err();
        assert!(
            matches!(r, Rejection::Start(StartProblem::Mismatch { ref joint, value, current, .. }) if joint == "a" && value == 0.0 && current == 0.2)
        );
        assert!(
            r.to_string()
                .starts_with("plan does not start at the current state"),
            "{r}"
        );
        // Within the tolerance (0.01) is fine; a wider tolerance is configurable.
        assert!(check(&pick_plan(1), &space(), &[0.009, 0.0, 0.0], &empty(), &cfg).is_ok());
        let wide = CheckConfig {
            start_tolerance: 0.3,
            ..cfg
        };
        assert!(check(&pick_plan(1), &space(), &q, &empty(), &wide).is_ok());
        // A joint first moved by a later step is checked against the current state too.
        let q = [0.0, 0.0, 0.5];
        let r = check(&pick_plan(1), &space(), &q, &empty(), &cfg).unwrap_err();
        assert!(
            matches!(r, Rejection::Start(StartProblem::Mismatch { ref joint, ref step, .. }) if joint == "f" && step.index == 1)
        );
    }

    #[test]
    fn later_steps_start_where_the_earlier_ones_end() {
        let mut p = pick_plan(1);
        trajectory_mut(&mut p.steps[3]).positions[0] = vec![0.45];
        let r = reject(&p);
        assert!(matches!(
            r,
            Rejection::Start(StartProblem::Discontinuity { ref joint, ref previous_step, previous, .. })
                if joint == "a" && previous_step.index == 0 && previous == 0.5
        ));
        assert_eq!(
            r.to_string(),
            "step 3 (back) does not start where step 0 (reach) ends: joint a at 0.4500, left at 0.5000 (tolerance 0.01)"
        );
    }

    #[test]
    fn hand_steps_may_have_no_finger_motion_and_plans_may_wait() {
        let p = plan(
            1,
            vec![
                close("left", Trajectory::default()),
                motion("wait", traj(&[], &[0.0, 1.0], &[&[], &[]])),
            ],
        );
        let c = check(&p, &space(), &Q0, &empty(), &CheckConfig::default()).unwrap();
        assert_eq!(c.duration(), 1.0);
    }

    #[test]
    fn hrp2_limits_name_the_joint() {
        let robot = robots::load_robot("hrp2").unwrap();
        let space = JointSpace::from_robot(&robot).unwrap();
        let home = robot.named_pose("home").unwrap();
        let p = one(traj(&["r_elbow"], &[0.0, 1.0], &[&[-0.6], &[0.5]]));
        let r = check(&p, &space, &home, &empty(), &CheckConfig::default()).unwrap_err();
        assert!(
            r.to_string()
                .contains("joint r_elbow at point 1 is 0.5000, outside its limits"),
            "{r}"
        );
        let ok = one(traj(&["r_elbow"], &[0.0, 1.0], &[&[-0.6], &[-0.9]]));
        assert!(check(&ok, &space, &home, &empty(), &CheckConfig::default()).is_ok());
    }

    #[test]
    fn config_tolerances_must_be_finite() {
        assert!(CheckConfig::default().validate().is_ok());
        let bad = CheckConfig {
            start_tolerance: f64::NAN,
            ..CheckConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
