//! Collision row: the full-robot check (FK, self-collision over the checked pairs, then every
//! link against a 20-body scene; first hit ends it), our `Robot::in_collision`, on random
//! configurations (seeded). Writes the URDF, the checked self pairs (link names), the scene's
//! primitives (world poses), the configurations and our verdicts.

use std::f64::consts::TAU;
use std::hint::black_box;

use nalgebra::Vector3;
use peers::{object_primitives, pose, print_result, time_reps, Args};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::Environment;
use serde_json::json;

/// The 20-body scene of `cargo bench -p robots` (robots/benches/kinematics.rs): a table, the
/// trash can, the three objects and 15 obstacles on the table. Returns the environment and
/// the primitives of its bodies in the peers' format.
fn scene() -> (Environment, Vec<serde_json::Value>) {
    let mut env = Environment::new();
    let mut prims = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut place = |name: &str, obj: &str, x: f64, y: f64, z: f64, yaw: f64| {
        let o = robots::load_object(obj).unwrap();
        let p = pose(x, y, z, Vector3::z() * yaw);
        env.add(name, o.shape.clone(), p).unwrap();
        prims.extend(object_primitives(obj, &p));
    };
    place("table", "table", 0.75, 0.0, 0.0, 0.0);
    place("trash", "trash_can", 0.3, -0.7, 0.0, 0.0);
    place("o1", "object1", 0.45, -0.15, 0.70, 0.3);
    place("o2", "object2", 0.45, 0.1, 0.70, 0.0);
    place("o3", "object3", 0.6, 0.0, 0.70, 1.0);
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
        let yaw = rng.gen_range(0.0..TAU);
        place(&format!("obs{k}"), kinds[k % kinds.len()], x, y, 0.70, yaw);
    }
    (env, prims)
}

fn main() {
    let args = Args::parse();
    let r = robots::load_robot("hrp2").unwrap();
    let m = &r.model;
    let (env, prims) = scene();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let qs: Vec<Vec<f64>> = (0..1000)
        .map(|_| {
            m.dof_limits()
                .iter()
                .map(|l| rng.gen_range(l.lower..=l.upper))
                .collect()
        })
        .collect();
    let verdicts: Vec<bool> = qs
        .iter()
        .map(|q| r.in_collision(q, &env).unwrap())
        .collect();
    let pairs: Vec<[&str; 2]> = r
        .self_pairs
        .iter()
        .map(|&(a, b)| [m.links[a].name.as_str(), m.links[b].name.as_str()])
        .collect();
    args.write_inputs(&json!({
        "urdf": r.dir.join(&r.config.urdf),
        "self_pairs": pairs,
        "scene": prims,
        "configs": qs.iter().map(|q| robots::json::joints_to_json(m, q)).collect::<Vec<_>>(),
        "verdicts": verdicts,
    }));
    let hits = verdicts.iter().filter(|&&v| v).count();
    eprintln!(
        "collision: {} configurations, {hits} in collision; {} self pairs, {} scene bodies ({} primitives)",
        qs.len(),
        pairs.len(),
        env.bodies().len(),
        prims.len()
    );
    let ops = 20_000;
    let ns = time_reps(args.reps, ops, |i| {
        black_box(r.in_collision(black_box(&qs[i % qs.len()]), &env).unwrap());
    });
    print_result(
        &format!(
            "robots Robot::in_collision, hrp2: FK + {} self pairs + {}-body scene, first hit",
            pairs.len(),
            env.bodies().len()
        ),
        &ns,
        json!({"ops_per_rep": ops, "colliding": hits, "configs": qs.len()}),
    );
}
