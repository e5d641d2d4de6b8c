//! Locating the model files: the models directory, listing and loading by name.

use std::path::PathBuf;

use crate::error::{Result, RobotError};
use crate::objects::ObjectModel;
use crate::robot::Robot;

/// What a model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// A robot with a TOML config (chains, hands).
    Robot,
    /// A scene object (URDF only).
    Object,
}

/// One model in the models directory.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModelEntry {
    /// Name used on the command line and in [`load_robot`] / [`load_object`].
    pub name: String,
    /// Robot or object.
    pub kind: ModelKind,
    /// The URDF file.
    pub urdf: PathBuf,
    /// The robot config file (robots only).
    pub config: Option<PathBuf>,
}

/// The models directory: `$ROBOTS_MODELS_DIR` if set, else this crate's `models/` directory
/// (compile-time path).
pub fn models_dir() -> PathBuf {
    match std::env::var_os("ROBOTS_MODELS_DIR") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models"),
    }
}

/// All robots (`DIR/NAME/NAME.toml`) and objects (`DIR/objects/*.urdf`), sorted by kind then
/// name.
pub fn list_models() -> Result<Vec<ModelEntry>> {
    let dir = models_dir();
    let rd = std::fs::read_dir(&dir).map_err(|source| RobotError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut out = Vec::new();
    let mut subdirs: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    subdirs.sort();
    for sub in subdirs {
        let name = sub
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_string();
        if name == "objects" {
            let rd = std::fs::read_dir(&sub).map_err(|source| RobotError::Io {
                path: sub.clone(),
                source,
            })?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "urdf"))
                .collect();
            files.sort();
            for f in files {
                let n = f
                    .file_stem()
                    .and_then(|n| n.to_str())
                    .unwrap_or("")
                    .to_string();
                out.push(ModelEntry {
                    name: n,
                    kind: ModelKind::Object,
                    urdf: f,
                    config: None,
                });
            }
        } else {
            let cfg = sub.join(format!("{name}.toml"));
            if cfg.is_file() {
                let urdf = sub.join(format!("{name}.urdf"));
                out.push(ModelEntry {
                    name,
                    kind: ModelKind::Robot,
                    urdf,
                    config: Some(cfg),
                });
            }
        }
    }
    out.sort_by(|a, b| (a.kind as u8, &a.name).cmp(&(b.kind as u8, &b.name)));
    Ok(out)
}

fn find(name: &str, kind: Option<ModelKind>) -> Result<ModelEntry> {
    let all = list_models()?;
    all.iter()
        .find(|e| e.name == name && (kind.is_none() || kind == Some(e.kind)))
        .cloned()
        .ok_or_else(|| RobotError::UnknownModel {
            name: name.to_string(),
            known: all
                .iter()
                .filter(|e| kind.is_none() || kind == Some(e.kind))
                .map(|e| e.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Finds a model (robot or object) by name.
pub fn find_model(name: &str) -> Result<ModelEntry> {
    find(name, None)
}

/// Loads a robot by name (e.g. `"hrp2"`, `"puma560_barrett"`).
pub fn load_robot(name: &str) -> Result<Robot> {
    let e = find(name, Some(ModelKind::Robot))?;
    Robot::load(e.config.as_deref().unwrap_or(&e.urdf))
}

/// Loads an object by name (e.g. `"object1"`, `"table"`, `"obstacle_box_small"`).
pub fn load_object(name: &str) -> Result<ObjectModel> {
    let e = find(name, Some(ModelKind::Object))?;
    ObjectModel::load(&e.urdf)
}
