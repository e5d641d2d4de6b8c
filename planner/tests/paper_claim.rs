//! The paper's claim (section IV-A, Fig. 9) as a regression test: ranking the grasps by the
//! grasp-scoring function G finds a valid grasp after fewer tests than a random order.
//!
//! It runs on the scoring coefficients' tuning seed 5 (docs/benchmark.md: "chosen on seed 5,
//! never on the benchmark's seed 1"), never on seed 1, so the published seed-1 table stays an
//! out-of-sample result that no test was fitted to.

use planner::benchmark::{run_object, BenchmarkSpec};
use planner::config::{grasps_dir_or, load_grasp_set, Config};

/// Seed of the scenes: the scoring coefficients' tuning seed.
const SEED: u64 = 5;
/// Scenes measured: docs/benchmark.md's c2 study used 20 scenes of seed 5.
const SCENES: usize = 20;
/// The share of scenes where scoring beats the random order that docs/benchmark.md reports for
/// HRP2 and object 3: 100 % ("Results (seed 1, 50 scenes)" table; the paper's figure is 98 %).
const DOC_BEAT_SHARE: f64 = 1.0;
/// Allowed shortfall of the share: 10 points, two of the 20 scenes.
const SHARE_TOLERANCE: f64 = 0.10;

/// HRP2's right hand, object 3 (the dumbbell), 20 scenes of seed 5, the built-in configuration
/// and grasp set, 10 random orders per scene: scoring beats the random order (its scored index
/// strictly below the mean naive index; a tie is not a win, as `Summary::beat_share` counts)
/// in at least 100 % − 10 points of the scenes, and the mean ratio naive/scored is above 1.
/// (docs/benchmark.md reports, for this object: seed 1, 50 scenes, 100 % and a mean ratio of
/// 10.56; seed 5, 20 scenes, a mean ratio of 20.88 with c2 = 3.) About 1 s in a debug build.
#[test]
fn scoring_beats_the_random_order_hrp2_object3_seed5() {
    let cfg = Config::builtin().unwrap();
    let robot = robots::load_robot("hrp2").unwrap();
    let b = &cfg.benchmark["hrp2"];
    let object = "object3";
    let set = load_grasp_set(&grasps_dir_or(None).unwrap(), "hrp2", &b.hand, object).unwrap();
    // As `planner benchmark --scenes 20 --seed 5` builds it (planner_cli/src/commands/benchmark.rs).
    let spec = BenchmarkSpec {
        hand: b.hand.clone(),
        chain: cfg.chain_for("hrp2", &b.hand).map(str::to_string),
        object: object.to_string(),
        start_pose: cfg.start_pose("hrp2").to_string(),
        scenes: b.scenes.clone(),
        count: SCENES,
        seed: SEED,
        naive_orders: 10,
        max_generated: SCENES * 4,
    };
    let r = run_object(&robot, &set, &spec, &cfg.params, &|_, _| {}).unwrap();
    assert_eq!(r.scenes.len(), SCENES, "skipped {}", r.skipped);
    let wins = r
        .scenes
        .iter()
        .filter(|s| (s.scored as f64) < s.naive_mean)
        .count();
    let ties = r
        .scenes
        .iter()
        .filter(|s| (s.scored as f64) == s.naive_mean)
        .count();
    let share = wins as f64 / SCENES as f64;
    eprintln!(
        "hrp2 {object}, seed {SEED}: {wins} wins, {ties} ties, {} losses of {SCENES} scenes \
         ({} skipped); beat_share {}, mean ratio {:.2}, mean naive {:.1}, mean scored {:.2}",
        SCENES - wins - ties,
        r.skipped,
        r.summary.beat_share,
        r.summary.mean_ratio,
        r.summary.mean_naive,
        r.summary.mean_scored
    );
    // Ties are not wins: the summary's share is the strict-win share.
    assert!((r.summary.beat_share - share).abs() < 1e-12);
    assert!(
        share >= DOC_BEAT_SHARE - SHARE_TOLERANCE - 1e-12,
        "scoring beat the random order in {wins} of {SCENES} scenes ({ties} ties): {share} < {} − {}",
        DOC_BEAT_SHARE,
        SHARE_TOLERANCE
    );
    assert!(
        r.summary.mean_ratio > 1.0,
        "mean ratio naive/scored {}",
        r.summary.mean_ratio
    );
}
