//! `planner plan`: a task planned offline, printed as the PLAN message `planner serve` would
//! publish for it.

use ::scene::scene::Scene;
use planner::config::load_grasp_set;
use planner::task::{Goal, GraspSets, Task};
use planner::task_plan::Destination;
use std::f64::consts::PI;

use crate::cli::{ProblemArgs, TaskKind};
use crate::messages;

/// Where `planner plan` takes the object, and with which hands.
/// What a task of `planner plan` goes to, from its arguments.
pub struct PlanTarget {
    /// `--container`.
    pub container: Option<String>,
    /// `--place`.
    pub place: Vec<f64>,
    /// `--upside-down`.
    pub upside_down: bool,
    /// `--to-hand`.
    pub to_hand: Option<String>,
    /// `--to-chain`.
    pub to_chain: Option<String>,
}

impl PlanTarget {
    /// The `--place` pose (world frame), checked.
    fn place_pose(&self, task: &str) -> crate::Result<robots::Pose> {
        let place = &self.place;
        if !(place.len() == 3 || place.len() == 4) {
            return Err(crate::Error::InvalidInput(format!(
                "{task} needs --place x,y,z[,yaw_deg]"
            )));
        }
        let yaw = place.get(3).copied().unwrap_or(0.0).to_radians();
        let mut rotation =
            nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw);
        if self.upside_down {
            rotation *= nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), PI);
        }
        let q = rotation.quaternion();
        scene::scene::pose_from_parts(&[place[0], place[1], place[2]], &[q.w, q.i, q.j, q.k])
            .map_err(crate::Error::InvalidInput)
    }
}

/// `planner plan`: builds the task from the arguments, plans it ([`Task::plan`], as
/// `planner serve` does for a TASK_REQUEST) and prints its PLAN message as JSON.
pub fn plan_command(
    p: &ProblemArgs,
    task: TaskKind,
    target: &PlanTarget,
    pose: &str,
    verbose: bool,
) -> crate::Result<()> {
    let cfg = p.setup.config()?;
    let robot = robots::load_robot(&p.robot)?;
    let scene = Scene::read(&p.scene)?;
    let start_name = p
        .start
        .clone()
        .unwrap_or_else(|| cfg.start_pose(&p.robot).to_string());
    let start = robot.named_pose(&start_name)?;
    let goal = match task {
        TaskKind::GoTo => Goal::GoTo {
            pose: pose.to_string(),
        },
        TaskKind::PickAndDrop => Goal::Pick(Destination::Drop {
            container: target.container.clone().ok_or_else(|| {
                crate::Error::InvalidInput("pick-and-drop needs --container".into())
            })?,
        }),
        TaskKind::PickAndPlace => Goal::Pick(Destination::Place {
            pose: target.place_pose("pick-and-place")?,
        }),
        TaskKind::HandOver => Goal::HandOver {
            to_hand: target.to_hand.clone(),
            to_chain: target.to_chain.clone(),
            destination: Destination::Place {
                pose: target.place_pose("hand-over")?,
            },
        },
    };
    let task = Task {
        object: p.object.clone(),
        hand: p.hand.clone(),
        chain: p.chain.clone(),
        goal,
    };
    let dir = p.setup.grasps()?;
    let mut sets = GraspSets::new();
    for (hand, model) in task.grasp_sets_needed(&robot, &scene)? {
        let set = load_grasp_set(&dir, &p.robot, &hand, &model)?;
        sets.insert((hand, model), set);
    }
    let plan = task.plan(&robot, &cfg, &sets, &scene, &start)?;
    if verbose {
        if let Some(g) = &plan.grasp {
            eprintln!(
                "grasp {} (rank {}, {} tested, {} valid grasps failed to plan)",
                g.index, g.rank, g.tested, g.failed_plans
            );
        }
        let t = &plan.times;
        eprintln!(
            "times: distance map {:.1} ms, scoring {:.1} ms, validation {:.1} ms, approach {:.1} ms, total {:.1} ms; {} steps",
            1e3 * t.distance_map, 1e3 * t.scoring, 1e3 * t.validation, 1e3 * t.approach, 1e3 * t.total, plan.steps.len()
        );
    }
    let msg = messages::plan_message(&plan, 1, 1, 0);
    println!("{}", serde_json::to_string_pretty(&msg).unwrap_or_default());
    Ok(())
}
