//! Conversions between the library's scenes and plans and the LCM messages (the process side;
//! the library knows no messages).

use lcmtypes::grasp::{JointTrajectory, Plan, PlanStep};
use planner::scene::{BodyKind, Scene, SceneBody};
use planner::task_plan::{self, TaskPlan};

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
