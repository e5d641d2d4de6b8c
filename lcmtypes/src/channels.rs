//! The stack's LCM channels: the one place their names are written.
//!
//! `docs/channels.md` describes them for users; a test checks that it lists every channel
//! here.

/// Scene frames from the motion-capture system (here, `sim_bridge`): `grasp.mocap_scene_t`.
pub const MOCAP_SCENE: &str = "MOCAP_SCENE";
/// The robot's joint state from the executor: `grasp.robot_state_t`.
pub const ROBOT_STATE: &str = "ROBOT_STATE";
/// Task requests to the planner: `grasp.task_request_t`.
pub const TASK_REQUEST: &str = "TASK_REQUEST";
/// Plans from the planner to the executor: `grasp.plan_t`.
pub const PLAN: &str = "PLAN";
/// The lifecycle of task requests, from the planner: `grasp.task_status_t`.
pub const TASK_STATUS: &str = "TASK_STATUS";
/// The planner's status: `grasp.planner_status_t`.
pub const PLANNER_STATUS: &str = "PLANNER_STATUS";
/// The executor's status: `grasp.executor_status_t`.
pub const EXECUTOR_STATUS: &str = "EXECUTOR_STATUS";
/// Requests to halt the executor at once: `grasp.stop_request_t`.
pub const EXECUTOR_STOP: &str = "EXECUTOR_STOP";
/// Signed requests to clear the executor's latched stop or fault: `grasp.reset_request_t`.
pub const EXECUTOR_RESET: &str = "EXECUTOR_RESET";

/// One channel: its name, the LCM type it carries, who publishes it, and at what rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    /// The channel name.
    pub name: &'static str,
    /// The LCM type (`package.name`).
    pub type_name: &'static str,
    /// The publishing process.
    pub publisher: &'static str,
    /// The nominal rate, in words.
    pub rate: &'static str,
}

/// Every channel of the stack.
pub const ALL: &[Channel] = &[
    Channel {
        name: MOCAP_SCENE,
        type_name: "grasp.mocap_scene_t",
        publisher: "sim_bridge",
        rate: "100 Hz",
    },
    Channel {
        name: ROBOT_STATE,
        type_name: "grasp.robot_state_t",
        publisher: "executor",
        rate: "100 Hz",
    },
    Channel {
        name: TASK_REQUEST,
        type_name: "grasp.task_request_t",
        publisher: "demo scripts, users",
        rate: "on demand",
    },
    Channel {
        name: PLAN,
        type_name: "grasp.plan_t",
        publisher: "planner",
        rate: "one per task",
    },
    Channel {
        name: TASK_STATUS,
        type_name: "grasp.task_status_t",
        publisher: "planner",
        rate: "on change (at most 20 Hz), and 1 Hz while a task is not final",
    },
    Channel {
        name: PLANNER_STATUS,
        type_name: "grasp.planner_status_t",
        publisher: "planner",
        rate: "on change, and 1 Hz",
    },
    Channel {
        name: EXECUTOR_STATUS,
        type_name: "grasp.executor_status_t",
        publisher: "executor",
        rate: "on change, and 2 Hz",
    },
    Channel {
        name: EXECUTOR_STOP,
        type_name: "grasp.stop_request_t",
        publisher: "users, demo scripts",
        rate: "on demand",
    },
    Channel {
        name: EXECUTOR_RESET,
        type_name: "grasp.reset_request_t",
        publisher: "users, demo scripts",
        rate: "on demand",
    },
];

#[cfg(test)]
mod tests {
    #[test]
    fn every_channel_names_a_generated_type() {
        for c in super::ALL {
            assert!(
                crate::REGISTRY.by_name(c.type_name).is_some(),
                "{} carries unknown type {}",
                c.name,
                c.type_name
            );
        }
    }
}
