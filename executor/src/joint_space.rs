//! The robot as plans are checked against it: its actuated joints (names, position and
//! velocity limits, in the model's configuration order) and its hands' names.

use std::collections::HashMap;

use crate::error::{Error, Result};

/// Position and velocity limits of one actuated joint (the plan check's own type, so that the
/// joint space needs no conversion to be checked against).
pub use plan::JointLimits;

/// The actuated joints and hands of a robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpace {
    robot: String,
    names: Vec<String>,
    limits: Vec<JointLimits>,
    hands: Vec<String>,
    index: HashMap<String, usize>,
}

impl JointSpace {
    /// A joint space from its parts. Names must be unique and limits ordered
    /// (`lower <= upper`, `velocity >= 0`, `acceleration > 0`, none NaN).
    pub fn new(
        robot: &str,
        names: Vec<String>,
        limits: Vec<JointLimits>,
        hands: Vec<String>,
    ) -> Result<JointSpace> {
        if names.len() != limits.len() {
            return Err(Error::InvalidInput(format!(
                "{} joint names but {} limits",
                names.len(),
                limits.len()
            )));
        }
        let mut index = HashMap::new();
        for (i, (n, l)) in names.iter().zip(&limits).enumerate() {
            if index.insert(n.clone(), i).is_some() {
                return Err(Error::InvalidInput(format!("joint '{n}' named twice")));
            }
            if l.lower.is_nan()
                || l.upper.is_nan()
                || l.lower > l.upper
                || l.velocity.is_nan()
                || l.velocity < 0.0
                || l.acceleration.is_nan()
                || l.acceleration <= 0.0
            {
                return Err(Error::InvalidInput(format!(
                    "joint '{n}': bad limits [{}, {}], velocity {}, acceleration {}",
                    l.lower, l.upper, l.velocity, l.acceleration
                )));
            }
        }
        for (i, h) in hands.iter().enumerate() {
            if hands[..i].contains(h) {
                return Err(Error::InvalidInput(format!("hand '{h}' named twice")));
            }
        }
        Ok(JointSpace {
            robot: robot.to_string(),
            names,
            limits,
            hands,
            index,
        })
    }

    /// The joint space of a robot model: `model.dof_names()` with `model.dof_limits()` and
    /// `robot.dof_accelerations()`, and `robot.hands` in their order.
    pub fn from_robot(robot: &robots::Robot) -> Result<JointSpace> {
        let names = robot
            .model
            .dof_names()
            .into_iter()
            .map(str::to_string)
            .collect();
        let limits = robot
            .model
            .dof_limits()
            .into_iter()
            .zip(robot.dof_accelerations())
            .map(|(l, acceleration)| JointLimits {
                lower: l.lower,
                upper: l.upper,
                velocity: l.velocity,
                acceleration,
            })
            .collect();
        let hands = robot.hands.iter().map(|h| h.name.clone()).collect();
        JointSpace::new(robot.name(), names, limits, hands)
    }

    /// The robot model's name.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// The actuated joints' names, in configuration order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Their limits, in the same order.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// The index of an actuated joint by name.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// The hands' names.
    pub fn hands(&self) -> &[String] {
        &self.hands
    }

    /// The index of a hand by name.
    pub fn hand(&self, name: &str) -> Option<usize> {
        self.hands.iter().position(|h| h == name)
    }

    /// Checks a configuration: one finite value per joint, each within its limits (with
    /// `tolerance`).
    pub fn check_config(&self, q: &[f64], tolerance: f64) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::InvalidInput(format!(
                "{} joint values for the {} joints of {}",
                q.len(),
                self.dof(),
                self.robot
            )));
        }
        for ((v, n), l) in q.iter().zip(&self.names).zip(&self.limits) {
            if !v.is_finite() || *v < l.lower - tolerance || *v > l.upper + tolerance {
                return Err(Error::InvalidInput(format!(
                    "joint {n} at {v} is outside its limits [{}, {}]",
                    l.lower, l.upper
                )));
            }
        }
        Ok(())
    }
}

/// The plan check finds a trajectory's joints among the actuated joints, by name.
impl plan::Joints for JointSpace {
    fn robot(&self) -> &str {
        &self.robot
    }

    fn joint(&self, name: &str) -> Option<(usize, JointLimits)> {
        let j = JointSpace::joint(self, name)?;
        self.limits.get(j).map(|&l| (j, l))
    }
}
