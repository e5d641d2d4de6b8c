//! One module per command of `planner` (`planner serve` is [`crate::serve`]), and what they
//! share: loading a problem from its arguments, writing JSON, progress on stderr.

pub mod benchmark;
pub mod check_plans;
pub mod grasps;
pub mod plan;
pub mod precompute;
pub mod rank;
pub mod render;
pub mod scene;

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use ::scene::scene::{PlanningScene, Scene};
use planner::config::{load_grasp_set, BenchmarkSection, Config};

use crate::cli::ProblemArgs;

/// A progress bar on stderr: on a terminal redrawn in place at most every 1 % of the work,
/// elsewhere (a log file) a line every 10 %.
pub fn progress_bar(label: String) -> impl Fn(usize, usize) + Sync {
    use std::io::IsTerminal;
    // A terminal gets one line redrawn in place; a log file a line every 10 %, so that a
    // recorded run reads as lines, not as carriage returns.
    let redraw = std::io::stderr().is_terminal();
    let step = if redraw { 1 } else { 10 };
    let last = AtomicUsize::new(usize::MAX);
    move |done, total| {
        let pct = done * 100 / total.max(1) / step * step;
        if last.swap(pct, Ordering::Relaxed) != pct {
            let bar = "#".repeat(pct / 4) + &" ".repeat(25 - pct / 4);
            let mut e = std::io::stderr().lock();
            if redraw {
                let _ = write!(e, "\r{label} [{bar}] {pct:3}% {done}/{total}");
                if done == total {
                    let _ = writeln!(e);
                }
            } else {
                let _ = writeln!(e, "{label} [{bar}] {pct:3}% {done}/{total}");
            }
        }
    }
}

pub fn benchmark_section<'a>(cfg: &'a Config, robot: &str) -> crate::Result<&'a BenchmarkSection> {
    cfg.benchmark.get(robot).ok_or_else(|| {
        crate::Error::InvalidInput(format!(
            "the configuration has no [benchmark.{robot}] (it has: {})",
            cfg.benchmark.keys().cloned().collect::<Vec<_>>().join(", ")
        ))
    })
}

/// Everything a problem on the command line refers to, loaded.
pub struct Loaded {
    pub cfg: Config,
    pub robot: robots::Robot,
    pub scene: Scene,
    pub hand: String,
    pub set: grasp::GraspSet,
    pub chain: Option<String>,
    pub start: Vec<f64>,
}

impl Loaded {
    /// The grasp problem of `hand` in `scene`, from the loaded robot, set, chain and start.
    fn problem<'a>(
        &'a self,
        hand: &str,
        scene: &'a PlanningScene,
    ) -> crate::Result<planner::validation::GraspProblem<'a>> {
        Ok(planner::validation::GraspProblem::new(
            &self.robot,
            hand,
            self.chain.as_deref(),
            &self.set,
            scene,
            &self.start,
        )?)
    }
}

pub fn load(p: &ProblemArgs) -> crate::Result<Loaded> {
    let cfg = p.setup.config()?;
    let robot = robots::load_robot(&p.robot)?;
    let scene = Scene::read(&p.scene)?;
    let hand = planner::task::hand_or_first(&robot, p.hand.as_deref())?;
    let model = &scene.body(&p.object)?.model;
    let set = load_grasp_set(&p.setup.grasps()?, &p.robot, &hand, model)?;
    let chain = p
        .chain
        .clone()
        .or_else(|| cfg.chain_for(&p.robot, &hand).map(str::to_string));
    let start_name = p
        .start
        .clone()
        .unwrap_or_else(|| cfg.start_pose(&p.robot).to_string());
    let start = robot.named_pose(&start_name)?;
    Ok(Loaded {
        cfg,
        robot,
        scene,
        hand,
        set,
        chain,
        start,
    })
}

/// Maps an I/O error on `path` to the library's error.
pub fn io_error_on(path: &Path) -> impl FnOnce(std::io::Error) -> crate::Error + '_ {
    move |source| crate::Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

pub fn write_json(path: &Path, value: &impl serde::Serialize) -> crate::Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| crate::Error::InvalidInput(format!("{}: {e}", path.display())))?;
    std::fs::write(path, text + "\n").map_err(io_error_on(path))
}
