//! The planner's state file: what must survive a restart. The next plan id (so that plan ids
//! never repeat, even after `kill -9`) and the tasks in flight (so that a restarted planner
//! reports the ones it lost and follows the ones it had handed to the executor).
//!
//! TOML, written atomically ([`cli_support::write_atomically`]) and to disk before a plan with
//! a new id is published. Default: `$XDG_STATE_HOME/grasp-stack/planner-ROBOT.toml`.

use std::path::{Path, PathBuf};

use planner::lifecycle::TaskState;
use serde::{Deserialize, Serialize};

use crate::Error;

/// One task in flight.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedTask {
    /// Who asked.
    pub requester: String,
    /// Its id.
    pub task_id: i64,
    /// Where it stood: `QUEUED`, `PLANNING`, `PLANNED` or `EXECUTING`.
    pub state: String,
    /// Its plan (0 before PLANNED).
    pub plan_id: i64,
    /// When it arrived, microseconds since the epoch.
    pub received_utime: i64,
}

impl SavedTask {
    /// Its state, if it is one of the states saved.
    pub fn task_state(&self) -> Option<TaskState> {
        TaskState::ALL
            .into_iter()
            .find(|s| s.to_string() == self.state && !s.is_final())
    }
}

/// The content of the file.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedPlanner {
    /// The id the next plan gets.
    pub next_plan_id: i64,
    /// Tasks not final when it was written.
    #[serde(default)]
    pub tasks: Vec<SavedTask>,
}

/// The default state file of a robot's planner.
pub fn default_path(robot: &str) -> Option<PathBuf> {
    cli_support::state_file(&format!("planner-{robot}"))
}

impl SavedPlanner {
    /// Reads the file: `Ok(None)` when there is none.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidInput`] naming the file when it cannot be read or parsed, or holds a
    /// plan id below 1 or a task in an unknown state.
    pub fn read(path: &Path) -> crate::Result<Option<SavedPlanner>> {
        let bad = |what: String| {
            Error::InvalidInput(format!(
                "the planner's state file {}: {what}",
                path.display()
            ))
        };
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(bad(e.to_string())),
        };
        let saved: SavedPlanner = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if saved.next_plan_id < 1 {
            return Err(bad(format!(
                "next_plan_id {} is not positive",
                saved.next_plan_id
            )));
        }
        if let Some(t) = saved.tasks.iter().find(|t| t.task_state().is_none()) {
            return Err(bad(format!(
                "task {} is in an unknown state {:?}",
                t.task_id, t.state
            )));
        }
        Ok(Some(saved))
    }

    /// Writes the file atomically, to disk when `durable`.
    ///
    /// # Errors
    ///
    /// [`Error::Io`] when it cannot be written.
    pub fn write(&self, path: &Path, durable: bool) -> crate::Result<()> {
        let text = toml::to_string(self)
            .map_err(|e| Error::InvalidInput(format!("cannot encode the planner's state: {e}")))?;
        cli_support::write_atomically(path, text.as_bytes(), durable).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_state_round_trips_and_bad_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("planner-state-{}", std::process::id()));
        let path = dir.join("planner-hrp2.toml");
        assert_eq!(SavedPlanner::read(&path).unwrap(), None);
        let s = SavedPlanner {
            next_plan_id: 42,
            tasks: vec![SavedTask {
                requester: "lcmtool".into(),
                task_id: -3,
                state: "EXECUTING".into(),
                plan_id: 41,
                received_utime: i64::MAX,
            }],
        };
        s.write(&path, true).unwrap();
        assert_eq!(SavedPlanner::read(&path).unwrap(), Some(s));
        std::fs::write(&path, "next_plan_id = 0\n").unwrap();
        assert!(SavedPlanner::read(&path).is_err());
        std::fs::write(&path, "next_plan_id = 3\n[[tasks]]\nrequester = \"\"\ntask_id = 1\nstate = \"SUCCEEDED\"\nplan_id = 2\nreceived_utime = 0\n").unwrap();
        assert!(SavedPlanner::read(&path).is_err());
        std::fs::write(&path, "garbage").unwrap();
        assert!(SavedPlanner::read(&path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
