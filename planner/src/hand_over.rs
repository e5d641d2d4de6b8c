//! The paper's regrasp (section IV-B): one hand picks the object, holds it up at a hand-over
//! pose in front of the chest, the other hand grasps it there, the first lets go and moves
//! away, and the second carries it to the place pose.

use std::time::Instant;

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use robots::{IkMode, Pose, Robot};

use crate::motion::{
    chain_dofs, connect, end_of, moved, palm_ik, pick_dofs, pregrasp_palm, straight, with_dofs,
    Steps,
};
use crate::params::PlannerParams;
use crate::pick::{
    deliver, drop_poses, pick_up, plan_in_merged_order, plan_in_rank_order, retreat, Candidate,
    Grip, Planned, DROP_HEADINGS,
};
use crate::task_plan::{Destination, TaskPlan};
use crate::validation::{GraspProblem, ValidGrasp};
use crate::{Error, Result};
use grasp::grasp_set::Grasp;
use scene::scene::{PlanningScene, Scene};

pub use crate::task_plan::HandUse;

/// A hand-over (the paper's regrasp task): the giving hand picks the object and holds it up
/// at the hand-over point, the taking hand grasps it there, the giving hand lets go and
/// returns to where it started, and the taking hand takes the object to `destination`.
#[derive(Debug, Clone)]
pub struct HandOverTask<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object (a body of the scene).
    pub object: &'a str,
    /// The hand that picks it.
    pub giver: HandUse<'a>,
    /// The hand that takes it over.
    pub taker: HandUse<'a>,
    /// Where the hands meet, robot frame: the object's centre is held there.
    pub hand_over_point: nalgebra::Point3<f64>,
    /// Where the taking hand puts the object.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

impl HandOverTask<'_> {
    /// Where the object's centre is held at the hand-over: the hand-over point, lowered by
    /// [`DROP_HAND_OVER_LOWER`] for a drop.
    pub fn meeting_point(&self) -> nalgebra::Point3<f64> {
        match self.destination {
            Destination::Drop { .. } => self.hand_over_point - Vector3::z() * DROP_HAND_OVER_LOWER,
            Destination::Place { .. } => self.hand_over_point,
        }
    }
}

/// How much lower than the hand-over point the object is handed over for a drop (m). An object
/// picked from a table is mostly held from above, and the giving palm above it at the
/// hand-over point is at the HRP2's shoulder height, where the taking arm (on its own chain,
/// the chest held by the giving one) reaches none of its grasps that can drop the object; a
/// hand's width lower it does (docs/tasks.md).
pub const DROP_HAND_OVER_LOWER: f64 = 0.12;

/// Candidate object poses at the hand-over, robot frame: the object's centre at `point`, its
/// orientation the one it was picked in, tilted by a quarter or half turn (or not) and turned
/// about the vertical.
pub(crate) fn hand_over_poses(scene: &PlanningScene, point: &nalgebra::Point3<f64>) -> Vec<Pose> {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let centre = scene.target.shape.compute_local_aabb().center();
    let tilts = [
        UnitQuaternion::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -FRAC_PI_2),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    ];
    let mut out = Vec::new();
    for tilt in tilts {
        for k in 0..HAND_OVER_HEADINGS {
            let yaw = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                k as f64 * TAU / HAND_OVER_HEADINGS as f64,
            );
            let rotation = yaw * tilt * scene.target_pose.rotation;
            let at = point.coords - rotation * centre.coords;
            out.push(Pose::from_parts(Translation3::from(at), rotation));
        }
    }
    out
}

/// Whether the giving arm reaches `palm` from `near` at all (collisions not checked), by IK
/// with validation's restarts stopping at the first solution: a cheap test before the plan's
/// IK with all its restarts ([`palm_ik`]), whose first starts are the same.
fn reaches(
    problem: &GraspProblem,
    palm: &Pose,
    near: &[f64],
    params: &PlannerParams,
) -> Result<()> {
    let mut opts = params.validation.ik.clone();
    opts.mode = IkMode::First;
    problem
        .robot
        .ik_palm_on(&problem.hand, &problem.chain, palm, near, &opts)
        .map(|_| ())
        .map_err(|e| Error::Unreachable(format!("the hand-over pose: {e}")))
}

/// How well a grasp's approach at `object_pose` points along `towards` (1: exactly).
pub(crate) fn facing(object_pose: &Pose, grasp: &Grasp, towards: &Vector3<f64>) -> f64 {
    ((object_pose * grasp.hand_pose).rotation * Vector3::z()).dot(towards)
}

/// The label of the step that carries the object to the hand-over.
pub const HAND_OVER_CARRY_LABEL: &str = "carry to the hand-over";

/// Headings about the vertical of each tilt of the object at the hand-over.
pub(crate) const HAND_OVER_HEADINGS: usize = 8;

/// Hand-over grasp pairs tried for each grasp of the giving hand before the next one.
pub(crate) const HAND_OVER_TRIES: usize = 12;

/// Grasps of the taking hand tried at one hand-over pose before the next pose.
pub(crate) const HAND_OVER_TRIES_PER_POSE: usize = 2;

/// Plans a hand-over; see [`HandOverTask`]. The giving hand's grasps are taken in rank order
/// as in [`plan_pick`](crate::pick::plan_pick); for each, the hand-over poses with the giving palm facing the taking
/// hand come first, and the taking hand's grasps are those valid at the destination too
/// (so that it can put the object down as it holds it), facing the giving hand first.
pub fn plan_hand_over(
    robot: &Robot,
    task: &HandOverTask,
    params: &PlannerParams,
) -> Result<TaskPlan> {
    let t0 = Instant::now();
    check_hands(robot, &task.giver, &task.taker)?;
    let scene = PlanningScene::new(task.scene, task.object)?;
    let prepared = Prepared::new(robot, task, &scene, params)?;
    plan_in_rank_order(&prepared.problem, task.object, params, t0, |valid| {
        prepared.attempt(task, valid).plan(params)
    })
}

/// A hand-over whose giving hand the planner chooses: one of `pairs` of (giving, taking)
/// hands, the giving hand picks the object and hands it over to its taking hand at the
/// hand-over point, which takes it to `destination`.
#[derive(Debug, Clone)]
pub struct AnyHandOver<'a> {
    /// The scene, world frame.
    pub scene: &'a Scene,
    /// The object (a body of the scene).
    pub object: &'a str,
    /// The (giving, taking) hands to choose from; ties of G go to the pair listed first.
    pub pairs: Vec<(HandUse<'a>, HandUse<'a>)>,
    /// Where the hands meet, robot frame: the object's centre is held there.
    pub hand_over_point: nalgebra::Point3<f64>,
    /// Where the taking hand puts the object.
    pub destination: Destination,
    /// The robot's current configuration.
    pub start: &'a [f64],
}

/// Plans a hand-over with the pair of hands the planner chooses: the grasps of the giving
/// hands of every pair are ranked together, each scored with its own arm's G_b, and validated
/// in that merged order; the first valid one whose hand-over (to its pair's taking hand) can be
/// planned is taken, as [`plan_hand_over`] does for one pair. A pair that cannot hand over
/// (one hand twice, arms that share joints, no grasp of the taking hand valid at the place
/// pose) is left out, and the error says why if none is left.
pub fn plan_hand_over_any(
    robot: &Robot,
    task: &AnyHandOver,
    params: &PlannerParams,
) -> Result<TaskPlan> {
    let t0 = Instant::now();
    let scene = PlanningScene::new(task.scene, task.object)?;
    let tasks: Vec<HandOverTask> = task
        .pairs
        .iter()
        .map(|(giver, taker)| HandOverTask {
            scene: task.scene,
            object: task.object,
            giver: *giver,
            taker: *taker,
            hand_over_point: task.hand_over_point,
            destination: task.destination.clone(),
            start: task.start,
        })
        .collect();
    let mut prepared = Vec::new();
    let mut left_out = Vec::new();
    for t in &tasks {
        let ready = check_hands(robot, &t.giver, &t.taker)
            .and_then(|()| Prepared::new(robot, t, &scene, params));
        match ready {
            Ok(p) => prepared.push((t, p)),
            Err(e @ (Error::InvalidInput(_) | Error::NoValidGrasp(_))) => {
                left_out.push(format!("from {} to {}: {e}", t.giver.hand, t.taker.hand));
            }
            Err(e) => return Err(e),
        }
    }
    if prepared.is_empty() {
        return Err(Error::NoValidGrasp(format!(
            "no pair of hands can hand {} over: {}",
            task.object,
            left_out.join("; ")
        )));
    }
    let candidates: Vec<Candidate> = prepared
        .iter()
        .map(|(t, p)| Candidate {
            problem: &p.problem,
            note: format!(" handing over to {}", t.taker.hand),
        })
        .collect();
    plan_in_merged_order(&candidates, task.object, params, t0, |c, valid| {
        let (t, p) = &prepared[c];
        p.attempt(t, valid).plan(params)
    })
}

/// Checks that the giving and the taking hand can hand over: two hands, each moving on its own
/// chain (the giving hand must hold still while the taking one closes, and the other way
/// round).
fn check_hands(robot: &Robot, giver: &HandUse, taker: &HandUse) -> Result<()> {
    let giver_hand = robot.hand(giver.hand)?;
    let taker_hand = robot.hand(taker.hand)?;
    if giver_hand.name == taker_hand.name {
        return Err(Error::InvalidInput(format!(
            "a hand-over needs two hands; both are '{}'",
            giver.hand
        )));
    }
    let giver_own = robot.chain(&giver_hand.chain)?;
    let taker_own = robot.chain(&taker_hand.chain)?;
    if giver_own.dofs.iter().any(|d| taker_own.dofs.contains(d)) {
        return Err(Error::InvalidInput(format!(
            "hands {} and {} share joints in their chains ({}, {}); a hand-over needs two arms \
             that move independently",
            giver.hand, taker.hand, giver_hand.chain, taker_hand.chain
        )));
    }
    Ok(())
}

/// What a hand-over of one pair of hands needs before its giving hand's grasps are tried: the
/// giving hand's grasp problem, the taking hand's grasps that can put the object down, and the
/// direction from the giving palm towards the taking one.
struct Prepared<'s> {
    problem: GraspProblem<'s>,
    place_ok: Vec<usize>,
    towards: Vector3<f64>,
}

impl<'s> Prepared<'s> {
    fn new(
        robot: &'s Robot,
        task: &HandOverTask<'s>,
        scene: &'s PlanningScene,
        params: &PlannerParams,
    ) -> Result<Self> {
        let (giver, taker) = (&task.giver, &task.taker);
        let problem =
            GraspProblem::new(robot, giver.hand, giver.chain, giver.set, scene, task.start)?;
        // The taking hand's grasps that can put the object down at a place pose (with the
        // giving arm back where it started); every grasp for a drop.
        let place_ok: Vec<usize> = match &task.destination {
            Destination::Place { pose } => {
                let placed = scene.with_target_pose(scene.robot_base.inverse() * pose);
                let at_place = GraspProblem::new(
                    robot,
                    taker.hand,
                    taker.chain,
                    taker.set,
                    &placed,
                    task.start,
                )?;
                let mut ok = Vec::new();
                for i in 0..taker.set.len() {
                    if at_place.validate(i, &params.validation)?.is_ok() {
                        ok.push(i);
                    }
                }
                if ok.is_empty() {
                    return Err(Error::NoValidGrasp(format!(
                        "none of the {} grasps of hand {} can put {} down at the place pose",
                        taker.set.len(),
                        taker.hand,
                        task.object
                    )));
                }
                ok
            }
            Destination::Drop { container } => {
                let t = Instant::now();
                let ok = drop_ok(robot, task, scene, container, params)?;
                tracing::debug!(
                    "{} of {} grasps of hand {} hold {} above {container} ({:.3} s)",
                    ok.len(),
                    taker.set.len(),
                    taker.hand,
                    task.object,
                    t.elapsed().as_secs_f64()
                );
                if ok.is_empty() {
                    return Err(Error::NoValidGrasp(format!(
                        "none of the {} grasps of hand {} can hold {} above {container}",
                        taker.set.len(),
                        taker.hand,
                        task.object
                    )));
                }
                ok
            }
        };
        // From the giving palm towards the taking one, at the start.
        let towards = (robot.palm_pose(taker.hand, task.start)?.translation.vector
            - robot.palm_pose(giver.hand, task.start)?.translation.vector)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::y);
        Ok(Prepared {
            problem,
            place_ok,
            towards,
        })
    }

    /// The hand-over of `task` from the valid grasp `valid` of the giving hand.
    fn attempt<'t>(
        &'t self,
        task: &'t HandOverTask<'t>,
        valid: &'t ValidGrasp,
    ) -> HandOverAttempt<'t, 't> {
        HandOverAttempt {
            task,
            problem: &self.problem,
            valid,
            place_ok: &self.place_ok,
            towards: self.towards,
        }
    }
}

/// The grasps of the taking hand that can hold the object above the container's opening, as
/// it will drop it ([`drop_poses`]): valid there (the hand hits nothing, open or closed, and
/// the taking arm on its chain reaches it free of collision, the giving arm where it started)
/// at one of [`DROP_FILTER_HEADINGS`] headings of the object about the vertical. In set order.
fn drop_ok(
    robot: &Robot,
    task: &HandOverTask,
    scene: &PlanningScene,
    container: &str,
    params: &PlannerParams,
) -> Result<Vec<usize>> {
    let taker = &task.taker;
    let poses = drop_poses(
        scene,
        container,
        &scene.target_pose,
        params.motion.drop_clearance,
    )?;
    let mut ok = vec![false; taker.set.len()];
    for pose in poses.iter().step_by(DROP_HEADINGS / DROP_FILTER_HEADINGS) {
        let above = scene.with_target_pose(*pose);
        let at_drop = GraspProblem::new(
            robot,
            taker.hand,
            taker.chain,
            taker.set,
            &above,
            task.start,
        )?;
        for (i, done) in ok.iter_mut().enumerate() {
            if !*done && at_drop.validate(i, &params.validation)?.is_ok() {
                *done = true;
            }
        }
    }
    Ok((0..taker.set.len()).filter(|&i| ok[i]).collect())
}

/// Headings of the object above a container at which [`drop_ok`] tries the taking hand's
/// grasps (evenly spaced, every `DROP_HEADINGS / DROP_FILTER_HEADINGS`-th of the drop's).
const DROP_FILTER_HEADINGS: usize = 12;

/// A hand-over planned from one valid grasp of the giving hand.
pub(crate) struct HandOverAttempt<'t, 'a> {
    task: &'t HandOverTask<'a>,
    problem: &'t GraspProblem<'t>,
    valid: &'t ValidGrasp,
    place_ok: &'t [usize],
    towards: Vector3<f64>,
}

impl HandOverAttempt<'_, '_> {
    /// The giving hand's grip on the object.
    fn giver_grip(&self) -> Grip<'_, '_> {
        Grip {
            problem: self.problem,
            grasp: &self.problem.set.grasps[self.valid.index],
            object: self.task.object,
        }
    }

    fn plan(&self, params: &PlannerParams) -> Result<Planned> {
        let (task, problem) = (self.task, self.problem);
        let robot = problem.robot;
        let scene = problem.scene;
        let giver_grip = self.giver_grip();
        let mut steps = Steps::new(robot, &params.motion);
        let lifted = pick_up(&mut steps, &giver_grip, self.valid, task.start, params)?;
        let carry_world = giver_grip.holding_world();
        let mut poses = hand_over_poses(scene, &task.meeting_point());
        poses.sort_by(|a, b| {
            facing(b, giver_grip.grasp, &self.towards).total_cmp(&facing(
                a,
                giver_grip.grasp,
                &self.towards,
            ))
        });
        // Why the last hand-over pose out of the giving arm's reach was, and why the last
        // exchange tried failed: the latter says more.
        let mut unreached = None;
        let mut last_error = None;
        let (mut reached, mut tries) = (0, 0);
        for object_pose in &poses {
            let mut tries_here = 0;
            let palm = object_pose * giver_grip.grasp.hand_pose;
            // Most hand-over poses are out of the giving arm's reach, which the full IK below
            // tells only after every one of its restarts: a pose that validation's few
            // restarts (the same first starts) do not reach at all is taken as out of reach.
            if let Err(e) = reaches(problem, &palm, &lifted.q, params) {
                unreached = Some(e);
                continue;
            }
            let q_meet = match palm_ik(
                problem,
                &carry_world,
                &palm,
                &lifted.q,
                &params.validation.ik,
                "the hand-over pose",
            ) {
                Ok(q) => q,
                Err(e) => {
                    unreached = Some(e);
                    continue;
                }
            };
            reached += 1;
            let meeting = scene.with_target_pose(*object_pose);
            let taker_hand = robot.hand(task.taker.hand)?;
            let mut taker = GraspProblem::new(
                robot,
                task.taker.hand,
                Some(&taker_hand.chain),
                task.taker.set,
                &meeting,
                &q_meet,
            )?;
            taker.holding_links = giver_grip.hand_links();
            let mut order = self.place_ok.to_vec();
            let away = -self.towards;
            let score = |i: usize| facing(object_pose, &task.taker.set.grasps[i], &away);
            order.sort_by(|&a, &b| score(b).total_cmp(&score(a)));
            for i in order {
                let Ok(taken) = taker.validate(i, &params.validation)? else {
                    continue;
                };
                let mut attempt = steps.clone();
                match self.exchange(&mut attempt, &taker, &taken, &lifted.q, &q_meet, params) {
                    Ok(q_end) => return Ok((attempt.list, q_end, lifted.approach_seconds)),
                    // The safety deadline fails the task, not just this grasp pair.
                    Err(e @ Error::PlanningDeadline { .. }) => return Err(e),
                    Err(e) => {
                        tracing::debug!("hand-over with grasp {i} of {}: {e}", task.taker.hand);
                        last_error = Some(e);
                    }
                }
                tries += 1;
                tries_here += 1;
                if tries >= HAND_OVER_TRIES || tries_here >= HAND_OVER_TRIES_PER_POSE {
                    break;
                }
            }
            if tries >= HAND_OVER_TRIES {
                break;
            }
        }
        Err(match (last_error, reached, unreached) {
            (Some(e), _, _) => e,
            (None, 0, Some(e)) => e,
            _ => Error::Unreachable(format!(
                "no grasp of hand {} that {} takes {} at the {reached} of {} hand-over poses \
                 the giving arm reaches",
                task.taker.hand,
                match task.destination {
                    Destination::Drop { .. } => "can drop it",
                    Destination::Place { .. } => "can put it down",
                },
                task.object,
                poses.len()
            )),
        })
    }

    /// From the object lifted (`q_lift`): carry it to the hand-over (`q_meet`), the taking
    /// hand grasps it (`taken`), the giving one lets go, retreats and returns, and the taking
    /// one delivers it. Returns the final configuration.
    fn exchange(
        &self,
        steps: &mut Steps,
        taker: &GraspProblem,
        taken: &ValidGrasp,
        q_lift: &[f64],
        q_meet: &[f64],
        params: &PlannerParams,
    ) -> Result<Vec<f64>> {
        let (task, giver) = (self.task, self.problem);
        let (robot, scene, m) = (giver.robot, giver.scene, &params.motion);
        let giver_grip = self.giver_grip();
        let taker_grip = Grip {
            problem: taker,
            grasp: &taker.set.grasps[taken.index],
            object: task.object,
        };
        // The giving hand holds the object up at the hand-over point.
        let carry_world = giver_grip.holding_world();
        let (carry, _) = connect(&carry_world, &chain_dofs(giver)?, q_lift, q_meet, &m.rrt)?;
        steps.motion(HAND_OVER_CARRY_LABEL, &carry)?;
        // The taking hand opens, approaches, moves in (it may touch the object now) and closes.
        let taker_arm = chain_dofs(taker)?;
        let q_taker_open = taker.with_hand(q_meet, &taker_grip.grasp.preshape_joints);
        let open = straight(
            &carry_world,
            &taker.hand_dofs,
            q_meet,
            &q_taker_open,
            "opening the taking hand",
            &m.rrt,
        )?;
        steps.open(&taker.hand, &open)?;
        // Held up in front of the chest the taking arm may be near the end of its reach:
        // back off less when the full distance is out of it.
        let mut q_pre = Err(Error::Unreachable(
            "the taking hand's pre-grasp pose".into(),
        ));
        for fraction in [1.0, 0.5, 0.25] {
            let pre = pregrasp_palm(&taken.palm, fraction * m.pregrasp_distance);
            q_pre = palm_ik(
                taker,
                &carry_world,
                &pre,
                &taken.q_open,
                &params.validation.ik,
                "the taking hand's pre-grasp pose",
            );
            if q_pre.is_ok() {
                break;
            }
        }
        let q_pre = q_pre?;
        let (approach, _) = connect(&carry_world, &taker_arm, &q_taker_open, &q_pre, &m.rrt)?;
        steps.motion("approach the hand-over", &approach)?;
        let meet_world = giver_grip.holding_world_touching(Vec::new(), taker_grip.hand_links());
        let move_in = straight(
            &meet_world,
            &taker_arm,
            &q_pre,
            &taken.q_open,
            "the taking hand moving in",
            &m.rrt,
        )?;
        steps.motion("move in", &move_in)?;
        let close = straight(
            &meet_world,
            &taker.hand_dofs,
            &taken.q_open,
            &taken.q_closed,
            "closing the taking hand",
            &m.rrt,
        )?;
        steps.close(&taker.hand, &close)?;
        steps.attach(&taker.hand, task.object);
        // Now in the taking hand: the giving hand opens (touching it) and lets go.
        let release_world = taker_grip.holding_world_touching(Vec::new(), giver_grip.hand_links());
        let q_released = giver.with_hand(&taken.q_closed, &giver_grip.grasp.preshape_joints);
        let open = straight(
            &release_world,
            &giver.hand_dofs,
            &taken.q_closed,
            &q_released,
            "releasing the giving hand",
            &m.rrt,
        )?;
        steps.open(&giver.hand, &open)?;
        steps.detach(&giver.hand, task.object);
        // The giving hand backs off on its own chain (the body holds still, and so does the
        // object), then its arm returns to where it started.
        let giver_hand = robot.hand(&giver.hand)?;
        let giver_alone = GraspProblem::new(
            robot,
            &giver.hand,
            Some(&giver_hand.chain),
            giver.set,
            taker.scene,
            &q_released,
        )?;
        let palm_now = robot.palm_pose(&giver.hand, &q_released)?;
        let shift = |v: Vector3<f64>| moved(&palm_now, v * m.pregrasp_distance);
        let candidates = [
            pregrasp_palm(&palm_now, m.pregrasp_distance),
            shift(-self.towards),
            shift(-Vector3::x()),
            shift(Vector3::z()),
        ];
        let in_taker = taker_grip.holding_world();
        let own = chain_dofs(&giver_alone)?;
        let back = match retreat(
            &giver_alone,
            &in_taker,
            &release_world,
            &q_released,
            &candidates,
            params,
        ) {
            Ok(b) => b,
            // A 6-DOF arm stretched to the hand-over may reach no exact palm pose nearby:
            // back off in joint space, part of the way to where the arm started, to the
            // first configuration clear of the object.
            Err(e) => [0.2, 0.35, 0.5]
                .iter()
                .find_map(|f| {
                    let part: Vec<f64> = own
                        .iter()
                        .map(|&d| q_released[d] + f * (task.start[d] - q_released[d]))
                        .collect();
                    let goal = with_dofs(&q_released, &own, &part);
                    if !in_taker.is_free(&goal) {
                        return None;
                    }
                    straight(
                        &release_world,
                        &own,
                        &q_released,
                        &goal,
                        "retreating",
                        &m.rrt,
                    )
                    .ok()
                })
                .ok_or(e)?,
        };
        steps.motion("retreat", &back)?;
        let q_back = end_of(&q_released, &back);
        let q_home = with_dofs(&q_back, &own, &pick_dofs(task.start, &own));
        let (home, _) = connect(&in_taker, &own, &q_back, &q_home, &m.rrt)?;
        steps.motion("return", &home)?;
        // The taking hand, on its configured chain, takes the object to the destination.
        let taker_chain = GraspProblem::new(
            robot,
            &taker.hand,
            task.taker.chain,
            taker.set,
            scene,
            &q_home,
        )?;
        let delivery = Grip {
            problem: &taker_chain,
            grasp: taker_grip.grasp,
            object: task.object,
        };
        deliver(steps, &delivery, &q_home, &task.destination, params)
    }
}
