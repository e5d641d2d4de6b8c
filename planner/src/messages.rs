//! Conversions between the library's scenes and plans and the LCM messages (the process side;
//! the library knows no messages).

use lcmtypes::grasp::{JointTrajectory, Plan, PlanStep, RobotState};
use planner::scene::{BodyKind, Scene, SceneBody};
use planner::task_plan::{self, TaskPlan};
use planner::Error;

/// The library's steps of a plan message; an error names the first step that is malformed.
pub fn steps_of(plan: &Plan) -> Result<Vec<task_plan::PlanStep>, String> {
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
            let trajectory = task_plan::Trajectory {
                joint_names: t.joint_names.clone(),
                times: t.times.clone(),
                positions: t.positions.clone(),
            };
            let (hand, object) = (s.hand.clone(), s.object.clone());
            Ok(match s.step {
                PlanStep::STEP_TRAJECTORY => task_plan::PlanStep::Trajectory {
                    label: s.label.clone(),
                    trajectory,
                },
                PlanStep::STEP_CLOSE_HAND => task_plan::PlanStep::CloseHand { hand, trajectory },
                PlanStep::STEP_OPEN_HAND => task_plan::PlanStep::OpenHand { hand, trajectory },
                PlanStep::STEP_ATTACH => task_plan::PlanStep::Attach { hand, object },
                PlanStep::STEP_DETACH => task_plan::PlanStep::Detach { hand, object },
                other => return Err(format!("step {k} has an unknown kind {other}")),
            })
        })
        .collect()
}

/// The robot's joint values from a robot state, in model order.
pub fn configuration_of(robot: &robots::Robot, state: &RobotState) -> planner::Result<Vec<f64>> {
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

fn trajectory(t: &task_plan::Trajectory) -> JointTrajectory {
    JointTrajectory {
        num_joints: t.joint_names.len() as i32,
        joint_names: t.joint_names.clone(),
        num_points: t.times.len() as i32,
        times: t.times.clone(),
        positions: t.positions.clone(),
    }
}

/// The message of a plan.
pub fn plan_message(plan: &TaskPlan, plan_id: i64, task_id: i64, utime: i64) -> Plan {
    let steps: Vec<PlanStep> = plan
        .steps
        .iter()
        .map(|s| {
            let mut m = PlanStep::default();
            match s {
                task_plan::PlanStep::Trajectory {
                    label,
                    trajectory: t,
                } => {
                    m.step = PlanStep::STEP_TRAJECTORY;
                    m.label = label.clone();
                    m.trajectory = trajectory(t);
                }
                task_plan::PlanStep::CloseHand {
                    hand,
                    trajectory: t,
                } => {
                    m.step = PlanStep::STEP_CLOSE_HAND;
                    m.label = "close hand".into();
                    m.hand = hand.clone();
                    m.trajectory = trajectory(t);
                }
                task_plan::PlanStep::OpenHand {
                    hand,
                    trajectory: t,
                } => {
                    m.step = PlanStep::STEP_OPEN_HAND;
                    m.label = "open hand".into();
                    m.hand = hand.clone();
                    m.trajectory = trajectory(t);
                }
                task_plan::PlanStep::Attach { hand, object } => {
                    m.step = PlanStep::STEP_ATTACH;
                    m.label = "attach".into();
                    m.hand = hand.clone();
                    m.object = object.clone();
                }
                task_plan::PlanStep::Detach { hand, object } => {
                    m.step = PlanStep::STEP_DETACH;
                    m.label = "detach".into();
                    m.hand = hand.clone();
                    m.object = object.clone();
                }
            }
            m
        })
        .collect();
    Plan {
        utime,
        plan_id,
        task_id,
        num_steps: steps.len() as i32,
        steps,
    }
}

/// A pose message as a pose, checked (finite, unit quaternion).
pub fn pose_of(p: &lcmtypes::grasp::Pose) -> Result<robots::Pose, String> {
    planner::scene::pose_from_parts(&p.position, &p.orientation)
}

/// A motion-capture frame as a scene; a body with a bad pose or an unknown kind is an error
/// naming it.
pub fn scene_of(m: &lcmtypes::grasp::MocapScene) -> planner::Result<Scene> {
    use lcmtypes::grasp::Body;
    let mut bodies = Vec::new();
    for b in &m.bodies {
        let kind = match b.kind {
            Body::KIND_ROBOT_BASE => BodyKind::RobotBase,
            Body::KIND_TARGET_OBJECT => BodyKind::TargetObject,
            Body::KIND_OBSTACLE => BodyKind::Obstacle,
            Body::KIND_TABLE => BodyKind::Table,
            Body::KIND_CONTAINER => BodyKind::Container,
            k => {
                return Err(planner::Error::InvalidInput(format!(
                    "scene body '{}' has an unknown kind {k}",
                    b.name
                )))
            }
        };
        let pose = pose_of(&b.pose)
            .map_err(|r| planner::Error::InvalidInput(format!("scene body '{}': {r}", b.name)))?;
        bodies.push(SceneBody::new(&b.name, kind, &b.model, &pose));
    }
    let scene = Scene {
        bodies,
        place_target: None,
    };
    scene.check()?;
    Ok(scene)
}
