//! The ranking of a grasp set in a scene (paper section II-D): the distance map of the scene's
//! target and G for every grasp, seen from where the arm reaches from.

use std::time::Instant;

use crate::distance_map::{self, DistanceMap};
use crate::params::PlannerParams;
use crate::scoring::{score_grasps, GraspScore};
use crate::validation::GraspProblem;
use crate::Result;

/// The ranking of a grasp set in a scene.
#[derive(Debug, Clone)]
pub struct Ranking {
    /// Grasps best first.
    pub scores: Vec<GraspScore>,
    /// The distance map G_e was read from.
    pub map: DistanceMap,
    /// Seconds for the distance map.
    pub distance_map_seconds: f64,
    /// Seconds for scoring.
    pub scoring_seconds: f64,
}

impl Ranking {
    /// The grasp indices, best first.
    pub fn order(&self) -> Vec<usize> {
        self.scores.iter().map(|s| s.index).collect()
    }
}

/// Scores every grasp of the problem's set for its scene's target, seen from where the arm
/// reaches from ([`GraspProblem::reach_origin`]).
pub fn rank(problem: &GraspProblem, params: &PlannerParams) -> Result<Ranking> {
    let t = Instant::now();
    let map = scene_map(problem, params)?;
    let distance_map_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let scores = scores_in(problem, &map, params)?;
    Ok(Ranking {
        scores,
        map,
        distance_map_seconds,
        scoring_seconds: t.elapsed().as_secs_f64(),
    })
}

/// The distance map of the problem's scene: its target among its obstacles. It depends on the
/// scene alone, not on the hand, so that the grasps of every hand in one scene are scored on
/// one map.
pub fn scene_map(problem: &GraspProblem, params: &PlannerParams) -> Result<DistanceMap> {
    let scene = problem.scene;
    distance_map::compute(
        &scene.target,
        &scene.target_pose,
        &scene.obstacles,
        &params.distance_map,
    )
}

/// The scores of every grasp of the problem's set on the distance map `map` of its scene
/// ([`scene_map`]), best first, G_b seen from where the problem's arm reaches from: what
/// [`rank`] sorts, and what a choice among hands merges (G is one formula for every hand, each
/// with its own arm's G_b).
pub fn scores_in(
    problem: &GraspProblem,
    map: &DistanceMap,
    params: &PlannerParams,
) -> Result<Vec<GraspScore>> {
    let scoring = params.scoring.for_hand(problem.robot.name(), &problem.hand);
    let reach_from = problem.reach_origin(scoring.reach_from.as_deref())?;
    score_grasps(
        problem.set,
        &problem.scene.target_pose,
        &reach_from,
        map,
        &scoring,
    )
}
