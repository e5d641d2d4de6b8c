//! The one trajectory check: what the executor checks before it runs a plan and what the
//! planner's replay checks after planning one, with the tolerances as parameters.
//!
//! For one trajectory, [`check_trajectory`] checks, in this order, and stops at the first
//! problem:
//! 1. as many times as points;
//! 2. every joint named is a joint of the robot ([`Joints`]), none twice;
//! 3. one value per joint at every point;
//! 4. every time, then every position, finite;
//! 5. the first time within [`Tolerances::first_time`] of 0, the times strictly increasing;
//! 6. every position within the joint's limits, widened by [`Tolerances::position`];
//! 7. the speed of every joint between consecutive points at most its velocity limit ×
//!    (1 + [`Tolerances::velocity`]) + [`Tolerances::velocity_absolute`].
//!
//! [`check_motion`] adds, for a step, that a move has points (a hand's finger motion may have
//! none). [`StartCheck`] follows a plan's motions in order: each must start, joint by joint
//! within [`Tolerances::start`], where the robot is (its state, or where the earlier motions
//! leave it).
//!
//! The order is the order in which the executor has always reported problems, so that a plan
//! with several is refused for the same one as before.
//!
//! [`check_acceleration`] checks a trajectory's accelerations on their own (neither
//! [`check_trajectory`] nor [`check_motion`] calls it: a plan's accelerations at the joins of
//! its steps are the executor's to check across the whole plan). The finite-difference rule:
//! the velocity of segment k is v_k = (q_{k+1} − q_k) / Δt_k, the acceleration at point k is
//! a_k = 2 (v_k − v_{k−1}) / (Δt_{k−1} + Δt_k), with the robot at rest before the first point
//! and after the last (v_{−1} = v_n = 0, Δt_{−1} = Δt_n = 0).

use crate::error::{Error, Result};
use crate::plan::{Action, StepRef, Trajectory};

/// Position, velocity and acceleration limits of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest position (rad or m; `-inf` for a continuous joint).
    pub lower: f64,
    /// Highest position (rad or m; `+inf` for a continuous joint).
    pub upper: f64,
    /// Largest speed (rad/s or m/s).
    pub velocity: f64,
    /// Largest |acceleration| (rad/s² or m/s²; `f64::INFINITY`: unlimited).
    pub acceleration: f64,
}

/// The joints a trajectory may move: how the check finds a joint by name.
pub trait Joints {
    /// The robot's name, for refusals ("not an actuated joint of hrp2").
    fn robot(&self) -> &str;

    /// The index of the joint named `name` in the robot's configuration, and its limits;
    /// `None` when the robot has no such joint.
    fn joint(&self, name: &str) -> Option<(usize, JointLimits)>;
}

/// The tolerances of the check. [`Tolerances::EXECUTOR`] and [`Tolerances::REPLAY`] are the
/// values of the executor and of the planner's replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Allowed excess over a joint's position limits (rad or m).
    pub position: f64,
    /// Allowed excess over a joint's velocity limit, relative (0.01: 1 % above).
    pub velocity: f64,
    /// Allowed excess over a joint's velocity limit on top of the relative one (rad/s or m/s),
    /// so that a speed computed on the limit is not refused for its rounding.
    pub velocity_absolute: f64,
    /// Largest distance of a trajectory's first time from 0 (s).
    pub first_time: f64,
    /// Largest distance, per joint, between a motion's first point and where the robot is, or
    /// where the earlier motions leave it (rad or m).
    pub start: f64,
}

impl Tolerances {
    /// The executor's: positions within 1e-6 of the limits, speeds up to 1 % (+1e-9) above
    /// them, the first time within 1e-9 of 0, starts within 0.01 (`executor serve
    /// --start-tolerance` changes this one).
    pub const EXECUTOR: Tolerances = Tolerances {
        position: 1e-6,
        velocity: 0.01,
        velocity_absolute: 1e-9,
        first_time: 1e-9,
        start: 0.01,
    };

    /// The planner's replay (`planner check-plans`): what the planner plans must hold
    /// exactly, up to rounding: positions within 1e-9 of the limits, speeds up to a relative
    /// 1e-9 above them, the first time exactly 0, starts within 1e-6.
    pub const REPLAY: Tolerances = Tolerances {
        position: 1e-9,
        velocity: 1e-9,
        velocity_absolute: 0.0,
        first_time: 0.0,
        start: 1e-6,
    };

    /// Checks that every tolerance is finite and not negative.
    ///
    /// # Errors
    ///
    /// [`Error::Tolerance`] for the first that is not, in the order start, velocity,
    /// position, absolute velocity, first time.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in [
            ("start tolerance", self.start),
            ("velocity tolerance", self.velocity),
            ("position tolerance", self.position),
            ("absolute velocity tolerance", self.velocity_absolute),
            ("first-time tolerance", self.first_time),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(Error::Tolerance { name, value });
            }
        }
        Ok(())
    }

    /// True when `v` lies within `limits`, widened by [`Tolerances::position`].
    pub fn within_limits(&self, v: f64, limits: &JointLimits) -> bool {
        !(v < limits.lower - self.position || v > limits.upper + self.position)
    }

    /// True when `speed` exceeds the velocity limit `limit` beyond the tolerances.
    pub fn too_fast(&self, speed: f64, limit: f64) -> bool {
        speed > limit * (1.0 + self.velocity) + self.velocity_absolute
    }

    /// True when `acceleration` (its magnitude) exceeds the acceleration limit `limit` beyond
    /// the relative tolerance [`Tolerances::velocity`], which accelerations share: both come
    /// from the same positions and times, with the same rounding. NaN is too much.
    pub fn too_accelerated(&self, acceleration: f64, limit: f64) -> bool {
        acceleration.is_nan() || acceleration.abs() > limit * (1.0 + self.velocity)
    }
}

/// Why a trajectory is refused. `Display` gives the reason the executor reports after the
/// step's name (`step 0 (reach): trajectory has no points`).
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectoryProblem {
    /// A move without points.
    NoPoints,
    /// The numbers of times and of points differ.
    PointCount {
        /// Number of times.
        times: usize,
        /// Number of points.
        points: usize,
    },
    /// A joint the robot does not have.
    UnknownJoint {
        /// The name given.
        joint: String,
        /// The robot ([`Joints::robot`]).
        robot: String,
    },
    /// A joint named twice.
    DuplicateJoint {
        /// The joint.
        joint: String,
    },
    /// A point with a number of values other than the number of joints.
    PointLength {
        /// The point's index.
        point: usize,
        /// Its number of values.
        values: usize,
        /// The number of joints named.
        joints: usize,
    },
    /// A NaN or infinite time or position.
    NotFinite {
        /// Which number ("the time of point 2", "joint r_elbow at point 1").
        what: String,
        /// Its value.
        value: f64,
    },
    /// The first time is not 0 (within [`Tolerances::first_time`]).
    FirstTimeNotZero {
        /// The first time (s).
        time: f64,
    },
    /// A time not after the one before it.
    TimesNotIncreasing {
        /// The point whose time it is.
        point: usize,
        /// Its time (s).
        time: f64,
        /// The time of the point before (s).
        previous: f64,
    },
    /// A position outside a joint's limits.
    OutOfLimits {
        /// The joint.
        joint: String,
        /// The point.
        point: usize,
        /// The position.
        value: f64,
        /// The joint's lower limit.
        lower: f64,
        /// The joint's upper limit.
        upper: f64,
    },
    /// A joint faster than its velocity limit between two consecutive points.
    TooFast {
        /// The joint.
        joint: String,
        /// The first of the two points.
        point: usize,
        /// The speed between them (rad/s or m/s).
        speed: f64,
        /// The joint's velocity limit.
        limit: f64,
    },
    /// A joint accelerating beyond its acceleration limit at a point (see
    /// [`check_acceleration`] for how the acceleration is computed).
    TooAccelerated {
        /// The joint.
        joint: String,
        /// The point.
        point: usize,
        /// The magnitude of the acceleration there (rad/s² or m/s²).
        acceleration: f64,
        /// The joint's acceleration limit.
        limit: f64,
    },
}

impl std::fmt::Display for TrajectoryProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use TrajectoryProblem::*;
        match self {
            NoPoints => write!(f, "trajectory has no points"),
            PointCount { times, points } => {
                write!(f, "trajectory has {times} times but {points} points")
            }
            UnknownJoint { joint, robot } => write!(
                f,
                "unknown joint '{joint}' (not an actuated joint of {robot})"
            ),
            DuplicateJoint { joint } => write!(f, "joint '{joint}' named twice in the trajectory"),
            PointLength {
                point,
                values,
                joints,
            } => write!(f, "point {point} has {values} values for {joints} joints"),
            NotFinite { what, value } => write!(f, "{what} is {value}, not a finite number"),
            FirstTimeNotZero { time } => write!(f, "trajectory starts at {time} s, not at 0"),
            TimesNotIncreasing {
                point,
                time,
                previous,
            } => write!(
                f,
                "times not strictly increasing: point {point} at {time} s after {previous} s"
            ),
            OutOfLimits {
                joint,
                point,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint {joint} at point {point} is {value:.4}, outside its limits [{lower:.4}, {upper:.4}]"
            ),
            TooFast {
                joint,
                point,
                speed,
                limit,
            } => write!(
                f,
                "joint {joint} moves at {speed:.4}/s between points {point} and {}, above its velocity limit {limit:.4}/s",
                point + 1
            ),
            TooAccelerated {
                joint,
                point,
                acceleration,
                limit,
            } => write!(
                f,
                "joint {joint} accelerates at {acceleration:.4}/s² at point {point}, above its acceleration limit {limit:.4}/s²"
            ),
        }
    }
}

/// Checks one trajectory (see the module's documentation for what and in which order); on
/// success the index ([`Joints::joint`]) of each joint it names, in its order.
///
/// # Errors
///
/// The first [`TrajectoryProblem`] found.
pub fn check_trajectory<J: Joints + ?Sized>(
    t: &Trajectory,
    joints: &J,
    tol: &Tolerances,
) -> std::result::Result<Vec<usize>, TrajectoryProblem> {
    if t.times.len() != t.positions.len() {
        return Err(TrajectoryProblem::PointCount {
            times: t.times.len(),
            points: t.positions.len(),
        });
    }
    let mut ids = Vec::with_capacity(t.joint_names.len());
    let mut limits = Vec::with_capacity(t.joint_names.len());
    for name in &t.joint_names {
        let Some((id, l)) = joints.joint(name) else {
            return Err(TrajectoryProblem::UnknownJoint {
                joint: name.clone(),
                robot: joints.robot().to_string(),
            });
        };
        if ids.contains(&id) {
            return Err(TrajectoryProblem::DuplicateJoint {
                joint: name.clone(),
            });
        }
        ids.push(id);
        limits.push(l);
    }
    for (k, row) in t.positions.iter().enumerate() {
        if row.len() != ids.len() {
            return Err(TrajectoryProblem::PointLength {
                point: k,
                values: row.len(),
                joints: ids.len(),
            });
        }
    }
    for (k, &time) in t.times.iter().enumerate() {
        if !time.is_finite() {
            return Err(TrajectoryProblem::NotFinite {
                what: format!("the time of point {k}"),
                value: time,
            });
        }
    }
    for (k, row) in t.positions.iter().enumerate() {
        for (name, &v) in t.joint_names.iter().zip(row) {
            if !v.is_finite() {
                return Err(TrajectoryProblem::NotFinite {
                    what: format!("joint {name} at point {k}"),
                    value: v,
                });
            }
        }
    }
    if let Some(&t0) = t.times.first() {
        if t0.abs() > tol.first_time {
            return Err(TrajectoryProblem::FirstTimeNotZero { time: t0 });
        }
    }
    for (k, w) in t.times.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(TrajectoryProblem::TimesNotIncreasing {
                point: k + 1,
                time: w[1],
                previous: w[0],
            });
        }
    }
    for (k, row) in t.positions.iter().enumerate() {
        for ((name, l), &v) in t.joint_names.iter().zip(&limits).zip(row) {
            if !tol.within_limits(v, l) {
                return Err(TrajectoryProblem::OutOfLimits {
                    joint: name.clone(),
                    point: k,
                    value: v,
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
    }
    for (k, (tw, pw)) in t.times.windows(2).zip(t.positions.windows(2)).enumerate() {
        let dt = tw[1] - tw[0];
        for (c, (name, l)) in t.joint_names.iter().zip(&limits).enumerate() {
            let speed = (pw[1][c] - pw[0][c]).abs() / dt;
            if tol.too_fast(speed, l.velocity) {
                return Err(TrajectoryProblem::TooFast {
                    joint: name.clone(),
                    point: k,
                    speed,
                    limit: l.velocity,
                });
            }
        }
    }
    Ok(ids)
}

/// The longest time a change of velocity at a point is spread over (s) by
/// [`knot_acceleration`]: the robot follows straight segments between points, so at a point
/// its velocity changes within one control tick; however long the segments around it, a change
/// of more than the acceleration limit × this window is refused.
pub const ACCELERATION_WINDOW: f64 = 0.1;

/// The acceleration at a point between a segment of velocity `v_before` lasting `dt_before`
/// and one of velocity `v_after` lasting `dt_after` (rest: velocity and duration 0): the second
/// divided difference 2 (v_after − v_before) / (dt_before + dt_after), the velocity change
/// spread over half the two segments' time but over [`ACCELERATION_WINDOW`] at most. Where the
/// two segments around a point average at most the window, it is the second divided
/// difference, which a trapezoidal profile keeps within its acceleration at any such sampling.
/// 0 when both durations are 0.
pub fn knot_acceleration(v_before: f64, v_after: f64, dt_before: f64, dt_after: f64) -> f64 {
    let span = (dt_before + dt_after) / 2.0;
    if span <= 0.0 {
        return 0.0;
    }
    (v_after - v_before) / span.min(ACCELERATION_WINDOW)
}

/// Checks the accelerations of a trajectory that passed [`check_trajectory`]: at every point k,
/// a_k = [`knot_acceleration`] of every joint (2 (v_k − v_{k−1}) / (Δt_{k−1} + Δt_k), the
/// velocity change spread over [`ACCELERATION_WINDOW`] at most), with v_k = (q_{k+1} − q_k) /
/// Δt_k and the robot at rest before the first point and after the last (so a motion must
/// start and end at rest), is within the joint's acceleration limit × (1 +
/// [`Tolerances::velocity`]). `joints[c]` is the index in `limits` of the trajectory's joint
/// `c` (as [`check_trajectory`] gives them, with `limits` the robot's, in its configuration
/// order); a joint without an index or a limit there is not checked. A trajectory of fewer than
/// two points does not move.
///
/// # Errors
///
/// [`TrajectoryProblem::TooAccelerated`] for the first point, and at it the first joint in the
/// trajectory's order, beyond its limit.
pub fn check_acceleration(
    t: &Trajectory,
    joints: &[usize],
    limits: &[JointLimits],
    tol: &Tolerances,
) -> std::result::Result<(), TrajectoryProblem> {
    let n = t.times.len().min(t.positions.len());
    if n < 2 {
        return Ok(());
    }
    let dt: Vec<f64> = t.times[..n].windows(2).map(|w| w[1] - w[0]).collect();
    // The joints checked, with their limits and their segment velocities.
    let mut checked = Vec::new();
    for (c, name) in t.joint_names.iter().enumerate() {
        let Some(l) = joints.get(c).and_then(|&j| limits.get(j)) else {
            continue;
        };
        let Some(q) = t.positions[..n]
            .iter()
            .map(|row| row.get(c).copied())
            .collect::<Option<Vec<f64>>>()
        else {
            continue;
        };
        let v: Vec<f64> = q
            .windows(2)
            .zip(&dt)
            .map(|(w, &d)| (w[1] - w[0]) / d)
            .collect();
        checked.push((name, l, v));
    }
    for k in 0..n {
        let dt_before = if k > 0 { dt[k - 1] } else { 0.0 };
        let dt_after = if k + 1 < n { dt[k] } else { 0.0 };
        for (name, l, v) in &checked {
            let v_before = if k > 0 { v[k - 1] } else { 0.0 };
            let v_after = if k + 1 < n { v[k] } else { 0.0 };
            let a = knot_acceleration(v_before, v_after, dt_before, dt_after);
            if tol.too_accelerated(a, l.acceleration) {
                return Err(TrajectoryProblem::TooAccelerated {
                    joint: (*name).clone(),
                    point: k,
                    acceleration: a.abs(),
                    limit: l.acceleration,
                });
            }
        }
    }
    Ok(())
}

/// Checks the motion of a step: a move must have points, and its trajectory, or a hand's
/// finger trajectory (which may be empty: the hand is then closed or opened at once), must
/// pass [`check_trajectory`]. Attach and detach have no motion. On success the joints'
/// indices, as [`check_trajectory`] gives them (none for attach and detach).
///
/// # Errors
///
/// [`TrajectoryProblem::NoPoints`] for a move without points, else the first problem of
/// [`check_trajectory`].
pub fn check_motion<J: Joints + ?Sized>(
    action: &Action,
    joints: &J,
    tol: &Tolerances,
) -> std::result::Result<Vec<usize>, TrajectoryProblem> {
    match action {
        Action::Move(t) if t.times.is_empty() => Err(TrajectoryProblem::NoPoints),
        Action::Move(t)
        | Action::CloseHand { trajectory: t, .. }
        | Action::OpenHand { trajectory: t, .. } => check_trajectory(t, joints, tol),
        Action::Attach { .. } | Action::Detach { .. } => Ok(Vec::new()),
    }
}

/// Why a motion does not start where the robot is. `Display` gives the reason the executor
/// reports.
#[derive(Debug, Clone, PartialEq)]
pub enum StartProblem {
    /// The plan's first motion of a joint does not start where the robot is.
    Mismatch {
        /// The step.
        step: StepRef,
        /// The joint.
        joint: String,
        /// Its position at the step's first point.
        value: f64,
        /// Its position in the robot's state.
        current: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// A motion does not start where an earlier step leaves a joint.
    Discontinuity {
        /// The step.
        step: StepRef,
        /// The joint.
        joint: String,
        /// Its position at the step's first point.
        value: f64,
        /// The earlier step that moved it last.
        previous_step: StepRef,
        /// Where that step leaves it.
        previous: f64,
        /// The tolerance.
        tolerance: f64,
    },
}

impl std::fmt::Display for StartProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StartProblem::Mismatch {
                step,
                joint,
                value,
                current,
                tolerance,
            } => write!(
                f,
                "plan does not start at the current state: {step} starts joint {joint} at {value:.4}, the robot is at {current:.4} (tolerance {tolerance})"
            ),
            StartProblem::Discontinuity {
                step,
                joint,
                value,
                previous_step,
                previous,
                tolerance,
            } => write!(
                f,
                "{step} does not start where {previous_step} ends: joint {joint} at {value:.4}, left at {previous:.4} (tolerance {tolerance})"
            ),
        }
    }
}

/// The start-state and continuity check of a plan's motions, followed step by step: where
/// each joint is (the robot's state, then where the motions so far leave it) and which step
/// moved it last.
#[derive(Debug, Clone, PartialEq)]
pub struct StartCheck {
    q: Vec<f64>,
    moved_by: Vec<Option<StepRef>>,
    tolerance: f64,
}

impl StartCheck {
    /// Starts from the robot's configuration `q`, with the start tolerance `tolerance`
    /// ([`Tolerances::start`]).
    pub fn new(q: &[f64], tolerance: f64) -> StartCheck {
        StartCheck {
            q: q.to_vec(),
            moved_by: vec![None; q.len()],
            tolerance,
        }
    }

    /// Checks that the motion `t` of `step`, whose joints have the indices `joints` (from
    /// [`check_trajectory`]), starts where each of them is, then moves them to its last point.
    /// An empty trajectory moves nothing; indices outside the configuration are skipped.
    ///
    /// # Errors
    ///
    /// For the first joint (in the trajectory's order) farther than the tolerance:
    /// [`StartProblem::Mismatch`] if no earlier step moved it, else
    /// [`StartProblem::Discontinuity`] naming the step that moved it last. Nothing moves then.
    pub fn follow(
        &mut self,
        step: &StepRef,
        t: &Trajectory,
        joints: &[usize],
    ) -> std::result::Result<(), StartProblem> {
        let (Some(first), Some(last)) = (t.first(), t.last()) else {
            return Ok(());
        };
        for (c, (&j, name)) in joints.iter().zip(&t.joint_names).enumerate() {
            let (Some(&now), Some(&v)) = (self.q.get(j), first.get(c)) else {
                continue;
            };
            if (v - now).abs() > self.tolerance {
                let joint = name.clone();
                let tolerance = self.tolerance;
                return Err(match self.moved_by.get(j).cloned().flatten() {
                    None => StartProblem::Mismatch {
                        step: step.clone(),
                        joint,
                        value: v,
                        current: now,
                        tolerance,
                    },
                    Some(previous_step) => StartProblem::Discontinuity {
                        step: step.clone(),
                        joint,
                        value: v,
                        previous_step,
                        previous: now,
                        tolerance,
                    },
                });
            }
        }
        for (c, &j) in joints.iter().enumerate() {
            if let (Some(slot), Some(&v)) = (self.q.get_mut(j), last.get(c)) {
                *slot = v;
                if let Some(m) = self.moved_by.get_mut(j) {
                    *m = Some(step.clone());
                }
            }
        }
        Ok(())
    }

    /// Where the joints are now.
    pub fn positions(&self) -> &[f64] {
        &self.q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Step;

    /// Joints `a` ([-1, 1], 1 /s) and `b` ([-2, 2], 2 /s), at indices 0 and 1.
    struct Toy;

    impl Joints for Toy {
        fn robot(&self) -> &str {
            "toy"
        }

        fn joint(&self, name: &str) -> Option<(usize, JointLimits)> {
            match name {
                "a" => Some((
                    0,
                    JointLimits {
                        lower: -1.0,
                        upper: 1.0,
                        velocity: 1.0,
                        acceleration: 4.0,
                    },
                )),
                "b" => Some((
                    1,
                    JointLimits {
                        lower: -2.0,
                        upper: 2.0,
                        velocity: 2.0,
                        acceleration: 10.0,
                    },
                )),
                _ => None,
            }
        }
    }

    fn traj(joints: &[&str], times: &[f64], positions: &[&[f64]]) -> Trajectory {
        Trajectory {
            joint_names: joints.iter().map(|s| s.to_string()).collect(),
            times: times.to_vec(),
            positions: positions.iter().map(|p| p.to_vec()).collect(),
        }
    }

    fn check(
        t: &Trajectory,
        tol: &Tolerances,
    ) -> std::result::Result<Vec<usize>, TrajectoryProblem> {
        check_trajectory(t, &Toy, tol)
    }

    const EX: Tolerances = Tolerances::EXECUTOR;
    const RE: Tolerances = Tolerances::REPLAY;

    #[test]
    fn a_sound_trajectory_gives_its_joint_indices() {
        let t = traj(&["b", "a"], &[0.0, 1.0], &[&[0.0, 0.0], &[1.5, -0.5]]);
        assert_eq!(check(&t, &EX), Ok(vec![1, 0]));
        assert_eq!(check(&t, &RE), Ok(vec![1, 0]));
        // A wait: no joints, two points.
        assert_eq!(check(&traj(&[], &[0.0, 1.0], &[&[], &[]]), &EX), Ok(vec![]));
    }

    #[test]
    fn a_step_too_fast_is_refused_with_its_speed() {
        // b: 1.0 in 0.5 s is 2 /s, on its limit; 1.0099 is 2.0198 /s, 0.99 % above: the
        // executor lets it pass, the replay does not; 1.02 (2.04 /s, 2 % above) fails both.
        let at = |d: f64| traj(&["b"], &[0.0, 0.5], &[&[0.0], &[d]]);
        assert!(check(&at(1.0), &EX).is_ok() && check(&at(1.0), &RE).is_ok());
        assert!(check(&at(1.0099), &EX).is_ok());
        assert!(check(&at(1.0099), &RE).is_err());
        let r = check(&at(-1.02), &EX).unwrap_err();
        assert!(
            matches!(r, TrajectoryProblem::TooFast { ref joint, point: 0, speed, limit } if joint == "b" && (speed - 2.04).abs() < 1e-12 && limit == 2.0),
            "{r}"
        );
        assert_eq!(
            r.to_string(),
            "joint b moves at 2.0400/s between points 0 and 1, above its velocity limit 2.0000/s"
        );
        // The second segment of three points: a moves 0.5 in 0.25 s (2 /s, limit 1).
        let t = traj(&["a"], &[0.0, 1.0, 1.25], &[&[0.0], &[0.5], &[1.0]]);
        assert!(matches!(
            check(&t, &EX),
            Err(TrajectoryProblem::TooFast { point: 1, .. })
        ));
    }

    #[test]
    fn a_limit_exceeded_names_the_joint_and_the_point() {
        let t = traj(&["b"], &[0.0, 2.0, 4.0], &[&[0.0], &[2.0], &[2.5]]);
        let r = check(&t, &EX).unwrap_err();
        assert_eq!(
            r,
            TrajectoryProblem::OutOfLimits {
                joint: "b".into(),
                point: 2,
                value: 2.5,
                lower: -2.0,
                upper: 2.0
            }
        );
        assert_eq!(
            r.to_string(),
            "joint b at point 2 is 2.5000, outside its limits [-2.0000, 2.0000]"
        );
        // 5e-7 over: within the executor's 1e-6, not within the replay's 1e-9.
        let over = traj(&["b"], &[0.0, 1.0], &[&[0.0], &[2.0 + 5e-7]]);
        assert!(check(&over, &EX).is_ok());
        assert!(matches!(
            check(&over, &RE),
            Err(TrajectoryProblem::OutOfLimits { point: 1, .. })
        ));
        // Limits are checked at every point before any speed.
        let both = traj(&["a"], &[0.0, 0.1, 1.0], &[&[0.0], &[0.9], &[1.5]]);
        assert!(matches!(
            check(&both, &EX),
            Err(TrajectoryProblem::OutOfLimits { point: 2, .. })
        ));
    }

    #[test]
    fn times_must_start_at_zero_and_increase_strictly() {
        let r = check(&traj(&["a"], &[0.5, 1.0], &[&[0.0], &[0.1]]), &EX).unwrap_err();
        assert_eq!(r, TrajectoryProblem::FirstTimeNotZero { time: 0.5 });
        assert_eq!(r.to_string(), "trajectory starts at 0.5 s, not at 0");
        // 1e-10: within the executor's 1e-9, not the replay's exact 0.
        let near = traj(&["a"], &[1e-10, 1.0], &[&[0.0], &[0.1]]);
        assert!(check(&near, &EX).is_ok());
        assert!(check(&near, &RE).is_err());
        let r = check(
            &traj(&["a"], &[0.0, 1.0, 1.0], &[&[0.0], &[0.1], &[0.2]]),
            &EX,
        )
        .unwrap_err();
        assert_eq!(
            r.to_string(),
            "times not strictly increasing: point 2 at 1 s after 1 s"
        );
        let r = check(
            &traj(&["a"], &[0.0, 1.0, 0.5], &[&[0.0], &[0.1], &[0.2]]),
            &EX,
        )
        .unwrap_err();
        assert_eq!(
            r,
            TrajectoryProblem::TimesNotIncreasing {
                point: 2,
                time: 0.5,
                previous: 1.0
            }
        );
    }

    #[test]
    fn shapes_names_and_numbers() {
        let r = check(&traj(&["a"], &[0.0, 1.0], &[&[0.0]]), &EX).unwrap_err();
        assert_eq!(r.to_string(), "trajectory has 2 times but 1 points");
        let r = check(&traj(&["a", "elbow"], &[0.0], &[&[0.0, 0.0]]), &EX).unwrap_err();
        assert_eq!(
            r.to_string(),
            "unknown joint 'elbow' (not an actuated joint of toy)"
        );
        let r = check(&traj(&["a", "a"], &[0.0], &[&[0.0, 0.0]]), &EX).unwrap_err();
        assert_eq!(r.to_string(), "joint 'a' named twice in the trajectory");
        let r = check(&traj(&["a", "b"], &[0.0], &[&[0.0]]), &EX).unwrap_err();
        assert_eq!(r.to_string(), "point 0 has 1 values for 2 joints");
        let r = check(&traj(&["a"], &[0.0, f64::NAN], &[&[0.0], &[0.1]]), &EX).unwrap_err();
        assert_eq!(
            r.to_string(),
            "the time of point 1 is NaN, not a finite number"
        );
        let r = check(
            &traj(
                &["a", "b"],
                &[0.0, 1.0],
                &[&[0.0, 0.0], &[0.1, f64::INFINITY]],
            ),
            &EX,
        )
        .unwrap_err();
        assert_eq!(
            r.to_string(),
            "joint b at point 1 is inf, not a finite number"
        );
    }

    #[test]
    fn a_move_needs_points_a_finger_motion_does_not() {
        let empty = Trajectory::default();
        assert_eq!(
            check_motion(&Action::Move(empty.clone()), &Toy, &EX),
            Err(TrajectoryProblem::NoPoints)
        );
        let close = Action::CloseHand {
            hand: "right".into(),
            trajectory: empty,
        };
        assert_eq!(check_motion(&close, &Toy, &EX), Ok(vec![]));
        let attach = Action::Attach {
            hand: "right".into(),
            object: "cup".into(),
        };
        assert_eq!(check_motion(&attach, &Toy, &EX), Ok(vec![]));
        let open = Action::OpenHand {
            hand: "right".into(),
            trajectory: traj(&["b"], &[0.0, 0.1], &[&[0.0], &[1.0]]),
        };
        assert!(matches!(
            check_motion(&open, &Toy, &EX),
            Err(TrajectoryProblem::TooFast { .. })
        ));
    }

    #[test]
    fn a_start_off_by_more_than_the_tolerance_is_refused() {
        let s = Step::new("reach", Action::Move(Trajectory::default())).reference(0);
        let t = traj(&["b", "a"], &[0.0, 1.0], &[&[0.0, 0.02], &[1.0, 0.5]]);
        // a is 0.02 from 0: beyond 0.01.
        let mut c = StartCheck::new(&[0.0, 0.0], EX.start);
        let r = c.follow(&s, &t, &[1, 0]).unwrap_err();
        assert_eq!(
            r,
            StartProblem::Mismatch {
                step: s.clone(),
                joint: "a".into(),
                value: 0.02,
                current: 0.0,
                tolerance: 0.01
            }
        );
        assert_eq!(
            r.to_string(),
            "plan does not start at the current state: step 0 (reach) starts joint a at 0.0200, the robot is at 0.0000 (tolerance 0.01)"
        );
        // Nothing moved.
        assert_eq!(c.positions(), &[0.0, 0.0]);
        // 0.009 off is within 0.01 but not within the replay's 1e-6.
        let t = traj(&["a"], &[0.0, 1.0], &[&[0.009], &[0.5]]);
        assert!(StartCheck::new(&[0.0, 0.0], EX.start)
            .follow(&s, &t, &[0])
            .is_ok());
        assert!(StartCheck::new(&[0.0, 0.0], RE.start)
            .follow(&s, &t, &[0])
            .is_err());
    }

    #[test]
    fn later_motions_start_where_the_earlier_ones_end() {
        let reach = Step::new("reach", Action::Move(Trajectory::default())).reference(0);
        let back = Step::new("back", Action::Move(Trajectory::default())).reference(3);
        let mut c = StartCheck::new(&[0.0, 0.0], EX.start);
        c.follow(&reach, &traj(&["a"], &[0.0, 1.0], &[&[0.0], &[0.5]]), &[0])
            .unwrap();
        assert_eq!(c.positions(), &[0.5, 0.0]);
        // An empty finger motion moves nothing.
        c.follow(&back, &Trajectory::default(), &[]).unwrap();
        let r = c
            .follow(&back, &traj(&["a"], &[0.0, 1.0], &[&[0.45], &[0.0]]), &[0])
            .unwrap_err();
        assert_eq!(
            r.to_string(),
            "step 3 (back) does not start where step 0 (reach) ends: joint a at 0.4500, left at 0.5000 (tolerance 0.01)"
        );
        // A joint no step has moved yet is compared with the robot's state.
        let r = c
            .follow(&back, &traj(&["b"], &[0.0, 1.0], &[&[0.3], &[0.0]]), &[1])
            .unwrap_err();
        assert!(matches!(r, StartProblem::Mismatch { current, .. } if current == 0.0));
    }

    /// Toy's limits in its configuration order (a: 4 /s², b: 10 /s²).
    fn toy_limits() -> Vec<JointLimits> {
        ["a", "b"].map(|n| Toy.joint(n).unwrap().1).to_vec()
    }

    /// The acceleration check alone (some of these trajectories are too fast as well).
    fn accel(t: &Trajectory, tol: &Tolerances) -> std::result::Result<(), TrajectoryProblem> {
        let ids: Vec<usize> = t
            .joint_names
            .iter()
            .map(|n| Toy.joint(n).unwrap().0)
            .collect();
        check_acceleration(t, &ids, &toy_limits(), tol)
    }

    #[test]
    fn a_trapezoid_sampled_anywhere_is_within_its_acceleration() {
        // a moves 0.6 at most 4 /s² and 0.8 /s: 0.2 s ramps (0.08 each), 0.55 s cruise.
        let s = |t: f64| {
            let (acc, t_ramp, total) = (4.0, 0.2, 0.95);
            if t <= t_ramp {
                0.5 * acc * t * t
            } else if t <= total - t_ramp {
                0.08 + 0.8 * (t - t_ramp)
            } else {
                0.6 - 0.5 * acc * (total - t) * (total - t)
            }
        };
        // Sampled unevenly, with the segments around each point averaging at most
        // ACCELERATION_WINDOW where the velocity changes.
        let times = [
            0.0, 0.013, 0.1, 0.21, 0.3, 0.5, 0.51, 0.74, 0.8, 0.9, 0.949, 0.95,
        ];
        let rows: Vec<Vec<f64>> = times.iter().map(|&t| vec![s(t)]).collect();
        let rows: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        let t = traj(&["a"], &times, &rows);
        assert_eq!(accel(&t, &RE), Ok(()));
        // The same positions twice as fast: four times the acceleration.
        let fast: Vec<f64> = times.iter().map(|t| t / 2.0).collect();
        let r = accel(&traj(&["a"], &fast, &rows), &RE).unwrap_err();
        assert!(
            matches!(r, TrajectoryProblem::TooAccelerated { ref joint, point: 0, acceleration, limit } if joint == "a" && (acceleration - 16.0).abs() < 1e-9 && limit == 4.0),
            "{r}"
        );
    }

    #[test]
    fn a_motion_starts_and_ends_at_rest() {
        // a jumps to 0.8 /s at once: 2 × 0.8 / 0.1 = 16 /s² at point 0 (and at point 1).
        let r = accel(&traj(&["a"], &[0.0, 0.1], &[&[0.0], &[0.08]]), &EX).unwrap_err();
        assert_eq!(
            r.to_string(),
            "joint a accelerates at 16.0000/s² at point 0, above its acceleration limit 4.0000/s²"
        );
        // On the limit: 2 × 0.2 / 0.1 = 4 /s².
        let on = |x: f64| traj(&["a"], &[0.0, 0.1], &[&[0.0], &[x]]);
        assert_eq!(accel(&on(0.02), &RE), Ok(()));
        // 1e-10 above passes the replay's relative 1e-9; 1e-8 above only the executor's 1 %.
        assert_eq!(accel(&on(0.02 * (1.0 + 1e-10)), &RE), Ok(()));
        assert!(accel(&on(0.02 * (1.0 + 1e-8)), &RE).is_err());
        assert_eq!(accel(&on(0.02 * (1.0 + 1e-8)), &EX), Ok(()));
        // One point, or none, does not move; nor does a wait without joints.
        assert_eq!(accel(&traj(&["a"], &[0.0], &[&[0.9]]), &RE), Ok(()));
        assert_eq!(accel(&Trajectory::default(), &RE), Ok(()));
        assert_eq!(accel(&traj(&[], &[0.0, 1.0], &[&[], &[]]), &RE), Ok(()));
    }

    #[test]
    fn the_first_point_then_the_first_joint_beyond_its_limit_is_reported() {
        // a turns at point 1 (5 /s² there, limit 4); b starts at 0.6 /s (12 /s² at point 0,
        // limit 10).
        let times = [0.0, 0.1, 0.2, 0.3];
        let t = traj(
            &["a", "b"],
            &times,
            &[&[0.0, 0.0], &[0.0, 0.06], &[0.05, 0.06], &[0.05, 0.06]],
        );
        let r = accel(&t, &RE).unwrap_err();
        assert!(
            matches!(r, TrajectoryProblem::TooAccelerated { ref joint, point: 0, acceleration, limit: 10.0 } if joint == "b" && (acceleration - 12.0).abs() < 1e-9),
            "{r}"
        );
        let t = traj(
            &["a", "b"],
            &times,
            &[&[0.0, 0.0], &[0.0, 0.0], &[0.05, 0.0], &[0.05, 0.0]],
        );
        let r = accel(&t, &RE).unwrap_err();
        assert!(
            matches!(r, TrajectoryProblem::TooAccelerated { ref joint, point: 1, acceleration, .. } if joint == "a" && (acceleration - 5.0).abs() < 1e-9),
            "{r}"
        );
        // Joints are found through their indices (here a gets b's limit, 10 /s²), and a joint
        // with no acceleration limit is never refused.
        assert_eq!(check_acceleration(&t, &[1, 0], &toy_limits(), &RE), Ok(()));
        let unlimited = [
            JointLimits {
                acceleration: f64::INFINITY,
                ..toy_limits()[0]
            },
            toy_limits()[1],
        ];
        assert_eq!(check_acceleration(&t, &[0, 1], &unlimited, &RE), Ok(()));
    }

    #[test]
    fn tolerances_must_be_finite_and_not_negative() {
        assert!(EX.validate().is_ok() && RE.validate().is_ok());
        let bad = Tolerances {
            start: f64::NAN,
            ..EX
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "start tolerance must be finite and not negative, got NaN"
        );
        let bad = Tolerances {
            velocity_absolute: -1.0,
            ..RE
        };
        assert!(bad.validate().is_err());
    }
}
