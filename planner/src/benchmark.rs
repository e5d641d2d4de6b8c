//! The paper's benchmark (section IV-A, Fig. 9): in random scenes, how many grasps are tested
//! until the first valid one when they are tried in a random order ("naive", the mean over
//! several orders) and in the order of the grasp-scoring function ("scored").
//!
//! Per scene the benchmark also times the online pipeline the way a user meets it: distance
//! map, scoring, validation in rank order, and the smoothed RRT-Connect path to the chosen
//! grasp's pre-grasp pose.

use std::collections::HashMap;
use std::time::Instant;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robots::Robot;
use serde::Serialize;

use crate::motion::plan_reach;
use crate::params::PlannerParams;
use crate::ranking::rank;
use crate::validation::GraspProblem;
use crate::Result;
use grasp::grasp_set::GraspSet;
use scene::scene::{PlanningScene, Scene};
use scene::scene_generator::{random_scene, RandomSceneParams};

/// What to run for one robot and object.
#[derive(Debug, Clone)]
pub struct BenchmarkSpec {
    /// The hand ranked.
    pub hand: String,
    /// The chain moving it (`None`: the hand's own).
    pub chain: Option<String>,
    /// The object.
    pub object: String,
    /// The named start pose of the robot.
    pub start_pose: String,
    /// How scenes are made.
    pub scenes: RandomSceneParams,
    /// Number of scenes (with at least one valid grasp) to measure.
    pub count: usize,
    /// Seed of the first scene; scene n uses a seed derived from it.
    pub seed: u64,
    /// Random orders per scene for the naive result.
    pub naive_orders: usize,
    /// Scenes generated at most, in case most have no valid grasp.
    pub max_generated: usize,
}

/// The result in one scene.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SceneResult {
    /// The scene's seed (`planner scene --seed` regenerates it).
    pub seed: u64,
    /// Obstacles placed.
    pub obstacles: usize,
    /// First-valid index (1-based) of each random order.
    pub naive: Vec<usize>,
    /// Their mean.
    pub naive_mean: f64,
    /// First-valid index in rank order (1-based).
    pub scored: usize,
    /// naive_mean / scored.
    pub ratio: f64,
    /// Seconds: distance map.
    pub distance_map_s: f64,
    /// Seconds: scoring.
    pub scoring_s: f64,
    /// Seconds: validation in rank order up to the first valid grasp.
    pub validation_s: f64,
    /// Seconds: RRT-Connect and smoothing to the pre-grasp (including valid grasps whose path
    /// failed before one succeeded).
    pub reach_s: f64,
    /// Seconds from the scene to a validated grasp with a smoothed path.
    pub total_s: f64,
    /// Whether a path was found for one of the first valid grasps.
    pub reached: bool,
}

/// The benchmark for one robot and object.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ObjectResult {
    /// Robot model.
    pub robot: String,
    /// Hand.
    pub hand: String,
    /// Object.
    pub object: String,
    /// Grasps in the set.
    pub grasps: usize,
    /// Scenes generated but left out: no grasp valid, or the robot's start pose collides.
    pub skipped: usize,
    /// The measured scenes.
    pub scenes: Vec<SceneResult>,
    /// The summary.
    pub summary: Summary,
}

/// The paper's figures for one robot and object, and ours.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// Scenes measured.
    pub scenes: usize,
    /// Share of scenes where the scored index is below the naive mean.
    pub beat_share: f64,
    /// Mean over scenes of naive_mean / scored.
    pub mean_ratio: f64,
    /// Median of that ratio.
    pub median_ratio: f64,
    /// Smallest scored index seen.
    pub best_scored: usize,
    /// Mean scored index.
    pub mean_scored: f64,
    /// Mean naive index.
    pub mean_naive: f64,
    /// Median seconds of the distance map plus scoring.
    pub median_map_and_scores_s: f64,
    /// Median seconds from scene to validated grasp with a smoothed path.
    pub median_total_s: f64,
    /// Share of scenes with a path to one of the first valid grasps.
    pub reached_share: f64,
}

/// The median of some values (0 for none), as the box plots compute it.
pub fn median(values: &[f64]) -> f64 {
    box_stats(values).map_or(0.0, |b| b.median)
}

fn summarise(scenes: &[SceneResult]) -> Summary {
    let n = scenes.len().max(1) as f64;
    let ratios: Vec<f64> = scenes.iter().map(|s| s.ratio).collect();
    Summary {
        scenes: scenes.len(),
        beat_share: scenes
            .iter()
            .filter(|s| (s.scored as f64) < s.naive_mean)
            .count() as f64
            / n,
        mean_ratio: ratios.iter().sum::<f64>() / n,
        median_ratio: median(&ratios),
        best_scored: scenes.iter().map(|s| s.scored).min().unwrap_or(0),
        mean_scored: scenes.iter().map(|s| s.scored as f64).sum::<f64>() / n,
        mean_naive: scenes.iter().map(|s| s.naive_mean).sum::<f64>() / n,
        median_map_and_scores_s: median(
            &scenes
                .iter()
                .map(|s| s.distance_map_s + s.scoring_s)
                .collect::<Vec<_>>(),
        ),
        median_total_s: median(&scenes.iter().map(|s| s.total_s).collect::<Vec<_>>()),
        reached_share: scenes.iter().filter(|s| s.reached).count() as f64 / n,
    }
}

/// The seed of the n-th generated scene of a run seeded with `seed`.
pub fn scene_seed(seed: u64, n: usize) -> u64 {
    seed.wrapping_mul(1_000_003).wrapping_add(n as u64)
}

/// Runs the benchmark for one robot, hand and object; `progress(done, total)` after each
/// measured scene.
pub fn run_object(
    robot: &Robot,
    set: &GraspSet,
    spec: &BenchmarkSpec,
    params: &PlannerParams,
    progress: &dyn Fn(usize, usize),
) -> Result<ObjectResult> {
    let start = robot.named_pose(&spec.start_pose)?;
    let mut scenes = Vec::new();
    let mut skipped = 0;
    let mut generated = 0;
    while scenes.len() < spec.count && generated < spec.max_generated {
        let seed = scene_seed(spec.seed, generated);
        generated += 1;
        let scene = random_scene(&spec.scenes, &spec.object, seed)?;
        match run_scene(robot, set, spec, params, &scene, seed, &start)? {
            Some(r) => {
                scenes.push(r);
                progress(scenes.len(), spec.count);
            }
            None => skipped += 1,
        }
    }
    Ok(ObjectResult {
        robot: robot.name().to_string(),
        hand: spec.hand.clone(),
        object: spec.object.clone(),
        grasps: set.len(),
        skipped,
        summary: summarise(&scenes),
        scenes,
    })
}

/// One scene: `None` when the start configuration collides or no grasp is valid.
pub fn run_scene(
    robot: &Robot,
    set: &GraspSet,
    spec: &BenchmarkSpec,
    params: &PlannerParams,
    scene: &Scene,
    seed: u64,
    start: &[f64],
) -> Result<Option<SceneResult>> {
    let t0 = Instant::now();
    let planning = PlanningScene::new(scene, &spec.object)?;
    let problem = GraspProblem::new(
        robot,
        &spec.hand,
        spec.chain.as_deref(),
        set,
        &planning,
        start,
    )?;
    if problem.world().collision(start).is_some() {
        return Ok(None);
    }
    let ranking = rank(&problem, params)?;
    // Scored: validate in rank order, timed.
    let t_val = Instant::now();
    let mut valid: HashMap<usize, bool> = HashMap::new();
    let mut scored = None;
    let mut first = None;
    for (k, s) in ranking.scores.iter().enumerate() {
        let v = problem.validate(s.index, &params.validation)?;
        valid.insert(s.index, v.is_ok());
        if let Ok(g) = v {
            scored = Some(k + 1);
            first = Some((k, g));
            break;
        }
    }
    let validation_s = t_val.elapsed().as_secs_f64();
    let (Some(scored), Some((first_rank, first_grasp))) = (scored, first) else {
        return Ok(None);
    };
    // The path to the first valid grasp, or the next ones if it fails.
    let t_reach = Instant::now();
    // A path found or not is the result; the safety deadline is not a result but a failure of
    // the run, so it ends the benchmark instead of counting as "not reached".
    let reaches = |g: &crate::validation::ValidGrasp| match plan_reach(&problem, g, params) {
        Ok(_) => Ok(true),
        Err(e @ crate::Error::PlanningDeadline { .. }) => Err(e),
        Err(_) => Ok(false),
    };
    let mut reached = reaches(&first_grasp)?;
    let mut tried = 1;
    for s in &ranking.scores[first_rank + 1..] {
        if reached || tried >= params.motion.max_grasps {
            break;
        }
        if let Ok(g) = problem.validate(s.index, &params.validation)? {
            tried += 1;
            reached = reaches(&g)?;
        }
    }
    let reach_s = t_reach.elapsed().as_secs_f64();
    let total_s = t0.elapsed().as_secs_f64();
    // Naive: random orders, validity memoised (it does not depend on the order).
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e61_6976_6521);
    let mut naive = Vec::new();
    for _ in 0..spec.naive_orders {
        let mut order: Vec<usize> = (0..set.len()).collect();
        order.shuffle(&mut rng);
        let mut index = None;
        for (k, &i) in order.iter().enumerate() {
            let ok = match valid.get(&i) {
                Some(&ok) => ok,
                None => {
                    let ok = problem.validate(i, &params.validation)?.is_ok();
                    valid.insert(i, ok);
                    ok
                }
            };
            if ok {
                index = Some(k + 1);
                break;
            }
        }
        // A valid grasp exists (the scored order found one), so every order finds one.
        naive.push(index.unwrap_or(set.len()));
    }
    let naive_mean = naive.iter().sum::<usize>() as f64 / naive.len().max(1) as f64;
    Ok(Some(SceneResult {
        seed,
        obstacles: scene
            .bodies
            .iter()
            .filter(|b| b.kind == scene::scene::BodyKind::Obstacle)
            .count(),
        naive,
        naive_mean,
        scored,
        ratio: naive_mean / scored as f64,
        distance_map_s: ranking.distance_map_seconds,
        scoring_s: ranking.scoring_seconds,
        validation_s,
        reach_s,
        total_s,
        reached,
    }))
}

/// The paper's figures (section IV-A): share of scenes where scoring beat naive, and the mean
/// ratio, for (robot, object).
pub fn paper_figures(robot: &str, object: &str) -> Option<(f64, f64)> {
    let table = [
        ("hrp2", "object1", 0.98, 57.06),
        ("hrp2", "object2", 1.00, 11.51),
        ("hrp2", "object3", 0.98, 10.59),
        ("puma560_barrett", "object1", 0.96, 6.861),
        ("puma560_barrett", "object2", 0.72, 3.101),
        ("puma560_barrett", "object3", 0.98, 12.54),
    ];
    table
        .iter()
        .find(|(r, o, _, _)| *r == robot && *o == object)
        .map(|&(_, _, share, ratio)| (share, ratio))
}

/// Five-number summary plus mean of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxStats {
    /// Smallest value.
    pub min: f64,
    /// First quartile (25th percentile).
    pub q1: f64,
    /// Median (50th percentile).
    pub median: f64,
    /// Third quartile (75th percentile).
    pub q3: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Number of values.
    pub n: usize,
}

/// Computes the box plot statistics of `values`.
///
/// Quartiles use linear interpolation between order statistics, like
/// numpy's default `percentile(..., method="linear")`: with the values
/// sorted as `x[0] <= ... <= x[n-1]`, the `p`-quantile is at position
/// `h = p * (n - 1)` and equals `x[floor(h)] + (h - floor(h)) *
/// (x[floor(h) + 1] - x[floor(h)])`. For `[1, 2, 3, 4]` this gives
/// q1 = 1.75, median = 2.5 and q3 = 3.25.
///
/// Returns `None` for an empty slice, and also if any value is NaN (which
/// has no place in an ordering); `figures::plot::box_plot` reports NaN as an error
/// before it gets here.
pub fn box_stats(values: &[f64]) -> Option<BoxStats> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let quantile = |p: f64| {
        let h = p * (n - 1) as f64;
        let lo = h.floor() as usize;
        let hi = (lo + 1).min(n - 1);
        sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
    };
    Some(BoxStats {
        min: sorted[0],
        q1: quantile(0.25),
        median: quantile(0.5),
        q3: quantile(0.75),
        max: sorted[n - 1],
        mean: sorted.iter().sum::<f64>() / n as f64,
        n,
    })
}
