//! The executor: drives a kinematic robot model (HRP2) along the planner's plans at a fixed
//! control rate.
//!
//! All of it is free of LCM; the `executor serve` process (`src/main.rs`) binds the channels
//! to these calls.
//! - plans are the `plan` crate's ([`plan::Plan`]: steps, each a label and a typed
//!   [`plan::Action`]), checked by its trajectory check;
//! - [`joint_space`]: the robot's actuated joints, their limits and its hands;
//! - [`plan_check`]: whether a plan's steps may run, and if not, the reason;
//! - [`envelope`]: the plan joined into one continuous timed path, checked as a whole
//!   (start, velocity, acceleration, duration);
//! - [`scene_check`]: the path against the robot itself and the latest scene (collisions),
//!   and which attaches the scene allows;
//! - [`state_file`]: the robot's last commanded state on disk, to restart from;
//! - [`kinematic_robot`]: the robot's state and the running plan, advanced by `dt`;
//! - [`service`]: plans and stop requests in, statuses out, with the counters;
//! - [`control_loop`]: the fixed-rate loop and its jitter statistics;
//! - [`error`]: the crate's one error type.

#![warn(missing_docs)]

pub mod control_loop;
pub mod envelope;
pub mod error;
pub mod joint_space;
pub mod kinematic_robot;
pub mod plan_check;
pub mod scene_check;
pub mod service;
pub mod state_file;

pub use control_loop::{ControlLoop, FixedRate, PeriodStats, Tick};
pub use error::{Error, Result};
pub use joint_space::{JointLimits, JointSpace};
pub use kinematic_robot::{Event, KinematicRobot, Mode};
pub use plan_check::{CheckConfig, CheckedPlan, PlanIds, Rejection};
pub use service::{Service, State, Status};

#[cfg(test)]
pub(crate) mod test_support {
    //! A small robot for the unit tests: joints `a` ([-1, 1], 1 /s), `b` ([-2, 2], 2 /s) and
    //! the finger `f` ([0, 1], 0.5 /s); hands `right` and `left`.

    use crate::joint_space::{JointLimits, JointSpace};
    use plan::{Action, Plan, Step, Trajectory};

    pub fn space() -> JointSpace {
        let l = |lower, upper, velocity| JointLimits {
            lower,
            upper,
            velocity,
            acceleration: 10.0,
        };
        JointSpace::new(
            "toy",
            vec!["a".into(), "b".into(), "f".into()],
            vec![l(-1.0, 1.0, 1.0), l(-2.0, 2.0, 2.0), l(0.0, 1.0, 0.5)],
            vec!["right".into(), "left".into()],
        )
        .unwrap()
    }

    pub fn traj(joints: &[&str], times: &[f64], positions: &[&[f64]]) -> Trajectory {
        Trajectory {
            joint_names: joints.iter().map(|s| s.to_string()).collect(),
            times: times.to_vec(),
            positions: positions.iter().map(|p| p.to_vec()).collect(),
        }
    }

    pub fn motion(label: &str, t: Trajectory) -> Step {
        Step::new(label, Action::Move(t))
    }

    /// Hand steps are labelled with their kind ("close hand", "attach", …).
    pub fn close(hand: &str, t: Trajectory) -> Step {
        Step::of_kind(Action::CloseHand {
            hand: hand.into(),
            trajectory: t,
        })
    }

    pub fn open(hand: &str, t: Trajectory) -> Step {
        Step::of_kind(Action::OpenHand {
            hand: hand.into(),
            trajectory: t,
        })
    }

    pub fn attach(hand: &str, object: &str) -> Step {
        Step::of_kind(Action::Attach {
            hand: hand.into(),
            object: object.into(),
        })
    }

    pub fn detach(hand: &str, object: &str) -> Step {
        Step::of_kind(Action::Detach {
            hand: hand.into(),
            object: object.into(),
        })
    }

    /// The hand of a hand step, to spoil it.
    pub fn hand_mut(s: &mut Step) -> &mut String {
        match &mut s.action {
            Action::CloseHand { hand, .. }
            | Action::OpenHand { hand, .. }
            | Action::Attach { hand, .. }
            | Action::Detach { hand, .. } => hand,
            Action::Move(_) => panic!("a move has no hand"),
        }
    }

    /// The object of an attach or detach step, to spoil it.
    pub fn object_mut(s: &mut Step) -> &mut String {
        match &mut s.action {
            Action::Attach { object, .. } | Action::Detach { object, .. } => object,
            _ => panic!("only attach and detach have an object"),
        }
    }

    /// The trajectory of a motion step, to spoil it.
    pub fn trajectory_mut(s: &mut Step) -> &mut Trajectory {
        s.action
            .trajectory_mut()
            .expect("attach and detach have no trajectory")
    }

    pub fn plan(id: i64, steps: Vec<Step>) -> Plan {
        Plan {
            plan_id: id,
            task_id: 10 + id,
            steps,
        }
    }

    /// From the zero configuration: `a` 0 → 0.5 in 1 s, close the right hand (`f` 0 → 1 in
    /// 2 s), attach "cup", `a` back to 0 in 1 s, open (`f` 1 → 0 in 2 s), detach "cup".
    pub fn pick_plan(id: i64) -> Plan {
        plan(
            id,
            vec![
                motion("reach", traj(&["a"], &[0.0, 1.0], &[&[0.0], &[0.5]])),
                close("right", traj(&["f"], &[0.0, 2.0], &[&[0.0], &[1.0]])),
                attach("right", "cup"),
                motion("back", traj(&["a"], &[0.0, 1.0], &[&[0.5], &[0.0]])),
                open("right", traj(&["f"], &[0.0, 2.0], &[&[1.0], &[0.0]])),
                detach("right", "cup"),
            ],
        )
    }
}
