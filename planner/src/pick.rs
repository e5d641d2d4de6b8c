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

use crate::collision_world::{CollisionWorld, HeldObject, HELD_CLEARANCE};
use crate::motion::{
    chain_dofs, connect, end_of, moved, palm_ik, plan_reach, pregrasp_palm, straight, Motion, Steps,
};
use crate::params::PlannerParams;
use crate::ranking::{scene_map, scores_in};
use crate::task_plan::{ChosenGrasp, Destination, HandUse, StageTimes, TaskPlan};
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

/// A pick whose hand the planner chooses: grasp the scene's target with whichever of `hands`
/// can take it to `destination`.
#[derive(Debug, Clone)]
pub struct AnyHandPick<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object to pick (a body of the scene).
    pub object: &'a str,
    /// The hands to choose from, each with its chain and its grasp set for the object; ties
    /// of G go to the hand listed first.
    pub hands: Vec<HandUse<'a>>,
    /// Where the object goes.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

/// Plans a pick with the hand the planner chooses: the grasps of every hand of `task.hands`
/// are ranked together, each scored with its own arm's G_b, and validated in that merged
/// order; the first valid one whose pick (with its own hand) can be planned is taken, as
/// [`plan_pick`] does for one hand. [`ChosenGrasp::hand`] says which hand it is; the error
/// counts each hand's rejections.
pub fn plan_pick_any(
    robot: &Robot,
    task: &AnyHandPick,
    params: &PlannerParams,
) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let scene = PlanningScene::new(task.scene, task.object)?;
    let problems = task
        .hands
        .iter()
        .map(|h| GraspProblem::new(robot, h.hand, h.chain, h.set, &scene, task.start))
        .collect::<Result<Vec<_>>>()?;
    let picks: Vec<PickTask> = task
        .hands
        .iter()
        .map(|h| PickTask {
            scene: task.scene,
            object: task.object,
            hand: h.hand,
            chain: h.chain,
            set: h.set,
            destination: task.destination.clone(),
            start: task.start,
        })
        .collect();
    let candidates: Vec<Candidate> = problems
        .iter()
        .map(|problem| Candidate {
            problem,
            note: String::new(),
        })
        .collect();
    plan_in_merged_order(&candidates, task.object, params, t0, |c, valid| {
        plan_pick_with(robot, &problems[c], &picks[c], valid, params)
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
    let one = [Candidate {
        problem,
        note: String::new(),
    }];
    plan_in_merged_order(&one, object, params, t0, |_, valid| plan(valid))
}

/// One hand's grasps in a merged ranking: its grasp problem, and what the failure summary adds
/// after "with hand H" (empty, or e.g. " handing over to left").
pub(crate) struct Candidate<'p, 'a> {
    pub(crate) problem: &'p GraspProblem<'a>,
    pub(crate) note: String,
}

/// [`plan_in_rank_order`] over the grasps of several hands in one scene: each hand's grasps
/// are scored on the one distance map of the scene, G_b from its own arm, and all of them are
/// validated, best G first (ties: the candidates' order, then each one's rank), each with its
/// own problem; `plan(candidate, valid)` plans a valid one. `max_grasps` counts the valid
/// grasps of all candidates that could not be planned; the error counts the rejections of each.
/// A candidate whose start configuration collides is left out; when all do, that is the error.
/// With one candidate this is exactly [`plan_in_rank_order`]: the same order, plan and error.
pub(crate) fn plan_in_merged_order(
    candidates: &[Candidate],
    object: &str,
    params: &PlannerParams,
    t0: Instant,
    mut plan: impl FnMut(usize, &ValidGrasp) -> Result<Planned>,
) -> Result<TaskPlan> {
    let mut usable = Vec::new();
    let mut start_collision = None;
    for (c, candidate) in candidates.iter().enumerate() {
        let problem = candidate.problem;
        match problem.world().collision(&problem.start) {
            Some(r) => {
                start_collision.get_or_insert(r);
            }
            None => usable.push(c),
        }
    }
    let Some(&first) = usable.first() else {
        return Err(match start_collision {
            Some(r) => {
                Error::StartInvalid(format!("the robot's current configuration collides: {r}"))
            }
            None => Error::InvalidInput(format!("no hand to pick {object} with")),
        });
    };
    let t = Instant::now();
    let map = scene_map(candidates[first].problem, params)?;
    let mut times = StageTimes {
        distance_map: t.elapsed().as_secs_f64(),
        ..StageTimes::default()
    };
    let t = Instant::now();
    // (candidate, score), best first; a stable sort keeps the candidates' order on ties.
    let mut merged = Vec::new();
    for &c in &usable {
        let problem = candidates[c].problem;
        debug_assert!(std::ptr::eq(problem.scene, candidates[first].problem.scene));
        merged.extend(
            scores_in(problem, &map, params)?
                .into_iter()
                .map(|s| (c, s)),
        );
    }
    merged.sort_by(|a, b| b.1.score.total_cmp(&a.1.score));
    times.scoring = t.elapsed().as_secs_f64();
    let merging = usable.len() > 1;
    let mut failures: Vec<String> = Vec::new();
    let mut rejections = vec![[0usize; 3]; candidates.len()];
    let mut tested_by = vec![0usize; candidates.len()];
    let t_val = Instant::now();
    for (rank_pos, (c, s)) in merged.iter().enumerate() {
        let problem = candidates[*c].problem;
        tested_by[*c] += 1;
        let valid = match problem.validate(s.index, &params.validation)? {
            Ok(v) => v,
            Err(r) => {
                rejections[*c][crate::validation::rejection_slot(&r)] += 1;
                continue;
            }
        };
        if failures.is_empty() {
            times.validation = t_val.elapsed().as_secs_f64();
        }
        match plan(*c, &valid) {
            Ok((steps, final_q, approach_seconds)) => {
                times.approach = approach_seconds;
                times.total = t0.elapsed().as_secs_f64();
                return Ok(TaskPlan {
                    steps,
                    grasp: Some(ChosenGrasp {
                        hand: problem.hand.clone(),
                        index: s.index,
                        rank: rank_pos + 1,
                        tested: rank_pos + 1,
                        failed_plans: failures.len(),
                    }),
                    final_q,
                    times,
                });
            }
            Err(e @ Error::PlanningDeadline { .. }) => return Err(e),
            Err(e) => {
                tracing::debug!(
                    "grasp {} of hand {} valid but not plannable: {e}",
                    s.index,
                    problem.hand
                );
                failures.push(if merging {
                    format!(
                        "grasp {} of hand {} (rank {}): {e}",
                        s.index,
                        problem.hand,
                        rank_pos + 1
                    )
                } else {
                    format!("grasp {} (rank {}): {e}", s.index, rank_pos + 1)
                });
                if failures.len() >= params.motion.max_grasps {
                    break;
                }
            }
        }
    }
    let summary = usable
        .iter()
        .map(|&c| {
            let r = &rejections[c];
            format!(
                "{} grasps tested for {} with hand {}{}: {} hit an obstacle, {} out of reach, {} arm in collision",
                tested_by[c], object, candidates[c].problem.hand, candidates[c].note, r[0], r[1], r[2]
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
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
/// container's opening: a ring of headings about the vertical ([`drop_poses`]).
pub(crate) fn drop_palms(
    scene: &PlanningScene,
    container: &str,
    grasp: &Grasp,
    object_pose: &Pose,
    clearance: f64,
) -> Result<Vec<Pose>> {
    Ok(drop_poses(scene, container, object_pose, clearance)?
        .into_iter()
        .map(|pose| pose * grasp.hand_pose)
        .collect())
}

/// Headings about the vertical of the object held above a container's opening.
pub(crate) const DROP_HEADINGS: usize = 12;

/// The object's poses (robot frame) above the container's opening, `clearance` above its rim:
/// upright as in `object_pose`, turned about the vertical to each of [`DROP_HEADINGS`]
/// headings, its centre over the opening's.
pub(crate) fn drop_poses(
    scene: &PlanningScene,
    container: &str,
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
    for k in 0..DROP_HEADINGS {
        let yaw = UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            k as f64 * std::f64::consts::TAU / DROP_HEADINGS as f64,
        );
        let rotation = yaw * object_pose.rotation;
        // Lowest point of the object at this orientation, relative to its frame.
        let low = object_aabb
            .vertices()
            .iter()
            .map(|v| (rotation * v.coords).z)
            .fold(f64::INFINITY, f64::min);
        out.push(Pose::from_parts(
            Translation3::new(centre.x, centre.y, top.maxs.z + clearance - low),
            rotation,
        ));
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
            clearance: HELD_CLEARANCE,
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
