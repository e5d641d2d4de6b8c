//! `planner rank`: a grasp set ranked in a scene, and the first valid grasp.

use ::scene::scene::PlanningScene;
use serde_json::json;

use super::load;
use crate::cli::ProblemArgs;

pub fn rank_command(p: &ProblemArgs, as_json: bool, limit: Option<usize>) -> crate::Result<()> {
    let l = load(p)?;
    let t = std::time::Instant::now();
    let scene = PlanningScene::new(&l.scene, &p.object)?;
    let setup_s = t.elapsed().as_secs_f64();
    let problem = l.problem(&l.hand, &scene)?;
    let ranking = planner::ranking::rank(&problem, &l.cfg.params)?;
    let t = std::time::Instant::now();
    let first =
        planner::validation::first_valid(&problem, &ranking.order(), &l.cfg.params.validation)?;
    let validation_s = t.elapsed().as_secs_f64();
    let shown = limit.unwrap_or(usize::MAX);
    if as_json {
        let grasps: Vec<_> = ranking
            .scores
            .iter()
            .take(shown)
            .enumerate()
            .map(|(k, s)| {
                json!({"rank": k + 1, "index": s.index, "g_q": s.quality, "g_b": s.direction,
                       "g_e": s.environment, "g": s.score})
            })
            .collect();
        let doc = json!({
            "scene": p.scene, "robot": p.robot, "hand": l.hand, "object": p.object,
            "grasps": l.set.len(),
            "first_valid": first.grasp.as_ref().map(|g| json!({"index": g.index, "rank": first.tested})),
            "tested": first.tested,
            "rejections": {"hand_hits_obstacle": first.rejections[0], "unreachable": first.rejections[1], "arm_collides": first.rejections[2]},
            "seconds": {"scene": setup_s, "distance_map": ranking.distance_map_seconds,
                        "scoring": ranking.scoring_seconds, "validation": validation_s},
            "ranking": grasps,
        });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(());
    }
    println!(
        "{} grasps of {} ({} hand {}) in {}",
        l.set.len(),
        p.object,
        p.robot,
        l.hand,
        p.scene.display()
    );
    println!(
        "times: scene {:.1} ms, distance map {:.1} ms, scoring {:.1} ms, validation {:.1} ms",
        1e3 * setup_s,
        1e3 * ranking.distance_map_seconds,
        1e3 * ranking.scoring_seconds,
        1e3 * validation_s
    );
    match &first.grasp {
        Some(g) => println!(
            "first valid grasp: index {} at rank {} ({} rejected: {} hand hits an obstacle, {} out of reach, {} arm collides)",
            g.index, first.tested, first.tested - 1, first.rejections[0], first.rejections[1], first.rejections[2]
        ),
        None => println!(
            "no valid grasp among {} ({} hand hits an obstacle, {} out of reach, {} arm collides)",
            first.tested, first.rejections[0], first.rejections[1], first.rejections[2]
        ),
    }
    println!(
        "{:>5} {:>6} {:>9} {:>7} {:>7} {:>11}",
        "rank", "index", "G_q", "G_b", "G_e", "G"
    );
    for (k, s) in ranking.scores.iter().take(shown).enumerate() {
        println!(
            "{:>5} {:>6} {:>9.5} {:>7.3} {:>7.3} {:>11.4e}",
            k + 1,
            s.index,
            s.quality,
            s.direction,
            s.environment,
            s.score
        );
    }
    Ok(())
}
