//! A pick plan (paper sections II-E and IV-B) takes the grasps in rank order, validates them
//! ([`crate::validation`]) and, for the first valid one that can be planned:
//! 1. opens the hand to the grasp's preshape;
//! 2. **approach**: an RRT-Connect path ([`crate::rrt`]) to a pre-grasp pose, the palm backed off
//!    along −P_d;
//! 3. **move in** to the grasp, **close** the hand, **attach** the object;
//! 4. **lift** it, **carry** it (RRT-Connect, the held object checked for collisions too) to
//!    above the container (pick-and-drop) or above the place pose and down onto it
//!    (pick-and-place);
//! 5. **release** (open, detach) and **retreat**.
//!
//! A grasp whose plan fails gives way to the next valid grasp; when none is left the error says
//! why each failed. Only a motion that hit the wall-clock safety deadline
//! ([`Error::PlanningDeadline`]) fails the pick at once: which grasp is chosen never depends
//! on the machine's speed.

use std::time::Instant;

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use robots::{Pose, Robot};

use crate::collision_world::{CollisionWorld, HeldObject};
use crate::motion::{
    chain_dofs, connect, end_of, moved, palm_ik, plan_reach, pregrasp_palm, straight, Motion, Steps,
};
use crate::params::PlannerParams;
use crate::ranking::rank;
use crate::task_plan::{ChosenGrasp, Destination, StageTimes, TaskPlan};
use crate::validation::{GraspProblem, ValidGrasp};
use crate::{Error, Result};
use grasp::grasp_set::{Grasp, GraspSet};
use plan::Step;
use scene::scene::{BodyKind, PlanningScene, Scene};

/// A pick: grasp the scene's target with `hand` and take it to `destination`.
#[derive(Debug, Clone)]
pub struct PickTask<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object to pick (a body of the scene).
    pub object: &'a str,
    /// The hand.
    pub hand: &'a str,
    /// The chain moving the hand (`None`: the hand's own).
    pub chain: Option<&'a str>,
    /// The hand's grasp set for the object.
    pub set: &'a GraspSet,
    /// Where the object goes.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

/// Plans a pick; see the module documentation.
pub fn plan_pick(robot: &Robot, task: &PickTask, params: &PlannerParams) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let scene = PlanningScene::new(task.scene, task.object)?;
    let problem = GraspProblem::new(robot, task.hand, task.chain, task.set, &scene, task.start)?;
    plan_in_rank_order(&problem, task.object, params, t0, |valid| {
        plan_pick_with(robot, &problem, task, valid, params)
    })
}

/// A plan's steps, its final configuration and the seconds its approach took to plan.
pub(crate) type Planned = (Vec<Step>, Vec<f64>, f64);

/// Ranks the grasps of `problem`, validates them in rank order and plans each valid one with
/// `plan` until one succeeds; after `max_grasps` valid grasps that could not be planned, or
/// when none is left, the error counts the rejections and says why each plan failed.
pub(crate) fn plan_in_rank_order(
    problem: &GraspProblem,
    object: &str,
    params: &PlannerParams,
    t0: Instant,
    mut plan: impl FnMut(&ValidGrasp) -> Result<Planned>,
) -> Result<TaskPlan> {
    if let Some(r) = problem.world().collision(&problem.start) {
        return Err(Error::StartInvalid(format!(
            "the robot's current configuration collides: {r}"
        )));
    }
    let ranking = rank(problem, params)?;
    let mut times = StageTimes {
        distance_map: ranking.distance_map_seconds,
        scoring: ranking.scoring_seconds,
        ..StageTimes::default()
    };
    let mut failures: Vec<String> = Vec::new();
    let mut rejections = [0usize; 3];
    let mut tested = 0;
    let t_val = Instant::now();
    for (rank_pos, s) in ranking.scores.iter().enumerate() {
        tested += 1;
        let valid = match problem.validate(s.index, &params.validation)? {
            Ok(v) => v,
            Err(r) => {
                rejections[crate::validation::rejection_slot(&r)] += 1;
                continue;
            }
        };
        if failures.is_empty() {
            times.validation = t_val.elapsed().as_secs_f64();
        }
        match plan(&valid) {
            Ok((steps, final_q, approach_seconds)) => {
                times.approach = approach_seconds;
                times.total = t0.elapsed().as_secs_f64();
                return Ok(TaskPlan {
                    steps,
                    grasp: Some(ChosenGrasp {
                        index: s.index,
                        rank: rank_pos + 1,
                        tested,
                        failed_plans: failures.len(),
                    }),
                    final_q,
                    times,
                });
            }
            Err(e @ Error::PlanningDeadline { .. }) => return Err(e),
            Err(e) => {
                tracing::debug!("grasp {} valid but not plannable: {e}", s.index);
                failures.push(format!("grasp {} (rank {}): {e}", s.index, rank_pos + 1));
                if failures.len() >= params.motion.max_grasps {
                    break;
                }
            }
        }
    }
    let summary = format!(
        "{} grasps tested for {} with hand {}: {} hit an obstacle, {} out of reach, {} arm in collision",
        tested, object, problem.hand, rejections[0], rejections[1], rejections[2]
    );
    Err(Error::NoValidGrasp(if failures.is_empty() {
        summary
    } else {
        format!(
            "{summary}; {} valid grasps could not be planned: {}",
            failures.len(),
            failures.join("; ")
        )
    }))
}

/// The palm poses (robot frame) that put the held object, kept upright as grasped, above the
/// container's opening: a ring of headings about the vertical.
pub(crate) fn drop_palms(
    scene: &PlanningScene,
    container: &str,
    grasp: &Grasp,
    object_pose: &Pose,
    clearance: f64,
) -> Result<Vec<Pose>> {
    let id = scene.obstacles.body_id(container).ok_or_else(|| {
        Error::Scene(scene::Error::UnknownObject {
            name: container.to_string(),
            known: scene
                .obstacles
                .bodies()
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
    })?;
    if scene.obstacle_kinds[id] != BodyKind::Container {
        return Err(Error::InvalidInput(format!(
            "'{container}' is not a container"
        )));
    }
    let body = &scene.obstacles.bodies()[id];
    let top = body.shape.compute_aabb(&body.pose);
    let centre = top.center();
    let object_aabb = scene.target.shape.compute_local_aabb();
    let mut out = Vec::new();
    for k in 0..12 {
        let yaw = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            k as f64 * std::f64::consts::TAU / 12.0,
        );
        let rotation = yaw * object_pose.rotation;
        // Lowest point of the object at this orientation, relative to its frame.
        let low = object_aabb
            .vertices()
            .iter()
            .map(|v| (rotation * v.coords).z)
            .fold(f64::INFINITY, f64::min);
        let pose = Pose::from_parts(
            Translation3::new(centre.x, centre.y, top.maxs.z + clearance - low),
            rotation,
        );
        out.push(pose * grasp.hand_pose);
    }
    Ok(out)
}

/// One hand's part of a plan: its grasp problem (hand, chain, scene) and the grasp by which
/// it holds the object.
pub(crate) struct Grip<'p, 'a> {
    pub(crate) problem: &'p GraspProblem<'a>,
    pub(crate) grasp: &'a Grasp,
    pub(crate) object: &'p str,
}

impl<'a> Grip<'_, 'a> {
    /// The world with the object in this hand, touching nothing.
    pub(crate) fn holding_world(&self) -> CollisionWorld<'a> {
        self.holding_world_touching(Vec::new(), Vec::new())
    }

    /// The world with the object in this hand, resting on (touching) the obstacle bodies
    /// `may_touch` and touched by the other hand's `touch_links`.
    pub(crate) fn holding_world_touching(
        &self,
        may_touch: Vec<usize>,
        touch_links: Vec<usize>,
    ) -> CollisionWorld<'a> {
        let mut w = CollisionWorld::new(self.problem.robot, &self.problem.scene.obstacles);
        w.held = Some(HeldObject {
            hand: self.problem.hand.clone(),
            shape: self.problem.scene.target.shape.clone(),
            in_palm: self.grasp.hand_pose.inverse(),
            may_touch,
            touch_links,
        });
        w
    }

    pub(crate) fn hand_links(&self) -> Vec<usize> {
        self.problem
            .robot
            .hand(&self.problem.hand)
            .map(|h| h.links.clone())
            .unwrap_or_default()
    }
}

/// The object lifted in the hand: the configuration and how long the approach took to plan.
pub(crate) struct Lifted {
    pub(crate) q: Vec<f64>,
    pub(crate) approach_seconds: f64,
}

/// Steps 1–4 of a pick up to the lift: open the hand, approach, move in, close, attach, lift.
pub(crate) fn pick_up(
    steps: &mut Steps,
    grip: &Grip,
    valid: &ValidGrasp,
    start: &[f64],
    params: &PlannerParams,
) -> Result<Lifted> {
    let (problem, grasp, m) = (grip.problem, grip.grasp, &params.motion);
    let arm = chain_dofs(problem)?;
    let t = Instant::now();
    let reach = plan_reach(problem, valid, params)?;
    let approach_seconds = t.elapsed().as_secs_f64();
    let start_open = problem.with_hand(start, &grasp.preshape_joints);
    let world = problem.world();
    let hand_dofs = &problem.hand_dofs;
    let open = straight(
        &world,
        hand_dofs,
        start,
        &start_open,
        "opening the hand",
        &m.rrt,
    )?;
    steps.open(&problem.hand, &open)?;
    steps.motion(
        "approach",
        &Motion {
            dofs: arm.clone(),
            waypoints: reach.approach.clone(),
        },
    )?;
    let move_in = straight(
        &world,
        &arm,
        &reach.q_pregrasp,
        &valid.q_open,
        "moving in",
        &m.rrt,
    )?;
    steps.motion("move in", &move_in)?;
    let close = straight(
        &world,
        hand_dofs,
        &valid.q_open,
        &valid.q_closed,
        "closing the hand",
        &m.rrt,
    )?;
    steps.close(&problem.hand, &close)?;
    steps.attach(&problem.hand, grip.object);
    // Holding it: the object moves with the palm and may touch what it stands on.
    let scene = problem.scene;
    let support = scene.support_below(&(scene.target_pose * nalgebra::Point3::new(0.0, 0.0, 1e-3)));
    let lift_world = grip.holding_world_touching(support.into_iter().collect(), Vec::new());
    let lifted_palm = moved(&valid.palm, Vector3::z() * m.lift_height);
    let q_lift = palm_ik(
        problem,
        &lift_world,
        &lifted_palm,
        &valid.q_closed,
        &params.validation.ik,
        "the lift pose",
    )?;
    let lift = straight(
        &lift_world,
        &arm,
        &valid.q_closed,
        &q_lift,
        "lifting",
        &m.rrt,
    )?;
    steps.motion("lift", &lift)?;
    Ok(Lifted {
        q: q_lift,
        approach_seconds,
    })
}

/// A straight retreat to the first of `palms` the arm reaches: the goal checked in `clear`
/// (touching nothing), the motion in `touching` (the hand may touch what it let go of as it
/// leaves).
pub(crate) fn retreat(
    problem: &GraspProblem,
    clear: &CollisionWorld,
    touching: &CollisionWorld,
    q_from: &[f64],
    palms: &[Pose],
    params: &PlannerParams,
) -> Result<Motion> {
    let arm = chain_dofs(problem)?;
    let mut last_error = None;
    for palm in palms {
        match palm_ik(
            problem,
            clear,
            palm,
            q_from,
            &params.validation.ik,
            "the retreat pose",
        )
        .and_then(|q| straight(touching, &arm, q_from, &q, "retreating", &params.motion.rrt))
        {
            Ok(motion) => return Ok(motion),
            Err(e) => last_error = Some(e),
        }
    }
    Err(last_error.unwrap_or_else(|| Error::Unreachable("the retreat pose".into())))
}

/// Steps 4–5 of a pick from the object held at `q_from`: carry it to `destination`, set it
/// down or drop it, release it and retreat. Returns the final configuration.
pub(crate) fn deliver(
    steps: &mut Steps,
    grip: &Grip,
    q_from: &[f64],
    destination: &Destination,
    params: &PlannerParams,
) -> Result<Vec<f64>> {
    let (problem, grasp, m) = (grip.problem, grip.grasp, &params.motion);
    let (robot, scene) = (problem.robot, problem.scene);
    let arm = chain_dofs(problem)?;
    let carry_world = grip.holding_world();
    let (q_release, set_down) = match destination {
        Destination::Drop { container } => {
            let palms = drop_palms(
                scene,
                container,
                grasp,
                &scene.target_pose,
                m.drop_clearance,
            )?;
            let mut found = None;
            let mut last = None;
            for p in &palms {
                match palm_ik(
                    problem,
                    &carry_world,
                    p,
                    q_from,
                    &params.validation.ik,
                    "above the container",
                ) {
                    Ok(q) => {
                        found = Some(q);
                        break;
                    }
                    Err(e) => last = Some(e),
                }
            }
            let q = found.ok_or_else(|| {
                last.unwrap_or_else(|| Error::Unreachable("above the container".into()))
            })?;
            (q, None)
        }
        Destination::Place { pose } => {
            let place = scene.robot_base.inverse() * pose;
            let palm = place * grasp.hand_pose;
            let above = moved(&palm, Vector3::z() * m.lift_height);
            let q_above = palm_ik(
                problem,
                &carry_world,
                &above,
                q_from,
                &params.validation.ik,
                "above the place pose",
            )?;
            // Set down, it may touch what it will stand on.
            let support = scene.support_below(&(place * nalgebra::Point3::new(0.0, 0.0, 1e-3)));
            let down_world = grip.holding_world_touching(support.into_iter().collect(), Vec::new());
            let q_place = palm_ik(
                problem,
                &down_world,
                &palm,
                &q_above,
                &params.validation.ik,
                "the place pose",
            )?;
            let down = straight(
                &down_world,
                &arm,
                &q_above,
                &q_place,
                "setting down",
                &m.rrt,
            )?;
            (q_above, Some((down, q_place, place)))
        }
    };
    let (carry, _) = connect(&carry_world, &arm, q_from, &q_release, &m.rrt)?;
    steps.motion("carry", &carry)?;
    let (q_at_release, object_after) = match set_down {
        Some((down, q_place, place)) => {
            steps.motion("set down", &down)?;
            (q_place, Some(place))
        }
        None => (q_release, None),
    };
    let q_opened = problem.with_hand(&q_at_release, &grasp.preshape_joints);
    // Opening and retreating: the released object (placed) may touch only the hand's links.
    let mut after = CollisionWorld::new(robot, &scene.obstacles);
    if let Some(place) = object_after {
        after.target = Some((scene.target.shape.clone(), place));
        after.target_touch_links = grip.hand_links();
    }
    let open = straight(
        &after,
        &problem.hand_dofs,
        &q_at_release,
        &q_opened,
        "releasing",
        &m.rrt,
    )?;
    steps.open(&problem.hand, &open)?;
    steps.detach(&problem.hand, grip.object);
    let palm_now = robot.palm_pose(&problem.hand, &q_opened)?;
    // Retreat: back along −P_d, up, or towards the robot, whichever the arm reaches freely.
    let shift = |v: Vector3<f64>| moved(&palm_now, v * m.pregrasp_distance);
    let mut candidates = vec![pregrasp_palm(&palm_now, m.pregrasp_distance)];
    if object_after.is_none() {
        candidates.insert(0, shift(Vector3::z()));
    }
    candidates.push(shift(Vector3::z()));
    candidates.push(shift(-Vector3::x()));
    let mut clear = after.clone();
    clear.target_touch_links.clear();
    let back = retreat(problem, &clear, &after, &q_opened, &candidates, params)?;
    steps.motion("retreat", &back)?;
    Ok(end_of(&q_opened, &back))
}

pub(crate) fn plan_pick_with(
    robot: &Robot,
    problem: &GraspProblem,
    task: &PickTask,
    valid: &ValidGrasp,
    params: &PlannerParams,
) -> Result<Planned> {
    let grip = Grip {
        problem,
        grasp: &problem.set.grasps[valid.index],
        object: task.object,
    };
    let mut steps = Steps::new(robot, &params.motion);
    let lifted = pick_up(&mut steps, &grip, valid, task.start, params)?;
    let q_end = deliver(&mut steps, &grip, &lifted.q, &task.destination, params)?;
    Ok((steps.list, q_end, lifted.approach_seconds))
}
