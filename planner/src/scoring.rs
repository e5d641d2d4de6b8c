//! The grasp-scoring function G(O, E, P) of the paper (section II-D):
//! G = exp(c1·G_q) · exp(c2·G_b) · exp(c3·G_e), evaluated for every grasp of a set with the
//! grasps transformed by the object's pose.
//!
//! - G_q: the grasp's force-closure quality ε, from the grasp set.
//! - G_b: the cosine of the angle between the approach direction and the vector from the
//!   robot to the object, so that grasps whose palm faces away from the robot rank higher.
//! - G_e: the environment clearance: the weighted average of the distance map at the k map
//!   points nearest to the grasp's target point (a k-d tree), weights falling off with
//!   distance; for hands configured so ([`ClearanceAt::TargetAndContacts`]), the least of
//!   that value at the target point and at each of the grasp's contacts.

use kiddo::{KdTree, SquaredEuclidean};
use nalgebra::{Point3, Vector3};
use robots::Pose;

use crate::distance_map::DistanceMap;
use crate::{Error, Result};
use grasp::grasp_set::GraspSet;

/// The coefficients of G, the neighbourhood of G_e and where the hand's G_b and G_e look, for
/// one hand of one robot ([`ScoringTable::for_hand`] resolves them from the configuration).
///
/// The defaults (c1 = 10, c2 = 3, c3 = 100, k = 8) were chosen on random scenes of seed 5,
/// never on the benchmark's seed 1: c1 and c3 on 10 scenes each of HRP2 objects 2 and 3 (a
/// larger c3 made scoring beat the random order more often); c2 on 20 scenes each of HRP2
/// objects 1–3 and the Puma's object 2 once G_b was measured from the shoulder
/// ([`ScoringParams::reach_from`]): 0.3, 1, 3 and 10 gave mean ratios 5.81–9.20 for the Puma
/// and 14.4–22.6 for HRP2 object 3, best around 3 (docs/benchmark.md).
#[derive(Debug, Clone, PartialEq)]
pub struct ScoringParams {
    /// c1, the weight of G_q.
    pub c_quality: f64,
    /// c2, the weight of G_b.
    pub c_direction: f64,
    /// c3, the weight of G_e.
    pub c_environment: f64,
    /// k, the number of map points averaged for G_e.
    pub neighbours: usize,
    /// Where "the robot" of G_b is: the link whose origin the arm reaches from (its shoulder);
    /// `None`, the robot's base origin.
    pub reach_from: Option<String>,
    /// Where G_e reads the distance map.
    pub clearance_at: ClearanceAt,
}

/// What one hand of one robot scores with instead of the common settings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HandScoring {
    /// Its [`ScoringParams::reach_from`].
    pub reach_from: Option<String>,
    /// Its [`ScoringParams::clearance_at`], when not the common one.
    pub clearance_at: Option<ClearanceAt>,
}

/// The scoring settings of every hand: the common ones and, per (robot, hand), what differs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScoringTable {
    /// The settings of a hand without an entry in [`ScoringTable::by_hand`].
    pub common: ScoringParams,
    /// Per (robot, hand), what that hand scores with instead.
    pub by_hand: std::collections::BTreeMap<(String, String), HandScoring>,
}

impl ScoringTable {
    /// The parameters for scoring the grasps of `hand` of `robot`: the common ones with the
    /// hand's own settings in place. The one place where per-hand settings are resolved.
    pub fn for_hand(&self, robot: &str, hand: &str) -> ScoringParams {
        let mut p = self.common.clone();
        if let Some(h) = self.by_hand.get(&(robot.to_string(), hand.to_string())) {
            p.reach_from = h.reach_from.clone();
            p.clearance_at = h.clearance_at.unwrap_or(p.clearance_at);
        }
        p
    }
}

/// Where on the object G_e reads the distance map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClearanceAt {
    /// At the target point P_t only (the paper).
    #[default]
    Target,
    /// The least of the values at P_t and at each contact of the closed hand: a finger that
    /// closes onto the object's side next to an obstacle is as blocked as a palm would be. For
    /// hands whose fingers touch the object far from P_t (the Barrett hand's pinches).
    TargetAndContacts,
}

impl Default for ScoringParams {
    fn default() -> Self {
        ScoringParams {
            c_quality: 10.0,
            c_direction: 3.0,
            c_environment: 100.0,
            neighbours: 8,
            reach_from: None,
            clearance_at: ClearanceAt::default(),
        }
    }
}

/// The terms and the score of one grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspScore {
    /// Index of the grasp in its set.
    pub index: usize,
    /// G_q.
    pub quality: f64,
    /// G_b.
    pub direction: f64,
    /// G_e, metres.
    pub environment: f64,
    /// G.
    pub score: f64,
}

/// A k-d tree over a distance map's points, for G_e.
pub struct ClearanceIndex<'a> {
    map: &'a DistanceMap,
    tree: KdTree<f64, 3>,
}

impl<'a> ClearanceIndex<'a> {
    /// Indexes the map's points (object frame).
    pub fn new(map: &'a DistanceMap) -> Self {
        let mut tree: KdTree<f64, 3> = KdTree::with_capacity(map.points.len().max(1));
        for (i, p) in map.points.iter().enumerate() {
            tree.add(&[p.x, p.y, p.z], i as u64);
        }
        ClearanceIndex { map, tree }
    }

    /// G_e at `target` (object frame): the average of the map at the k nearest points, each
    /// weighted by 1 / (distance + 1 mm) so that the nearest dominate.
    pub fn clearance(&self, target: &Point3<f64>, k: usize) -> f64 {
        if self.map.points.is_empty() {
            return 0.0;
        }
        let nearest = self
            .tree
            .nearest_n::<SquaredEuclidean>(&[target.x, target.y, target.z], k.max(1));
        let (mut sum, mut weights) = (0.0, 0.0);
        for n in nearest {
            let w = 1.0 / (n.distance.sqrt() + 1e-3);
            sum += w * self.map.distances[n.item as usize];
            weights += w;
        }
        sum / weights
    }
}

/// Scores every grasp of `set` for the object at `object_pose` seen from a robot at
/// `robot_position` (world frame), best first (ties keep the set's order).
pub fn score_grasps(
    set: &GraspSet,
    object_pose: &Pose,
    robot_position: &Point3<f64>,
    map: &DistanceMap,
    params: &ScoringParams,
) -> Result<Vec<GraspScore>> {
    let to_object: Vector3<f64> = object_pose.translation.vector - robot_position.coords;
    if !to_object.iter().all(|v| v.is_finite()) || to_object.norm() < 1e-9 {
        return Err(Error::InvalidInput(format!(
            "the robot ({robot_position}) and the object ({}) must be at distinct finite positions",
            object_pose.translation.vector
        )));
    }
    let to_object = to_object.normalize();
    let index = ClearanceIndex::new(map);
    let mut scores: Vec<GraspScore> = set
        .grasps
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let approach = (object_pose.rotation * g.approach).normalize();
            let quality = g.epsilon;
            let direction = approach.dot(&to_object);
            let at_target = index.clearance(&g.target, params.neighbours);
            let at_contacts = g
                .contacts
                .iter()
                .map(|c| index.clearance(&c.point, params.neighbours));
            let environment = match params.clearance_at {
                ClearanceAt::Target => at_target,
                ClearanceAt::TargetAndContacts => at_contacts.fold(at_target, f64::min),
            };
            GraspScore {
                index: i,
                quality,
                direction,
                environment,
                score: (params.c_quality * quality).exp()
                    * (params.c_direction * direction).exp()
                    * (params.c_environment * environment).exp(),
            }
        })
        .collect();
    scores.sort_by(|a, b| b.score.total_cmp(&a.score));
    Ok(scores)
}
