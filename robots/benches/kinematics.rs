//! Benchmarks (`cargo bench -p robots`): FK, Jacobian, IK and a full-robot collision check
//! against a 20-body scene, plus Pinocchio's FK on the same URDF and configurations (through
//! python3 and tests/peers/pinocchio_fk.py) in the same run, with the ratio.

use std::hint::black_box;
use std::io::Write;
use std::process::{Command, Stdio};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{load_object, load_robot, Environment, IkOptions, Pose, Robot};

/// The Python interpreter for the peers: `$PYTHON` (the project's venv) or `python3`.
/// The Python of the peers, by the rule every test's `python()` follows: `$PYTHON` if set and
/// not empty, else the project's venv (`build/venv/bin/python`), else `python3`.
fn python() -> String {
    if let Some(p) = std::env::var_os("PYTHON").filter(|p| !p.is_empty()) {
        return p.to_string_lossy().into_owned();
    }
    let venv = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../build/venv/bin/python");
    if venv.exists() {
        return venv.to_string_lossy().into_owned();
    }
    "python3".into()
}

fn ns_per_call(iters: usize, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..iters.min(1000) {
        f(i);
    }
    let t = Instant::now();
    for i in 0..iters {
        f(i);
    }
    t.elapsed().as_nanos() as f64 / iters as f64
}

fn random_configs(r: &Robot, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let lim = r.model.dof_limits();
    (0..n)
        .map(|_| {
            lim.iter()
                .map(|l| rng.gen_range(l.lower..=l.upper))
                .collect()
        })
        .collect()
}

fn pinocchio_fk_ns(r: &Robot, qs: &[Vec<f64>], iters: usize) -> Option<(f64, f64, String)> {
    let urdf = r.dir.join(&r.config.urdf);
    let cfgs: Vec<_> = qs
        .iter()
        .map(|q| robots::json::joints_to_json(&r.model, q))
        .collect();
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/pinocchio_fk.py");
    let mut child = Command::new(python())
        .arg(script)
        .args(["--bench", &iters.to_string()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .ok()?;
    child
        .stdin
        .take()?
        .write_all(
            serde_json::json!({"urdf": urdf, "configs": cfgs})
                .to_string()
                .as_bytes(),
        )
        .ok()?;
    let out = child.wait_with_output().ok()?;
    if !out.status.success() {
        eprintln!(
            "pinocchio benchmark failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    Some((
        v["ns_per_fk"].as_f64()?,
        v["ns_per_call_overhead"].as_f64()?,
        v["pinocchio"].as_str()?.to_string(),
    ))
}

/// Builds (once, cached in the temp directory) and runs the C++ Pinocchio peer; `None` when a
/// compiler, Eigen or the urdfdom headers are missing.
fn pinocchio_cpp_ns(urdf: &std::path::Path, iters: usize) -> Option<(f64, f64)> {
    let src =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/pinocchio_fk_bench.cpp");
    let bin = std::env::temp_dir().join("robots_pinocchio_fk_bench");
    let stale = match (
        std::fs::metadata(&bin).and_then(|m| m.modified()),
        std::fs::metadata(&src).and_then(|m| m.modified()),
    ) {
        (Ok(b), Ok(s)) => b < s,
        _ => true,
    };
    if stale {
        let site = Command::new(python())
            .args(["-c", "import site; print(site.getsitepackages()[0])"])
            .output()
            .ok()?;
        let prefix = std::path::PathBuf::from(String::from_utf8_lossy(&site.stdout).trim())
            .join("cmeel.prefix");
        eprintln!("building the C++ Pinocchio peer (about a minute)...");
        let st = Command::new("g++")
            .args([
                "-O3",
                "-DNDEBUG",
                "-std=c++17",
                "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
                "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
                "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
            ])
            .arg(format!("-I{}", prefix.join("include").display()))
            .arg("-I/usr/include/eigen3")
            .arg(&src)
            .arg(format!("-L{}", prefix.join("lib").display()))
            .args(["-lpinocchio_default", "-lpinocchio_parsers"])
            .arg(format!("-Wl,-rpath,{}", prefix.join("lib").display()))
            .arg("-o")
            .arg(&bin)
            .stderr(Stdio::null())
            .status()
            .ok()?;
        if !st.success() {
            return None;
        }
    }
    let out = Command::new(&bin)
        .arg(urdf)
        .arg(iters.to_string())
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
    Some((v["ns_frames_fk"].as_f64()?, v["ns_joint_fk"].as_f64()?))
}

fn scene() -> Environment {
    // Table in front of the robot, trash can to the side, the three objects on the table and
    // 15 obstacles (boxes and cylinders) on the table around them: 20 bodies.
    let mut env = Environment::new();
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let place = |env: &mut Environment, name: &str, obj: &str, x: f64, y: f64, z: f64, yaw: f64| {
        let o = load_object(obj).unwrap();
        env.add(
            name,
            o.shape.clone(),
            Pose::new(
                nalgebra::Vector3::new(x, y, z),
                nalgebra::Vector3::z() * yaw,
            ),
        )
        .unwrap();
    };
    place(&mut env, "table", "table", 0.75, 0.0, 0.0, 0.0);
    place(&mut env, "trash", "trash_can", 0.3, -0.7, 0.0, 0.0);
    place(&mut env, "o1", "object1", 0.45, -0.15, 0.70, 0.3);
    place(&mut env, "o2", "object2", 0.45, 0.1, 0.70, 0.0);
    place(&mut env, "o3", "object3", 0.6, 0.0, 0.70, 1.0);
    let kinds = [
        "obstacle_box_small",
        "obstacle_box_medium",
        "obstacle_box_large",
        "obstacle_cylinder_small",
        "obstacle_cylinder_medium",
        "obstacle_cylinder_large",
    ];
    for k in 0..15 {
        let x = rng.gen_range(0.45..1.05);
        let y = rng.gen_range(-0.5..0.5);
        place(
            &mut env,
            &format!("obs{k}"),
            kinds[k % kinds.len()],
            x,
            y,
            0.70,
            rng.gen_range(0.0..std::f64::consts::TAU),
        );
    }
    assert_eq!(env.bodies().len(), 20);
    env
}

fn main() {
    // `cargo bench` passes --bench; nothing else to parse.
    let quick = std::env::args().any(|a| a == "--quick");
    let scale = if quick { 10 } else { 1 };
    println!("| benchmark | ns per call |");
    println!("|---|---:|");
    let mut ratios = Vec::new();
    let mut cpp_ratios = Vec::new();
    for name in ["hrp2", "puma560_barrett"] {
        let r = load_robot(name).unwrap();
        let qs = random_configs(&r, 1000, 1);
        let mut poses = Vec::new();
        let fk = ns_per_call(1_000_000 / scale, |i| {
            r.model
                .fk_into(black_box(&qs[i % qs.len()]), &mut poses)
                .unwrap();
            black_box(&poses);
        });
        println!(
            "| {name}: FK, all {} links | {fk:.0} |",
            r.model.links.len()
        );
        let chain = r
            .chain(if name == "hrp2" { "right_arm" } else { "arm" })
            .unwrap();
        let jac = ns_per_call(500_000 / scale, |i| {
            let q = &qs[i % qs.len()];
            black_box(
                r.model
                    .chain_jacobian(chain, black_box(q), &Pose::identity(), &Pose::identity())
                    .unwrap(),
            );
        });
        println!("| {name}: chain Jacobian ({}) | {jac:.0} |", chain.name);
        // Reachable targets: random values of the chain's joints, the other joints at zero.
        let targets: Vec<Pose> = qs
            .iter()
            .map(|q| {
                let mut z = r.model.zero_config();
                for &d in &chain.dofs {
                    z[d] = q[d];
                }
                r.model.fk(&z).unwrap()[chain.tip]
            })
            .collect();
        let start = r.model.zero_config();
        let n_ik = if name == "hrp2" {
            300 / scale
        } else {
            20_000 / scale
        };
        let solve = |i: usize| {
            let opts = IkOptions {
                seed: i as u64,
                ..Default::default()
            };
            r.ik(
                &chain.name,
                black_box(&targets[i % targets.len()]),
                &start,
                &opts,
            )
        };
        let ik = ns_per_call(n_ik, |i| {
            let _ = black_box(solve(i));
        });
        let fails = (0..n_ik).filter(|&i| solve(i).is_err()).count();
        let kind = if name == "hrp2" {
            "damped least squares, first solution"
        } else {
            "closed form, nearest of all branches"
        };
        println!(
            "| {name}: IK {} ({kind}; {} of {n_ik} random reachable poses solved) | {ik:.0} |",
            chain.name,
            n_ik - fails
        );
        match pinocchio_fk_ns(&r, &qs, 200_000 / scale) {
            Some((p, overhead, ver)) => {
                println!("| {name}: Pinocchio {ver} framesForwardKinematics via Python | {p:.0} |");
                println!("| {name}: Python call overhead (pinocchio.neutral) | {overhead:.0} |");
                ratios.push((name, fk, p, (p - overhead).max(1.0)));
            }
            None => println!("| {name}: Pinocchio FK | not available (pip install pin) |"),
        }
        match pinocchio_cpp_ns(&r.dir.join(&r.config.urdf), 1_000_000 / scale) {
            Some((frames, joints)) => {
                println!("| {name}: Pinocchio C++ framesForwardKinematics (all frames) | {frames:.0} |");
                println!("| {name}: Pinocchio C++ forwardKinematics (joint frames only) | {joints:.0} |");
                cpp_ratios.push((name, fk, frames));
            }
            None => println!(
                "| {name}: Pinocchio C++ | not available (needs g++, libeigen3-dev, liburdfdom-headers-dev) |"
            ),
        }
    }
    let r = load_robot("hrp2").unwrap();
    let env = scene();
    let qs = random_configs(&r, 1000, 2);
    let mut hits = 0usize;
    let coll = ns_per_call(20_000 / scale, |i| {
        if r.in_collision(black_box(&qs[i % qs.len()]), &env).unwrap() {
            hits += 1;
        }
    });
    println!("| hrp2: full-robot collision check (self + 20-body scene, early exit) | {coll:.0} |");
    let all = ns_per_call(20_000 / scale, |i| {
        let q = &qs[i % qs.len()];
        black_box(r.self_collisions(q).unwrap());
        black_box(r.env_collisions(q, &env, &[], &[]).unwrap());
    });
    println!("| hrp2: all colliding pairs (self + 20-body scene) | {all:.0} |");
    println!();
    for (name, ours, pin, pin_net) in ratios {
        println!(
            "FK ratio {name}: robots {ours:.0} ns / Pinocchio {pin:.0} ns = {:.2} (against Pinocchio less Python overhead {pin_net:.0} ns: {:.2})",
            ours / pin,
            ours / pin_net
        );
    }
    for (name, ours, pin) in cpp_ratios {
        println!(
            "FK ratio {name}: robots {ours:.0} ns / Pinocchio C++ framesForwardKinematics {pin:.0} ns = {:.2}",
            ours / pin
        );
    }
}
