//! The robot's last commanded state on disk, so that a restarted executor goes on from where
//! the robot is instead of jumping to its home pose.
//!
//! The file is TOML (the robot, its joints by name, what each hand holds and whether it is
//! closed), written atomically: to a temporary file beside it (flushed to the disk when it must
//! survive a power cut), then renamed over the old one, so that a crash leaves the old file or
//! the new one, never half of one.
//! Numbers are written in their shortest exact form, so reading gives back the same bits.
//! A missing file, one of another robot, or one that does not parse or holds values outside the
//! joint limits is refused with the reason ([`StateFileError`]); the process then starts at
//! home and says why.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::joint_space::JointSpace;

/// The saved state of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedState {
    /// The robot model's name.
    pub robot: String,
    /// When it was saved (µs since the epoch).
    pub utime: i64,
    /// The joints' names.
    pub joint_names: Vec<String>,
    /// Their positions, in the same order.
    pub positions: Vec<f64>,
    /// The hands' names.
    pub hand_names: Vec<String>,
    /// What each holds ("" for nothing).
    pub held_objects: Vec<String>,
    /// Whether each is closed.
    pub hands_closed: Vec<bool>,
    /// The reason of the stop latched when it was saved ("" for none): a restart does not clear
    /// a stop, only a signed reset does.
    #[serde(default)]
    pub stopped: String,
}

/// Why a state file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StateFileError {
    /// There is no file.
    #[error("no state file at {0}")]
    Missing(PathBuf),
    /// The file cannot be read or written.
    #[error("state file {path}: {what}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        what: String,
    },
    /// The file does not hold a state of this robot.
    #[error("state file {path} is corrupt: {what}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// The default state file of a robot: `$XDG_STATE_HOME/grasp-stack/executor-ROBOT.toml`, else
/// `~/.local/state/grasp-stack/executor-ROBOT.toml`; `None` when neither variable is set.
pub fn default_path(robot: &str) -> Option<PathBuf> {
    cli_support::state_file(&format!("executor-{robot}"))
}

impl SavedState {
    /// Reads the state saved at `path` and checks it against the joint space: the same robot,
    /// every joint present, finite and within its limits, one entry per hand.
    ///
    /// # Errors
    ///
    /// [`StateFileError`]: missing, unreadable or corrupt (with the reason).
    pub fn read(path: &Path, space: &JointSpace) -> Result<SavedState, StateFileError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(StateFileError::Missing(path.to_path_buf()))
            }
            Err(e) => {
                return Err(StateFileError::Io {
                    path: path.to_path_buf(),
                    what: e.to_string(),
                })
            }
        };
        let corrupt = |what: String| StateFileError::Corrupt {
            path: path.to_path_buf(),
            what,
        };
        let saved: SavedState = toml::from_str(&text).map_err(|e| corrupt(e.to_string()))?;
        if saved.robot != space.robot() {
            return Err(corrupt(format!(
                "it is a state of '{}', not of '{}'",
                saved.robot,
                space.robot()
            )));
        }
        if saved.hand_names != space.hands()
            || saved.held_objects.len() != space.hands().len()
            || saved.hands_closed.len() != space.hands().len()
        {
            return Err(corrupt(format!(
                "its hands do not match the robot's ({})",
                space.hands().join(", ")
            )));
        }
        saved
            .configuration(space)
            .map_err(|e| corrupt(e.to_string()))?;
        Ok(saved)
    }

    /// The saved positions in the joint space's order, checked (finite, within the limits).
    ///
    /// # Errors
    ///
    /// A missing joint, or a value outside its limits.
    pub fn configuration(&self, space: &JointSpace) -> crate::Result<Vec<f64>> {
        let mut q = Vec::with_capacity(space.dof());
        for name in space.names() {
            let k = self
                .joint_names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| crate::Error::InvalidInput(format!("no joint {name}")))?;
            let v =
                self.positions.get(k).copied().ok_or_else(|| {
                    crate::Error::InvalidInput("fewer positions than joints".into())
                })?;
            q.push(v);
        }
        space.check_config(&q, 1e-9)?;
        Ok(q)
    }

    /// Writes the state to `path` atomically (see the module's documentation), creating its
    /// directory. With `durable`, the file is flushed to the disk before it replaces the old
    /// one (it then survives a power cut, not only a crash of the process); without, it is as
    /// atomic against a killed process, and cheap enough to write fifty times a second.
    ///
    /// # Errors
    ///
    /// [`StateFileError::Io`] when the directory, the temporary file or the rename fails.
    pub fn write(&self, path: &Path, durable: bool) -> Result<(), StateFileError> {
        let io = |what: String| StateFileError::Io {
            path: path.to_path_buf(),
            what,
        };
        let text = toml::to_string(self).map_err(|e| io(e.to_string()))?;
        cli_support::write_atomically(path, text.as_bytes(), durable).map_err(|e| io(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::space;

    fn state() -> SavedState {
        SavedState {
            robot: "toy".into(),
            utime: 1_765_650_000_000_000,
            joint_names: vec!["f".into(), "a".into(), "b".into()],
            positions: vec![0.25, 0.1 + 0.2, -1.0 / 3.0],
            hand_names: vec!["right".into(), "left".into()],
            held_objects: vec!["cup".into(), String::new()],
            hands_closed: vec![true, false],
            stopped: "stop requested: operator".into(),
        }
    }

    #[test]
    fn a_state_round_trips_exactly() {
        let dir = std::env::temp_dir().join(format!("executor-state-{}", std::process::id()));
        let path = dir.join("sub/state.toml");
        let s = state();
        s.write(&path, true).unwrap();
        let back = SavedState::read(&path, &space()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.positions[1].to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!(
            back.configuration(&space()).unwrap(),
            vec![0.1 + 0.2, -1.0 / 3.0, 0.25]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_files_are_refused_with_a_reason() {
        let dir = std::env::temp_dir().join(format!("executor-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state.toml");
        assert!(matches!(
            SavedState::read(&path, &space()),
            Err(StateFileError::Missing(_))
        ));
        std::fs::write(&path, "robot = \"toy\"\npositions = [0.1, ").unwrap();
        let e = SavedState::read(&path, &space()).unwrap_err();
        assert!(e.to_string().contains("is corrupt"), "{e}");
        let mut s = state();
        s.robot = "hrp2".into();
        s.write(&path, true).unwrap();
        let e = SavedState::read(&path, &space()).unwrap_err();
        assert!(e.to_string().contains("not of 'toy'"), "{e}");
        let mut s = state();
        s.positions[1] = 7.0;
        s.write(&path, true).unwrap();
        let e = SavedState::read(&path, &space()).unwrap_err();
        assert!(e.to_string().contains("outside its limits"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
