//! Every shipped scene file is plausible ([`scene::plausibility::check`]): the planner's
//! scenes (`planner/scenes/*.toml`) and any scene file under `sim_bridge/` (a TOML file with
//! `[[bodies]]`; none ships today, the sim bridge plays the planner's scenes).

use std::path::{Path, PathBuf};

use scene::plausibility::{check, Plausibility};
use scene::Scene;

/// The TOML files under `dir`, recursively (skipping build output).
fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                toml_files(&path, out);
            }
        } else if path.extension().is_some_and(|x| x == "toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_shipped_scene_is_plausible() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    toml_files(&root.join("planner/scenes"), &mut files);
    let planner_scenes = files.len();
    assert!(planner_scenes >= 5, "only {planner_scenes} planner scenes");
    toml_files(&root.join("sim_bridge"), &mut files);
    let mut checked = 0;
    for (i, path) in files.iter().enumerate() {
        let text = std::fs::read_to_string(path).unwrap();
        if i >= planner_scenes && !text.contains("[[bodies]]") {
            continue; // Cargo.toml and other non-scene files of the sim bridge
        }
        let s = Scene::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let Err(e) = check(&s, &Plausibility::default()) {
            panic!("{}: {e}", path.display());
        }
        checked += 1;
    }
    assert!(checked >= planner_scenes);
}
