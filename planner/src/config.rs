//! The planner's configuration file (TOML; the shipped one is `planner/planner.toml`): the
//! scoring coefficients, distance-map, validation and motion settings, which chain moves each
//! hand, and the random scenes of the benchmark.
//!
//! Every table and key is optional; what is left out takes the library defaults.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use crate::grasp_set::GraspSet;
use crate::precompute::model_hashes;
use crate::scene_generator::RandomSceneParams;
use crate::task_plan::PlannerParams;
use crate::{Error, Result};

/// The shipped configuration, `planner/planner.toml`.
pub fn default_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("planner.toml")
}

/// The shipped grasp sets, `planner/grasps/`.
pub fn grasps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("grasps")
}

/// Where `planner serve` keeps the grasp sets it computes because a shipped one is missing or
/// out of date: `build/grasp-cache/` at the top of the repository (derived data, not tracked).
pub fn grasp_cache_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("build")
        .join("grasp-cache")
}

/// The grasp set of `robot`'s `hand` on `object` from `dir` (files named
/// `ROBOT_HAND_OBJECT.grasps`, as `scripts/grasp-sets` writes them), checked against the
/// current models' hashes.
pub fn load_grasp_set(dir: &Path, robot: &str, hand: &str, object: &str) -> Result<GraspSet> {
    let path = dir.join(format!("{robot}_{hand}_{object}.grasps"));
    let (hand_hash, object_hash) = model_hashes(robot, object)?;
    GraspSet::read_from(&path, Some(hand_hash), Some(object_hash))
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ScoringSection {
    c1: Option<f64>,
    c2: Option<f64>,
    c3: Option<f64>,
    k: Option<usize>,
    g_e_at: Option<crate::scoring::ClearanceAt>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct DistanceMapSection {
    spacing: Option<f64>,
    half_angle_deg: Option<f64>,
    rays: Option<usize>,
    max_distance: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ValidationSection {
    ik_restarts: Option<usize>,
    ik_iterations: Option<usize>,
    seed: Option<u64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct MotionSection {
    step: Option<f64>,
    edge_resolution: Option<f64>,
    max_iterations: Option<usize>,
    time_budget_s: Option<f64>,
    shortcut_attempts: Option<usize>,
    seed: Option<u64>,
    pregrasp_distance: Option<f64>,
    lift_height: Option<f64>,
    drop_clearance: Option<f64>,
    speed_scale: Option<f64>,
    max_joint_step: Option<f64>,
    max_grasps: Option<usize>,
}

/// How one robot is used.
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// The chain that moves each hand (hand name → chain name).
    pub chains: BTreeMap<String, String>,
    /// The named pose the robot starts from in generated scenes.
    pub start_pose: Option<String>,
    /// The link each hand's arm reaches from (hand name → link, e.g. its shoulder): "the
    /// robot" of the scoring function's G_b. Without it, the robot's base origin.
    pub reach_from: BTreeMap<String, String>,
    /// Where G_e reads the distance map for each hand (hand name → `"target"` or
    /// `"target_and_contacts"`); without an entry, `[scoring] g_e_at`.
    pub g_e_at: BTreeMap<String, crate::scoring::ClearanceAt>,
    /// Where one hand hands an object over to the other (robot frame, metres): a point both
    /// hands reach with several palm orientations (docs/robots.md, the hand-over region).
    pub hand_over_point: Option<[f64; 3]>,
    /// The surface-sampling grid of this robot's grasp sets, metres (default 0.02, OpenRAVE's):
    /// what `planner precompute` and `planner serve` use when they compute a set.
    pub grid_spacing: Option<f64>,
}

/// One robot's benchmark: the hand and the scenes.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BenchmarkSection {
    /// The hand whose grasp sets are ranked.
    pub hand: String,
    /// How scenes are generated.
    pub scenes: RandomSceneParams,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct File {
    scoring: ScoringSection,
    distance_map: DistanceMapSection,
    validation: ValidationSection,
    motion: MotionSection,
    robots: BTreeMap<String, RobotSection>,
    benchmark: BTreeMap<String, BenchmarkSection>,
}

/// The configuration.
#[derive(Debug, Clone, Default)]
pub struct Config {
    /// The planning parameters.
    pub params: PlannerParams,
    /// Per robot settings.
    pub robots: BTreeMap<String, RobotSection>,
    /// Per robot benchmark settings.
    pub benchmark: BTreeMap<String, BenchmarkSection>,
}

impl Config {
    /// Parses a configuration; unknown keys and bad values are errors.
    pub fn from_toml(text: &str) -> Result<Config> {
        let f: File = toml::from_str(text).map_err(|e| Error::InvalidInput(e.to_string()))?;
        let mut p = PlannerParams::default();
        let s = &mut p.scoring;
        s.c_quality = f.scoring.c1.unwrap_or(s.c_quality);
        s.c_direction = f.scoring.c2.unwrap_or(s.c_direction);
        s.c_environment = f.scoring.c3.unwrap_or(s.c_environment);
        s.neighbours = f.scoring.k.unwrap_or(s.neighbours);
        s.clearance_at = f.scoring.g_e_at.unwrap_or(s.clearance_at);
        for (robot, r) in &f.robots {
            for (hand, link) in &r.reach_from {
                s.reach_from
                    .insert((robot.clone(), hand.clone()), link.clone());
            }
            for (hand, at) in &r.g_e_at {
                s.clearance_at_by_hand
                    .insert((robot.clone(), hand.clone()), *at);
            }
        }
        let d = &mut p.distance_map;
        d.spacing = f.distance_map.spacing.unwrap_or(d.spacing);
        d.half_angle = f
            .distance_map
            .half_angle_deg
            .map(f64::to_radians)
            .unwrap_or(d.half_angle);
        d.rays = f.distance_map.rays.unwrap_or(d.rays);
        d.max_distance = f.distance_map.max_distance.unwrap_or(d.max_distance);
        let v = &mut p.validation.ik;
        v.restarts = f.validation.ik_restarts.unwrap_or(v.restarts);
        v.max_iterations = f.validation.ik_iterations.unwrap_or(v.max_iterations);
        v.seed = f.validation.seed.unwrap_or(v.seed);
        let m = &mut p.motion;
        let r = &mut m.rrt;
        r.step = f.motion.step.unwrap_or(r.step);
        r.edge_resolution = f.motion.edge_resolution.unwrap_or(r.edge_resolution);
        r.max_iterations = f.motion.max_iterations.unwrap_or(r.max_iterations);
        if let Some(t) = f.motion.time_budget_s {
            r.time_budget = Duration::try_from_secs_f64(t)
                .map_err(|e| Error::InvalidInput(format!("motion.time_budget_s = {t}: {e}")))?;
        }
        r.shortcut_attempts = f.motion.shortcut_attempts.unwrap_or(r.shortcut_attempts);
        r.seed = f.motion.seed.unwrap_or(r.seed);
        m.pregrasp_distance = f.motion.pregrasp_distance.unwrap_or(m.pregrasp_distance);
        m.lift_height = f.motion.lift_height.unwrap_or(m.lift_height);
        m.drop_clearance = f.motion.drop_clearance.unwrap_or(m.drop_clearance);
        m.speed_scale = f.motion.speed_scale.unwrap_or(m.speed_scale);
        m.max_joint_step = f.motion.max_joint_step.unwrap_or(m.max_joint_step);
        m.max_grasps = f.motion.max_grasps.unwrap_or(m.max_grasps);
        let positive = [
            ("distance_map.spacing", p.distance_map.spacing),
            ("motion.step", p.motion.rrt.step),
            ("motion.edge_resolution", p.motion.rrt.edge_resolution),
            ("motion.speed_scale", p.motion.speed_scale),
            ("motion.max_joint_step", p.motion.max_joint_step),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        for b in f.benchmark.values() {
            b.scenes.check()?;
        }
        for (robot, r) in &f.robots {
            if let Some(g) = r.grid_spacing {
                if !(g.is_finite() && g > 0.0) {
                    return Err(Error::InvalidInput(format!(
                        "robots.{robot}.grid_spacing must be positive, got {g}"
                    )));
                }
            }
        }
        Ok(Config {
            params: p,
            robots: f.robots,
            benchmark: f.benchmark,
        })
    }

    /// Reads a configuration file.
    pub fn read(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Config::from_toml(&text)
            .map_err(|e| Error::InvalidInput(format!("{}: {e}", path.display())))
    }

    /// The chain that moves `hand` of `robot`: the configured one, else `None` (the hand's own).
    pub fn chain_for(&self, robot: &str, hand: &str) -> Option<&str> {
        self.robots
            .get(robot)
            .and_then(|r| r.chains.get(hand))
            .map(String::as_str)
    }

    /// Where `robot` hands objects from one hand to the other, robot frame; an error when the
    /// configuration has none for it.
    pub fn hand_over_point(&self, robot: &str) -> Result<nalgebra::Point3<f64>> {
        self.robots
            .get(robot)
            .and_then(|r| r.hand_over_point)
            .map(|[x, y, z]| nalgebra::Point3::new(x, y, z))
            .ok_or_else(|| {
                Error::InvalidInput(format!(
                    "the configuration has no hand_over_point for {robot}"
                ))
            })
    }

    /// The parameters `robot`'s grasp sets are computed with: the defaults of
    /// [`crate::precompute::PrecomputeParams`] with the robot's `grid_spacing`.
    pub fn precompute_params(&self, robot: &str) -> crate::precompute::PrecomputeParams {
        let mut p = crate::precompute::PrecomputeParams::default();
        if let Some(g) = self.robots.get(robot).and_then(|r| r.grid_spacing) {
            p.spacing = g;
        }
        p
    }

    /// The named start pose of `robot` ("home" unless configured).
    pub fn start_pose(&self, robot: &str) -> &str {
        self.robots
            .get(robot)
            .and_then(|r| r.start_pose.as_deref())
            .unwrap_or("home")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_parses() {
        let c = Config::read(&default_path()).unwrap();
        assert!(c.benchmark.contains_key("hrp2"));
        assert!(c.benchmark.contains_key("puma560_barrett"));
        use crate::scoring::ClearanceAt;
        let s = &c.params.scoring;
        assert_eq!(
            s.for_hand("puma560_barrett", "barrett").clearance_at,
            ClearanceAt::TargetAndContacts
        );
        assert_eq!(
            s.for_hand("hrp2", "right").clearance_at,
            ClearanceAt::Target
        );
        assert_eq!(c.precompute_params("puma560_barrett").spacing, 0.01);
        assert_eq!(c.precompute_params("hrp2").spacing, 0.02);
    }

    #[test]
    fn bad_files_are_errors() {
        for text in [
            "[scoring]\nc4 = 1.0",
            "[motion]\nstep = -1.0",
            "[motion]\ntime_budget_s = -1.0",
            "[scoring]\nc1 = \"ten\"",
            "[scoring]\ng_e_at = \"contacts\"",
            "[robots.hrp2]\ng_e_at = { right = 1 }",
            "[robots.hrp2]\ngrid_spacing = 0.0",
        ] {
            assert!(Config::from_toml(text).is_err(), "{text}");
        }
        assert!(Config::from_toml("").is_ok());
    }
}
