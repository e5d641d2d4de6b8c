//! Locating the model files: the models directory, listing and loading by name.
//!
//! The models come from `$ROBOTS_MODELS_DIR` when it is set, else from the models built into
//! the binary ([`BUILTIN_MODELS`], this crate's `models/` directory at build time), unpacked on
//! first use into the user's cache directory, so that the binaries run without the source tree.

use std::path::PathBuf;

use crate::error::{Error, Result};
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

/// The environment variable naming a models directory to use instead of the built-in models.
pub const MODELS_DIR_ENV: &str = "ROBOTS_MODELS_DIR";

/// The models shipped with the stack (this crate's `models/` directory, `*.py` left out),
/// built into the binary by `build.rs`.
pub static BUILTIN_MODELS: assets::Bundle =
    assets::Bundle::new("models", include!(concat!(env!("OUT_DIR"), "/models.rs")));

/// The built-in models unpacked once per process (checked again if the directory goes).
static UNPACKED: std::sync::Mutex<Option<PathBuf>> = std::sync::Mutex::new(None);

/// The built-in models as files: [`BUILTIN_MODELS`] unpacked into the user's cache directory
/// (`$XDG_CACHE_HOME/grasp-stack/models-HASH`, else `$HOME/.cache/grasp-stack/models-HASH`;
/// see [`assets::Bundle::materialise`]). The error says how to use other models instead.
pub fn builtin_models_dir() -> Result<PathBuf> {
    let mut cached = UNPACKED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(dir) = cached.as_ref().filter(|d| d.is_dir()) {
        return Ok(dir.clone());
    }
    let hint = format!(
        "needed to unpack the built-in models; set {MODELS_DIR_ENV} to a models directory \
         instead, or XDG_CACHE_HOME or HOME to a writable directory"
    );
    let dir = BUILTIN_MODELS.materialise().map_err(|e| match e {
        assets::Error::Io { path, source } => Error::Io {
            path,
            source: std::io::Error::new(source.kind(), format!("{source} ({hint})")),
        },
        e => Error::Io {
            path: PathBuf::from(format!("$XDG_CACHE_HOME/{}", assets::CACHE_SUBDIR)),
            source: std::io::Error::other(format!("{e} ({hint})")),
        },
    })?;
    *cached = Some(dir.clone());
    Ok(dir)
}

/// The models directory given by `$ROBOTS_MODELS_DIR`, if that is set and not empty.
pub fn models_dir_from_env() -> Option<PathBuf> {
    std::env::var_os(MODELS_DIR_ENV)
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
}

/// The models directory: `$ROBOTS_MODELS_DIR` if set (and not empty), else the built-in models
/// unpacked into the user's cache directory ([`builtin_models_dir`]).
pub fn models_dir() -> Result<PathBuf> {
    match models_dir_from_env() {
        Some(dir) => Ok(dir),
        None => builtin_models_dir(),
    }
}

/// All robots (`DIR/NAME/NAME.toml`) and objects (`DIR/objects/*.urdf`) of [`models_dir`],
/// sorted by kind then name.
pub fn list_models() -> Result<Vec<ModelEntry>> {
    let (dir, origin) = match models_dir_from_env() {
        Some(dir) => (
            dir,
            format!("the models directory, set by {MODELS_DIR_ENV}"),
        ),
        None => (
            builtin_models_dir()?,
            format!("the built-in models; set {MODELS_DIR_ENV} to use others"),
        ),
    };
    let io = |path: &std::path::Path| {
        let origin = origin.clone();
        let path = path.to_path_buf();
        move |source: std::io::Error| Error::Io {
            path,
            source: std::io::Error::new(source.kind(), format!("{source} ({origin})")),
        }
    };
    let rd = std::fs::read_dir(&dir).map_err(io(&dir))?;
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
            let rd = std::fs::read_dir(&sub).map_err(io(&sub))?;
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
        .ok_or_else(|| Error::UnknownModel {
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
