//! `planner render-scores` (Fig. 6 and 7) and `planner render-plan` (a plan's key frames).

use std::path::Path;

use ::scene::scene::{PlanningScene, Scene};
use planner::config::Config;

use super::check_plans::plan_steps_of;
use super::{io_error_on, load};
use crate::cli::ProblemArgs;

pub fn render_scores(p: &ProblemArgs, out: &Path) -> crate::Result<()> {
    let l = load(p)?;
    std::fs::create_dir_all(out).map_err(io_error_on(out))?;
    let scene = PlanningScene::new(&l.scene, &p.object)?;
    let problem = l.problem(&l.hand, &scene)?;
    let ranking = planner::ranking::rank(&problem, &l.cfg.params)?;
    let written =
        figures::render::render_scores(&scene, &ranking.map, &l.set, &ranking.scores, out)?;
    for w in written {
        println!("{}", w.display());
    }
    Ok(())
}

/// `planner render-plan`: the key frames of the plan in `plan_file` (a PLAN message as JSON).
#[allow(clippy::too_many_arguments)]
pub fn render_plan(
    scene: &Path,
    robot: &str,
    start: Option<String>,
    plan: &Path,
    object: &str,
    out: &Path,
    width: u32,
    height: u32,
    config: Option<&Path>,
) -> crate::Result<()> {
    let cfg = Config::load(config)?;
    let r = robots::load_robot(robot)?;
    let scene = Scene::read(scene)?;
    let start = start.unwrap_or_else(|| cfg.start_pose(robot).to_string());
    let q = r.named_pose(&start)?;
    let steps = plan_steps_of(plan)?;
    let picture = figures::render::PlanPicture {
        tile_width: width,
        tile_height: height,
        ..Default::default()
    };
    let frames = figures::render::render_plan(&r, &scene, object, &q, &steps, &picture, out)?;
    eprintln!("wrote {} ({} frames)", out.display(), frames.len());
    Ok(())
}
