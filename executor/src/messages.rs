//! The executor's messages: `grasp.plan_t` in, `grasp.robot_state_t` and
//! `grasp.executor_status_t` out (the process side; the library knows no messages).
//!
//! A `PLAN` message is read once into the plan crate's typed [`Plan`] here, at the edge; a
//! step whose kind code is none of the known kinds never becomes a plan step and is refused
//! here, with the reason the library would give for the plan's first faulty step.

use executor::joint_space::JointSpace;
use executor::kinematic_robot::{KinematicRobot, Mode};
use executor::plan_check::{self, CheckConfig, CheckedPlan, PlanIds, Rejection, StepRef};
use executor::service::{State, Status};
use lcmtypes::grasp::{self, ExecutorStatus, Pose, RobotState};
use plan::{Plan, Step};

/// A `PLAN` message with a step of an unknown kind: the steps before it, and it.
#[derive(Debug, Clone, PartialEq)]
pub struct UnknownStep {
    /// The steps before it, read.
    pub before: Vec<Step>,
    /// The step.
    pub step: StepRef,
    /// Its kind code.
    pub code: i8,
}

impl UnknownStep {
    /// Why the message is refused: the first problem of the steps before the unknown one
    /// (as the plan check finds them), else the unknown kind.
    pub fn rejection(&self, space: &JointSpace, cfg: &CheckConfig) -> Rejection {
        plan_check::reject_unreadable(
            &self.before,
            Rejection::UnknownStepKind {
                step: self.step.clone(),
                code: self.code,
            },
            space,
            cfg,
        )
    }
}

/// The ids of a `PLAN` message, for its status whether or not it is a plan.
pub fn plan_ids(m: &grasp::Plan) -> PlanIds {
    PlanIds {
        plan_id: m.plan_id,
        task_id: m.task_id,
        num_steps: m.steps.len(),
    }
}

/// The plan of a `PLAN` message. What a step of a kind carries beyond its kind's data (a
/// trajectory on an attach, a hand on a move) is not read: the executor never used it.
///
/// # Errors
///
/// [`UnknownStep`] for the first step whose kind code is unknown.
pub fn plan_of(m: &grasp::Plan) -> Result<Plan, UnknownStep> {
    let mut steps = Vec::with_capacity(m.steps.len());
    for (index, s) in m.steps.iter().enumerate() {
        let Some(action) = lcmtypes::plan_message::action_of(s) else {
            return Err(UnknownStep {
                before: steps,
                step: StepRef {
                    index,
                    label: s.label.clone(),
                },
                code: s.step,
            });
        };
        steps.push(Step::new(s.label.clone(), action));
    }
    Ok(Plan {
        plan_id: m.plan_id,
        task_id: m.task_id,
        steps,
    })
}

/// A `PLAN` message read and given the checks that do not depend on the robot's state
/// ([`plan_check::prepare`]), with its ids.
pub fn prepare(
    m: &grasp::Plan,
    space: &JointSpace,
    cfg: &CheckConfig,
) -> (PlanIds, Result<CheckedPlan, Rejection>) {
    let prepared = match plan_of(m) {
        Ok(plan) => plan_check::prepare(&plan, space, cfg),
        Err(unknown) => Err(unknown.rejection(space, cfg)),
    };
    (plan_ids(m), prepared)
}

fn mode_code(mode: Mode) -> i8 {
    match mode {
        Mode::Idle => RobotState::MODE_IDLE,
        Mode::Executing => RobotState::MODE_EXECUTING,
        Mode::Holding => RobotState::MODE_HOLDING,
        Mode::Stopped => RobotState::MODE_STOPPED,
        Mode::Fault => RobotState::MODE_FAULT,
    }
}

fn state_code(state: State) -> i8 {
    match state {
        State::Idle => ExecutorStatus::STATE_IDLE,
        State::Executing => ExecutorStatus::STATE_EXECUTING,
        State::Done => ExecutorStatus::STATE_DONE,
        State::Rejected => ExecutorStatus::STATE_REJECTED,
        State::Stopped => ExecutorStatus::STATE_STOPPED,
        State::Fault => ExecutorStatus::STATE_FAULT,
    }
}

fn count(n: usize) -> i32 {
    i32::try_from(n).unwrap_or(i32::MAX)
}

fn counter(n: u64) -> i64 {
    i64::try_from(n).unwrap_or(i64::MAX)
}

/// The `ROBOT_STATE` message of the robot now (fixed base at the world origin).
pub fn robot_state(robot: &KinematicRobot, utime: i64) -> RobotState {
    let space = robot.space();
    let (plan_id, task_id) = robot.plan().map_or((0, 0), |p| (p.plan_id(), p.task_id()));
    RobotState {
        utime,
        robot: space.robot().to_string(),
        base_pose: Pose {
            position: [0.0; 3],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        num_joints: count(space.dof()),
        joint_names: space.names().to_vec(),
        positions: robot.positions().to_vec(),
        velocities: robot.velocities().to_vec(),
        num_hands: count(space.hands().len()),
        hand_names: space.hands().to_vec(),
        held_objects: robot.held_objects().to_vec(),
        plan_id,
        task_id,
        step_index: count(robot.step_index().unwrap_or(0)),
        mode: mode_code(robot.mode()),
        ..Default::default()
    }
}

/// What the status channel says of the authentication: the refusals counted, by reason, and
/// whether the process runs without a key.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AuthReport {
    /// Refused messages by reason.
    pub refused: Vec<(String, i64)>,
    /// Running with `--insecure`.
    pub insecure: bool,
}

/// The `EXECUTOR_STATUS` message of a status with the loop's timing (µs) and the
/// authentication report.
pub fn status(
    s: &Status,
    period_us: f64,
    jitter_p99_us: f64,
    utime: i64,
    auth: &AuthReport,
) -> ExecutorStatus {
    ExecutorStatus {
        utime,
        state: state_code(s.state),
        plan_id: s.plan_id,
        task_id: s.task_id,
        step_index: count(s.step_index),
        num_steps: count(s.num_steps),
        plans_accepted: counter(s.plans_accepted),
        plans_rejected: counter(s.plans_rejected),
        plans_completed: counter(s.plans_completed),
        bad_messages: counter(s.bad_messages),
        control_period_us: period_us,
        jitter_p99_us,
        reason: s.reason.clone(),
        num_refused: count(auth.refused.len()),
        refused_reasons: auth.refused.iter().map(|(r, _)| r.clone()).collect(),
        refused_counts: auth.refused.iter().map(|(_, n)| *n).collect(),
        insecure: auth.insecure,
        auth: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use executor::joint_space::JointLimits;
    use lcmtypes::grasp::{JointTrajectory, PlanStep};
    use plan::Action;

    /// Joints `a` ([-1, 1], 1 /s) and the finger `f` ([0, 1], 0.5 /s); hands `right`, `left`.
    fn space() -> JointSpace {
        let l = |lower, upper, velocity| JointLimits {
            lower,
            upper,
            velocity,
            acceleration: 10.0,
        };
        JointSpace::new(
            "toy",
            vec!["a".into(), "f".into()],
            vec![l(-1.0, 1.0, 1.0), l(0.0, 1.0, 0.5)],
            vec!["right".into(), "left".into()],
        )
        .unwrap()
    }

    fn traj(joint: &str, from: f64, to: f64, duration: f64) -> JointTrajectory {
        JointTrajectory {
            num_joints: 1,
            joint_names: vec![joint.into()],
            num_points: 2,
            times: vec![0.0, duration],
            positions: vec![vec![from], vec![to]],
        }
    }

    fn step(code: i8, label: &str, t: JointTrajectory, hand: &str, object: &str) -> PlanStep {
        PlanStep {
            step: code,
            label: label.into(),
            trajectory: t,
            hand: hand.into(),
            object: object.into(),
        }
    }

    /// Reach, close the right hand, attach "cup", back, open, detach, as the planner labels
    /// them.
    fn pick_message(id: i64) -> grasp::Plan {
        let none = JointTrajectory::default;
        let steps = vec![
            step(
                PlanStep::STEP_TRAJECTORY,
                "reach",
                traj("a", 0.0, 0.5, 1.0),
                "",
                "",
            ),
            step(
                PlanStep::STEP_CLOSE_HAND,
                "close hand",
                traj("f", 0.0, 1.0, 2.0),
                "right",
                "",
            ),
            step(PlanStep::STEP_ATTACH, "attach", none(), "right", "cup"),
            step(
                PlanStep::STEP_TRAJECTORY,
                "back",
                traj("a", 0.5, 0.0, 1.0),
                "",
                "",
            ),
            step(
                PlanStep::STEP_OPEN_HAND,
                "open hand",
                traj("f", 1.0, 0.0, 2.0),
                "right",
                "",
            ),
            step(PlanStep::STEP_DETACH, "detach", none(), "right", "cup"),
        ];
        grasp::Plan {
            utime: 0,
            plan_id: id,
            task_id: 10 + id,
            num_steps: steps.len() as i32,
            steps,
            ..Default::default()
        }
    }

    #[test]
    fn every_kind_is_read_into_its_action() {
        let p = plan_of(&pick_message(1)).unwrap();
        assert_eq!((p.plan_id, p.task_id, p.steps.len()), (1, 11, 6));
        let kinds: Vec<String> = p.steps.iter().map(|s| s.kind().to_string()).collect();
        assert_eq!(
            kinds,
            [
                "trajectory",
                "close hand",
                "attach",
                "trajectory",
                "open hand",
                "detach"
            ]
        );
        assert_eq!(p.steps[0].label, "reach");
        assert_eq!(
            p.steps[2].action,
            Action::Attach {
                hand: "right".into(),
                object: "cup".into()
            }
        );
        assert_eq!(
            p.steps[4].action.trajectory().map(|t| t.duration()),
            Some(2.0)
        );
        let (ids, prepared) = prepare(&pick_message(1), &space(), &CheckConfig::default());
        assert_eq!(ids.num_steps, 6);
        assert!((prepared.unwrap().duration() - 6.0).abs() < 1e-12);
    }

    #[test]
    fn an_unknown_step_kind_is_refused_where_the_message_is_read() {
        let mut m = pick_message(1);
        m.steps[2].step = 9;
        let (ids, prepared) = prepare(&m, &space(), &CheckConfig::default());
        assert_eq!((ids.plan_id, ids.task_id, ids.num_steps), (1, 11, 6));
        let r = prepared.unwrap_err();
        assert!(matches!(r, Rejection::UnknownStepKind { code: 9, ref step } if step.index == 2));
        assert!(
            r.to_string()
                .starts_with("step 2 (attach): unknown step kind 9"),
            "{r}"
        );
        assert_eq!(
            r.to_string(),
            "step 2 (attach): unknown step kind 9 (0 trajectory, 1 close hand, 2 open hand, 3 attach, 4 detach)"
        );
        // A negative code too.
        m.steps[2].step = -1;
        let (_, prepared) = prepare(&m, &space(), &CheckConfig::default());
        assert!(matches!(
            prepared,
            Err(Rejection::UnknownStepKind { code: -1, .. })
        ));
    }

    #[test]
    fn a_fault_before_the_unknown_step_is_the_reason() {
        let mut m = pick_message(1);
        m.steps[3].step = 7;
        m.steps[1].hand = "right_hand".into();
        let (_, prepared) = prepare(&m, &space(), &CheckConfig::default());
        assert_eq!(
            prepared.unwrap_err().to_string(),
            "step 1 (close hand): unknown hand 'right_hand' (hands: right, left)"
        );
        // A fault after it does not hide it.
        let mut m = pick_message(1);
        m.steps[0].step = 7;
        m.steps[1].hand = "right_hand".into();
        let (_, prepared) = prepare(&m, &space(), &CheckConfig::default());
        assert!(matches!(
            prepared,
            Err(Rejection::UnknownStepKind { code: 7, ref step }) if step.index == 0
        ));
    }

    #[test]
    fn what_a_kind_does_not_carry_is_not_read() {
        // A trajectory on an attach (here an impossible one) and a hand on a move are ignored,
        // as they always were.
        let mut m = pick_message(1);
        m.steps[2].trajectory = traj("nope", 0.0, 5.0, 0.1);
        m.steps[0].hand = "nope".into();
        m.steps[0].object = "plate".into();
        let (_, prepared) = prepare(&m, &space(), &CheckConfig::default());
        assert!(prepared.is_ok(), "{prepared:?}");
    }
}
