//! `planner benchmark`: the paper's naive-vs-scored benchmark (section IV-A, Fig. 9).

use std::path::Path;

use planner::config::load_grasp_set;
use serde_json::json;

use super::{benchmark_section, io_error_on, progress_bar, write_json};
use crate::cli::SetupArgs;

pub fn benchmark_command(
    robots_wanted: &[String],
    objects: &[String],
    scenes: usize,
    seed: u64,
    naive_orders: usize,
    out: &Path,
    setup: &SetupArgs,
) -> crate::Result<()> {
    let cfg = setup.config()?;
    let grasps = setup.grasps()?;
    let robot_names: Vec<String> = if robots_wanted.is_empty() {
        cfg.benchmark.keys().cloned().collect()
    } else {
        robots_wanted.to_vec()
    };
    std::fs::create_dir_all(out).map_err(io_error_on(out))?;
    let total = robot_names.len() * objects.len() * scenes;
    let bar = progress_bar("benchmark".to_string());
    let mut results = Vec::new();
    let mut done_before = 0;
    for name in &robot_names {
        let b = benchmark_section(&cfg, name)?;
        let robot = robots::load_robot(name)?;
        let first = results.len();
        for object in objects {
            let set = load_grasp_set(&grasps, name, &b.hand, object)?;
            let spec = planner::benchmark::BenchmarkSpec {
                hand: b.hand.clone(),
                chain: cfg.chain_for(name, &b.hand).map(str::to_string),
                object: object.clone(),
                start_pose: cfg.start_pose(name).to_string(),
                scenes: b.scenes.clone(),
                count: scenes,
                seed,
                naive_orders,
                max_generated: scenes * 4,
            };
            let r = planner::benchmark::run_object(&robot, &set, &spec, &cfg.params, &|d, _| {
                bar(done_before + d, total)
            })?;
            done_before += scenes;
            bar(done_before, total);
            write_json(&out.join(format!("{name}_{object}.json")), &r)?;
            results.push(r);
        }
        if figures::benchmark::fig9(out, name, &results[first..])?.is_none() {
            tracing::warn!("{name}: no scene with a valid grasp, no box plot");
        }
    }
    let table = figures::benchmark::markdown_table(&results);
    let summaries: Vec<_> = results
        .iter()
        .map(|r| {
            json!({"robot": r.robot, "hand": r.hand, "object": r.object, "grasps": r.grasps,
                        "skipped": r.skipped, "summary": r.summary,
                        "paper": planner::benchmark::paper_figures(&r.robot, &r.object)
                            .map(|(s, m)| json!({"beat_share": s, "mean_ratio": m}))})
        })
        .collect();
    write_json(
        &out.join("summary.json"),
        &json!({"scenes": scenes, "seed": seed, "naive_orders": naive_orders, "results": summaries}),
    )?;
    let summary = out.join("summary.md");
    std::fs::write(&summary, &table).map_err(io_error_on(&summary))?;
    print!("{table}");
    Ok(())
}
