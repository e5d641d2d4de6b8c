//! `robots`: command-line access to the robot and object models.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use serde_json::json;

use robots::json::{joints_to_json, parse_joints, parse_pose, PoseJson};
use robots::{
    list_models, load_object, load_robot, AllowedCollisions, Error, IkMode, IkOptions, ModelKind,
    Result,
};

/// Where the models come from, for `--help`.
const MODELS_HELP: &str =
    "Models: the directory named by $ROBOTS_MODELS_DIR if it is set, else the \
built-in models (built into this binary), unpacked on first use into \
$XDG_CACHE_HOME/grasp-stack/models-HASH (else $HOME/.cache/grasp-stack/models-HASH).";

#[derive(Parser)]
#[command(
    name = "robots",
    version,
    about = "Robot and object models: kinematics, IK, collision, rendering",
    after_help = MODELS_HELP
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// List the robots and objects in the models directory, with their URDF files.
    ///
    /// The models directory is $ROBOTS_MODELS_DIR if it is set, else the built-in models,
    /// unpacked on first use into $XDG_CACHE_HOME/grasp-stack/models-HASH (else
    /// $HOME/.cache/grasp-stack/models-HASH).
    List,
    /// Joints, limits, chains and hands of a robot (or the links of an object), as JSON.
    ///
    /// "urdf" is the model's file: in $ROBOTS_MODELS_DIR if it is set, else in the built-in
    /// models, unpacked on first use into $XDG_CACHE_HOME/grasp-stack/models-HASH (else
    /// $HOME/.cache/grasp-stack/models-HASH).
    Info {
        /// Model name.
        name: String,
    },
    /// Pose of every link (position and quaternion w, x, y, z in the root frame), as JSON.
    Fk {
        /// Robot name.
        name: String,
        /// Joint values: {"joint": value, ...} (others stay zero) or an array of all values.
        #[arg(long, default_value = "{}")]
        joints: String,
    },
    /// Inverse kinematics for a chain: solutions as JSON, or an error saying why none.
    Ik {
        /// Robot name.
        name: String,
        /// Chain name.
        chain: String,
        /// Target pose {"position": [x, y, z], "quaternion": [w, x, y, z]} of the chain tip
        /// (or of the palm frame with --palm).
        #[arg(long)]
        pose: String,
        /// Start configuration (first seed and values of the other joints).
        #[arg(long, default_value = "{}")]
        joints: String,
        /// Target the palm frame of this hand (carried by CHAIN) instead of the chain tip.
        #[arg(long)]
        palm: Option<String>,
        /// Return every solution found instead of the nearest one.
        #[arg(long)]
        all: bool,
        /// Seed of the random restarts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Self-collisions at a configuration, as JSON (exit code 0 either way).
    Check {
        /// Robot name.
        name: String,
        /// Joint values.
        #[arg(long, default_value = "{}")]
        joints: String,
    },
    /// Render a robot (default pose "home" if defined) or an object to a PNG file.
    Render {
        /// Model name.
        name: String,
        /// Output PNG file.
        #[arg(long)]
        out: PathBuf,
        /// Joint values (robots), applied on top of the named pose.
        #[arg(long)]
        joints: Option<String>,
        /// Named pose (robots).
        #[arg(long)]
        pose: Option<String>,
        /// Image width in pixels (at most 2048).
        #[arg(long, default_value_t = 640)]
        width: u32,
        /// Image height in pixels (at most 2048).
        #[arg(long, default_value_t = 480)]
        height: u32,
        /// Camera azimuth (deg, about z, 0 = looking along -x from the front).
        #[arg(long, default_value_t = 35.0)]
        azimuth: f64,
        /// Camera elevation (deg).
        #[arg(long, default_value_t = 20.0)]
        elevation: f64,
        /// Add another model to the picture: NAME@x,y,z or NAME@x,y,z,yaw (m, rad; repeatable).
        #[arg(long = "add", value_name = "NAME@X,Y,Z[,YAW]")]
        add: Vec<String>,
    },
    /// Compute the allowed-collision list of a robot by sampling.
    Acl {
        /// Robot name.
        name: String,
        /// Number of random configurations.
        #[arg(long, default_value_t = 20000)]
        samples: usize,
        /// Sampling seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Pairs closer than this (m) in any sample are checked, not "never".
        #[arg(long, default_value_t = 0.05)]
        margin: f64,
        /// Write the list to the file named in the robot config (otherwise print it). Point
        /// $ROBOTS_MODELS_DIR at a models directory of your own first: the built-in models'
        /// unpacked copy is restored to the built-in files on the next run.
        #[arg(long)]
        write: bool,
    },
}

fn print(v: &serde_json::Value) {
    use std::io::Write;
    let text = serde_json::to_string_pretty(v).unwrap_or_else(|_| v.to_string());
    // A closed pipe (e.g. `| head`) is not an error worth a panic.
    let _ = writeln!(std::io::stdout(), "{text}");
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::List => {
            let all = list_models()?;
            for e in &all {
                let kind = match e.kind {
                    ModelKind::Robot => "robot",
                    ModelKind::Object => "object",
                };
                use std::io::Write;
                if writeln!(
                    std::io::stdout(),
                    "{:<28} {:<7} {}",
                    e.name,
                    kind,
                    e.urdf.display()
                )
                .is_err()
                {
                    break;
                }
            }
        }
        Cmd::Info { name } => {
            let entry = robots::registry::find_model(&name)?;
            if entry.kind == ModelKind::Object {
                let o = load_object(&name)?;
                let a = o.local_aabb();
                print(&json!({
                    "name": o.name, "kind": "object", "urdf": entry.urdf,
                    "links": o.model.links.iter().map(|l| &l.name).collect::<Vec<_>>(),
                    "aabb": {"min": [a.mins.x, a.mins.y, a.mins.z], "max": [a.maxs.x, a.maxs.y, a.maxs.z]},
                }));
                return Ok(());
            }
            let r = load_robot(&name)?;
            let m = &r.model;
            let joints: Vec<_> = m
                .joints
                .iter()
                .map(|j| {
                    json!({
                        "name": j.name,
                        "type": format!("{:?}", j.kind).to_lowercase(),
                        "parent": m.links[j.parent].name,
                        "child": m.links[j.child].name,
                        "axis": [j.axis.x, j.axis.y, j.axis.z],
                        "lower": j.limits.lower, "upper": j.limits.upper, "velocity": j.limits.velocity,
                        "actuated": j.dof.is_some(),
                        "mimic": j.mimic.map(|mm| json!({"joint": m.joints[m.dofs[mm.dof]].name, "multiplier": mm.multiplier, "offset": mm.offset})),
                    })
                })
                .collect();
            let chains: Vec<_> = r
                .chains
                .iter()
                .map(|c| {
                    json!({"name": c.name, "base": m.links[c.base].name, "tip": m.links[c.tip].name,
                    "joints": c.joint_names(m), "solver": format!("{:?}", c.solver).to_lowercase()})
                })
                .collect();
            let hands: Vec<_> = r
                .hands
                .iter()
                .map(|h| json!({"name": h.name, "chain": h.chain, "palm_link": m.links[h.palm_link].name,
                    "palm_frame": PoseJson::from(&h.palm_frame),
                    "fingers": h.fingers.iter().map(|f| json!({"joint": f.joint, "closing": f.closing})).collect::<Vec<_>>(),
                    "preshapes": h.preshapes.iter().map(|p| &p.name).collect::<Vec<_>>()}))
                .collect();
            print(&json!({
                "name": m.name, "kind": "robot", "description": r.config.description, "urdf": entry.urdf,
                "dof": m.dof(), "actuated_joints": m.dof_names(), "links": m.links.len(),
                "joints": joints, "chains": chains, "hands": hands,
                "poses": r.config.poses.keys().collect::<Vec<_>>(),
            }));
        }
        Cmd::Fk { name, joints } => {
            let r = load_robot(&name)?;
            let q = parse_joints(&r.model, &joints, None)?;
            r.model.check_limits(&q)?;
            let poses = r.fk(&q)?;
            let mut links = serde_json::Map::new();
            for (l, p) in r.model.links.iter().zip(&poses) {
                links.insert(
                    l.name.clone(),
                    serde_json::to_value(PoseJson::from(p)).unwrap_or_default(),
                );
            }
            print(
                &json!({"model": r.name(), "root": r.model.links[0].name, "joints": joints_to_json(&r.model, &q), "links": links}),
            );
        }
        Cmd::Ik {
            name,
            chain,
            pose,
            joints,
            palm,
            all,
            seed,
        } => {
            let r = load_robot(&name)?;
            let target = parse_pose(&pose)?;
            let start = parse_joints(&r.model, &joints, None)?;
            let opts = IkOptions {
                seed,
                mode: if all { IkMode::All } else { IkMode::First },
                ..Default::default()
            };
            let sols = match palm {
                Some(h) => r.ik_palm_on(&h, &chain, &target, &start, &opts)?,
                None => r.ik(&chain, &target, &start, &opts)?,
            };
            let c = r.chain(&chain)?;
            let out: Vec<_> = sols
                .iter()
                .map(|s| {
                    json!({
                        "chain_joints": c.dofs.iter().map(|&d| s.q[d]).collect::<Vec<_>>(),
                        "joints": joints_to_json(&r.model, &s.q),
                        "position_error": s.position_error, "rotation_error": s.rotation_error, "branch": s.branch,
                    })
                })
                .collect();
            print(
                &json!({"model": r.name(), "chain": chain, "joint_names": c.joint_names(&r.model), "solutions": out}),
            );
        }
        Cmd::Check { name, joints } => {
            let r = load_robot(&name)?;
            let q = parse_joints(&r.model, &joints, None)?;
            r.model.check_limits(&q)?;
            let pairs = r.self_collisions(&q)?;
            print(
                &json!({"model": r.name(), "self_collision": !pairs.is_empty(),
                "pairs": pairs.iter().map(|(a, b)| [a, b]).collect::<Vec<_>>(), "checked_pairs": r.self_pairs.len()}),
            );
        }
        Cmd::Render {
            name,
            out,
            joints,
            pose,
            width,
            height,
            azimuth,
            elevation,
            add,
        } => {
            let view = robots::render::View {
                width,
                height,
                azimuth_deg: azimuth,
                elevation_deg: elevation,
            };
            let mut items: Vec<(robots::Model, Vec<f64>, robots::Pose)> = Vec::new();
            let (m, mut q) = model_and_pose(&name, pose.as_deref())?;
            if let Some(j) = joints {
                q = parse_joints(&m, &j, Some(&q))?;
            }
            m.check_limits(&q)?;
            items.push((m, q, robots::Pose::identity()));
            for spec in &add {
                let (n, p) = parse_placement(spec)?;
                let (m, q) = model_and_pose(n, None)?;
                items.push((m, q, p));
            }
            let refs: Vec<(&robots::Model, &[f64], robots::Pose)> = items
                .iter()
                .map(|(m, q, p)| (m, q.as_slice(), *p))
                .collect();
            let img = robots::render::render_scene(&refs, &view)?;
            img.save_png(&out)?;
            eprintln!("wrote {}", out.display());
        }
        Cmd::Acl {
            name,
            samples,
            seed,
            margin,
            write,
        } => {
            let r = load_robot(&name)?;
            let acl = AllowedCollisions::compute(&r.model, &r.collision, samples, seed, margin)?;
            if write {
                let p = r.dir.join(&r.config.acl);
                acl.save(&p)?;
                eprintln!(
                    "wrote {} ({} allowed pairs)",
                    p.display(),
                    acl.allowed.len()
                );
            } else {
                println!(
                    "{}",
                    toml::to_string(&acl).map_err(|e| Error::Input(e.to_string()))?
                );
            }
        }
    }
    Ok(())
}

/// A model by name with a configuration: objects at zero, robots at the named pose (default
/// "home", else zero).
fn model_and_pose(name: &str, pose: Option<&str>) -> Result<(robots::Model, Vec<f64>)> {
    let entry = robots::registry::find_model(name)?;
    if entry.kind == ModelKind::Object {
        if pose.is_some() {
            return Err(Error::Input(format!(
                "'{name}' is an object; it has no named poses"
            )));
        }
        let o = load_object(name)?;
        let q = o.model.zero_config();
        return Ok((o.model, q));
    }
    let r = load_robot(name)?;
    let q = match pose {
        Some(p) => r.named_pose(p)?,
        None => r.named_pose("home").or_else(|_| r.named_pose("zero"))?,
    };
    Ok((r.model, q))
}

/// Parses `NAME@x,y,z[,yaw]`.
fn parse_placement(spec: &str) -> Result<(&str, robots::Pose)> {
    let bad = || {
        Error::Input(format!(
            "--add expects NAME@x,y,z or NAME@x,y,z,yaw, got '{spec}'"
        ))
    };
    let (name, coords) = spec.split_once('@').ok_or_else(bad)?;
    let v: Vec<f64> = coords
        .split(',')
        .map(|c| c.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    if !(v.len() == 3 || v.len() == 4) || !v.iter().all(|x| x.is_finite()) {
        return Err(bad());
    }
    let yaw = v.get(3).copied().unwrap_or(0.0);
    Ok((
        name,
        robots::Pose::new(
            robots::nalgebra::Vector3::new(v[0], v[1], v[2]),
            robots::nalgebra::Vector3::z() * yaw,
        ),
    ))
}

fn main() -> ExitCode {
    cli_support::init_logging("warn");
    let cli = Cli::parse();
    cli_support::end_quietly_on_broken_pipe();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("robots: error: {e}");
            ExitCode::FAILURE
        }
    }
}
