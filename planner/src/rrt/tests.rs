use super::*;
use std::cell::{Cell, RefCell};

/// Step (Euclidean) of the independent verification walk along an edge;
/// much finer than any planner resolution used below.
const FINE: f64 = 1e-4;

/// Independent edge check: walks `a → b` in Euclidean steps of at most
/// [`FINE`] (not using `edge_is_free`).
fn segment_free_fine(a: &[f64], b: &[f64], truth: &dyn Fn(&[f64]) -> bool) -> bool {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let n = ((d / FINE).ceil() as usize).max(1);
    (0..=n).all(|i| {
        let t = i as f64 / n as f64;
        let q: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(x, y)| x * (1.0 - t) + y * t)
            .collect();
        truth(&q)
    })
}

fn bits(q: &[f64]) -> Vec<u64> {
    q.iter().map(|v| v.to_bits()).collect()
}

fn path_bits(path: &[Vec<f64>]) -> Vec<Vec<u64>> {
    path.iter().map(|q| bits(q)).collect()
}

/// Path starts and ends exactly at `start`/`goal`, and every waypoint and
/// every edge (checked at [`FINE`]) is free in the un-inflated world.
fn assert_valid_path(
    path: &[Vec<f64>],
    start: &[f64],
    goal: &[f64],
    truth: &dyn Fn(&[f64]) -> bool,
) {
    assert!(path.len() >= 2, "path too short: {path:?}");
    assert_eq!(bits(&path[0]), bits(start), "path must start at the start");
    assert_eq!(
        bits(&path[path.len() - 1]),
        bits(goal),
        "path must end at the goal"
    );
    for (k, q) in path.iter().enumerate() {
        assert!(truth(q), "waypoint {k} {q:?} is in collision");
    }
    for (k, w) in path.windows(2).enumerate() {
        assert!(
            segment_free_fine(&w[0], &w[1], truth),
            "edge {k} {:?} -> {:?} passes through an obstacle",
            w[0],
            w[1]
        );
    }
}

/// Every edge passes `edge_is_free` for the planner's own predicate.
fn assert_edges_pass(path: &[Vec<f64>], resolution: f64, planner: &dyn Fn(&[f64]) -> bool) {
    for (k, w) in path.windows(2).enumerate() {
        assert!(
            edge_is_free(&w[0], &w[1], resolution, planner),
            "edge {k} fails edge_is_free"
        );
    }
}

/// Points where the path crosses the hyperplane `q[0] == 0.5`.
fn crossings_of_half(path: &[Vec<f64>]) -> Vec<Vec<f64>> {
    path.windows(2)
        .filter(|w| (w[0][0] - 0.5) * (w[1][0] - 0.5) <= 0.0 && w[0][0] != w[1][0])
        .map(|w| {
            let t = (0.5 - w[0][0]) / (w[1][0] - w[0][0]);
            lerp(&w[0], &w[1], t)
        })
        .collect()
}

// ---- worlds -----------------------------------------------------------

/// Planner edge resolution in the 2-D worlds, and the max-norm margin by
/// which the planner's obstacles are grown. Every point of a checked edge is
/// within `resolution / 2` (max-norm) of a checked configuration, so with
/// `margin >= resolution / 2` edges accepted by the planner provably miss
/// the true obstacles, which the fine walk then verifies.
const RES_2D: f64 = 0.005;
const WALL_MARGIN: f64 = 0.003;

/// Wall `x ∈ [0.45, 0.55]` across the unit square with a gap at
/// `y ∈ (0.48, 0.52)`, grown by `margin` (max-norm).
fn wall_blocks(q: &[f64], margin: f64) -> bool {
    let in_slab = (0.45 - margin..=0.55 + margin).contains(&q[0]);
    let in_gap = q[1] > 0.48 + margin && q[1] < 0.52 - margin;
    in_slab && !in_gap
}

fn unit_square() -> JointBounds {
    JointBounds::uniform(2, 0.0, 1.0)
}

fn wall_params(seed: u64) -> RrtParams {
    RrtParams {
        edge_resolution: RES_2D,
        max_iterations: 20_000,
        deadline: Some(Duration::from_secs(60)),
        seed,
        ..RrtParams::default()
    }
}

fn plan_wall(params: &RrtParams) -> Result<RrtPath> {
    let planner = |q: &[f64]| !wall_blocks(q, WALL_MARGIN);
    rrt_connect(&[0.1, 0.1], &[0.9, 0.9], &unit_square(), &planner, params)
}

type Disc = ([f64; 2], f64);

/// `count` random discs in the unit square, none covering `keep_clear`.
fn disc_field(seed: u64, count: usize, keep_clear: &[[f64; 2]]) -> Vec<Disc> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut discs = Vec::new();
    while discs.len() < count {
        let c = [rng.gen_range(0.0..1.0), rng.gen_range(0.0..1.0)];
        let r = rng.gen_range(0.03..0.08);
        if keep_clear.iter().all(|p| euclidean(p, &c) > r + 0.05) {
            discs.push((c, r));
        }
    }
    discs
}

fn in_discs(q: &[f64], discs: &[Disc], margin: f64) -> bool {
    discs.iter().any(|(c, r)| euclidean(q, c) <= r + margin)
}

// ---- rrt_connect ------------------------------------------------------

#[test]
fn narrow_passage_is_found_and_used() {
    let truth = |q: &[f64]| !wall_blocks(q, 0.0);
    let planner = |q: &[f64]| !wall_blocks(q, WALL_MARGIN);
    let (start, goal) = ([0.1, 0.1], [0.9, 0.9]);
    assert!(
        !segment_free_fine(&start, &goal, &truth),
        "straight line must be blocked"
    );
    for seed in 0..3 {
        let params = wall_params(seed);
        let found = plan_wall(&params).expect("narrow passage should be solved");
        assert_valid_path(&found.waypoints, &start, &goal, &truth);
        assert_edges_pass(&found.waypoints, RES_2D, &planner);
        let crossings = crossings_of_half(&found.waypoints);
        assert!(!crossings.is_empty(), "path must cross the wall plane");
        for c in crossings {
            assert!(
                c[1] > 0.48 && c[1] < 0.52,
                "crossed the wall at y = {}",
                c[1]
            );
        }
        assert!(found.iterations >= 1 && found.iterations <= params.max_iterations);
        assert!(found.tree_sizes.0 >= 1 && found.tree_sizes.1 >= 1);
        assert!(found.raw_waypoints >= 3);
    }
}

#[test]
fn never_through_an_obstacle_in_disc_fields() {
    let (start, goal) = ([0.05, 0.05], [0.95, 0.95]);
    let bounds = unit_square();
    // Euclidean distance to a checked configuration is at most
    // sqrt(2) * RES_2D / 2 < margin.
    let margin = 0.004;
    let mut searched = 0;
    for field in 0..6 {
        let discs = disc_field(field, 20, &[start, goal]);
        let truth = |q: &[f64]| !in_discs(q, &discs, 0.0);
        let planner = |q: &[f64]| !in_discs(q, &discs, margin);
        for seed in [field, 100 + field] {
            let params = RrtParams {
                edge_resolution: RES_2D,
                step: 0.1,
                max_iterations: 20_000,
                deadline: Some(Duration::from_secs(60)),
                seed,
                ..RrtParams::default()
            };
            let found = rrt_connect(&start, &goal, &bounds, &planner, &params)
                .unwrap_or_else(|e| panic!("field {field} seed {seed}: {e}"));
            assert_valid_path(&found.waypoints, &start, &goal, &truth);
            assert_edges_pass(&found.waypoints, RES_2D, &planner);
            if found.iterations > 0 {
                searched += 1;
            }
        }
    }
    assert!(
        searched >= 4,
        "too few fields needed a tree search ({searched})"
    );
}

#[test]
fn same_seed_gives_bitwise_identical_results() {
    let a = plan_wall(&wall_params(7)).unwrap();
    let b = plan_wall(&wall_params(7)).unwrap();
    // A different (unreached) time budget must not change anything.
    let c = plan_wall(&RrtParams {
        deadline: Some(Duration::from_secs(3600)),
        ..wall_params(7)
    })
    .unwrap();
    for other in [&b, &c] {
        assert_eq!(path_bits(&a.waypoints), path_bits(&other.waypoints));
        assert_eq!(a.raw_waypoints, other.raw_waypoints);
        assert_eq!(a.iterations, other.iterations);
        assert_eq!(a.tree_sizes, other.tree_sizes);
    }
}

#[test]
fn different_seeds_give_different_raw_paths() {
    let raw = |seed| {
        plan_wall(&RrtParams {
            shortcut_attempts: 0,
            ..wall_params(seed)
        })
        .unwrap()
    };
    let (a, b) = (raw(1), raw(2));
    assert_ne!(path_bits(&a.waypoints), path_bits(&b.waypoints));
}

#[test]
fn smoothing_does_not_lengthen_the_raw_path() {
    let raw = plan_wall(&RrtParams {
        shortcut_attempts: 0,
        ..wall_params(3)
    })
    .unwrap();
    let smooth = plan_wall(&wall_params(3)).unwrap();
    // Same search, so the same raw path went into the smoother.
    assert_eq!(raw.iterations, smooth.iterations);
    assert!(path_length(&smooth.waypoints) < 0.95 * path_length(&raw.waypoints));
}

#[test]
fn free_straight_line_is_returned_directly() {
    let start = [0.2, -0.3, 1.0];
    let goal = [0.9, 0.4, -1.0];
    let bounds = JointBounds::uniform(3, -2.0, 2.0);
    let found = rrt_connect(&start, &goal, &bounds, &|_| true, &RrtParams::default()).unwrap();
    assert_eq!(found.waypoints, vec![start.to_vec(), goal.to_vec()]);
    assert_eq!(found.raw_waypoints, 2);
    assert_eq!(found.iterations, 0);
    assert_eq!(found.tree_sizes, (1, 1));
}

#[test]
fn six_dof_wall_with_a_hole() {
    const HALF: f64 = 0.15; // hole: |q[k] - 0.5| < HALF for k = 1..6
    const RES: f64 = 0.02;
    const MARGIN: f64 = 0.011; // >= RES / 2 (max-norm)
    let blocks = |q: &[f64], m: f64| {
        (0.45 - m..=0.55 + m).contains(&q[0]) && !q[1..].iter().all(|&v| (v - 0.5).abs() < HALF - m)
    };
    let truth = |q: &[f64]| !blocks(q, 0.0);
    let planner = |q: &[f64]| !blocks(q, MARGIN);
    let start = [0.1, 0.15, 0.85, 0.15, 0.85, 0.15];
    let goal = [0.9, 0.2, 0.8, 0.8, 0.2, 0.2];
    assert!(
        !segment_free_fine(&start, &goal, &truth),
        "straight line must be blocked"
    );
    let bounds = JointBounds::uniform(6, 0.0, 1.0);
    for seed in 40..44 {
        let params = RrtParams {
            edge_resolution: RES,
            max_iterations: 20_000,
            deadline: Some(Duration::from_secs(60)),
            seed,
            ..RrtParams::default()
        };
        let found = rrt_connect(&start, &goal, &bounds, &planner, &params).unwrap();
        assert_valid_path(&found.waypoints, &start, &goal, &truth);
        assert_edges_pass(&found.waypoints, RES, &planner);
        let crossings = crossings_of_half(&found.waypoints);
        assert!(!crossings.is_empty());
        for c in crossings {
            assert!(
                c[1..].iter().all(|&v| (v - 0.5).abs() < HALF),
                "missed the hole: {c:?}"
            );
        }
    }
}

// ---- errors -----------------------------------------------------------

fn disc_at(centre: [f64; 2]) -> impl Fn(&[f64]) -> bool {
    move |q: &[f64]| euclidean(q, &centre) > 0.05
}

#[test]
fn start_in_collision_is_start_invalid() {
    let err = rrt_connect(
        &[0.1, 0.1],
        &[0.9, 0.9],
        &unit_square(),
        &disc_at([0.1, 0.1]),
        &RrtParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, Error::StartInvalid(m) if m.contains("collision")),
        "{err:?}"
    );
}

#[test]
fn goal_in_collision_is_goal_invalid() {
    let err = rrt_connect(
        &[0.1, 0.1],
        &[0.9, 0.9],
        &unit_square(),
        &disc_at([0.9, 0.9]),
        &RrtParams::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, Error::GoalInvalid(m) if m.contains("collision")),
        "{err:?}"
    );
}

#[test]
fn endpoints_outside_bounds_name_the_joint() {
    let p = RrtParams::default();
    let err = rrt_connect(&[0.1, 1.5], &[0.9, 0.9], &unit_square(), &|_| true, &p).unwrap_err();
    assert!(
        matches!(&err, Error::StartInvalid(m) if m.contains("joint 1") && m.contains("outside the joint bounds")),
        "{err:?}"
    );
    let err = rrt_connect(&[0.1, 0.1], &[-0.2, 0.9], &unit_square(), &|_| true, &p).unwrap_err();
    assert!(
        matches!(&err, Error::GoalInvalid(m) if m.contains("joint 0")),
        "{err:?}"
    );
}

/// Ring of walls around the goal `(0.8, 0.8)`: max-norm distance in
/// `[0.1, 0.15]`.
fn ring_around_goal(q: &[f64]) -> bool {
    let d = (q[0] - 0.8).abs().max((q[1] - 0.8).abs());
    !(0.1..=0.15).contains(&d)
}

#[test]
fn enclosed_goal_spends_the_iteration_budget() {
    let params = RrtParams {
        edge_resolution: 0.01,
        max_iterations: 300,
        deadline: None,
        ..RrtParams::default()
    };
    let clock = Instant::now();
    let err = rrt_connect(
        &[0.1, 0.1],
        &[0.8, 0.8],
        &unit_square(),
        &ring_around_goal,
        &params,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::PlanningBudgetSpent {
                iterations: 300,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(clock.elapsed() < Duration::from_secs(5));
}

#[test]
fn enclosed_goal_hits_the_safety_deadline() {
    let params = RrtParams {
        edge_resolution: 0.01,
        max_iterations: usize::MAX,
        deadline: Some(Duration::from_millis(50)),
        ..RrtParams::default()
    };
    let clock = Instant::now();
    let err = rrt_connect(
        &[0.1, 0.1],
        &[0.8, 0.8],
        &unit_square(),
        &ring_around_goal,
        &params,
    )
    .unwrap_err();
    match &err {
        Error::PlanningDeadline {
            deadline_s,
            iterations,
        } => {
            assert_eq!(*deadline_s, 0.05);
            assert!(*iterations > 0 && *iterations < usize::MAX);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(
        err.to_string()
            .starts_with("planning took longer than the safety deadline of 0.05 s"),
        "{err}"
    );
    assert!(clock.elapsed() >= Duration::from_millis(50));
}

/// The deadline is only a safety net: a search that ends before it returns what it returns
/// without one, and the iteration budget alone decides when a search gives up.
#[test]
fn the_deadline_changes_no_result() {
    let run = |max_iterations, deadline| {
        rrt_connect(
            &[0.1, 0.1],
            &[0.8, 0.8],
            &unit_square(),
            &ring_around_goal,
            &RrtParams {
                edge_resolution: 0.01,
                max_iterations,
                deadline,
                ..RrtParams::default()
            },
        )
    };
    for deadline in [None, Some(Duration::from_secs(3600))] {
        match run(200, deadline) {
            Err(Error::PlanningBudgetSpent { iterations, .. }) => assert_eq!(iterations, 200),
            other => panic!("unexpected {other:?}"),
        }
    }
    let free = |_: &[f64]| true;
    let wall = |q: &[f64]| !(0.4..0.6).contains(&q[0]) || q[1] > 0.9;
    for is_free in [&free as &dyn Fn(&[f64]) -> bool, &wall] {
        let plan = |deadline| {
            let p = rrt_connect(
                &[0.1, 0.1],
                &[0.8, 0.1],
                &unit_square(),
                is_free,
                &RrtParams {
                    deadline,
                    ..RrtParams::default()
                },
            )
            .unwrap();
            (p.waypoints, p.iterations, p.tree_sizes)
        };
        assert_eq!(plan(None), plan(Some(Duration::from_secs(3600))));
    }
}

/// (name, start, goal, bounds, params) of a call that must be rejected.
type InvalidCase = (&'static str, Vec<f64>, Vec<f64>, JointBounds, RrtParams);

#[test]
fn invalid_inputs_are_rejected_before_collision_checking() {
    let calls = Cell::new(0usize);
    let is_free = |_: &[f64]| {
        calls.set(calls.get() + 1);
        true
    };
    let b2 = unit_square();
    let ok = RrtParams::default();
    let cases: Vec<InvalidCase> = vec![
        (
            "NaN start",
            vec![f64::NAN, 0.1],
            vec![0.9, 0.9],
            b2.clone(),
            ok.clone(),
        ),
        (
            "infinite goal",
            vec![0.1, 0.1],
            vec![f64::INFINITY, 0.9],
            b2.clone(),
            ok.clone(),
        ),
        (
            "goal dimension",
            vec![0.1, 0.1],
            vec![0.9, 0.9, 0.9],
            b2.clone(),
            ok.clone(),
        ),
        (
            "bounds dimension",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            JointBounds::uniform(3, 0.0, 1.0),
            ok.clone(),
        ),
        (
            "empty",
            vec![],
            vec![],
            JointBounds::uniform(0, 0.0, 1.0),
            ok.clone(),
        ),
        (
            "NaN bound",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            JointBounds::new(vec![0.0, f64::NAN], vec![1.0, 1.0]),
            ok.clone(),
        ),
        (
            "lower > upper",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            JointBounds::new(vec![0.0, 1.0], vec![1.0, 0.0]),
            ok.clone(),
        ),
        (
            "zero step",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            b2.clone(),
            RrtParams {
                step: 0.0,
                ..ok.clone()
            },
        ),
        (
            "NaN step",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            b2.clone(),
            RrtParams {
                step: f64::NAN,
                ..ok.clone()
            },
        ),
        (
            "negative resolution",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            b2.clone(),
            RrtParams {
                edge_resolution: -0.01,
                ..ok.clone()
            },
        ),
        (
            "zero iterations",
            vec![0.1, 0.1],
            vec![0.9, 0.9],
            b2.clone(),
            RrtParams {
                max_iterations: 0,
                ..ok.clone()
            },
        ),
    ];
    for (name, start, goal, bounds, params) in cases {
        let result = rrt_connect(&start, &goal, &bounds, &is_free, &params);
        assert!(
            matches!(result, Err(Error::InvalidInput(_))),
            "{name}: {result:?}"
        );
    }
    assert_eq!(
        calls.get(),
        0,
        "is_free must not be called on invalid input"
    );
}

// ---- shortcut ---------------------------------------------------------

fn zigzag() -> Vec<Vec<f64>> {
    (0..=10)
        .map(|k| vec![k as f64 * 0.1, if k % 2 == 0 { 0.0 } else { 1.0 }])
        .collect()
}

#[test]
fn shortcut_never_lengthens_a_zigzag_and_keeps_endpoints() {
    let path = zigzag();
    let before = path_length(&path);
    for seed in 0..20 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let out = shortcut(&path, &|_| true, 0.01, 50, &mut rng);
        assert_eq!(bits(&out[0]), bits(&path[0]));
        assert_eq!(bits(&out[out.len() - 1]), bits(&path[path.len() - 1]));
        assert!(
            path_length(&out) < before,
            "free space: shortcuts must help"
        );
    }
}

/// Comb: walls `x ∈ [c - 0.02, c + 0.02]` at `c = 0.2, 0.6` from the bottom
/// (`y <= 0.7`) and at `c = 0.4, 0.8` from the top (`y >= 0.3`), grown by
/// `margin`.
fn comb_blocks(q: &[f64], margin: f64) -> bool {
    let (x, y) = (q[0], q[1]);
    [(0.2, true), (0.4, false), (0.6, true), (0.8, false)]
        .iter()
        .any(|&(c, from_bottom)| {
            (x - c).abs() <= 0.02 + margin
                && if from_bottom {
                    y <= 0.7 + margin
                } else {
                    y >= 0.3 - margin
                }
        })
}

#[test]
fn shortcut_respects_obstacles() {
    let truth = |q: &[f64]| !comb_blocks(q, 0.0);
    let planner = |q: &[f64]| !comb_blocks(q, WALL_MARGIN);
    let path: Vec<Vec<f64>> = [
        [0.1, 0.1],
        [0.1, 0.85],
        [0.3, 0.85],
        [0.3, 0.15],
        [0.5, 0.15],
        [0.5, 0.85],
        [0.7, 0.85],
        [0.7, 0.15],
        [0.9, 0.15],
        [0.9, 0.9],
    ]
    .iter()
    .map(|p| p.to_vec())
    .collect();
    assert_edges_pass(&path, RES_2D, &planner);
    let before = path_length(&path);
    for seed in 0..10 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let out = shortcut(&path, &planner, RES_2D, 100, &mut rng);
        assert_valid_path(&out, &path[0], &path[path.len() - 1], &truth);
        assert_edges_pass(&out, RES_2D, &planner);
        let after = path_length(&out);
        assert!(after < before, "seed {seed}: {after} !< {before}");
    }
}

#[test]
fn shortcut_property_on_random_polylines() {
    // Random polylines (not necessarily free) against a disc obstacle: every
    // output edge is an input edge or passes edge_is_free, the length never
    // grows, and the endpoints are kept.
    let mut gen_rng = ChaCha8Rng::seed_from_u64(99);
    let obstacle = |q: &[f64]| q.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>() > 0.04;
    for case in 0..100 {
        let dim = 1 + case % 4;
        let n = gen_rng.gen_range(2..10);
        let path: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..dim).map(|_| gen_rng.gen_range(0.0..1.0)).collect())
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(case as u64);
        let out = shortcut(&path, &obstacle, 0.01, 30, &mut rng);
        assert_eq!(bits(&out[0]), bits(&path[0]));
        assert_eq!(bits(&out[out.len() - 1]), bits(&path[n - 1]));
        // Never longer, up to rounding of the length sum.
        assert!(
            path_length(&out) <= path_length(&path) + 1e-12,
            "case {case}"
        );
        let input_edges: Vec<_> = path.windows(2).map(path_bits).collect();
        for w in out.windows(2) {
            assert!(
                input_edges.contains(&path_bits(w)) || edge_is_free(&w[0], &w[1], 0.01, &obstacle),
                "case {case}: new edge {w:?} is not free"
            );
        }
    }
}

#[test]
fn shortcut_straight_line_collapses_to_two_waypoints() {
    let mut path: Vec<Vec<f64>> = (0..=10)
        .map(|k| vec![k as f64 * 0.1, k as f64 * 0.05, 0.3])
        .collect();
    path.insert(4, path[4].clone()); // a duplicate
    for attempts in [0, 10] {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let out = shortcut(&path, &|_| true, 0.02, attempts, &mut rng);
        assert_eq!(out, vec![path[0].clone(), path[path.len() - 1].clone()]);
    }
}

#[test]
fn shortcut_leaves_short_paths_and_bad_resolution_alone() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let two = vec![vec![0.0, 0.0], vec![1.0, 1.0]];
    assert_eq!(shortcut(&two, &|_| true, 0.01, 10, &mut rng), two);
    let one = vec![vec![0.5]];
    assert_eq!(shortcut(&one, &|_| true, 0.01, 10, &mut rng), one);
    let zz = zigzag();
    assert_eq!(shortcut(&zz, &|_| true, 0.0, 10, &mut rng), zz);
}

// ---- edge_is_free, densify, path_length --------------------------------

#[test]
fn edge_checks_are_spaced_by_the_resolution_and_include_endpoints() {
    let a = [0.0, 1.0, -0.5];
    let b = [0.33, 0.9, 0.2];
    let res = 0.02;
    let record = |from: &[f64], to: &[f64]| {
        let seen = RefCell::new(Vec::new());
        let is_free = |q: &[f64]| {
            seen.borrow_mut().push(q.to_vec());
            true
        };
        assert!(edge_is_free(from, to, res, &is_free));
        let mut seen = seen.into_inner();
        // Joint 2 changes monotonically along the edge.
        seen.sort_by(|p, q| p[2].total_cmp(&q[2]));
        seen.dedup();
        seen
    };
    let seen = record(&a, &b);
    assert_eq!(bits(&seen[0]), bits(&a));
    assert_eq!(bits(&seen[seen.len() - 1]), bits(&b));
    for w in seen.windows(2) {
        assert!(max_abs_diff(&w[0], &w[1]) <= res * (1.0 + 1e-12), "{w:?}");
    }
    // Not wasteful: ceil(0.7 / 0.02) + 1 configurations.
    assert_eq!(seen.len(), 36);
    // Symmetric.
    assert_eq!(path_bits(&record(&b, &a)), path_bits(&seen));
}

#[test]
fn edge_check_catches_an_obstacle_thicker_than_the_resolution() {
    let slab = |q: &[f64]| !(0.5..=0.521).contains(&q[0]);
    for (a, b) in [(0.0, 1.0), (0.013, 0.977), (1.0, 0.0)] {
        assert!(!edge_is_free(&[a], &[b], 0.02, &slab), "{a} -> {b}");
    }
    assert!(edge_is_free(&[0.0], &[0.49], 0.02, &slab));
    // Blocked endpoints.
    assert!(!edge_is_free(&[0.51], &[0.51], 0.02, &slab));
}

#[test]
fn edge_check_is_conservative_on_bad_input() {
    let free = |_: &[f64]| true;
    assert!(!edge_is_free(&[0.0, 0.0], &[1.0], 0.1, &free));
    assert!(!edge_is_free(&[0.0], &[1.0], 0.0, &free));
    assert!(!edge_is_free(&[0.0], &[1.0], f64::NAN, &free));
    assert!(!edge_is_free(&[0.0], &[f64::NAN], 0.1, &free));
    assert!(edge_is_free(&[0.0], &[1.0], 0.1, &free));
}

#[test]
fn densify_limits_the_step_and_keeps_waypoints() {
    let path = zigzag();
    let dense = densify(&path, 0.05).unwrap();
    for w in dense.windows(2) {
        assert!(max_abs_diff(&w[0], &w[1]) <= 0.05 * (1.0 + 1e-12));
    }
    let mut rest = dense.iter();
    for q in &path {
        assert!(rest.any(|d| d == q), "waypoint {q:?} lost");
    }
    assert_eq!(dense[0], path[0]);
    assert_eq!(dense[dense.len() - 1], path[path.len() - 1]);
    assert!((path_length(&dense) - path_length(&path)).abs() < 1e-9);
    assert!(matches!(densify(&path, 0.0), Err(Error::InvalidInput(_))));
    assert!(matches!(
        densify(&[vec![0.0], vec![1.0, 2.0]], 0.1),
        Err(Error::InvalidInput(_))
    ));
    assert!(densify(&[], 0.1).unwrap().is_empty());
}

#[test]
fn path_length_is_euclidean() {
    assert_eq!(path_length(&[]), 0.0);
    assert_eq!(path_length(&[vec![1.0, 2.0]]), 0.0);
    let p = vec![vec![0.0, 0.0], vec![3.0, 4.0], vec![3.0, 5.0]];
    assert!((path_length(&p) - 6.0).abs() < 1e-12);
}
