//! FK row: every link pose of a robot for random configurations (seeded), our
//! `Model::fk_into`. Writes the URDF, the link names, the configurations (by joint name) and
//! our link poses of the first configurations (for the peer to check that it computes the same
//! poses).

use std::hint::black_box;

use peers::{pose_json, print_result, time_reps, Args};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

fn main() {
    let args = Args::parse();
    let robot = std::env::var("PEER_ROBOT").unwrap_or_else(|_| "hrp2".into());
    let r = robots::load_robot(&robot).unwrap();
    let m = &r.model;
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let qs: Vec<Vec<f64>> = (0..1000)
        .map(|_| {
            m.dof_limits()
                .iter()
                .map(|l| rng.gen_range(l.lower..=l.upper))
                .collect()
        })
        .collect();
    let check: Vec<_> = qs[..10]
        .iter()
        .map(|q| {
            let p = m.fk(q).unwrap();
            p.iter().map(pose_json).collect::<Vec<_>>()
        })
        .collect();
    args.write_inputs(&json!({
        "robot": robot,
        "urdf": r.dir.join(&r.config.urdf),
        "links": m.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>(),
        "configs": qs.iter().map(|q| robots::json::joints_to_json(m, q)).collect::<Vec<_>>(),
        "check_poses": check,
    }));
    let mut poses = Vec::new();
    let ops = 200_000;
    let ns = time_reps(args.reps, ops, |i| {
        m.fk_into(black_box(&qs[i % qs.len()]), &mut poses).unwrap();
        black_box(&poses);
    });
    print_result(
        &format!(
            "robots Model::fk_into, {robot}, all {} link poses",
            m.links.len()
        ),
        &ns,
        json!({"links": m.links.len(), "ops_per_rep": ops}),
    );
}
