//! A plan: ordered steps, each a label and what the step does (a joint trajectory or a hand
//! action). Nothing here is checked; [`crate::check`] decides whether a plan may run.

/// A joint-space trajectory: positions of the named joints at times from the step's start,
/// linearly interpolated (the content of `grasp.joint_trajectory_t`). Joints not named keep
/// their values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// The joints it moves.
    pub joint_names: Vec<String>,
    /// Seconds from the step's start: the first 0, strictly increasing.
    pub times: Vec<f64>,
    /// `positions[i][j]`: joint `joint_names[j]` at `times[i]` (rad or m).
    pub positions: Vec<Vec<f64>>,
}

impl Trajectory {
    /// The time of the last point (0 for an empty trajectory).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Its number of points (its number of times).
    pub fn num_points(&self) -> usize {
        self.times.len()
    }

    /// True when it has no points.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty() && self.positions.is_empty()
    }

    /// The first point, if any.
    pub fn first(&self) -> Option<&[f64]> {
        self.positions.first().map(Vec::as_slice)
    }

    /// The last point, if any.
    pub fn last(&self) -> Option<&[f64]> {
        self.positions.last().map(Vec::as_slice)
    }
}

/// What a step does.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Move joints along the trajectory (it must have points).
    Move(Trajectory),
    /// Move the hand's fingers along the trajectory (possibly empty), then the hand is closed.
    CloseHand {
        /// The hand.
        hand: String,
        /// The finger motion.
        trajectory: Trajectory,
    },
    /// Move the hand's fingers along the trajectory (possibly empty), then the hand is open.
    OpenHand {
        /// The hand.
        hand: String,
        /// The finger motion.
        trajectory: Trajectory,
    },
    /// The hand now holds the object, which moves with it. Takes no time.
    Attach {
        /// The hand.
        hand: String,
        /// The object.
        object: String,
    },
    /// The hand lets go of the object ("" for whatever it holds). Takes no time.
    Detach {
        /// The hand.
        hand: String,
        /// The object.
        object: String,
    },
}

/// The kind of an [`Action`], without its data (for logs and for code that runs steps).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// [`Action::Move`].
    Move,
    /// [`Action::CloseHand`].
    CloseHand,
    /// [`Action::OpenHand`].
    OpenHand,
    /// [`Action::Attach`].
    Attach,
    /// [`Action::Detach`].
    Detach,
}

impl Kind {
    /// True for the kinds that move joints along a trajectory (move, close, open).
    pub fn is_motion(self) -> bool {
        matches!(self, Kind::Move | Kind::CloseHand | Kind::OpenHand)
    }
}

impl std::fmt::Display for Kind {
    /// "trajectory", "close hand", "open hand", "attach", "detach": the message's names of the
    /// kinds, and the labels the planner gives its hand steps.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Kind::Move => "trajectory",
            Kind::CloseHand => "close hand",
            Kind::OpenHand => "open hand",
            Kind::Attach => "attach",
            Kind::Detach => "detach",
        })
    }
}

impl Action {
    /// Its kind.
    pub fn kind(&self) -> Kind {
        match self {
            Action::Move(_) => Kind::Move,
            Action::CloseHand { .. } => Kind::CloseHand,
            Action::OpenHand { .. } => Kind::OpenHand,
            Action::Attach { .. } => Kind::Attach,
            Action::Detach { .. } => Kind::Detach,
        }
    }

    /// The trajectory of a move, close or open; `None` for attach and detach.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        match self {
            Action::Move(t)
            | Action::CloseHand { trajectory: t, .. }
            | Action::OpenHand { trajectory: t, .. } => Some(t),
            Action::Attach { .. } | Action::Detach { .. } => None,
        }
    }

    /// The trajectory, to change it (e.g. to retime it); `None` for attach and detach.
    pub fn trajectory_mut(&mut self) -> Option<&mut Trajectory> {
        match self {
            Action::Move(t)
            | Action::CloseHand { trajectory: t, .. }
            | Action::OpenHand { trajectory: t, .. } => Some(t),
            Action::Attach { .. } | Action::Detach { .. } => None,
        }
    }

    /// The hand it closes, opens, attaches to or detaches from; `None` for a move.
    pub fn hand(&self) -> Option<&str> {
        match self {
            Action::Move(_) => None,
            Action::CloseHand { hand, .. }
            | Action::OpenHand { hand, .. }
            | Action::Attach { hand, .. }
            | Action::Detach { hand, .. } => Some(hand),
        }
    }

    /// The object it attaches or detaches; `None` for the motions.
    pub fn object(&self) -> Option<&str> {
        match self {
            Action::Attach { object, .. } | Action::Detach { object, .. } => Some(object),
            Action::Move(_) | Action::CloseHand { .. } | Action::OpenHand { .. } => None,
        }
    }

    /// How long it takes (s): its trajectory's duration, 0 for attach and detach.
    pub fn duration(&self) -> f64 {
        self.trajectory().map_or(0.0, Trajectory::duration)
    }
}

/// One step of a plan: what it is for and what it does.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What it is for ("approach", "lift", "close hand", …), for refusals and logs.
    pub label: String,
    /// What it does.
    pub action: Action,
}

impl Step {
    /// A step from its label and action.
    pub fn new(label: impl Into<String>, action: Action) -> Step {
        Step {
            label: label.into(),
            action,
        }
    }

    /// A step labelled with its kind ("close hand", "attach", …), as the planner labels its
    /// hand steps.
    pub fn of_kind(action: Action) -> Step {
        Step {
            label: action.kind().to_string(),
            action,
        }
    }

    /// Its kind.
    pub fn kind(&self) -> Kind {
        self.action.kind()
    }

    /// How long it takes (s); see [`Action::duration`].
    pub fn duration(&self) -> f64 {
        self.action.duration()
    }

    /// How refusals name it, as step `index` of its plan.
    pub fn reference(&self, index: usize) -> StepRef {
        StepRef {
            index,
            label: self.label.clone(),
        }
    }
}

/// A step named in a refusal: its index in the plan and its label.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StepRef {
    /// Index in the plan, from 0.
    pub index: usize,
    /// The step's label ("" when it has none).
    pub label: String,
}

impl std::fmt::Display for StepRef {
    /// `step 2 (attach)`, or `step 2` without a label.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.label.is_empty() {
            write!(f, "step {}", self.index)
        } else {
            write!(f, "step {} ({})", self.index, self.label)
        }
    }
}

/// A plan for one task: steps run in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The planner's id for it.
    pub plan_id: i64,
    /// The task it serves.
    pub task_id: i64,
    /// The steps, in order.
    pub steps: Vec<Step>,
}

impl Plan {
    /// The total duration of its steps (s).
    pub fn duration(&self) -> f64 {
        self.steps.iter().map(Step::duration).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(times: &[f64]) -> Trajectory {
        Trajectory {
            joint_names: vec!["a".into()],
            times: times.to_vec(),
            positions: times.iter().map(|_| vec![0.0]).collect(),
        }
    }

    #[test]
    fn durations_add_up_and_hand_actions_take_no_time() {
        let p = Plan {
            plan_id: 1,
            task_id: 2,
            steps: vec![
                Step::new("reach", Action::Move(traj(&[0.0, 1.5]))),
                Step::of_kind(Action::CloseHand {
                    hand: "right".into(),
                    trajectory: traj(&[0.0, 0.5]),
                }),
                Step::of_kind(Action::Attach {
                    hand: "right".into(),
                    object: "cup".into(),
                }),
                Step::of_kind(Action::OpenHand {
                    hand: "right".into(),
                    trajectory: Trajectory::default(),
                }),
            ],
        };
        assert_eq!(p.duration(), 2.0);
        assert_eq!(p.steps[2].duration(), 0.0);
        assert_eq!(p.steps[3].duration(), 0.0);
        assert_eq!(p.steps[1].label, "close hand");
        assert_eq!(p.steps[2].action.object(), Some("cup"));
        assert_eq!(p.steps[0].action.hand(), None);
        assert!(p.steps[2].action.trajectory().is_none());
    }

    #[test]
    fn kinds_are_named_as_in_the_message() {
        let names: Vec<String> = [
            Kind::Move,
            Kind::CloseHand,
            Kind::OpenHand,
            Kind::Attach,
            Kind::Detach,
        ]
        .iter()
        .map(Kind::to_string)
        .collect();
        assert_eq!(
            names,
            ["trajectory", "close hand", "open hand", "attach", "detach"]
        );
        assert!(Kind::OpenHand.is_motion() && !Kind::Detach.is_motion());
    }

    #[test]
    fn step_refs_show_the_label_when_there_is_one() {
        let s = Step::new("lift", Action::Move(Trajectory::default()));
        assert_eq!(s.reference(3).to_string(), "step 3 (lift)");
        let s = Step::new("", Action::Move(Trajectory::default()));
        assert_eq!(s.reference(0).to_string(), "step 0");
    }
}
