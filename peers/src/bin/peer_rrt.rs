//! RRT-Connect row: `planner::rrt::rrt_connect` (no shortcutting: OMPL's solve does not
//! simplify) on a 7-D world of hyperspheres in [-π, π]^7 (seeded), step 0.2, edge resolution
//! 0.02. The validity checker (a point is free when it is outside every sphere) is implemented
//! identically on the peer's side. Writes the spheres and the start/goal pairs.

use std::cell::Cell;
use std::f64::consts::PI;
use std::hint::black_box;

use peers::{print_result, time_reps, Args};
use planner::rrt::{rrt_connect, JointBounds, RrtParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

const DIM: usize = 7;

fn main() {
    let args = Args::parse();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // A big sphere at the centre (every start → goal segment crosses it) and 20 others.
    let mut spheres: Vec<(Vec<f64>, f64)> = vec![(vec![0.0; DIM], 2.4)];
    for _ in 0..20 {
        let c: Vec<f64> = (0..DIM).map(|_| rng.gen_range(-2.8..2.8)).collect();
        spheres.push((c, rng.gen_range(1.2..2.0)));
    }
    let free = |q: &[f64]| {
        spheres.iter().all(|(c, r)| {
            let mut d = 0.0;
            for (a, b) in q.iter().zip(c) {
                d += (a - b) * (a - b);
            }
            d > r * r
        })
    };
    let mut problems = Vec::new();
    while problems.len() < 10 {
        let s: Vec<f64> = (0..DIM).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let g: Vec<f64> = s.iter().map(|v| -v).collect();
        if free(&s) && free(&g) {
            problems.push((s, g));
        }
    }
    args.write_inputs(&json!({
        "dim": DIM,
        "bounds": [-PI, PI],
        "spheres": spheres.iter().map(|(c, r)| json!({"center": c, "radius": r})).collect::<Vec<_>>(),
        "problems": problems.iter().map(|(s, g)| json!({"start": s, "goal": g})).collect::<Vec<_>>(),
        "step": 0.2,
        "edge_resolution": 0.02,
    }));
    let bounds = JointBounds::uniform(DIM, -PI, PI);
    let checks = Cell::new(0usize);
    let counted = |q: &[f64]| {
        checks.set(checks.get() + 1);
        free(q)
    };
    let params = |seed: u64| RrtParams {
        step: 0.2,
        edge_resolution: 0.02,
        max_iterations: 1_000_000,
        deadline: None,
        shortcut_attempts: 0,
        seed,
    };
    let mut nodes = 0;
    for (k, (s, g)) in problems.iter().enumerate() {
        let p = rrt_connect(s, g, &bounds, &counted, &params(k as u64)).unwrap();
        nodes += p.tree_sizes.0 + p.tree_sizes.1;
    }
    let per_solve_checks = checks.get() as f64 / problems.len() as f64;
    let ns = time_reps(args.reps, problems.len(), |k| {
        let (s, g) = &problems[k];
        black_box(rrt_connect(s, g, &bounds, &free, &params(k as u64)).unwrap());
    });
    eprintln!(
        "rrt: {} problems, {per_solve_checks:.0} validity checks and {} tree nodes per solve (mean)",
        problems.len(),
        nodes / problems.len()
    );
    print_result(
        &format!(
            "planner rrt_connect, 7-D sphere world ({} spheres), no shortcutting",
            spheres.len()
        ),
        &ns,
        json!({"checks_per_solve": per_solve_checks, "nodes_per_solve": nodes as f64 / problems.len() as f64}),
    );
}
