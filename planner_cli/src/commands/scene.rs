//! `planner scene`: one of the benchmark's random scenes.

use std::path::Path;

use super::benchmark_section;
use crate::cli::SetupArgs;

/// `planner scene`: the scene of `seed` for `robot` and `object`, to `out` or stdout.
pub fn scene(
    robot: &str,
    object: &str,
    seed: u64,
    out: Option<&Path>,
    setup: &SetupArgs,
) -> crate::Result<()> {
    let cfg = setup.config()?;
    let b = benchmark_section(&cfg, robot)?;
    let scene = scene::scene_generator::random_scene(&b.scenes, object, seed)?;
    match out {
        Some(p) => scene.write(p)?,
        None => print!("{}", scene.to_toml()),
    }
    Ok(())
}
