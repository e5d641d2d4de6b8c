//! Benchmark of the force-closure quality and of grasp-set file loading.
//!
//! `cargo bench -p planner --bench force_closure`. Plain `std::time`, prints its figures:
//! ε evaluations per second for 3- and 4-contact grasps with 8-edge cones (24 and 32
//! wrenches), the LP check for comparison, and writing/loading a 10 000-grasp file.

use grasp::force_closure::{
    contact_wrenches, epsilon_of_wrenches, force_closure_quality, lp_force_closure,
    max_distance_from, Contact, ForceClosureParams,
};
use grasp::grasp_set::{
    hash_bytes, tool_version, Grasp, GraspContact, GraspSet, GraspSetHeader, SamplingParams,
};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Force-closure contact sets of `k` contacts on a 8×6×10 cm box (what a hand makes on a
/// box-like object), μ = 0.4, 8 cone edges.
fn grasps(k: usize, count: usize, rng: &mut ChaCha8Rng) -> (Vec<Vec<Contact>>, ForceClosureParams) {
    let half = Vector3::new(0.04, 0.03, 0.05);
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|b| {
            Point3::new(
                if b & 1 == 0 { half.x } else { -half.x },
                if b & 2 == 0 { half.y } else { -half.y },
                if b & 4 == 0 { half.z } else { -half.z },
            )
        })
        .collect();
    let params = ForceClosureParams::new(
        Point3::origin(),
        max_distance_from(&Point3::origin(), &corners),
    );
    let mut out = Vec::new();
    while out.len() < count {
        let contacts: Vec<Contact> = (0..k)
            .map(|_| {
                let axis = rng.gen_range(0..3);
                let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                let mut p = Vector3::new(
                    rng.gen_range(-1.0..1.0) * half.x,
                    rng.gen_range(-1.0..1.0) * half.y,
                    rng.gen_range(-1.0..1.0) * half.z,
                );
                p[axis] = sign * half[axis];
                let mut n = Vector3::zeros();
                n[axis] = sign;
                Contact::new(Point3::from(p), n)
            })
            .collect();
        if force_closure_quality(&contacts, &params).is_ok_and(|q| q.is_force_closure) {
            out.push(contacts);
        }
    }
    (out, params)
}

fn rate(label: &str, n: usize, elapsed: Duration) {
    println!(
        "{label:<44} {:>10.0} /s  ({:.1} µs each, {n} runs)",
        n as f64 / elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e6 / n as f64
    );
}

fn big_set(n: usize) -> GraspSet {
    let header = GraspSetHeader {
        hand_hash: hash_bytes(b"hand"),
        object_hash: hash_bytes(b"object"),
        tool_version: tool_version(),
        hand_name: "barrett".into(),
        object_name: "box".into(),
        sampling: SamplingParams {
            grid_spacing: 0.02,
            num_rolls: 8,
            preshape_names: vec!["p0".into(), "p1".into()],
        },
        mu: 0.4,
        cone_edges: 8,
        center_of_mass: Point3::origin(),
        torque_scale: 0.07,
        finger_joint_names: (0..7).map(|i| format!("j{i}")).collect(),
    };
    let grasps = (0..n)
        .map(|i| Grasp {
            target: Point3::new(i as f64, 0.0, 0.0),
            approach: -Vector3::z(),
            roll: 0.5,
            preshape_index: 1,
            preshape_joints: vec![0.0; 7],
            hand_pose: Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.1, 0.2, 0.3)),
            finger_joints: vec![0.3; 7],
            contacts: (0..4)
                .map(|k| GraspContact {
                    point: Point3::new(0.01 * k as f64, 0.0, 0.0),
                    normal: Vector3::x(),
                    link: format!("finger{k}"),
                })
                .collect(),
            epsilon: 0.1,
            volume: 1e-3,
        })
        .collect();
    GraspSet { header, grasps }
}

fn main() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for k in [3usize, 4] {
        let (sets, params) = grasps(k, 200, &mut rng);
        let wrenches: Vec<_> = sets
            .iter()
            .map(|s| contact_wrenches(s, &params).unwrap())
            .collect();
        let reps = 5;
        let start = Instant::now();
        for _ in 0..reps {
            for w in &wrenches {
                black_box(epsilon_of_wrenches(black_box(w)).unwrap());
            }
        }
        rate(
            &format!("epsilon, {k} contacts ({} wrenches)", k * 8),
            reps * wrenches.len(),
            start.elapsed(),
        );
        let start = Instant::now();
        for s in &sets {
            black_box(force_closure_quality(black_box(s), &params).unwrap());
        }
        rate(
            &format!("contacts -> epsilon, {k} contacts"),
            sets.len(),
            start.elapsed(),
        );
        let start = Instant::now();
        for w in &wrenches {
            black_box(lp_force_closure(black_box(w)).unwrap());
        }
        rate(
            &format!("LP check, {k} contacts"),
            wrenches.len(),
            start.elapsed(),
        );
    }

    let set = big_set(10_000);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.grasps");
    let start = Instant::now();
    set.write_to(&path).unwrap();
    let write = start.elapsed();
    let size = std::fs::metadata(&path).unwrap().len();
    let reps = 10;
    let start = Instant::now();
    for _ in 0..reps {
        black_box(GraspSet::read_from(&path, Some(set.header.hand_hash), None).unwrap());
    }
    let read = start.elapsed() / reps;
    println!(
        "grasp set, 10000 grasps ({:.1} MB): write {:.1} ms, load {:.1} ms",
        size as f64 / 1e6,
        write.as_secs_f64() * 1e3,
        read.as_secs_f64() * 1e3
    );
}
