//! Conversions between the library's scenes and plans and the LCM messages (the process side;
//! the library knows no messages).

use crate::Error;
use lcmtypes::grasp::{Plan, PlanStep, RobotState, TaskRequest};
use lcmtypes::plan_message;
use plan::Step;
use planner::task::{Goal, Task};
use planner::task_plan::Destination;
use planner::task_plan::TaskPlan;
use scene::scene::Scene;

/// The steps of a plan message; an error names the first step that is malformed.
pub fn steps_of(plan: &Plan) -> Result<Vec<Step>, String> {
    plan.steps
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let t = &s.trajectory;
            if t.positions.len() != t.times.len() {
                return Err(format!(
                    "step {k}: {} times but {} points",
                    t.times.len(),
                    t.positions.len()
                ));
            }
            let action = plan_message::action_of(s)
                .ok_or_else(|| format!("step {k} has an unknown kind {}", s.step))?;
            Ok(Step::new(s.label.clone(), action))
        })
        .collect()
}

/// The robot's joint values from a robot state, in model order.
pub fn configuration_of(robot: &robots::Robot, state: &RobotState) -> crate::Result<Vec<f64>> {
    if state.robot != robot.name() {
        return Err(Error::InvalidInput(format!(
            "the robot state is of '{}', this planner plans for '{}'",
            state.robot,
            robot.name()
        )));
    }
    let mut q = robot.model.zero_config();
    for (d, name) in robot.model.dof_names().iter().enumerate() {
        let k = state
            .joint_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::InvalidInput(format!("the robot state has no joint {name}")))?;
        let v = *state.positions.get(k).ok_or_else(|| {
            Error::InvalidInput("the robot state has fewer positions than joints".into())
        })?;
        if !v.is_finite() {
            return Err(Error::InvalidInput(format!(
                "the robot state's joint {name} is {v}"
            )));
        }
        q[d] = v;
    }
    Ok(q)
}

/// The message of a plan.
pub fn plan_message(plan: &TaskPlan, plan_id: i64, task_id: i64, utime: i64) -> Plan {
    let steps: Vec<PlanStep> = plan.steps.iter().map(plan_message::step_message).collect();
    Plan {
        utime,
        plan_id,
        task_id,
        num_steps: steps.len() as i32,
        steps,
        ..Default::default()
    }
}

/// The TASK_STATUS entry of a task's report.
pub fn task_state_message(r: &planner::lifecycle::TaskReport) -> lcmtypes::grasp::TaskState {
    use lcmtypes::grasp::TaskState as M;
    use planner::lifecycle::TaskState as S;
    M {
        requester: r.key.requester.clone(),
        task_id: r.key.task_id,
        state: match r.state {
            S::Received => M::STATE_RECEIVED,
            S::Queued => M::STATE_QUEUED,
            S::Planning => M::STATE_PLANNING,
            S::Planned => M::STATE_PLANNED,
            S::Executing => M::STATE_EXECUTING,
            S::Succeeded => M::STATE_SUCCEEDED,
            S::Rejected => M::STATE_REJECTED,
            S::Failed => M::STATE_FAILED,
            S::Cancelled => M::STATE_CANCELLED,
        },
        plan_id: r.plan_id,
        queue_position: i32::try_from(r.queue_position).unwrap_or(i32::MAX),
        received_utime: r.received_utime,
        changed_utime: r.changed_utime,
        reason: r.reason.clone(),
    }
}

/// A pose message as a pose, checked (finite, unit quaternion).
pub fn pose_of(p: &lcmtypes::grasp::Pose) -> Result<robots::Pose, String> {
    scene::scene::pose_from_parts(&p.position, &p.orientation)
}

/// A motion-capture frame as a scene ([`scene::message::scene_of`]).
pub fn scene_of(m: &lcmtypes::grasp::MocapScene) -> crate::Result<Scene> {
    Ok(scene::message::scene_of(m)?)
}

/// A task request as the planner's task; an unknown kind or a bad place pose is an error
/// naming it. An empty hand lets the planner choose (every hand's grasps ranked together, a
/// hand-over when one hand cannot do the whole task); an empty receiving hand of a hand-over
/// means the other hand ([`Task::to_hand`]).
pub fn task_of(m: &TaskRequest) -> crate::Result<Task> {
    let name = |s: &str| (!s.is_empty()).then(|| s.to_string());
    let place = || -> crate::Result<Destination> {
        Ok(Destination::Place {
            pose: pose_of(&m.place_pose)
                .map_err(|r| crate::Error::InvalidInput(format!("place pose: {r}")))?,
        })
    };
    let goal = match m.task {
        TaskRequest::TASK_GO_HOME => Goal::GoTo {
            pose: "home".into(),
        },
        TaskRequest::TASK_PICK_AND_DROP => Goal::Pick(Destination::Drop {
            container: m.container.clone(),
        }),
        TaskRequest::TASK_PICK_AND_PLACE => Goal::Pick(place()?),
        TaskRequest::TASK_HAND_OVER => Goal::HandOver {
            to_hand: name(&m.to_hand),
            to_chain: None,
            destination: place()?,
        },
        other => {
            return Err(crate::Error::InvalidInput(format!(
                "unknown task kind {other}"
            )))
        }
    };
    Ok(Task {
        object: m.object.clone(),
        hand: name(&m.hand),
        chain: None,
        goal,
    })
}
