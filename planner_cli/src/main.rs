//! `planner`: the grasp planner at a terminal.
//!
//! ```text
//! planner precompute --robot hrp2 --hand right --object object1 --out r_obj1.grasps
//! planner grasps show FILE [--json] [--limit N]
//! planner grasps render FILE --out PNG
//! planner policies --robot hrp2 --hand right     # surface-normal vs centre-approach policy
//! planner scene --robot hrp2 --object object2 --seed 7 --out scene.toml
//! planner rank --scene scene.toml --robot hrp2 --hand right --object object2 [--json]
//! planner plan --scene scene.toml --robot hrp2 --hand right --task pick-and-drop \
//!     --object object1 --container trash_can
//! planner render-scores --scene scene.toml --robot hrp2 --hand right --object object2 --out DIR
//! planner render-plan --scene scene.toml --robot hrp2 --plan plan.json --object object2 --out PNG
//! planner benchmark --scenes 50 --seed 1 --out docs/benchmark
//! ```

mod cli;
mod commands;
mod error;
mod messages;
mod serve;
mod state_file;

pub use error::{Error, Result};

use clap::Parser;

use cli::{Cli, Command, GraspsCommand};
use commands::plan::PlanTarget;

fn main() {
    cli_support::init_logging("warn");
    let cli = Cli::parse();
    // A server keeps running whatever happens to its output; a command is done when its reader is.
    if !matches!(cli.command, Command::Serve { .. }) {
        cli_support::end_quietly_on_broken_pipe();
    }
    if let Err(e) = run(cli) {
        eprintln!("planner: error: {e}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> crate::Result<()> {
    match cli.command {
        Command::Scene {
            robot,
            object,
            seed,
            out,
            setup,
        } => commands::scene::scene(&robot, &object, seed, out.as_deref(), &setup),
        Command::Rank {
            problem,
            json,
            limit,
        } => commands::rank::rank_command(&problem, json, limit),
        Command::Serve {
            lcm_url,
            robot,
            objects,
            scene_max_age,
            status_rate,
            grasp_cache,
            auth_window,
            state_file,
            no_state_file,
            key,
            setup,
        } => {
            let robot_name = robot.clone();
            if scene_max_age.is_some_and(|a| !(a.is_finite() && a > 0.0)) {
                return Err(crate::Error::InvalidInput(
                    "--scene-max-age must be positive".into(),
                ));
            }
            if !(auth_window.is_finite() && auth_window > 0.0) {
                return Err(crate::Error::InvalidInput(
                    "--auth-window must be a positive number of seconds".into(),
                ));
            }
            serve::serve(&serve::ServeOptions {
                security: key.security()?,
                auth_window: std::time::Duration::from_secs_f64(auth_window),
                lcm_url,
                robot,
                config: setup.config.clone(),
                grasps: setup.grasps()?,
                grasp_cache: planner::config::grasp_cache_dir_or(grasp_cache.as_deref())?,
                objects,
                scene_max_age: scene_max_age.map(std::time::Duration::from_secs_f64),
                status_rate,
                state_file: if no_state_file {
                    None
                } else {
                    state_file.or_else(|| state_file::default_path(&robot_name))
                },
            })
        }
        Command::Plan {
            problem,
            task,
            container,
            place,
            upside_down,
            to_hand,
            to_chain,
            pose,
            verbose,
        } => commands::plan::plan_command(
            &problem,
            task,
            &PlanTarget {
                container,
                place,
                upside_down,
                to_hand,
                to_chain,
            },
            &pose,
            verbose,
        ),
        Command::RenderScores { problem, out } => commands::render::render_scores(&problem, &out),
        Command::CheckPlans {
            log,
            robot,
            resolution,
            motion_only,
        } => commands::check_plans::check_plans(&log, &robot, resolution, motion_only),
        Command::RenderPlan {
            scene,
            robot,
            start,
            plan,
            object,
            out,
            width,
            height,
            config,
        } => commands::render::render_plan(
            &scene,
            &robot,
            start,
            &plan,
            &object,
            &out,
            width,
            height,
            config.as_deref(),
        ),
        Command::Benchmark {
            robot,
            object,
            scenes,
            seed,
            naive_orders,
            out,
            setup,
        } => commands::benchmark::benchmark_command(
            &robot,
            &object,
            scenes,
            seed,
            naive_orders,
            &out,
            &setup,
        ),
        Command::Precompute {
            robot,
            hand,
            object,
            out,
            policy,
            sampling,
        } => commands::precompute::precompute_command(
            &robot, &hand, &object, &out, policy, &sampling,
        ),
        Command::Grasps { command } => match command {
            GraspsCommand::Show { file, json, limit } => commands::grasps::show(&file, json, limit),
            GraspsCommand::Render {
                file,
                out,
                width,
                height,
            } => commands::grasps::render(&file, &out, width, height),
        },
        Command::Policies {
            robot,
            hand,
            objects,
            json,
            sampling,
        } => commands::precompute::policies(&robot, &hand, &objects, json.as_deref(), &sampling),
    }
}
