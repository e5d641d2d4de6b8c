//! The planner's configuration file (TOML; the shipped one is `planner/planner.toml`): the
//! scoring coefficients, distance-map, validation and motion settings, which chain moves each
//! hand, and the random scenes of the benchmark.
//!
//! Every table and key is optional; what is left out takes the library defaults.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use crate::params::PlannerParams;
use crate::{Error, Result};
use grasp::grasp_set::GraspSet;
use grasp::precompute::model_hashes;
use scene::scene_generator::RandomSceneParams;

/// The environment variable naming the configuration file used when no `--config` is given.
pub const CONFIG_ENV: &str = "PLANNER_CONFIG";

/// The environment variable naming the grasp-set directory used when no `--grasps` is given.
pub const GRASPS_DIR_ENV: &str = "PLANNER_GRASPS_DIR";

/// The environment variable naming the grasp-set cache used when no `--grasp-cache` is given.
pub const GRASP_CACHE_ENV: &str = "PLANNER_GRASP_CACHE";

/// The shipped configuration, `planner/planner.toml`, built into the binary.
pub const BUILTIN_CONFIG: &str = include_str!("../planner.toml");

/// The shipped grasp sets, `planner/grasps/*.grasps`, built into the binary (by `build.rs`).
pub static BUILTIN_GRASPS: assets::Bundle =
    assets::Bundle::new("grasps", include!(concat!(env!("OUT_DIR"), "/grasps.rs")));

/// A value of the environment variable `name`, if it is set and not empty.
fn env_path(name: &str) -> Option<PathBuf> {
    std::env::var_os(name)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// An error of the `assets` crate as the planner's, with what to set instead.
fn assets_error(e: assets::Error, what: &str, instead: &str) -> Error {
    let hint = format!("needed for {what}; {instead}");
    match e {
        assets::Error::Io { path, source } => Error::Io {
            path,
            source: std::io::Error::new(source.kind(), format!("{source} ({hint})")),
        },
        e => Error::InvalidInput(format!("{e} ({hint})")),
    }
}

/// A bundle unpacked into the user's cache directory (see [`assets::Bundle::materialise`]).
fn materialise(bundle: &assets::Bundle, what: &str, instead: &str) -> Result<PathBuf> {
    bundle.materialise().map_err(|e| {
        assets_error(
            e,
            what,
            &format!("{instead}, or XDG_CACHE_HOME or HOME to a writable directory"),
        )
    })
}

/// The built-in grasp sets ([`BUILTIN_GRASPS`]) unpacked into the user's cache directory
/// (`$XDG_CACHE_HOME/grasp-stack/grasps-HASH/`, else under `$HOME/.cache/grasp-stack/`).
pub fn builtin_grasps_dir() -> Result<PathBuf> {
    materialise(
        &BUILTIN_GRASPS,
        "the built-in grasp sets",
        &format!("give a directory of grasp-set files with --grasps or ${GRASPS_DIR_ENV}"),
    )
}

/// The directory of grasp-set files: `dir` if given (the `--grasps` option), else
/// `$PLANNER_GRASPS_DIR` if set, else the built-in grasp sets ([`builtin_grasps_dir`]).
pub fn grasps_dir_or(dir: Option<&Path>) -> Result<PathBuf> {
    match dir
        .map(Path::to_path_buf)
        .or_else(|| env_path(GRASPS_DIR_ENV))
    {
        Some(d) => Ok(d),
        None => builtin_grasps_dir(),
    }
}

/// Where `planner serve` keeps the grasp sets it computes because a shipped one is missing or
/// out of date: `dir` if given (the `--grasp-cache` option), else `$PLANNER_GRASP_CACHE` if
/// set, else `grasp-sets/` in the user's cache directory (`$XDG_CACHE_HOME/grasp-stack/`,
/// else `$HOME/.cache/grasp-stack/`). Nothing is created.
pub fn grasp_cache_dir_or(dir: Option<&Path>) -> Result<PathBuf> {
    if let Some(d) = dir
        .map(Path::to_path_buf)
        .or_else(|| env_path(GRASP_CACHE_ENV))
    {
        return Ok(d);
    }
    assets::cache_dir()
        .map(|c| c.join("grasp-sets"))
        .map_err(|e| {
            assets_error(
                e,
                "the grasp-set cache",
                &format!("give one with --grasp-cache or ${GRASP_CACHE_ENV}"),
            )
        })
}

/// The grasp set of `robot`'s `hand` on `object` from `dir` (files named
/// `ROBOT_HAND_OBJECT.grasps`, as `scripts/grasp-sets` writes them; see [`grasps_dir_or`] for
/// the directory), checked against the current models' hashes. A missing file is an
/// [`Error::Io`] that says where grasp sets come from.
pub fn load_grasp_set(dir: &Path, robot: &str, hand: &str, object: &str) -> Result<GraspSet> {
    let path = dir.join(format!("{robot}_{hand}_{object}.grasps"));
    let (hand_hash, object_hash) = model_hashes(robot, object)?;
    match GraspSet::read_from(&path, Some(hand_hash), Some(object_hash)) {
        Ok(set) => Ok(set),
        Err(grasp::Error::File(assets::FileError::Missing { path })) => Err(Error::Io {
            path,
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!(
                    "no such grasp-set file (grasp sets come from --grasps DIR, else \
                     ${GRASPS_DIR_ENV}, else the built-in ones)"
                ),
            ),
        }),
        Err(e) => Err(e.into()),
    }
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
    safety_deadline_s: Option<f64>,
    /// Gone (it made the result depend on the machine's load); read only to say so.
    time_budget_s: Option<f64>,
    shortcut_attempts: Option<usize>,
    seed: Option<u64>,
    pregrasp_distance: Option<f64>,
    lift_height: Option<f64>,
    drop_clearance: Option<f64>,
    speed_scale: Option<f64>,
    accel_scale: Option<f64>,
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

/// How `planner serve` handles tasks (`[serve]`; docs/stack.md, the task lifecycle).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ServeSettings {
    /// Tasks that can wait; one more is refused with "queue full".
    pub queue_size: usize,
    /// Final tasks remembered, so that a duplicate request is answered with its outcome.
    pub history: usize,
    /// A scene is fresh when its time stamp is at most this many seconds from the planner's
    /// clock, in the past or the future.
    pub scene_max_age: f64,
    /// The same for the robot state.
    pub state_max_age: f64,
    /// A task waiting for a fresh scene, a fresh robot state or a ready executor fails after
    /// this many seconds, with the reason.
    pub input_timeout: f64,
    /// A task whose plan is with the executor fails when no robot state has arrived for this
    /// many seconds (the executor went silent).
    pub executor_timeout: f64,
    /// A published plan that the executor, though alive, neither starts nor refuses within
    /// this many seconds fails the task (it never got the plan).
    pub plan_ack_timeout: f64,
    /// After a plan ends, the next task is planned this many seconds later, from a scene in
    /// which what the robot released has come to rest (the sim bridge lets it fall).
    pub settle_time: f64,
    /// TASK_STATUS and PLANNER_STATUS messages at most, each, per second (one per change,
    /// changes coming faster are gathered into one message).
    pub max_status_rate: f64,
    /// Bodies of a scene farther than this from the robot's base, metres, make it implausible.
    pub workspace_radius: f64,
}

impl Default for ServeSettings {
    fn default() -> Self {
        ServeSettings {
            queue_size: 16,
            history: 1024,
            scene_max_age: 1.0,
            state_max_age: 0.5,
            input_timeout: 5.0,
            executor_timeout: 5.0,
            plan_ack_timeout: 30.0,
            settle_time: 1.0,
            max_status_rate: 20.0,
            workspace_radius: 50.0,
        }
    }
}

impl ServeSettings {
    fn check(&self) -> Result<()> {
        let positive = [
            ("scene_max_age", self.scene_max_age),
            ("state_max_age", self.state_max_age),
            ("input_timeout", self.input_timeout),
            ("executor_timeout", self.executor_timeout),
            ("plan_ack_timeout", self.plan_ack_timeout),
            ("max_status_rate", self.max_status_rate),
            ("workspace_radius", self.workspace_radius),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "serve.{name} must be positive, got {v}"
                )));
            }
        }
        if !(self.settle_time.is_finite() && self.settle_time >= 0.0) {
            return Err(Error::InvalidInput(format!(
                "serve.settle_time must be zero or positive, got {}",
                self.settle_time
            )));
        }
        if self.queue_size == 0 {
            return Err(Error::InvalidInput(
                "serve.queue_size must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct File {
    serve: ServeSettings,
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
    /// How `planner serve` handles tasks.
    pub serve: ServeSettings,
}

impl Config {
    /// The scoring parameters of `hand` of `robot`, its own settings resolved
    /// ([`ScoringTable::for_hand`](crate::scoring::ScoringTable::for_hand)).
    pub fn scoring_for(&self, robot: &str, hand: &str) -> crate::scoring::ScoringParams {
        self.params.scoring.for_hand(robot, hand)
    }

    /// Parses a configuration; unknown keys and bad values are errors.
    pub fn from_toml(text: &str) -> Result<Config> {
        let f: File = toml::from_str(text).map_err(|e| Error::InvalidInput(e.to_string()))?;
        let mut p = PlannerParams::default();
        let s = &mut p.scoring.common;
        s.c_quality = f.scoring.c1.unwrap_or(s.c_quality);
        s.c_direction = f.scoring.c2.unwrap_or(s.c_direction);
        s.c_environment = f.scoring.c3.unwrap_or(s.c_environment);
        s.neighbours = f.scoring.k.unwrap_or(s.neighbours);
        s.clearance_at = f.scoring.g_e_at.unwrap_or(s.clearance_at);
        for (robot, r) in &f.robots {
            let by_hand = &mut p.scoring.by_hand;
            for (hand, link) in &r.reach_from {
                let entry = by_hand.entry((robot.clone(), hand.clone())).or_default();
                entry.reach_from = Some(link.clone());
            }
            for (hand, at) in &r.g_e_at {
                let entry = by_hand.entry((robot.clone(), hand.clone())).or_default();
                entry.clearance_at = Some(*at);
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
        if f.motion.time_budget_s.is_some() {
            return Err(Error::InvalidInput(
                "motion.time_budget_s is gone: the RRT's budget counts iterations \
                 (motion.max_iterations), and motion.safety_deadline_s is a wall-clock limit \
                 that fails the task when hit"
                    .into(),
            ));
        }
        if let Some(t) = f.motion.safety_deadline_s {
            r.deadline = if t == f64::INFINITY {
                None
            } else if t > 0.0 {
                Some(Duration::try_from_secs_f64(t).map_err(|e| {
                    Error::InvalidInput(format!("motion.safety_deadline_s = {t}: {e}"))
                })?)
            } else {
                return Err(Error::InvalidInput(format!(
                    "motion.safety_deadline_s = {t}: must be positive (inf for no deadline)"
                )));
            };
        }
        r.shortcut_attempts = f.motion.shortcut_attempts.unwrap_or(r.shortcut_attempts);
        r.seed = f.motion.seed.unwrap_or(r.seed);
        m.pregrasp_distance = f.motion.pregrasp_distance.unwrap_or(m.pregrasp_distance);
        m.lift_height = f.motion.lift_height.unwrap_or(m.lift_height);
        m.drop_clearance = f.motion.drop_clearance.unwrap_or(m.drop_clearance);
        m.speed_scale = f.motion.speed_scale.unwrap_or(m.speed_scale);
        m.accel_scale = f.motion.accel_scale.unwrap_or(m.accel_scale);
        m.max_joint_step = f.motion.max_joint_step.unwrap_or(m.max_joint_step);
        m.max_grasps = f.motion.max_grasps.unwrap_or(m.max_grasps);
        let positive = [
            ("distance_map.spacing", p.distance_map.spacing),
            ("motion.step", p.motion.rrt.step),
            ("motion.edge_resolution", p.motion.rrt.edge_resolution),
            ("motion.speed_scale", p.motion.speed_scale),
            ("motion.accel_scale", p.motion.accel_scale),
            ("motion.max_joint_step", p.motion.max_joint_step),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        // Above 1 the planner's own trajectories would break the limits the executor and the
        // replay hold them to.
        if p.motion.accel_scale > 1.0 {
            return Err(Error::InvalidInput(format!(
                "motion.accel_scale must be at most 1, got {}",
                p.motion.accel_scale
            )));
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
        f.serve.check()?;
        Ok(Config {
            params: p,
            robots: f.robots,
            benchmark: f.benchmark,
            serve: f.serve,
        })
    }

    /// Reads a configuration file. A file that cannot be read is an [`Error::Io`] that says
    /// where the configuration comes from.
    pub fn read(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                source.kind(),
                format!(
                    "{source} (the configuration comes from --config FILE, else \
                     ${CONFIG_ENV}, else the built-in one)"
                ),
            ),
        })?;
        Config::from_toml(&text)
            .map_err(|e| Error::InvalidInput(format!("{}: {e}", path.display())))
    }

    /// The built-in configuration ([`BUILTIN_CONFIG`], the shipped `planner/planner.toml`).
    pub fn builtin() -> Result<Config> {
        Config::from_toml(BUILTIN_CONFIG)
            .map_err(|e| Error::InvalidInput(format!("the built-in configuration: {e}")))
    }

    /// The configuration: the file `path` if given (the `--config` option), else the file
    /// named by `$PLANNER_CONFIG` if set, else the built-in one ([`Config::builtin`]).
    pub fn load(path: Option<&Path>) -> Result<Config> {
        match path.map(Path::to_path_buf).or_else(|| env_path(CONFIG_ENV)) {
            Some(p) => Config::read(&p),
            None => Config::builtin(),
        }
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
    /// [`grasp::precompute::PrecomputeParams`] with the robot's `grid_spacing`.
    pub fn precompute_params(&self, robot: &str) -> grasp::precompute::PrecomputeParams {
        let mut p = grasp::precompute::PrecomputeParams::default();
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
        let c = Config::load(None).unwrap();
        assert!(c.benchmark.contains_key("hrp2"));
        assert!(c.benchmark.contains_key("puma560_barrett"));
        use crate::scoring::ClearanceAt;
        assert_eq!(
            c.scoring_for("puma560_barrett", "barrett").clearance_at,
            ClearanceAt::TargetAndContacts
        );
        assert_eq!(
            c.scoring_for("hrp2", "right").clearance_at,
            ClearanceAt::Target
        );
        assert_eq!(
            c.scoring_for("hrp2", "left").reach_from.as_deref(),
            Some("l_shoulder_link")
        );
        assert_eq!(c.precompute_params("puma560_barrett").spacing, 0.01);
        assert_eq!(c.precompute_params("hrp2").spacing, 0.02);
    }

    #[test]
    fn the_safety_deadline_parses() {
        let shipped = Config::load(None).unwrap();
        assert_eq!(
            shipped.params.motion.rrt.deadline,
            Some(Duration::from_secs(30))
        );
        let parse = |t: &str| Config::from_toml(t).unwrap().params.motion.rrt.deadline;
        assert_eq!(parse(""), crate::rrt::RrtParams::default().deadline);
        assert_eq!(parse("[motion]\nsafety_deadline_s = inf"), None);
        assert_eq!(
            parse("[motion]\nsafety_deadline_s = 2.5"),
            Some(Duration::from_millis(2500))
        );
        let e = Config::from_toml("[motion]\ntime_budget_s = 2.0").unwrap_err();
        assert!(e.to_string().contains("max_iterations"), "{e}");
    }

    #[test]
    fn the_built_in_files_are_the_shipped_ones() {
        // Tests may use the source tree; the library does not.
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(
            BUILTIN_CONFIG,
            std::fs::read_to_string(root.join("planner.toml")).unwrap()
        );
        let mut shipped: Vec<String> = std::fs::read_dir(root.join("grasps"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with(".grasps"))
            .collect();
        shipped.sort();
        let built_in: Vec<&str> = BUILTIN_GRASPS.files().iter().map(|(n, _)| *n).collect();
        assert_eq!(built_in, shipped);
        for (name, bytes) in BUILTIN_GRASPS.files() {
            assert_eq!(
                *bytes,
                std::fs::read(root.join("grasps").join(name)).unwrap()
            );
        }
        if std::env::var_os(CONFIG_ENV).is_none() {
            // The built-in configuration is read from memory, and is the shipped file's.
            let c = Config::load(None).unwrap();
            assert_eq!(
                c.robots,
                Config::read(&root.join("planner.toml")).unwrap().robots
            );
        }
        if std::env::var_os(GRASPS_DIR_ENV).is_none() {
            let dir = grasps_dir_or(None).unwrap();
            assert!(!dir.starts_with(root), "{}", dir.display());
            // The models' hashes in the shipped sets match the built-in models.
            let set = load_grasp_set(&dir, "hrp2", "right", "object2").unwrap();
            assert!(!set.grasps.is_empty());
            let e = load_grasp_set(&dir, "hrp2", "right", "table").unwrap_err();
            assert!(e.to_string().contains(GRASPS_DIR_ENV), "{e}");
        }
        if std::env::var_os(GRASP_CACHE_ENV).is_none() {
            let c = grasp_cache_dir_or(None).unwrap();
            assert_eq!(c, assets::cache_dir().unwrap().join("grasp-sets"));
        }
        let given = Path::new("/given");
        assert_eq!(grasps_dir_or(Some(given)).unwrap(), given);
        assert_eq!(grasp_cache_dir_or(Some(given)).unwrap(), given);
        let e = Config::load(Some(&given.join("planner.toml"))).unwrap_err();
        assert!(e.to_string().contains(CONFIG_ENV), "{e}");
    }

    #[test]
    fn bad_files_are_errors() {
        for text in [
            "[scoring]\nc4 = 1.0",
            "[motion]\nstep = -1.0",
            "[motion]\nsafety_deadline_s = -1.0",
            "[motion]\nsafety_deadline_s = 0.0",
            "[motion]\nsafety_deadline_s = nan",
            "[motion]\ntime_budget_s = 2.0",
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
