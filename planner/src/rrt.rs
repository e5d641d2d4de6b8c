//! Seeded RRT-Connect motion planning in joint space, with shortcut smoothing.
//!
//! This module plans a collision-free joint-space path for an arm from a start
//! configuration to a goal configuration (typically the pre-grasp or grasp
//! configuration chosen by the grasp planner). Berenson et al., "Grasp Planning
//! in Complex Scenes" (IEEE-RAS Humanoids 2007), reach the chosen grasp with a
//! bidirectional RRT; this is that planner: RRT-Connect (Kuffner & LaValle,
//! "RRT-Connect: An Efficient Approach to Single-Query Path Planning", ICRA
//! 2000).
//!
//! # Algorithm
//!
//! * If the straight edge start → goal is free it is returned as is.
//! * Otherwise two trees are grown, one rooted at the start and one at the goal.
//!   Each iteration draws one configuration uniformly from the [`JointBounds`]
//!   box, EXTENDs the active tree one step towards it, then CONNECTs the other
//!   tree greedily (repeated steps) towards the new node. When the CONNECT
//!   reaches that node, the two tree branches form the path. The trees then
//!   swap roles.
//! * Nearest neighbours are found by a linear scan with the Euclidean distance in
//!   joint space (ties go to the oldest node), and a step moves at most
//!   [`RrtParams::step`] in that Euclidean norm.
//! * Every tree edge (and every edge the smoother introduces) is checked with
//!   [`edge_is_free`] at the fixed resolution [`RrtParams::edge_resolution`]: no
//!   two consecutive checked configurations differ by more than the resolution in
//!   any joint. A collision predicate that is only called on configurations
//!   cannot certify a continuous motion, so pad the obstacles (or the robot) by
//!   what the arm can sweep between two checks.
//! * The raw path is then shortened by [`shortcut`]: random shortcutting between
//!   points taken anywhere along the path (by arc length), followed by removal of
//!   duplicate and collinear waypoints.
//!
//! # Reproducibility
//!
//! All randomness comes from [`rand_chacha::ChaCha8Rng`] seeded with
//! [`RrtParams::seed`] (planning uses stream 0, smoothing stream 1 of the same
//! seed), so the same inputs and seed give bit-for-bit the same path on every
//! run and platform. The `rrt` crate on crates.io cannot be used for this: its
//! `smooth_path` draws from `rand::thread_rng()` and takes no RNG or seed.
//!
//! The budget that decides whether a search gives up is counted in iterations
//! ([`RrtParams::max_iterations`]), never in seconds, so the result (path or
//! [`Error::PlanningBudgetSpent`]) depends on the inputs alone, not on how
//! loaded the machine is. The optional wall-clock [`RrtParams::deadline`] is
//! only a safety net: when it is hit the call fails with
//! [`Error::PlanningDeadline`], which the task planners pass on as the task's
//! failure instead of trying another grasp.

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Error, Result};

/// Tolerance (radians of extra path length) below which an interior waypoint
/// counts as redundant: `|a-b| + |b-c| - |a-c| <= REDUNDANT_DETOUR`.
const REDUNDANT_DETOUR: f64 = 1e-9;

/// Tuning parameters of [`rrt_connect`].
#[derive(Debug, Clone, PartialEq)]
pub struct RrtParams {
    /// Largest distance one EXTEND step moves a tree towards its target, in
    /// radians, measured with the **Euclidean** norm over all joints (the same
    /// norm as the nearest-neighbour search). Must be positive and finite.
    pub step: f64,
    /// Largest change of any single joint (max-norm, radians) between two
    /// consecutive collision checks along an edge; see [`edge_is_free`]. Must be
    /// positive and finite.
    pub edge_resolution: f64,
    /// Largest number of RRT-Connect iterations (one sample, one EXTEND and at
    /// most one CONNECT each) before giving up. Must be at least 1.
    pub max_iterations: usize,
    /// Optional wall-clock safety deadline of the tree search, checked before
    /// every iteration (so it can be overshot by at most one iteration; the
    /// final smoothing pass is not limited by it). It never decides a result:
    /// when hit, the call fails with [`Error::PlanningDeadline`] (not
    /// [`Error::PlanningBudgetSpent`]), and the planners fail the task rather
    /// than move on to another grasp. `None`: no deadline.
    pub deadline: Option<Duration>,
    /// Number of random shortcut attempts made by [`shortcut`] on the raw path
    /// (0 keeps the raw path apart from removing redundant waypoints).
    pub shortcut_attempts: usize,
    /// Seed of the random number generators; equal seeds give equal paths.
    pub seed: u64,
}

impl Default for RrtParams {
    /// Defaults suited to a 6–7 joint arm with joints in radians: `step` 0.2 rad,
    /// `edge_resolution` 0.02 rad, 5000 iterations, a 30 s safety deadline,
    /// 100 shortcut attempts and seed 0.
    fn default() -> Self {
        Self {
            step: 0.2,
            edge_resolution: 0.02,
            max_iterations: 5000,
            deadline: Some(Duration::from_secs(30)),
            shortcut_attempts: 100,
            seed: 0,
        }
    }
}

/// Axis-aligned joint-limit box that [`rrt_connect`] samples from and that the
/// start and goal must lie in (bounds inclusive).
#[derive(Debug, Clone, PartialEq)]
pub struct JointBounds {
    /// Lower limit of each joint, radians.
    pub lower: Vec<f64>,
    /// Upper limit of each joint, radians; `upper[j] >= lower[j]`.
    pub upper: Vec<f64>,
}

impl JointBounds {
    /// Bounds from per-joint lower and upper limits (validated by
    /// [`rrt_connect`], not here).
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Self {
        Self { lower, upper }
    }

    /// The same limits `[lower, upper]` for each of `dim` joints.
    pub fn uniform(dim: usize, lower: f64, upper: f64) -> Self {
        Self {
            lower: vec![lower; dim],
            upper: vec![upper; dim],
        }
    }

    /// Number of joints (length of `lower`).
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Whether `q` has one value per joint, each within its limits (inclusive).
    pub fn contains(&self, q: &[f64]) -> bool {
        q.len() == self.lower.len()
            && q.len() == self.upper.len()
            && q.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(&v, (&lo, &hi))| lo <= v && v <= hi)
    }
}

/// A planned path and statistics about the search that produced it.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtPath {
    /// Smoothed waypoints; the first is exactly the start and the last exactly
    /// the goal, and every edge between consecutive waypoints passed
    /// [`edge_is_free`] at [`RrtParams::edge_resolution`].
    pub waypoints: Vec<Vec<f64>>,
    /// Number of waypoints of the raw RRT-Connect path, before smoothing.
    pub raw_waypoints: usize,
    /// RRT-Connect iterations used (0 when the straight edge was free).
    pub iterations: usize,
    /// Number of nodes in the (start tree, goal tree) when the trees connected.
    pub tree_sizes: (usize, usize),
    /// Wall-clock time of the whole call, seconds (the only field that differs
    /// between repeated runs with the same seed).
    pub seconds: f64,
}

/// Whether the straight joint-space edge from `a` to `b` is collision free.
///
/// `is_free` is called on both endpoints and on evenly spaced intermediate
/// configurations such that no two consecutive checked configurations differ
/// by more than `resolution` in any joint (max-norm). The check is symmetric:
/// `edge_is_free(a, b, ..)` examines exactly the same configurations as
/// `edge_is_free(b, a, ..)`. Returns `false` (conservatively) if `a` and `b`
/// have different lengths, contain non-finite values, or `resolution` is not
/// positive and finite.
pub fn edge_is_free(
    a: &[f64],
    b: &[f64],
    resolution: f64,
    is_free: &dyn Fn(&[f64]) -> bool,
) -> bool {
    if a.len() != b.len() || !positive_finite(resolution) {
        return false;
    }
    // Canonical direction, so that both directions check identical points.
    let (a, b) = if lex_greater(a, b) { (b, a) } else { (a, b) };
    let span = max_abs_diff(a, b);
    if !span.is_finite() {
        return false;
    }
    if !is_free(a) || !is_free(b) {
        return false;
    }
    let segments = (span / resolution).ceil().max(1.0) as usize;
    let mut q = vec![0.0; a.len()];
    // The same configurations a + (b − a)·i/segments, visited coarse to fine (every
    // `stride`-th, halving the stride) instead of from one end: a colliding edge mostly
    // collides over a stretch away from its free endpoints, which the coarse points find
    // after a few checks. The answer is the same; only a rejection comes sooner.
    let mut stride = 1;
    while stride * 2 < segments {
        stride *= 2;
    }
    let mut first_level = true;
    while stride >= 1 {
        let mut i = stride;
        while i < segments {
            // Below the first level, the even multiples of the stride were checked already.
            if first_level || (i / stride) % 2 == 1 {
                let t = i as f64 / segments as f64;
                for ((qj, &aj), &bj) in q.iter_mut().zip(a).zip(b) {
                    *qj = aj + (bj - aj) * t;
                }
                if !is_free(&q) {
                    return false;
                }
            }
            i += stride;
        }
        first_level = false;
        stride /= 2;
    }
    true
}

/// Plans a collision-free joint-space path from `start` to `goal` with a seeded
/// RRT-Connect and shortens it with [`shortcut`].
///
/// `is_free(q)` must return whether configuration `q` is collision free; edges
/// are checked with [`edge_is_free`] at `params.edge_resolution`.
///
/// # Errors
///
/// * [`Error::InvalidInput`] if the dimension is zero, `start`, `goal`,
///   `bounds.lower` and `bounds.upper` differ in length, any of them holds a
///   non-finite value, some `lower[j] > upper[j]`, `step` or `edge_resolution`
///   is not positive and finite, or `max_iterations` is 0.
/// * [`Error::StartInvalid`] / [`Error::GoalInvalid`] if that configuration is
///   outside the joint bounds (the message names the joint) or in collision.
/// * [`Error::PlanningBudgetSpent`] if no path was found within
///   `max_iterations` iterations.
/// * [`Error::PlanningDeadline`] if the search was still running when the
///   wall-clock safety `deadline` passed.
pub fn rrt_connect(
    start: &[f64],
    goal: &[f64],
    bounds: &JointBounds,
    is_free: &dyn Fn(&[f64]) -> bool,
    params: &RrtParams,
) -> Result<RrtPath> {
    let clock = Instant::now();
    validate(start, goal, bounds, params)?;
    check_endpoint(start, bounds, is_free).map_err(Error::StartInvalid)?;
    check_endpoint(goal, bounds, is_free).map_err(Error::GoalInvalid)?;
    let resolution = params.edge_resolution;

    if edge_is_free(start, goal, resolution, is_free) {
        return Ok(RrtPath {
            waypoints: vec![start.to_vec(), goal.to_vec()],
            raw_waypoints: 2,
            iterations: 0,
            tree_sizes: (1, 1),
            seconds: clock.elapsed().as_secs_f64(),
        });
    }

    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut start_tree = Tree::new(start);
    let mut goal_tree = Tree::new(goal);
    let mut extend_start_tree = true;
    let mut iterations = 0;
    let raw = loop {
        if iterations >= params.max_iterations {
            return Err(Error::PlanningBudgetSpent {
                iterations,
                seconds: clock.elapsed().as_secs_f64(),
            });
        }
        if let Some(deadline) = params.deadline {
            if clock.elapsed() > deadline {
                return Err(Error::PlanningDeadline {
                    deadline_s: deadline.as_secs_f64(),
                    iterations,
                });
            }
        }
        iterations += 1;
        let sample = sample_in(bounds, &mut rng);
        let (active, other) = if extend_start_tree {
            (&mut start_tree, &mut goal_tree)
        } else {
            (&mut goal_tree, &mut start_tree)
        };
        if let Extension::Advanced(new) | Extension::Reached(new) =
            extend(active, &sample, params.step, resolution, is_free)
        {
            let target = active.nodes[new].clone();
            if let Extension::Reached(met) =
                connect(other, &target, params.step, resolution, is_free)
            {
                let (start_node, goal_node) = if extend_start_tree {
                    (new, met)
                } else {
                    (met, new)
                };
                break join(&start_tree, start_node, &goal_tree, goal_node);
            }
        }
        extend_start_tree = !extend_start_tree;
    };

    let mut smoothing_rng = ChaCha8Rng::seed_from_u64(params.seed);
    smoothing_rng.set_stream(1);
    let waypoints = shortcut(
        &raw,
        is_free,
        resolution,
        params.shortcut_attempts,
        &mut smoothing_rng,
    );
    Ok(RrtPath {
        waypoints,
        raw_waypoints: raw.len(),
        iterations,
        tree_sizes: (start_tree.nodes.len(), goal_tree.nodes.len()),
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Shortens `path` by random shortcutting, then drops redundant waypoints.
///
/// Each of the `attempts` rounds draws two points uniformly by arc length along
/// the current path (they may lie inside segments), and replaces the part of
/// the path between them by a straight edge if that makes the path strictly
/// shorter and every new edge passes [`edge_is_free`] at `resolution`.
/// Afterwards, duplicate and collinear interior waypoints are removed when the
/// edge that bypasses them is free and the path does not get longer.
///
/// Guarantees: the result starts with exactly `path[0]` and ends with exactly
/// the last waypoint; it is never longer than `path` (a shortcut is kept only if
/// it makes the computed [`path_length`] strictly smaller, and a removed
/// redundant waypoint lies within a 1e-9 rad detour of the edge replacing it,
/// which cannot lengthen the path except by floating-point rounding of the sum);
/// and every edge of it is either an edge of `path` or passed [`edge_is_free`]
/// at `resolution` — so if every edge of `path` is free at `resolution`, so is
/// every edge of the result. Paths with fewer than three waypoints are returned
/// unchanged, and an invalid `resolution` (see [`edge_is_free`]) leaves the
/// path unchanged because no new edge passes the check.
pub fn shortcut(
    path: &[Vec<f64>],
    is_free: &dyn Fn(&[f64]) -> bool,
    resolution: f64,
    attempts: usize,
    rng: &mut impl Rng,
) -> Vec<Vec<f64>> {
    let mut current = path.to_vec();
    if current.len() < 3 {
        return current;
    }
    let mut cumulative = Vec::with_capacity(current.len());
    for _ in 0..attempts {
        if current.len() < 3 {
            break;
        }
        cumulative_lengths(&current, &mut cumulative);
        let total = cumulative[cumulative.len() - 1];
        if !positive_finite(total) {
            break;
        }
        let mut s1 = rng.r#gen::<f64>() * total;
        let mut s2 = rng.r#gen::<f64>() * total;
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let (i, p1) = point_at(&current, &cumulative, s1);
        let (j, p2) = point_at(&current, &cumulative, s2);
        if i >= j {
            continue; // both points on one straight segment: nothing to gain
        }
        // current[..=i], p1, p2, current[j + 1..], leaving out exact repeats.
        let tail = current.len() - (j + 1);
        let mut candidate = Vec::with_capacity(i + 3 + tail);
        candidate.extend_from_slice(&current[..=i]);
        if p1 != current[i] {
            candidate.push(p1);
        }
        if p2 != current[j + 1] {
            candidate.push(p2);
        }
        candidate.extend_from_slice(&current[j + 1..]);
        // The new edges run from current[i] (index i) to current[j + 1] (index
        // `joined`).
        let joined = candidate.len() - tail;
        if path_length(&candidate) < path_length(&current)
            && (i..joined)
                .all(|k| edge_is_free(&candidate[k], &candidate[k + 1], resolution, is_free))
        {
            current = candidate;
        }
    }
    remove_redundant(current, is_free, resolution)
}

/// Total Euclidean length of the polyline through `path` (0 for fewer than two
/// waypoints).
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| euclidean(&w[0], &w[1])).sum()
}

/// Inserts evenly spaced waypoints into every edge so that consecutive
/// waypoints differ by at most `max_step` in every joint (max-norm), e.g. to
/// hand a path to a controller. All original waypoints are kept exactly.
///
/// # Errors
///
/// [`Error::InvalidInput`] if `max_step` is not positive and finite, the
/// waypoints differ in length, or a waypoint holds a non-finite value.
pub fn densify(path: &[Vec<f64>], max_step: f64) -> Result<Vec<Vec<f64>>> {
    if !positive_finite(max_step) {
        return Err(Error::InvalidInput(format!(
            "densify: max_step must be positive and finite, got {max_step}"
        )));
    }
    let Some(first) = path.first() else {
        return Ok(Vec::new());
    };
    for (k, q) in path.iter().enumerate() {
        if q.len() != first.len() {
            return Err(Error::InvalidInput(format!(
                "densify: waypoint {k} has {} joints, waypoint 0 has {}",
                q.len(),
                first.len()
            )));
        }
        if let Some(j) = q.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "densify: waypoint {k} joint {j} is not finite"
            )));
        }
    }
    let mut out = vec![first.clone()];
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let segments = (max_abs_diff(a, b) / max_step).ceil().max(1.0) as usize;
        for i in 1..segments {
            out.push(lerp(a, b, i as f64 / segments as f64));
        }
        out.push(b.clone());
    }
    Ok(out)
}

/// One RRT tree: nodes with parent links (the root is its own parent).
struct Tree {
    nodes: Vec<Vec<f64>>,
    parents: Vec<usize>,
}

/// Outcome of one EXTEND step.
enum Extension {
    /// The edge towards the target collided; the tree is unchanged.
    Trapped,
    /// A node one step towards the target was added (index given).
    Advanced(usize),
    /// The tree now contains the target itself (index given).
    Reached(usize),
}

impl Tree {
    fn new(root: &[f64]) -> Self {
        Self {
            nodes: vec![root.to_vec()],
            parents: vec![0],
        }
    }

    /// Index of the node nearest to `q` (Euclidean; first one on ties).
    fn nearest(&self, q: &[f64]) -> usize {
        let mut best = 0;
        let mut best_d2 = f64::INFINITY;
        for (k, node) in self.nodes.iter().enumerate() {
            let d2 = squared_euclidean(node, q);
            if d2 < best_d2 {
                best = k;
                best_d2 = d2;
            }
        }
        best
    }

    fn add(&mut self, q: Vec<f64>, parent: usize) -> usize {
        self.nodes.push(q);
        self.parents.push(parent);
        self.nodes.len() - 1
    }

    /// Configurations from node `k` up to the root, inclusive.
    fn branch(&self, mut k: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.nodes[k].clone()];
        while k != 0 {
            k = self.parents[k];
            out.push(self.nodes[k].clone());
        }
        out
    }
}

/// EXTEND: move the tree one step (at most `step`, Euclidean) from its nearest
/// node towards `target`.
fn extend(
    tree: &mut Tree,
    target: &[f64],
    step: f64,
    resolution: f64,
    is_free: &dyn Fn(&[f64]) -> bool,
) -> Extension {
    let near = tree.nearest(target);
    let from = &tree.nodes[near];
    let d = euclidean(from, target);
    if d == 0.0 {
        return Extension::Reached(near);
    }
    let reaches = d <= step;
    let new = if reaches {
        target.to_vec()
    } else {
        lerp(from, target, step / d)
    };
    if !edge_is_free(from, &new, resolution, is_free) {
        return Extension::Trapped;
    }
    let k = tree.add(new, near);
    if reaches {
        Extension::Reached(k)
    } else {
        Extension::Advanced(k)
    }
}

/// CONNECT: EXTEND repeatedly towards `target` until it is reached or trapped.
/// Terminates because the tree's distance to `target` drops by `step` per
/// advance.
fn connect(
    tree: &mut Tree,
    target: &[f64],
    step: f64,
    resolution: f64,
    is_free: &dyn Fn(&[f64]) -> bool,
) -> Extension {
    loop {
        match extend(tree, target, step, resolution, is_free) {
            Extension::Advanced(_) => {}
            done => return done,
        }
    }
}

/// Path start → goal through start-tree node `s` and goal-tree node `g`, which
/// hold the same configuration.
fn join(start_tree: &Tree, s: usize, goal_tree: &Tree, g: usize) -> Vec<Vec<f64>> {
    let mut path = start_tree.branch(s);
    path.reverse();
    path.extend(goal_tree.branch(g).into_iter().skip(1));
    path
}

fn validate(start: &[f64], goal: &[f64], bounds: &JointBounds, params: &RrtParams) -> Result<()> {
    let invalid = |msg: String| Err(Error::InvalidInput(msg));
    let dim = start.len();
    if dim == 0 {
        return invalid("motion planning needs at least one joint (start is empty)".into());
    }
    for (name, len) in [
        ("goal", goal.len()),
        ("lower joint bounds", bounds.lower.len()),
        ("upper joint bounds", bounds.upper.len()),
    ] {
        if len != dim {
            return invalid(format!("{name} has {len} joints but start has {dim}"));
        }
    }
    for (name, values) in [
        ("start", start),
        ("goal", goal),
        ("lower joint bound", &bounds.lower[..]),
        ("upper joint bound", &bounds.upper[..]),
    ] {
        if let Some(j) = values.iter().position(|v| !v.is_finite()) {
            return invalid(format!("{name} of joint {j} is not finite ({})", values[j]));
        }
    }
    if let Some(j) = (0..dim).find(|&j| bounds.lower[j] > bounds.upper[j]) {
        return invalid(format!(
            "joint {j}: lower bound {} exceeds upper bound {}",
            bounds.lower[j], bounds.upper[j]
        ));
    }
    if !positive_finite(params.step) {
        return invalid(format!(
            "RRT step must be positive and finite, got {}",
            params.step
        ));
    }
    if !positive_finite(params.edge_resolution) {
        return invalid(format!(
            "edge resolution must be positive and finite, got {}",
            params.edge_resolution
        ));
    }
    if params.max_iterations == 0 {
        return invalid("max_iterations must be at least 1".into());
    }
    Ok(())
}

/// Why `q` cannot be a start or goal, if it cannot.
fn check_endpoint(
    q: &[f64],
    bounds: &JointBounds,
    is_free: &dyn Fn(&[f64]) -> bool,
) -> std::result::Result<(), String> {
    for (j, (&v, (&lo, &hi))) in q
        .iter()
        .zip(bounds.lower.iter().zip(&bounds.upper))
        .enumerate()
    {
        if v < lo || v > hi {
            return Err(format!(
                "joint {j} = {v} is outside the joint bounds [{lo}, {hi}]"
            ));
        }
    }
    if !is_free(q) {
        return Err("in collision".into());
    }
    Ok(())
}

/// Uniform sample in the bounds box (one `f64` draw per joint).
fn sample_in(bounds: &JointBounds, rng: &mut impl Rng) -> Vec<f64> {
    bounds
        .lower
        .iter()
        .zip(&bounds.upper)
        .map(|(&lo, &hi)| lo + (hi - lo) * rng.r#gen::<f64>())
        .collect()
}

/// Removes interior waypoints whose detour is below [`REDUNDANT_DETOUR`]
/// (duplicates and collinear points), if the bypassing edge is free. By the
/// triangle inequality a removal never lengthens the path in exact arithmetic;
/// the computed [`path_length`] may move by rounding (a few ulps).
fn remove_redundant(
    mut path: Vec<Vec<f64>>,
    is_free: &dyn Fn(&[f64]) -> bool,
    resolution: f64,
) -> Vec<Vec<f64>> {
    let mut k = 1;
    while k + 1 < path.len() {
        let (a, b, c) = (&path[k - 1], &path[k], &path[k + 1]);
        let detour = euclidean(a, b) + euclidean(b, c) - euclidean(a, c);
        if detour <= REDUNDANT_DETOUR && edge_is_free(a, c, resolution, is_free) {
            path.remove(k);
            // The previous waypoint may have become redundant in turn.
            k = k.saturating_sub(1).max(1);
        } else {
            k += 1;
        }
    }
    path
}

/// `cumulative[k]` = length of the path up to waypoint `k` (summed exactly as
/// [`path_length`] does, so the last entry equals it).
fn cumulative_lengths(path: &[Vec<f64>], cumulative: &mut Vec<f64>) {
    cumulative.clear();
    cumulative.push(0.0);
    let mut total = 0.0;
    for w in path.windows(2) {
        total += euclidean(&w[0], &w[1]);
        cumulative.push(total);
    }
}

/// The point at arc length `s` and the index of the segment containing it.
fn point_at(path: &[Vec<f64>], cumulative: &[f64], s: f64) -> (usize, Vec<f64>) {
    let k = cumulative
        .partition_point(|&c| c <= s)
        .saturating_sub(1)
        .min(path.len() - 2);
    let length = cumulative[k + 1] - cumulative[k];
    let t = if length > 0.0 {
        ((s - cumulative[k]) / length).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (k, lerp(&path[k], &path[k + 1], t))
}

/// `a + (b - a) t`, exactly `a` at `t = 0` and exactly `b` at `t >= 1`.
fn lerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    if t >= 1.0 {
        return b.to_vec();
    }
    a.iter().zip(b).map(|(&x, &y)| x + (y - x) * t).collect()
}

fn squared_euclidean(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn euclidean(a: &[f64], b: &[f64]) -> f64 {
    squared_euclidean(a, b).sqrt()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, |m, d| if d > m || d.is_nan() { d } else { m })
}

/// Lexicographic `a > b` (total order on `f64`).
fn lex_greater(a: &[f64], b: &[f64]) -> bool {
    for (x, y) in a.iter().zip(b) {
        match x.total_cmp(y) {
            std::cmp::Ordering::Equal => {}
            order => return order == std::cmp::Ordering::Greater,
        }
    }
    false
}

fn positive_finite(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

#[cfg(test)]
mod tests;
