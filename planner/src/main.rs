//! `planner`: the grasp planner at a terminal.
//!
//! ```text
//! planner precompute --robot hrp2 --hand right --object object1 --out r_obj1.grasps
//! planner grasps show FILE [--json] [--limit N]
//! planner grasps render FILE --out PNG
//! planner policies --robot hrp2 --hand right     # surface-normal vs centre-approach policy
//! ```

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Parser, Subcommand, ValueEnum};
use planner::grasp_set::{hex, GraspSet};
use planner::precompute::{precompute, CandidatePolicy, PrecomputeParams, PrecomputeReport};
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
    /// Ray-grid spacing, metres.
    #[arg(long, default_value_t = 0.02)]
    spacing: f64,
    /// Roll bins over [0, 2π).
    #[arg(long, default_value_t = 8)]
    rolls: u32,
    /// Preshapes to use (comma-separated names); default: all of the hand's.
    #[arg(long, value_delimiter = ',')]
    preshapes: Vec<String>,
    /// Friction coefficient μ.
    #[arg(long, default_value_t = 0.4)]
    mu: f64,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Subcommand, Debug)]
enum Command {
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
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .init();
    if let Err(e) = run(Cli::parse()) {
        eprintln!("planner: error: {e}");
        std::process::exit(1);
    }
}

fn params_of(s: &SamplingArgs, policy: Policy) -> PrecomputeParams {
    PrecomputeParams {
        spacing: s.spacing,
        rolls: s.rolls,
        preshapes: s.preshapes.clone(),
        mu: s.mu,
        policy: match policy {
            Policy::Surface => CandidatePolicy::SurfaceNormal,
            Policy::Centre => CandidatePolicy::CentreApproach,
        },
        ..PrecomputeParams::default()
    }
}

fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> planner::Result<T> + Send,
) -> planner::Result<T> {
    match threads {
        None => f(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| planner::Error::InvalidInput(format!("cannot start {n} threads: {e}")))?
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
) -> planner::Result<(GraspSet, PrecomputeReport)> {
    let r = robots::load_robot(robot)?;
    let o = robots::load_object(object)?;
    let bar = progress_bar(format!("{robot}/{hand} on {object}"));
    with_threads(threads, || precompute(&r, hand, &o, params, &bar))
}

fn run(cli: Cli) -> planner::Result<()> {
    match cli.command {
        Command::Precompute {
            robot,
            hand,
            object,
            out,
            policy,
            sampling,
        } => {
            let params = params_of(&sampling, policy);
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
                planner::render::render_grasp_set(&object, &samples, &set, &view, &out)?;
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
                    let params = params_of(&sampling, policy);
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
                .map_err(|e| planner::Error::InvalidInput(format!("{}: {e}", path.display())))?;
            }
            Ok(())
        }
    }
}

fn show(file: &std::path::Path, as_json: bool, limit: Option<usize>) -> planner::Result<()> {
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
