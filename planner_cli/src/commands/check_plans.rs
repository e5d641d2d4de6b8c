//! `planner check-plans`: every plan of a decoded log replayed and checked.

use std::path::Path;

use super::io_error_on;
use crate::messages;

/// The steps of a plan file (a PLAN message as JSON).
/// `planner check-plans`: see the subcommand's documentation.
pub fn check_plans(log: &Path, robot_name: &str, resolution: f64) -> crate::Result<()> {
    use lcmtypes::grasp::{MocapScene, Plan, RobotState};
    let robot = robots::load_robot(robot_name)?;
    let text = std::fs::read_to_string(log).map_err(io_error_on(log))?;
    let bad_line = |n: usize, what: String| {
        crate::Error::InvalidInput(format!("{}:{}: {what}", log.display(), n + 1))
    };
    let (mut scene, mut state): (Option<MocapScene>, Option<RobotState>) = (None, None);
    let (mut checked, mut failed) = (0, 0);
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let entry: serde_json::Value =
            serde_json::from_str(line).map_err(|e| bad_line(n, e.to_string()))?;
        // Entries that did not decode carry no "msg".
        let Some(msg) = entry.get("msg") else {
            continue;
        };
        match entry["channel"].as_str() {
            Some("MOCAP_SCENE") => scene = serde_json::from_value(msg.clone()).ok(),
            Some("ROBOT_STATE") => state = serde_json::from_value(msg.clone()).ok(),
            Some("PLAN") => {
                let plan: Plan =
                    serde_json::from_value(msg.clone()).map_err(|e| bad_line(n, e.to_string()))?;
                checked += 1;
                let (Some(sc), Some(st)) = (&scene, &state) else {
                    println!(
                        "plan {}: no scene or robot state before it in the log",
                        plan.plan_id
                    );
                    failed += 1;
                    continue;
                };
                let steps = messages::steps_of(&plan).map_err(|e| bad_line(n, e))?;
                let report = planner::plan_replay::replay_plan(
                    &robot,
                    &messages::scene_of(sc)?,
                    &steps,
                    &messages::configuration_of(&robot, st)?,
                    resolution,
                )?;
                if report.problems.is_empty() {
                    println!(
                        "plan {}: {} steps, {} configurations replayed: within the limits, \
                         collision-free, objects held as planned",
                        plan.plan_id,
                        steps.len(),
                        report.configurations
                    );
                } else {
                    failed += 1;
                    println!("plan {}: {}", plan.plan_id, report.problems.join("; "));
                }
            }
            _ => {}
        }
    }
    if checked == 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{}: no plan in the log",
            log.display()
        )));
    }
    if failed > 0 {
        return Err(crate::Error::InvalidInput(format!(
            "{failed} of {checked} plans failed the check"
        )));
    }
    Ok(())
}

pub fn plan_steps_of(path: &Path) -> crate::Result<Vec<plan::Step>> {
    let bad = |what: String| crate::Error::InvalidInput(format!("{}: {what}", path.display()));
    let text = std::fs::read_to_string(path).map_err(io_error_on(path))?;
    let plan: lcmtypes::grasp::Plan =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a plan: {e}")))?;
    messages::steps_of(&plan).map_err(bad)
}
