//! `planner`: the grasp planner at a terminal.
//!
//! ```text
//! planner precompute --robot hrp2 --hand right --object object1 --out r_obj1.grasps
//! planner grasps show FILE [--json] [--limit N]
//! planner grasps render FILE --out PNG
//! planner policies --robot hrp2 --hand right     # surface-normal vs centre-approach policy
//! planner scene --robot hrp2 --object object2 --seed 7 --out scene.toml
//! planner rank --scene scene.toml --robot hrp2 --hand right --object object2 [--json]
//! planner plan --scene scene.toml --robot hrp2 --hand right --task pick-and-drop \
//!     --object object1 --container trash_can
//! planner render-scores --scene scene.toml --robot hrp2 --hand right --object object2 --out DIR
//! planner render-plan --scene scene.toml --robot hrp2 --plan plan.json --object object2 --out PNG
//! planner benchmark --scenes 50 --seed 1 --out docs/benchmark
//! ```

mod error;
mod messages;
mod serve;

pub use error::{Error, Result};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Parser, Subcommand, ValueEnum};
use grasp::grasp_policy::PolicyParams;
use grasp::grasp_set::{hex, GraspSet};
use grasp::precompute::{precompute, CandidatePolicy, PrecomputeParams, PrecomputeReport};
use serde_json::json;

#[derive(Parser, Debug)]
#[command(
    name = "planner",
    version,
    about = "Grasp planning in complex scenes (Berenson et al. 2007)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum Policy {
    /// The paper's: a target point on the surface, approach along the inward normal.
    Surface,
    /// Reference [1]'s: approach the object's centre from a direction.
    Centre,
}

#[derive(clap::Args, Debug, Clone)]
struct SamplingArgs {
    /// Ray-grid spacing, metres (default: the robot's `grid_spacing` in the configuration,
    /// else 0.02).
    #[arg(long)]
    spacing: Option<f64>,
    /// Roll bins over [0, 2π).
    #[arg(long, default_value_t = 8)]
    rolls: u32,
    /// Preshapes to use (comma-separated names); default: all of the hand's.
    #[arg(long, value_delimiter = ',')]
    preshapes: Vec<String>,
    /// Friction coefficient μ.
    #[arg(long, default_value_t = 0.4)]
    mu: f64,
    /// The paper's floating-object policy: grasp the object floating free even with a hand that
    /// keeps a support clearance (the Barrett hand's grasps otherwise stand the object on a
    /// plane). A user option; scripts/grasp-sets does not use it.
    #[arg(long)]
    no_support_plane: bool,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Planner configuration (TOML): the robot's `grid_spacing` [default: $PLANNER_CONFIG if
    /// set, else the built-in planner.toml].
    #[arg(long)]
    config: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The planner process: plans the TASK_REQUESTs it receives in the newest MOCAP_SCENE from
    /// the newest ROBOT_STATE, publishes PLAN and PLANNER_STATUS.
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
        /// A task fails when the newest scene is older than this, seconds.
        #[arg(long, default_value_t = 1.0)]
        scene_max_age: f64,
        /// Status messages per second besides those on every change.
        #[arg(long, default_value_t = 1.0)]
        status_rate: f64,
        /// Where grasp sets missing from --grasps (or made for other models) are computed to
        /// and kept [default: $PLANNER_GRASP_CACHE if set, else
        /// $XDG_CACHE_HOME/grasp-stack/grasp-sets, else $HOME/.cache/grasp-stack/grasp-sets].
        #[arg(long)]
        grasp_cache: Option<PathBuf>,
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
    /// Plan a task; prints the plan as JSON (the content of the PLAN message).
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
    /// Check every plan of a recorded log (`lcmtool log2json` output): each is replayed from
    /// the robot state and against the scene received last before it, with the robots
    /// crate's collision queries (planner::plan_replay). Exits 1 when a plan has a problem.
    CheckPlans {
        /// The decoded log: JSON lines of `lcmtool log2json`.
        log: PathBuf,
        /// Robot model.
        #[arg(long, default_value = "hrp2")]
        robot: String,
        /// Largest joint change between checked configurations, radians.
        #[arg(long, default_value_t = 0.01)]
        resolution: f64,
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
struct SetupArgs {
    /// Planner configuration (TOML) [default: $PLANNER_CONFIG if set, else the built-in
    /// planner.toml].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Directory of grasp-set files named ROBOT_HAND_OBJECT.grasps [default:
    /// $PLANNER_GRASPS_DIR if set, else the built-in grasp sets, unpacked into
    /// $XDG_CACHE_HOME/grasp-stack/grasps-HASH, else $HOME/.cache/grasp-stack/grasps-HASH].
    #[arg(long)]
    grasps: Option<PathBuf>,
}

impl SetupArgs {
    /// The configuration: --config, else $PLANNER_CONFIG, else the built-in one.
    fn config(&self) -> crate::Result<Config> {
        Ok(Config::load(self.config.as_deref())?)
    }

    /// The grasp-set directory: --grasps, else $PLANNER_GRASPS_DIR, else the built-in sets.
    fn grasps(&self) -> crate::Result<PathBuf> {
        Ok(planner::config::grasps_dir_or(self.grasps.as_deref())?)
    }
}

/// A scene and the grasping hand.
#[derive(clap::Args, Debug, Clone)]
struct ProblemArgs {
    /// Scene file (TOML).
    #[arg(long)]
    scene: PathBuf,
    /// Robot model.
    #[arg(long)]
    robot: String,
    /// Hand of the robot.
    #[arg(long)]
    hand: String,
    /// The target object (a body of the scene).
    #[arg(long)]
    object: String,
    /// The chain moving the hand (default: the configuration's, else the hand's own).
    #[arg(long)]
    chain: Option<String>,
    /// The robot's named start pose (default: the configuration's).
    #[arg(long)]
    start: Option<String>,
    #[command(flatten)]
    setup: SetupArgs,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum TaskKind {
    /// Pick the object and drop it into `--container`.
    PickAndDrop,
    /// Pick the object and set it down at `--place`.
    PickAndPlace,
    /// Move the hand's chain to the named pose `--pose`.
    GoTo,
    /// Pick the object with `--hand`, hand it over to `--to-hand`, which sets it down at
    /// `--place` (the paper's regrasp task).
    HandOver,
}

#[derive(Subcommand, Debug)]
enum GraspsCommand {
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

fn main() {
    cli_support::init_logging("warn");
    let cli = Cli::parse();
    // A server keeps running whatever happens to its output; a command is done when its reader is.
    if !matches!(cli.command, Command::Serve { .. }) {
        cli_support::end_quietly_on_broken_pipe();
    }
    if let Err(e) = run(cli) {
        eprintln!("planner: error: {e}");
        std::process::exit(1);
    }
}

fn params_of(s: &SamplingArgs, robot: &str, policy: Policy) -> crate::Result<PrecomputeParams> {
    let configured = Config::load(s.config.as_deref())?.precompute_params(robot);
    Ok(PrecomputeParams {
        spacing: s.spacing.unwrap_or(configured.spacing),
        rolls: s.rolls,
        preshapes: s.preshapes.clone(),
        mu: s.mu,
        policy: match policy {
            Policy::Surface => CandidatePolicy::SurfaceNormal,
            Policy::Centre => CandidatePolicy::CentreApproach,
        },
        policy_params: PolicyParams {
            support_plane: !s.no_support_plane,
            ..PolicyParams::default()
        },
        ..configured
    })
}

fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> crate::Result<T> + Send,
) -> crate::Result<T> {
    match threads {
        None => f(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| crate::Error::InvalidInput(format!("cannot start {n} threads: {e}")))?
            .install(f),
    }
}

/// A progress bar on stderr, redrawn at most every 1 % of the work.
fn progress_bar(label: String) -> impl Fn(usize, usize) + Sync {
    let last = AtomicUsize::new(usize::MAX);
    move |done, total| {
        let pct = done * 100 / total.max(1);
        if last.swap(pct, Ordering::Relaxed) != pct {
            let bar = "#".repeat(pct / 4) + &" ".repeat(25 - pct / 4);
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r{label} [{bar}] {pct:3}% {done}/{total}");
            if done == total {
                let _ = writeln!(e);
            }
        }
    }
}

fn compute(
    robot: &str,
    hand: &str,
    object: &str,
    params: &PrecomputeParams,
    threads: Option<usize>,
) -> crate::Result<(GraspSet, PrecomputeReport)> {
    let r = robots::load_robot(robot)?;
    let o = robots::load_object(object)?;
    let bar = progress_bar(format!("{robot}/{hand} on {object}"));
    with_threads(threads, || Ok(precompute(&r, hand, &o, params, &bar)?))
}

fn run(cli: Cli) -> crate::Result<()> {
    match cli.command {
        Command::Scene {
            robot,
            object,
            seed,
            out,
            setup,
        } => {
            let cfg = setup.config()?;
            let b = benchmark_section(&cfg, &robot)?;
            let scene = scene::scene_generator::random_scene(&b.scenes, &object, seed)?;
            match out {
                Some(p) => scene.write(&p)?,
                None => print!("{}", scene.to_toml()),
            }
            Ok(())
        }
        Command::Rank {
            problem,
            json,
            limit,
        } => rank_command(&problem, json, limit),
        Command::Serve {
            lcm_url,
            robot,
            objects,
            scene_max_age,
            status_rate,
            grasp_cache,
            setup,
        } => {
            if !(scene_max_age.is_finite() && scene_max_age > 0.0) {
                return Err(crate::Error::InvalidInput(
                    "--scene-max-age must be positive".into(),
                ));
            }
            serve::serve(&serve::ServeOptions {
                lcm_url,
                robot,
                config: planner::config::config_path_or(setup.config.as_deref())?,
                grasps: setup.grasps()?,
                grasp_cache: planner::config::grasp_cache_dir_or(grasp_cache.as_deref())?,
                objects,
                scene_max_age: std::time::Duration::from_secs_f64(scene_max_age),
                status_rate,
            })
        }
        Command::Plan {
            problem,
            task,
            container,
            place,
            upside_down,
            to_hand,
            to_chain,
            pose,
            verbose,
        } => plan_command(
            &problem,
            task,
            &PlanTarget {
                container,
                place,
                upside_down,
                to_hand,
                to_chain,
            },
            &pose,
            verbose,
        ),
        Command::RenderScores { problem, out } => render_scores(&problem, &out),
        Command::CheckPlans {
            log,
            robot,
            resolution,
        } => check_plans(&log, &robot, resolution),
        Command::RenderPlan {
            scene,
            robot,
            start,
            plan,
            object,
            out,
            width,
            height,
            config,
        } => {
            let cfg = Config::load(config.as_deref())?;
            let r = robots::load_robot(&robot)?;
            let scene = Scene::read(&scene)?;
            let start = start.unwrap_or_else(|| cfg.start_pose(&robot).to_string());
            let q = r.named_pose(&start)?;
            let steps = plan_steps_of(&plan)?;
            let picture = figures::render::PlanPicture {
                tile_width: width,
                tile_height: height,
                ..Default::default()
            };
            let frames =
                figures::render::render_plan(&r, &scene, &object, &q, &steps, &picture, &out)?;
            eprintln!("wrote {} ({} frames)", out.display(), frames.len());
            Ok(())
        }
        Command::Benchmark {
            robot,
            object,
            scenes,
            seed,
            naive_orders,
            out,
            setup,
        } => benchmark_command(&robot, &object, scenes, seed, naive_orders, &out, &setup),
        Command::Precompute {
            robot,
            hand,
            object,
            out,
            policy,
            sampling,
        } => {
            let params = params_of(&sampling, &robot, policy)?;
            let (set, report) = compute(&robot, &hand, &object, &params, sampling.threads)?;
            set.write_to(&out)?;
            println!(
                "{}: {} surface points x {} rolls x {} preshapes = {} candidates; {} placed; {} force closure ({:.1} %); {:.2} s, {:.0} candidates/s",
                out.display(),
                report.points,
                params.rolls,
                set.header.sampling.preshape_names.len(),
                report.candidates,
                report.placed,
                report.force_closure,
                100.0 * report.force_closure_share(),
                report.seconds,
                report.candidates as f64 / report.seconds.max(1e-9)
            );
            Ok(())
        }
        Command::Grasps { command } => match command {
            GraspsCommand::Show { file, json, limit } => show(&file, json, limit),
            GraspsCommand::Render {
                file,
                out,
                width,
                height,
            } => {
                let set = GraspSet::read_from(&file, None, None)?;
                let object = robots::load_object(&set.header.object_name)?;
                let samples: Vec<_> = object
                    .sample_surface(set.header.sampling.grid_spacing, 0.01)?
                    .iter()
                    .map(|s| s.point)
                    .collect();
                let view = robots::render::View {
                    width,
                    height,
                    azimuth_deg: 35.0,
                    elevation_deg: 35.0,
                };
                figures::render::render_grasp_set(&object, &samples, &set, &view, &out)?;
                println!("{}: {} grasps drawn", out.display(), set.grasps.len());
                Ok(())
            }
        },
        Command::Policies {
            robot,
            hand,
            objects,
            json,
            sampling,
        } => {
            let mut rows = Vec::new();
            println!("| object | policy | candidates | force closure | share |");
            println!("|---|---|---|---|---|");
            for object in &objects {
                let mut shares = Vec::new();
                for policy in [Policy::Surface, Policy::Centre] {
                    let params = params_of(&sampling, &robot, policy)?;
                    let (_, r) = compute(&robot, &hand, object, &params, sampling.threads)?;
                    println!(
                        "| {object} | {policy:?} | {} | {} | {:.1} % |",
                        r.candidates,
                        r.force_closure,
                        100.0 * r.force_closure_share()
                    );
                    shares.push(r.force_closure_share());
                    rows.push(
                        json!({"object": object, "policy": format!("{policy:?}").to_lowercase(),
                        "candidates": r.candidates, "force_closure": r.force_closure,
                        "share": r.force_closure_share()}),
                    );
                }
                let ratio = if shares[1] > 0.0 {
                    format!("{:.2} x", shares[0] / shares[1])
                } else {
                    "no centre-policy grasp".to_string()
                };
                println!("| {object} | surface / centre | | | {ratio} |");
            }
            if let Some(path) = json {
                let doc = json!({"robot": robot, "hand": hand, "spacing": sampling.spacing,
                    "rolls": sampling.rolls, "mu": sampling.mu, "rows": rows});
                std::fs::write(
                    &path,
                    serde_json::to_string_pretty(&doc).unwrap_or_default(),
                )
                .map_err(|e| crate::Error::InvalidInput(format!("{}: {e}", path.display())))?;
            }
            Ok(())
        }
    }
}

fn show(file: &std::path::Path, as_json: bool, limit: Option<usize>) -> crate::Result<()> {
    let set = GraspSet::read_from(file, None, None)?;
    let h = &set.header;
    let mut order: Vec<usize> = (0..set.grasps.len()).collect();
    order.sort_by(|&a, &b| set.grasps[b].epsilon.total_cmp(&set.grasps[a].epsilon));
    order.truncate(limit.unwrap_or(usize::MAX));
    if as_json {
        let v3 = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        let p3 = |p: &nalgebra::Point3<f64>| [p.x, p.y, p.z];
        let grasps: Vec<_> = order
            .iter()
            .map(|&i| {
                let g = &set.grasps[i];
                let q = g.hand_pose.rotation.quaternion();
                json!({
                    "index": i,
                    "target": p3(&g.target), "approach": v3(&g.approach), "roll": g.roll,
                    "preshape": h.sampling.preshape_names.get(g.preshape_index as usize),
                    "preshape_joints": g.preshape_joints,
                    "hand_pose": {"position": v3(&g.hand_pose.translation.vector), "quaternion": [q.w, q.i, q.j, q.k]},
                    "finger_joints": g.finger_joints,
                    "contacts": g.contacts.iter().map(|c| json!({"point": p3(&c.point), "normal": v3(&c.normal), "link": c.link})).collect::<Vec<_>>(),
                    "mu": h.mu, "cone_edges": h.cone_edges,
                    "center_of_mass": p3(&h.center_of_mass), "torque_scale": h.torque_scale,
                    "epsilon": g.epsilon, "volume": g.volume,
                })
            })
            .collect();
        let doc = json!({
            "header": {
                "hand": h.hand_name, "object": h.object_name, "tool_version": h.tool_version,
                "hand_hash": hex(&h.hand_hash), "object_hash": hex(&h.object_hash),
                "grid_spacing": h.sampling.grid_spacing, "rolls": h.sampling.num_rolls,
                "preshapes": h.sampling.preshape_names, "mu": h.mu, "cone_edges": h.cone_edges,
                "center_of_mass": p3(&h.center_of_mass), "torque_scale": h.torque_scale,
                "finger_joints": h.finger_joint_names, "grasps": set.grasps.len(),
            },
            "grasps": grasps,
        });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(());
    }
    println!("grasp set {}", file.display());
    println!(
        "  hand {} ({}), object {} ({})",
        h.hand_name,
        &hex(&h.hand_hash)[..12],
        h.object_name,
        &hex(&h.object_hash)[..12]
    );
    println!(
        "  sampling: spacing {} m, {} rolls, preshapes {}; mu {}, {} cone edges; c = ({:.4}, {:.4}, {:.4}), rho = {:.4} m; {}",
        h.sampling.grid_spacing, h.sampling.num_rolls, h.sampling.preshape_names.join(", "), h.mu, h.cone_edges,
        h.center_of_mass.x, h.center_of_mass.y, h.center_of_mass.z, h.torque_scale, h.tool_version
    );
    println!("  {} grasps", set.grasps.len());
    println!(
        "  {:>6} {:>10} {:>28} {:>24} {:>6} {:>8} {:>4}",
        "index", "epsilon", "target (m)", "approach", "roll", "preshape", "nc"
    );
    for &i in &order {
        let g = &set.grasps[i];
        println!(
            "  {i:>6} {:>10.6} ({:>7.4}, {:>7.4}, {:>7.4}) ({:>6.3}, {:>6.3}, {:>6.3}) {:>6.3} {:>8} {:>4}",
            g.epsilon, g.target.x, g.target.y, g.target.z, g.approach.x, g.approach.y, g.approach.z, g.roll,
            h.sampling.preshape_names.get(g.preshape_index as usize).map(String::as_str).unwrap_or("?"),
            g.contacts.len()
        );
    }
    Ok(())
}

use planner::config::{load_grasp_set, BenchmarkSection, Config};
use scene::scene::{PlanningScene, Scene};
use planner::task_plan::{Destination};
use planner::hand_over::{HandOverTask, HandUse};
use planner::pick::{PickTask};
use std::f64::consts::PI;

fn benchmark_section<'a>(cfg: &'a Config, robot: &str) -> crate::Result<&'a BenchmarkSection> {
    cfg.benchmark.get(robot).ok_or_else(|| {
        crate::Error::InvalidInput(format!(
            "the configuration has no [benchmark.{robot}] (it has: {})",
            cfg.benchmark.keys().cloned().collect::<Vec<_>>().join(", ")
        ))
    })
}

/// Everything a problem on the command line refers to, loaded.
struct Loaded {
    cfg: Config,
    robot: robots::Robot,
    scene: Scene,
    set: grasp::GraspSet,
    chain: Option<String>,
    start: Vec<f64>,
}

impl Loaded {
    /// The grasp problem of `hand` in `scene`, from the loaded robot, set, chain and start.
    fn problem<'a>(
        &'a self,
        hand: &str,
        scene: &'a PlanningScene,
    ) -> crate::Result<planner::validation::GraspProblem<'a>> {
        Ok(planner::validation::GraspProblem::new(
            &self.robot,
            hand,
            self.chain.as_deref(),
            &self.set,
            scene,
            &self.start,
        )?)
    }
}

fn load(p: &ProblemArgs) -> crate::Result<Loaded> {
    let cfg = p.setup.config()?;
    let robot = robots::load_robot(&p.robot)?;
    let scene = Scene::read(&p.scene)?;
    let model = &scene.body(&p.object)?.model;
    let set = load_grasp_set(&p.setup.grasps()?, &p.robot, &p.hand, model)?;
    let chain = p
        .chain
        .clone()
        .or_else(|| cfg.chain_for(&p.robot, &p.hand).map(str::to_string));
    let start_name = p
        .start
        .clone()
        .unwrap_or_else(|| cfg.start_pose(&p.robot).to_string());
    let start = robot.named_pose(&start_name)?;
    Ok(Loaded {
        cfg,
        robot,
        scene,
        set,
        chain,
        start,
    })
}

/// Maps an I/O error on `path` to the library's error.
fn io_error_on(path: &Path) -> impl FnOnce(std::io::Error) -> crate::Error + '_ {
    move |source| crate::Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> crate::Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| crate::Error::InvalidInput(format!("{}: {e}", path.display())))?;
    std::fs::write(path, text + "\n").map_err(io_error_on(path))
}

fn rank_command(p: &ProblemArgs, as_json: bool, limit: Option<usize>) -> crate::Result<()> {
    let l = load(p)?;
    let t = std::time::Instant::now();
    let scene = PlanningScene::new(&l.scene, &p.object)?;
    let setup_s = t.elapsed().as_secs_f64();
    let problem = l.problem(&p.hand, &scene)?;
    let ranking = planner::ranking::rank(&problem, &l.cfg.params)?;
    let t = std::time::Instant::now();
    let first =
        planner::validation::first_valid(&problem, &ranking.order(), &l.cfg.params.validation)?;
    let validation_s = t.elapsed().as_secs_f64();
    let shown = limit.unwrap_or(usize::MAX);
    if as_json {
        let grasps: Vec<_> = ranking
            .scores
            .iter()
            .take(shown)
            .enumerate()
            .map(|(k, s)| {
                json!({"rank": k + 1, "index": s.index, "g_q": s.quality, "g_b": s.direction,
                       "g_e": s.environment, "g": s.score})
            })
            .collect();
        let doc = json!({
            "scene": p.scene, "robot": p.robot, "hand": p.hand, "object": p.object,
            "grasps": l.set.len(),
            "first_valid": first.grasp.as_ref().map(|g| json!({"index": g.index, "rank": first.tested})),
            "tested": first.tested,
            "rejections": {"hand_hits_obstacle": first.rejections[0], "unreachable": first.rejections[1], "arm_collides": first.rejections[2]},
            "seconds": {"scene": setup_s, "distance_map": ranking.distance_map_seconds,
                        "scoring": ranking.scoring_seconds, "validation": validation_s},
            "ranking": grasps,
        });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(());
    }
    println!(
        "{} grasps of {} ({} hand {}) in {}",
        l.set.len(),
        p.object,
        p.robot,
        p.hand,
        p.scene.display()
    );
    println!(
        "times: scene {:.1} ms, distance map {:.1} ms, scoring {:.1} ms, validation {:.1} ms",
        1e3 * setup_s,
        1e3 * ranking.distance_map_seconds,
        1e3 * ranking.scoring_seconds,
        1e3 * validation_s
    );
    match &first.grasp {
        Some(g) => println!(
            "first valid grasp: index {} at rank {} ({} rejected: {} hand hits an obstacle, {} out of reach, {} arm collides)",
            g.index, first.tested, first.tested - 1, first.rejections[0], first.rejections[1], first.rejections[2]
        ),
        None => println!(
            "no valid grasp among {} ({} hand hits an obstacle, {} out of reach, {} arm collides)",
            first.tested, first.rejections[0], first.rejections[1], first.rejections[2]
        ),
    }
    println!(
        "{:>5} {:>6} {:>9} {:>7} {:>7} {:>11}",
        "rank", "index", "G_q", "G_b", "G_e", "G"
    );
    for (k, s) in ranking.scores.iter().take(shown).enumerate() {
        println!(
            "{:>5} {:>6} {:>9.5} {:>7.3} {:>7.3} {:>11.4e}",
            k + 1,
            s.index,
            s.quality,
            s.direction,
            s.environment,
            s.score
        );
    }
    Ok(())
}

/// Where `planner plan` takes the object, and with which hands.
struct PlanTarget {
    container: Option<String>,
    place: Vec<f64>,
    upside_down: bool,
    to_hand: Option<String>,
    to_chain: Option<String>,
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

fn plan_command(
    p: &ProblemArgs,
    task: TaskKind,
    target: &PlanTarget,
    pose: &str,
    verbose: bool,
) -> crate::Result<()> {
    let l = load(p)?;
    let plan = match task {
        TaskKind::GoTo => {
            let hand = l.robot.hand(&p.hand)?;
            let chain = l.chain.clone().unwrap_or_else(|| hand.chain.clone());
            planner::task_plan::plan_go_to(
                &l.robot,
                &l.scene,
                &chain,
                &l.start,
                pose,
                &l.cfg.params,
            )?
        }
        TaskKind::PickAndDrop | TaskKind::PickAndPlace => {
            let destination = if task == TaskKind::PickAndDrop {
                Destination::Drop {
                    container: target.container.clone().ok_or_else(|| {
                        crate::Error::InvalidInput("pick-and-drop needs --container".into())
                    })?,
                }
            } else {
                Destination::Place {
                    pose: target.place_pose("pick-and-place")?,
                }
            };
            let task = PickTask {
                scene: &l.scene,
                object: &p.object,
                hand: &p.hand,
                chain: l.chain.as_deref(),
                set: &l.set,
                destination,
                start: &l.start,
            };
            planner::pick::plan_pick(&l.robot, &task, &l.cfg.params)?
        }
        TaskKind::HandOver => {
            let to_hand = target
                .to_hand
                .as_deref()
                .ok_or_else(|| crate::Error::InvalidInput("hand-over needs --to-hand".into()))?;
            let model = &l.scene.body(&p.object)?.model;
            let to_set = load_grasp_set(&p.setup.grasps()?, &p.robot, to_hand, model)?;
            let to_chain = target
                .to_chain
                .as_deref()
                .or_else(|| l.cfg.chain_for(&p.robot, to_hand));
            let hand_over_point = l.cfg.hand_over_point(&p.robot)?;
            let task = HandOverTask {
                scene: &l.scene,
                object: &p.object,
                giver: HandUse {
                    hand: &p.hand,
                    chain: l.chain.as_deref(),
                    set: &l.set,
                },
                taker: HandUse {
                    hand: to_hand,
                    chain: to_chain,
                    set: &to_set,
                },
                hand_over_point,
                destination: Destination::Place {
                    pose: target.place_pose("hand-over")?,
                },
                start: &l.start,
            };
            planner::hand_over::plan_hand_over(&l.robot, &task, &l.cfg.params)?
        }
    };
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

/// The steps of a plan file (a PLAN message as JSON).
/// `planner check-plans`: see the subcommand's documentation.
fn check_plans(log: &Path, robot_name: &str, resolution: f64) -> crate::Result<()> {
    use lcmtypes::grasp::{MocapScene, Plan, RobotState};
    let robot = robots::load_robot(robot_name)?;
    let text = std::fs::read_to_string(log).map_err(io_error_on(log))?;
    let bad_line = |n: usize, what: String| {
        crate::Error::InvalidInput(format!("{}:{}: {what}", log.display(), n + 1))
    };
    let (mut scene, mut state): (Option<MocapScene>, Option<RobotState>) = (None, None);
    let (mut checked, mut failed) = (0, 0);
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let entry: serde_json::Value =
            serde_json::from_str(line).map_err(|e| bad_line(n, e.to_string()))?;
        // Entries that did not decode carry no "msg".
        let Some(msg) = entry.get("msg") else {
            continue;
        };
        match entry["channel"].as_str() {
            Some("MOCAP_SCENE") => scene = serde_json::from_value(msg.clone()).ok(),
            Some("ROBOT_STATE") => state = serde_json::from_value(msg.clone()).ok(),
            Some("PLAN") => {
                let plan: Plan =
                    serde_json::from_value(msg.clone()).map_err(|e| bad_line(n, e.to_string()))?;
                checked += 1;
                let (Some(sc), Some(st)) = (&scene, &state) else {
                    println!(
                        "plan {}: no scene or robot state before it in the log",
                        plan.plan_id
                    );
                    failed += 1;
                    continue;
                };
                let steps = messages::steps_of(&plan).map_err(|e| bad_line(n, e))?;
                let report = planner::plan_replay::replay_plan(
                    &robot,
                    &messages::scene_of(sc)?,
                    &steps,
                    &messages::configuration_of(&robot, st)?,
                    resolution,
                )?;
                if report.problems.is_empty() {
                    println!(
                        "plan {}: {} steps, {} configurations replayed: within the limits, \
                         collision-free, objects held as planned",
                        plan.plan_id,
                        steps.len(),
                        report.configurations
                    );
                } else {
                    failed += 1;
                    println!("plan {}: {}", plan.plan_id, report.problems.join("; "));
                }
            }
            _ => {}
        }
    }
    if checked == 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{}: no plan in the log",
            log.display()
        )));
    }
    if failed > 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{failed} of {checked} plans failed the check"
        )));
    }
    Ok(())
}

fn plan_steps_of(path: &Path) -> crate::Result<Vec<plan::Step>> {
    let bad = |what: String| crate::Error::InvalidInput(format!("{}: {what}", path.display()));
    let text = std::fs::read_to_string(path).map_err(io_error_on(path))?;
    let plan: lcmtypes::grasp::Plan =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a plan: {e}")))?;
    messages::steps_of(&plan).map_err(bad)
}

fn render_scores(p: &ProblemArgs, out: &Path) -> crate::Result<()> {
    let l = load(p)?;
    std::fs::create_dir_all(out).map_err(io_error_on(out))?;
    let scene = PlanningScene::new(&l.scene, &p.object)?;
    let problem = l.problem(&p.hand, &scene)?;
    let ranking = planner::ranking::rank(&problem, &l.cfg.params)?;
    let written =
        figures::render::render_scores(&scene, &ranking.map, &l.set, &ranking.scores, out)?;
    for w in written {
        println!("{}", w.display());
    }
    Ok(())
}

fn benchmark_command(
    robots_wanted: &[String],
    objects: &[String],
    scenes: usize,
    seed: u64,
    naive_orders: usize,
    out: &Path,
    setup: &SetupArgs,
) -> crate::Result<()> {
    let cfg = setup.config()?;
    let grasps = setup.grasps()?;
    let robot_names: Vec<String> = if robots_wanted.is_empty() {
        cfg.benchmark.keys().cloned().collect()
    } else {
        robots_wanted.to_vec()
    };
    std::fs::create_dir_all(out).map_err(io_error_on(out))?;
    let total = robot_names.len() * objects.len() * scenes;
    let bar = progress_bar("benchmark".to_string());
    let mut results = Vec::new();
    let mut done_before = 0;
    for name in &robot_names {
        let b = benchmark_section(&cfg, name)?;
        let robot = robots::load_robot(name)?;
        let first = results.len();
        for object in objects {
            let set = load_grasp_set(&grasps, name, &b.hand, object)?;
            let spec = planner::benchmark::BenchmarkSpec {
                hand: b.hand.clone(),
                chain: cfg.chain_for(name, &b.hand).map(str::to_string),
                object: object.clone(),
                start_pose: cfg.start_pose(name).to_string(),
                scenes: b.scenes.clone(),
                count: scenes,
                seed,
                naive_orders,
                max_generated: scenes * 4,
            };
            let r = planner::benchmark::run_object(&robot, &set, &spec, &cfg.params, &|d, _| {
                bar(done_before + d, total)
            })?;
            done_before += scenes;
            bar(done_before, total);
            write_json(&out.join(format!("{name}_{object}.json")), &r)?;
            results.push(r);
        }
        if figures::benchmark::fig9(out, name, &results[first..])?.is_none() {
            tracing::warn!("{name}: no scene with a valid grasp, no box plot");
        }
    }
    let table = figures::benchmark::markdown_table(&results);
    let summaries: Vec<_> = results
        .iter()
        .map(|r| {
            json!({"robot": r.robot, "hand": r.hand, "object": r.object, "grasps": r.grasps,
                        "skipped": r.skipped, "summary": r.summary,
                        "paper": planner::benchmark::paper_figures(&r.robot, &r.object)
                            .map(|(s, m)| json!({"beat_share": s, "mean_ratio": m}))})
        })
        .collect();
    write_json(
        &out.join("summary.json"),
        &json!({"scenes": scenes, "seed": seed, "naive_orders": naive_orders, "results": summaries}),
    )?;
    let summary = out.join("summary.md");
    std::fs::write(&summary, &table).map_err(io_error_on(&summary))?;
    print!("{table}");
    Ok(())
}
