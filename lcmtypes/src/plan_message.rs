//! The one conversion between the `grasp.plan_t` message's steps and the stack's plan type
//! ([`plan::Step`]), used by the planner (to publish and to replay logged plans) and the
//! executor (to run them): a message step carries every field, a [`plan::Action`] only those
//! its kind uses.

use crate::grasp::{JointTrajectory, PlanStep};
use plan::{Action, Step, Trajectory};

/// The action of a message step; `None` for a kind code no action has. Fields the kind does
/// not use (a trajectory on an attach, a hand on a move) are not read.
pub fn action_of(s: &PlanStep) -> Option<Action> {
    let trajectory = || Trajectory {
        joint_names: s.trajectory.joint_names.clone(),
        times: s.trajectory.times.clone(),
        positions: s.trajectory.positions.clone(),
    };
    let hand = s.hand.clone();
    let object = s.object.clone();
    Some(match s.step {
        PlanStep::STEP_TRAJECTORY => Action::Move(trajectory()),
        PlanStep::STEP_CLOSE_HAND => Action::CloseHand {
            hand,
            trajectory: trajectory(),
        },
        PlanStep::STEP_OPEN_HAND => Action::OpenHand {
            hand,
            trajectory: trajectory(),
        },
        PlanStep::STEP_ATTACH => Action::Attach { hand, object },
        PlanStep::STEP_DETACH => Action::Detach { hand, object },
        _ => return None,
    })
}

/// The message of a trajectory.
pub fn trajectory_message(t: &Trajectory) -> JointTrajectory {
    JointTrajectory {
        num_joints: t.joint_names.len() as i32,
        joint_names: t.joint_names.clone(),
        num_points: t.times.len() as i32,
        times: t.times.clone(),
        positions: t.positions.clone(),
    }
}

/// The message of a step: its kind code, label, and the fields its action has (the others
/// empty).
pub fn step_message(s: &Step) -> PlanStep {
    let mut m = PlanStep {
        label: s.label.clone(),
        ..PlanStep::default()
    };
    match &s.action {
        Action::Move(t) => {
            m.step = PlanStep::STEP_TRAJECTORY;
            m.trajectory = trajectory_message(t);
        }
        Action::CloseHand { hand, trajectory } => {
            m.step = PlanStep::STEP_CLOSE_HAND;
            m.hand = hand.clone();
            m.trajectory = trajectory_message(trajectory);
        }
        Action::OpenHand { hand, trajectory } => {
            m.step = PlanStep::STEP_OPEN_HAND;
            m.hand = hand.clone();
            m.trajectory = trajectory_message(trajectory);
        }
        Action::Attach { hand, object } => {
            m.step = PlanStep::STEP_ATTACH;
            m.hand = hand.clone();
            m.object = object.clone();
        }
        Action::Detach { hand, object } => {
            m.step = PlanStep::STEP_DETACH;
            m.hand = hand.clone();
            m.object = object.clone();
        }
    }
    m
}
