//! The command line: every command and its arguments (clap). What each command does is in
//! [`crate::commands`]; `planner serve` is [`crate::serve`].

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use planner::config::Config;

/// The command line of `planner`.
#[derive(Parser, Debug)]
#[command(
    name = "planner",
    version,
    about = "Grasp planning in complex scenes (Berenson et al. 2007)"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Policy {
    /// The paper's: a target point on the surface, approach along the inward normal.
    Surface,
    /// Reference [1]'s: approach the object's centre from a direction.
    Centre,
}

#[derive(clap::Args, Debug, Clone)]
pub(crate) struct SamplingArgs {
    /// Ray-grid spacing, metres (default: the robot's `grid_spacing` in the configuration,
    /// else 0.02).
    #[arg(long)]
    pub(crate) spacing: Option<f64>,
    /// Roll bins over [0, 2π).
    #[arg(long, default_value_t = 8)]
    pub(crate) rolls: u32,
    /// Preshapes to use (comma-separated names); default: all of the hand's.
    #[arg(long, value_delimiter = ',')]
    pub(crate) preshapes: Vec<String>,
    /// Friction coefficient μ.
    #[arg(long, default_value_t = 0.4)]
    pub(crate) mu: f64,
    /// The paper's floating-object policy: grasp the object floating free even with a hand that
    /// keeps a support clearance (the Barrett hand's grasps otherwise stand the object on a
    /// plane). A user option; scripts/grasp-sets does not use it.
    #[arg(long)]
    pub(crate) no_support_plane: bool,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Planner configuration (TOML): the robot's `grid_spacing` [default: $PLANNER_CONFIG if
    /// set, else the built-in planner.toml].
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// The planner process: plans the TASK_REQUESTs it receives in the newest MOCAP_SCENE from
    /// the newest ROBOT_STATE, publishes PLAN and PLANNER_STATUS. It needs the stack's key
    /// (--key-file or $GRASP_STACK_KEY_FILE): it checks the tag of every task request, scene
    /// and robot state, drops and counts (in PLANNER_STATUS) those it refuses, and signs its
    /// plans. With --insecure instead it checks and signs nothing, and says so.
    Serve {
        /// LCM URL (default: $LCM_DEFAULT_URL, then LCM's default).
        #[arg(long)]
        lcm_url: Option<String>,
        /// Robot model.
        #[arg(long, default_value = "hrp2")]
        robot: String,
        /// Objects whose grasp sets are loaded at start-up.
        #[arg(long, value_delimiter = ',', default_value = "object1,object2,object3")]
        objects: Vec<String>,
        /// A scene stamped further than this from the planner's clock (past or future) is
        /// stale, seconds [default: the configuration's `[serve] scene_max_age`, 1 s]; the
        /// other task-handling settings are in `[serve]` of the configuration.
        #[arg(long)]
        scene_max_age: Option<f64>,
        /// Status messages per second besides those on every change.
        #[arg(long, default_value_t = 1.0)]
        status_rate: f64,
        /// Where grasp sets missing from --grasps (or made for other models) are computed to
        /// and kept [default: $PLANNER_GRASP_CACHE if set, else
        /// $XDG_CACHE_HOME/grasp-stack/grasp-sets, else $HOME/.cache/grasp-stack/grasp-sets].
        #[arg(long)]
        grasp_cache: Option<PathBuf>,
        /// A task request, scene or robot state whose authentication time is further than
        /// this from the planner's clock is refused as stale, seconds.
        #[arg(long, value_name = "SECONDS", default_value_t = auth::DEFAULT_WINDOW.as_secs_f64())]
        auth_window: f64,
        /// Where the next plan id and the tasks in flight are kept across restarts [default:
        /// $XDG_STATE_HOME/grasp-stack/planner-ROBOT.toml, else
        /// ~/.local/state/grasp-stack/planner-ROBOT.toml].
        #[arg(long)]
        state_file: Option<PathBuf>,
        /// Keep no state file: plan ids start at 1 and tasks in flight are forgotten on a
        /// restart.
        #[arg(long, conflicts_with = "state_file")]
        no_state_file: bool,
        #[command(flatten)]
        key: auth::KeyArgs,
        #[command(flatten)]
        setup: SetupArgs,
    },
    /// Generate one of the benchmark's random scenes (TOML on stdout or to --out).
    Scene {
        /// Robot (a `[benchmark.ROBOT]` table of the configuration).
        #[arg(long)]
        robot: String,
        /// Target object model.
        #[arg(long)]
        object: String,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// File to write.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        setup: SetupArgs,
    },
    /// Rank a grasp set in a scene: G_q, G_b, G_e and G of each grasp, best first.
    Rank {
        #[command(flatten)]
        problem: ProblemArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// At most this many grasps.
        #[arg(long)]
        limit: Option<usize>,
    },
    /// Plan a task; prints the plan as JSON (the content of the PLAN message). Without
    /// --hand the planner chooses the hand (and may hand over: the step to the hand-over is
    /// labelled "hand over from A to B: ...").
    Plan {
        #[command(flatten)]
        problem: ProblemArgs,
        /// The task.
        #[arg(long, value_enum)]
        task: TaskKind,
        /// Container to drop into (pick-and-drop).
        #[arg(long)]
        container: Option<String>,
        /// Place pose x,y,z[,yaw_deg] (world frame; pick-and-place, hand-over): the object
        /// upright at that position, turned by yaw.
        #[arg(long, value_delimiter = ',')]
        place: Vec<f64>,
        /// The object upside down at the place pose (half a turn about x, then the yaw).
        #[arg(long)]
        upside_down: bool,
        /// The hand that takes the object over (hand-over).
        #[arg(long)]
        to_hand: Option<String>,
        /// The chain that moves the taking hand (default: the configuration's).
        #[arg(long)]
        to_chain: Option<String>,
        /// Named pose (go-to).
        #[arg(long, default_value = "home")]
        pose: String,
        /// Print a summary on stderr too.
        #[arg(long)]
        verbose: bool,
    },
    /// Draw the distance map on the object (Fig. 6) and G_e, G_q, G_b and G over the grasps
    /// (Fig. 7) as PNGs.
    RenderScores {
        #[command(flatten)]
        problem: ProblemArgs,
        /// Directory to write into.
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw key frames of a plan (the JSON `planner plan` prints) as one PNG: the start, the
    /// moment after every attach and detach, and the end.
    RenderPlan {
        /// Scene file (TOML).
        #[arg(long)]
        scene: PathBuf,
        /// Robot model.
        #[arg(long)]
        robot: String,
        /// The robot's named start pose (default: the configuration's).
        #[arg(long)]
        start: Option<String>,
        /// The plan: a PLAN message as JSON.
        #[arg(long)]
        plan: PathBuf,
        /// The object the plan moves (a body of the scene).
        #[arg(long)]
        object: String,
        /// PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Tile width and height, pixels.
        #[arg(long, default_value_t = 400)]
        width: u32,
        #[arg(long, default_value_t = 300)]
        height: u32,
        /// Planner configuration (TOML) [default: $PLANNER_CONFIG if set, else the built-in
        /// planner.toml].
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Check a recorded log (`lcmtool log2json` output): every ROBOT_STATE within the joint
    /// and velocity limits; between consecutive ones, every joint's |dq|/dt (dt from the
    /// `utime` stamps, 1 µs for their resolution) within its velocity limit; every plan replayed
    /// with the robots crate's collision queries (planner::plan_replay) from the robot state and
    /// scene received last before it, and against the fixed bodies of every distinct scene frame
    /// received while the executor ran it (at most 16 per plan). One line per problem, then a
    /// summary line; exits 1 when there is a problem.
    CheckPlans {
        /// The decoded log: JSON lines of `lcmtool log2json`.
        log: PathBuf,
        /// Robot model.
        #[arg(long, default_value = "hrp2")]
        robot: String,
        /// Largest joint change between checked configurations, radians.
        #[arg(long, default_value_t = 0.01)]
        resolution: f64,
        /// Judge only the robot's recorded motion (joint limits, speeds between consecutive
        /// robot states), not the plans: for logs without scene frames.
        #[arg(long)]
        motion_only: bool,
    },
    /// The paper's benchmark (section IV-A, Fig. 9): naive vs scored grasp order in random
    /// scenes; writes JSON, Markdown and box plots.
    Benchmark {
        /// Robots (default: every `[benchmark.*]` of the configuration).
        #[arg(long, value_delimiter = ',')]
        robot: Vec<String>,
        /// Objects.
        #[arg(long, value_delimiter = ',', default_value = "object1,object2,object3")]
        object: Vec<String>,
        /// Scenes per robot and object.
        #[arg(long, default_value_t = 50)]
        scenes: usize,
        /// Seed of the scenes.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Random orders per scene for the naive result.
        #[arg(long, default_value_t = 10)]
        naive_orders: usize,
        /// Directory for results.json, results.md and the box plots.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        setup: SetupArgs,
    },
    /// Compute the force-closure grasp set of a hand on an object.
    Precompute {
        /// Robot model (see `robots list`).
        #[arg(long)]
        robot: String,
        /// Hand of the robot (see `robots info ROBOT`).
        #[arg(long)]
        hand: String,
        /// Object model.
        #[arg(long)]
        object: String,
        /// Grasp-set file to write.
        #[arg(long)]
        out: PathBuf,
        /// Candidate policy.
        #[arg(long, value_enum, default_value_t = Policy::Surface)]
        policy: Policy,
        #[command(flatten)]
        sampling: SamplingArgs,
    },
    /// Read grasp-set files.
    Grasps {
        #[command(subcommand)]
        command: GraspsCommand,
    },
    /// Share of force-closure grasps under the surface-normal policy and reference [1]'s
    /// centre-approach policy, for each object.
    Policies {
        /// Robot model.
        #[arg(long)]
        robot: String,
        /// Hand of the robot.
        #[arg(long)]
        hand: String,
        /// Objects (default: object1, object2, object3).
        #[arg(long, value_delimiter = ',', default_value = "object1,object2,object3")]
        objects: Vec<String>,
        /// Also write the table as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        #[command(flatten)]
        sampling: SamplingArgs,
    },
}

/// Where the configuration and the grasp sets are.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct SetupArgs {
    /// Planner configuration (TOML) [default: $PLANNER_CONFIG if set, else the built-in
    /// planner.toml].
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
    /// Directory of grasp-set files named ROBOT_HAND_OBJECT.grasps [default:
    /// $PLANNER_GRASPS_DIR if set, else the built-in grasp sets, unpacked into
    /// $XDG_CACHE_HOME/grasp-stack/grasps-HASH, else $HOME/.cache/grasp-stack/grasps-HASH].
    #[arg(long)]
    pub(crate) grasps: Option<PathBuf>,
}

impl SetupArgs {
    /// The configuration: --config, else $PLANNER_CONFIG, else the built-in one.
    pub(crate) fn config(&self) -> crate::Result<Config> {
        Ok(Config::load(self.config.as_deref())?)
    }

    /// The grasp-set directory: --grasps, else $PLANNER_GRASPS_DIR, else the built-in sets.
    pub(crate) fn grasps(&self) -> crate::Result<PathBuf> {
        Ok(planner::config::grasps_dir_or(self.grasps.as_deref())?)
    }
}

/// A scene and the grasping hand.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct ProblemArgs {
    /// Scene file (TOML).
    #[arg(long)]
    pub(crate) scene: PathBuf,
    /// Robot model.
    #[arg(long)]
    pub(crate) robot: String,
    /// Hand of the robot. Default for `plan` (as `planner serve` for a task request without
    /// one): the planner chooses, ranking the grasps of every hand together and handing over
    /// between the hands when no one hand can pick and deliver; a go-to moves the first hand.
    /// Default for the other commands: the robot's first hand.
    #[arg(long)]
    pub(crate) hand: Option<String>,
    /// The target object (a body of the scene).
    #[arg(long)]
    pub(crate) object: String,
    /// The chain moving the hand (default: the configuration's, else the hand's own).
    #[arg(long)]
    pub(crate) chain: Option<String>,
    /// The robot's named start pose (default: the configuration's).
    #[arg(long)]
    pub(crate) start: Option<String>,
    #[command(flatten)]
    pub(crate) setup: SetupArgs,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum TaskKind {
    /// Pick the object and drop it into `--container`.
    PickAndDrop,
    /// Pick the object and set it down at `--place`.
    PickAndPlace,
    /// Move the hand's chain to the named pose `--pose`.
    GoTo,
    /// Pick the object with `--hand` (default: the hand the planner chooses), hand it over to
    /// `--to-hand`, which sets it down at `--place` (the paper's regrasp task).
    HandOver,
}

#[derive(Subcommand, Debug)]
pub(crate) enum GraspsCommand {
    /// The header and the grasps of a file.
    Show {
        /// The grasp-set file.
        file: PathBuf,
        /// Everything as one JSON document (contacts, μ, c, ρ and ε of every grasp).
        #[arg(long)]
        json: bool,
        /// At most this many grasps (best ε first).
        #[arg(long)]
        limit: Option<usize>,
    },
    /// Draw the object, its sampled surface points and the grasps' approach directions
    /// coloured by ε (like the paper's Fig. 4).
    Render {
        /// The grasp-set file.
        file: PathBuf,
        /// PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Image width and height, pixels.
        #[arg(long, default_value_t = 640)]
        width: u32,
        #[arg(long, default_value_t = 480)]
        height: u32,
    },
}
