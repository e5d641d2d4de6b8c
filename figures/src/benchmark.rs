//! The benchmark's figures: the Markdown table next to the paper's numbers and the Fig. 9 box
//! plots, from the results `planner::benchmark` computes.

use std::path::{Path, PathBuf};

use planner::benchmark::{paper_figures, ObjectResult};

use crate::plot::{box_plot, BoxGroup};
use crate::Result;

/// The Markdown table of results next to the paper's.
pub fn markdown_table(results: &[ObjectResult]) -> String {
    let mut s = String::from(
        "| robot | object | grasps | scenes (skipped) | scoring beat naive | paper | mean ratio naive/scored | paper | median ratio | mean naive | mean scored | best scored | median map + scores | median scene → grasp + path | paths found |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let m = &r.summary;
        let (ps, pr) = paper_figures(&r.robot, &r.object)
            .map(|(a, b)| (format!("{:.0} %", 100.0 * a), format!("{b}")))
            .unwrap_or_default();
        s.push_str(&format!(
            "| {} | {} | {} | {} ({}) | {:.0} % | {} | {:.2} | {} | {:.2} | {:.1} | {:.2} | {} | {:.1} ms | {:.1} ms | {:.0} % |\n",
            r.robot,
            r.object,
            r.grasps,
            m.scenes,
            r.skipped,
            100.0 * m.beat_share,
            ps,
            m.mean_ratio,
            pr,
            m.median_ratio,
            m.mean_naive,
            m.mean_scored,
            m.best_scored,
            1e3 * m.median_map_and_scores_s,
            1e3 * m.median_total_s,
            100.0 * m.reached_share
        ));
    }
    s
}

/// Draws Fig. 9 for one robot: per object, the grasps tested until the first valid one in the
/// naive and the scored order, to `dir/fig9_ROBOT.png`. Objects without a scene that has a
/// valid grasp are left out; returns the file written, `None` when no object had one.
///
/// # Errors
///
/// [`crate::Error::Plot`] or [`crate::Error::InvalidInput`] from [`box_plot`].
pub fn fig9(dir: &Path, robot: &str, results: &[ObjectResult]) -> Result<Option<PathBuf>> {
    let groups: Vec<BoxGroup> = results
        .iter()
        .map(|r| BoxGroup {
            label: r.object.clone(),
            naive: r.scenes.iter().map(|s| s.naive_mean).collect(),
            scored: r.scenes.iter().map(|s| s.scored as f64).collect(),
        })
        .filter(|g| !g.scored.is_empty())
        .collect();
    if groups.is_empty() {
        return Ok(None);
    }
    let path = dir.join(format!("fig9_{robot}.png"));
    box_plot(
        &path,
        &format!("{robot}: grasps tested until the first valid one"),
        "grasps tested (log scale)",
        &groups,
    )?;
    Ok(Some(path))
}
