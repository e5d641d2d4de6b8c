//! The safety envelope of a plan: the one continuous timed joint path the robot will follow,
//! and its checks as a whole.
//!
//! A plan's steps are checked one by one by [`crate::plan_check`]; that is not enough, because
//! the robot moves along *all* of them, one after the other, and a plan can hide a jump in the
//! seams (three hundred one-point steps each 0.0099 rad further on are each "within the start
//! tolerance"). So before a plan is accepted, [`Path::build`] joins its steps, from where the
//! robot is, into one path of knots (time, full configuration):
//! - each motion step's first point is *not* a knot: the robot goes on from where the path
//!   ends, so the path is continuous by construction. That first point must be within the start
//!   tolerance of the path's end (rule `start`, measured against where the robot really is,
//!   not where the plan claims the earlier steps left it);
//! - the step's other points are knots at the step's start time plus their times, the joints it
//!   does not name held;
//! - attach, detach and one-point steps add no knot and take no time.
//!
//! The path is then checked: every segment's speed within the joint's velocity limit (rule
//! `velocity`, the first segment of each step included), the acceleration at every knot within
//! the joint's acceleration limit (rule `acceleration`, see [`Path::build`]), with the robot at
//! rest before the first knot and after the last, and the whole path no longer than the maximum
//! plan duration (rule `duration`). Collisions along the path are checked against the scene by
//! [`crate::scene_check`], on the samples of [`Path::samples`].

use plan::Kind;

use crate::joint_space::JointSpace;
use crate::plan_check::{CheckedPlan, StepRef};

/// The settings of the envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeConfig {
    /// Largest distance, per joint, between a motion step's first point and where the path
    /// is when the step begins (rad or m).
    pub start_tolerance: f64,
    /// Allowed excess over a velocity or acceleration limit, relative (0.01: 1 %).
    pub relative_tolerance: f64,
    /// The longest plan accepted (s). Default 300.
    pub max_duration: f64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        EnvelopeConfig {
            start_tolerance: plan::Tolerances::EXECUTOR.start,
            relative_tolerance: plan::Tolerances::EXECUTOR.velocity,
            max_duration: 300.0,
        }
    }
}

/// Which rule of the envelope a plan breaks.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// A motion's first point is too far from where the robot is when it begins.
    Start {
        /// The joint.
        joint: String,
        /// The distance (rad or m).
        offset: f64,
        /// The start tolerance.
        tolerance: f64,
    },
    /// A joint faster than its velocity limit on a segment of the path.
    Velocity {
        /// The joint.
        joint: String,
        /// Its speed (rad/s or m/s).
        speed: f64,
        /// Its velocity limit.
        limit: f64,
    },
    /// A joint accelerating harder than its limit at a knot of the path.
    Acceleration {
        /// The joint.
        joint: String,
        /// |acceleration| (rad/s² or m/s²).
        acceleration: f64,
        /// Its acceleration limit.
        limit: f64,
    },
    /// Two links of the robot touch.
    SelfCollision {
        /// One link.
        a: String,
        /// The other.
        b: String,
    },
    /// A link reaches into a body of the scene.
    Collision {
        /// The link.
        link: String,
        /// The body.
        body: String,
        /// How deep (m).
        depth: f64,
    },
    /// An attach the scene does not allow.
    Attach {
        /// Why, in words ("'table' is a table, not a target object").
        why: String,
    },
}

impl Violation {
    /// The rule's name, the first word of the refusal.
    pub fn rule(&self) -> &'static str {
        match self {
            Violation::Start { .. } => "start",
            Violation::Velocity { .. } => "velocity",
            Violation::Acceleration { .. } => "acceleration",
            Violation::SelfCollision { .. } => "self-collision",
            Violation::Collision { .. } => "collision",
            Violation::Attach { .. } => "attach",
        }
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::Start {
                joint,
                offset,
                tolerance,
            } => write!(
                f,
                "{joint} starts {offset:.4} from where the robot is (tolerance {tolerance})"
            ),
            Violation::Velocity {
                joint,
                speed,
                limit,
            } => write!(f, "{joint} moves at {speed:.4}/s, limit {limit}"),
            Violation::Acceleration {
                joint,
                acceleration,
                limit,
            } => write!(
                f,
                "{joint} accelerates at {acceleration:.4}/s², limit {limit}"
            ),
            Violation::SelfCollision { a, b } => write!(f, "{a} / {b}"),
            Violation::Collision { link, body, depth } => {
                write!(f, "{link} / {body} ({:.1} mm deep)", depth * 1e3)
            }
            Violation::Attach { why } => write!(f, "{why}"),
        }
    }
}

/// Where on the path a rule is broken, and which. `Display`: `rule: step 3 (reach) at 1.234
/// s: detail`.
#[derive(Debug, Clone, PartialEq)]
pub struct PathProblem {
    /// The step.
    pub step: StepRef,
    /// The time on the path (s from the plan's start).
    pub time: f64,
    /// The rule broken.
    pub violation: Violation,
}

impl std::fmt::Display for PathProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} at {:.3} s: {}",
            self.violation.rule(),
            self.step,
            self.time,
            self.violation
        )
    }
}

/// Why a path cannot be built or is refused.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvelopeError {
    /// A rule broken at a point of the path.
    At(PathProblem),
    /// The plan lasts longer than the maximum (s).
    TooLong {
        /// Its duration.
        duration: f64,
        /// The maximum.
        limit: f64,
    },
}

impl std::fmt::Display for EnvelopeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EnvelopeError::At(p) => write!(f, "{p}"),
            EnvelopeError::TooLong { duration, limit } => {
                write!(f, "duration: the plan lasts {duration} s, limit {limit} s")
            }
        }
    }
}

/// The span of one step on the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    /// When it begins (s).
    pub start: f64,
    /// When it ends (s; equal to `start` for attach, detach and one-point steps).
    pub end: f64,
}

/// A plan as one continuous timed path of full configurations (see the module's
/// documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    times: Vec<f64>,
    positions: Vec<Vec<f64>>,
    /// The step each knot belongs to (the step whose motion reaches it; the first knot: 0).
    knot_steps: Vec<usize>,
    spans: Vec<Span>,
    labels: Vec<StepRef>,
}

impl Path {
    /// Joins `plan`'s steps from the configuration `q0` into one path and checks it (see the
    /// module's documentation). The acceleration at knot k, per joint, is
    /// [`plan::check::knot_acceleration`] of the segments around it (their second divided
    /// difference, the velocity change spread over 0.1 s at most: the robot's velocity changes
    /// within one tick at a knot, so long segments must not hide a reversal), with the robot at
    /// rest (v = 0, Δt = 0) before the first knot and after the last.
    ///
    /// # Errors
    ///
    /// The first rule broken, in this order: duration, then knot by knot start, velocity;
    /// then acceleration.
    pub fn build(
        plan: &CheckedPlan,
        q0: &[f64],
        space: &JointSpace,
        cfg: &EnvelopeConfig,
    ) -> Result<Path, EnvelopeError> {
        let duration = plan.duration();
        if duration.is_nan() || duration > cfg.max_duration {
            return Err(EnvelopeError::TooLong {
                duration,
                limit: cfg.max_duration,
            });
        }
        let limits = space.limits();
        let names = space.names();
        let too_much = |v: f64, limit: f64| v > limit * (1.0 + cfg.relative_tolerance) + 1e-9;
        let mut path = Path {
            times: vec![0.0],
            positions: vec![q0.to_vec()],
            knot_steps: vec![0],
            spans: Vec::with_capacity(plan.steps().len()),
            labels: Vec::with_capacity(plan.steps().len()),
        };
        let mut t = 0.0;
        for (i, s) in plan.steps().iter().enumerate() {
            let step = StepRef {
                index: i,
                label: s.label().to_string(),
            };
            let at = |time: f64, violation: Violation| {
                EnvelopeError::At(PathProblem {
                    step: step.clone(),
                    time,
                    violation,
                })
            };
            let start = t;
            if matches!(s.kind(), Kind::Move | Kind::CloseHand | Kind::OpenHand) {
                let points = s.positions();
                if let Some(first) = points.first() {
                    let end = path.end().to_vec();
                    for (c, &j) in s.joints().iter().enumerate() {
                        let offset = (first[c] - end[j]).abs();
                        if offset.is_nan() || offset > cfg.start_tolerance {
                            return Err(at(
                                start,
                                Violation::Start {
                                    joint: names[j].clone(),
                                    offset,
                                    tolerance: cfg.start_tolerance,
                                },
                            ));
                        }
                    }
                }
                for (k, p) in points.iter().enumerate().skip(1) {
                    let mut q = path.end().to_vec();
                    for (c, &j) in s.joints().iter().enumerate() {
                        q[j] = p[c];
                    }
                    let time = start + s.times()[k];
                    let dt = time - path.last_time();
                    for (j, (a, b)) in path.end().iter().zip(&q).enumerate() {
                        let speed = (b - a).abs() / dt;
                        if dt.is_nan() || dt <= 0.0 || too_much(speed, limits[j].velocity) {
                            return Err(at(
                                path.last_time(),
                                Violation::Velocity {
                                    joint: names[j].clone(),
                                    speed,
                                    limit: limits[j].velocity,
                                },
                            ));
                        }
                    }
                    path.times.push(time);
                    path.positions.push(q);
                    path.knot_steps.push(i);
                }
                t = path.last_time();
            }
            path.spans.push(Span { start, end: t });
            path.labels.push(step);
        }
        path.check_acceleration(space, cfg)?;
        Ok(path)
    }

    fn check_acceleration(
        &self,
        space: &JointSpace,
        cfg: &EnvelopeConfig,
    ) -> Result<(), EnvelopeError> {
        let n = self.times.len();
        let segment = |k: usize, j: usize| -> (f64, f64) {
            // (velocity, duration) of segment k (from knot k to k + 1); rest outside.
            if k + 1 >= n {
                return (0.0, 0.0);
            }
            let dt = self.times[k + 1] - self.times[k];
            ((self.positions[k + 1][j] - self.positions[k][j]) / dt, dt)
        };
        for k in 0..n {
            for (j, l) in space.limits().iter().enumerate() {
                let (v_after, dt_after) = segment(k, j);
                let (v_before, dt_before) = if k == 0 {
                    (0.0, 0.0)
                } else {
                    segment(k - 1, j)
                };
                let a =
                    plan::check::knot_acceleration(v_before, v_after, dt_before, dt_after).abs();
                if a > l.acceleration * (1.0 + cfg.relative_tolerance) + 1e-9 {
                    let step = self.knot_steps[(k + 1).min(n - 1)];
                    return Err(EnvelopeError::At(PathProblem {
                        step: self.labels[step].clone(),
                        time: self.times[k],
                        violation: Violation::Acceleration {
                            joint: space.names()[j].clone(),
                            acceleration: a,
                            limit: l.acceleration,
                        },
                    }));
                }
            }
        }
        Ok(())
    }

    /// The path's last configuration: where the plan leaves the robot.
    pub fn end(&self) -> &[f64] {
        self.positions.last().map_or(&[][..], Vec::as_slice)
    }

    fn last_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// How long the path takes (s).
    pub fn duration(&self) -> f64 {
        self.spans.last().map_or(0.0, |s| s.end)
    }

    /// Each step's span, in order.
    pub fn spans(&self) -> &[Span] {
        &self.spans
    }

    /// The step at `index`, for refusals.
    pub fn step_ref(&self, index: usize) -> StepRef {
        self.labels[index].clone()
    }

    /// The knots' times (s), increasing, the first 0.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The knots' configurations.
    pub fn positions(&self) -> &[Vec<f64>] {
        &self.positions
    }

    /// The configuration and velocity at time `t` (clamped to the path), by linear
    /// interpolation between the knots; the velocity is the slope of the segment holding `t`
    /// (0 before the first and after the last knot).
    pub fn at(&self, t: f64, q: &mut [f64], qd: &mut [f64]) {
        let n = self.times.len();
        qd.fill(0.0);
        if n == 0 {
            return;
        }
        if t.is_nan() || t <= 0.0 || n == 1 {
            q.copy_from_slice(&self.positions[0]);
            return;
        }
        if t >= self.times[n - 1] {
            q.copy_from_slice(&self.positions[n - 1]);
            return;
        }
        let k = self.times.partition_point(|&x| x <= t).saturating_sub(1);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let (a, b) = (&self.positions[k], &self.positions[k + 1]);
        let s = (t - t0) / (t1 - t0);
        for j in 0..q.len() {
            q[j] = a[j] + s * (b[j] - a[j]);
            qd[j] = (b[j] - a[j]) / (t1 - t0);
        }
    }

    /// The step under way at time `t`: the first whose span ends after `t`, else the last.
    pub fn step_at(&self, t: f64) -> usize {
        self.spans
            .iter()
            .position(|s| s.end > t)
            .unwrap_or(self.spans.len().saturating_sub(1))
    }

    /// Configurations along the path from time `from` on, at most `max_step` apart per joint
    /// (rad or m), each with its time and the step it belongs to; the knots are among them.
    /// At most `limit` of them, the first in time (a bounded re-check builds no more).
    pub fn samples(&self, from: f64, max_step: f64, limit: usize) -> Vec<(f64, usize, Vec<f64>)> {
        let mut out = Vec::new();
        if limit == 0 {
            return out;
        }
        let n = self.times.len();
        let max_step = if max_step > 0.0 {
            max_step
        } else {
            f64::INFINITY
        };
        let mut q = vec![0.0; self.positions.first().map_or(0, Vec::len)];
        let mut qd = q.clone();
        self.at(from, &mut q, &mut qd);
        out.push((from.max(0.0), self.step_at(from), q.clone()));
        for k in 0..n.saturating_sub(1) {
            let (t0, t1) = (self.times[k], self.times[k + 1]);
            if t1 <= from {
                continue;
            }
            let start = from.max(t0);
            let (a, b) = (&self.positions[k], &self.positions[k + 1]);
            let s0 = (start - t0) / (t1 - t0);
            let longest = a
                .iter()
                .zip(b)
                .map(|(x, y)| (y - x).abs() * (1.0 - s0))
                .fold(0.0, f64::max);
            let pieces = (longest / max_step).ceil().max(1.0) as usize;
            for p in 1..=pieces {
                if out.len() >= limit {
                    return out;
                }
                let s = s0 + (1.0 - s0) * p as f64 / pieces as f64;
                let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
                out.push((t0 + s * (t1 - t0), self.knot_steps[k + 1], q));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan_check::{self, CheckConfig};
    use crate::test_support::*;
    use plan::Plan;

    fn checked(p: &Plan) -> CheckedPlan {
        plan_check::prepare(p, &space(), &CheckConfig::default()).unwrap()
    }

    fn build(p: &Plan) -> Result<Path, EnvelopeError> {
        Path::build(&checked(p), &[0.0; 3], &space(), &EnvelopeConfig::default())
    }

    /// `a` from 0 to `to` in `duration` s on a trapezoid-like cosine profile of `n` points.
    fn smooth(to: f64, duration: f64, n: usize) -> plan::Trajectory {
        let times: Vec<f64> = (0..n)
            .map(|k| duration * k as f64 / (n - 1) as f64)
            .collect();
        let points: Vec<Vec<f64>> = times
            .iter()
            .map(|t| vec![to * (1.0 - (std::f64::consts::PI * t / duration).cos()) / 2.0])
            .collect();
        plan::Trajectory {
            joint_names: vec!["a".into()],
            times,
            positions: points,
        }
    }

    #[test]
    fn a_smooth_plan_makes_one_path() {
        let p = plan(
            1,
            vec![motion("m", smooth(0.5, 2.0, 41)), attach("right", "cup")],
        );
        let path = build(&p).unwrap();
        assert_eq!(path.times().len(), 41);
        assert!((path.duration() - 2.0).abs() < 1e-12);
        assert_eq!(
            path.spans()[1],
            Span {
                start: 2.0,
                end: 2.0
            }
        );
        let (mut q, mut qd) = (vec![0.0; 3], vec![0.0; 3]);
        path.at(1.0, &mut q, &mut qd);
        assert!((q[0] - 0.25).abs() < 1e-3);
        let samples = path.samples(0.0, 0.01, usize::MAX);
        assert_eq!(path.samples(0.0, 0.01, 7).len(), 7);
        assert!(samples.len() >= 50);
        for w in samples.windows(2) {
            assert!((w[1].2[0] - w[0].2[0]).abs() <= 0.01 + 1e-12);
        }
    }

    #[test]
    fn one_point_steps_cannot_add_up_to_a_jump() {
        // Each step's one point is 0.0099 further on: each within the start tolerance of the
        // one before, which the step-by-step check accepts. On the path nothing moves, so the
        // second step already starts 0.0198 away.
        let steps = (1..=300)
            .map(|k| motion("p", traj(&["a"], &[0.0], &[&[0.0099 * k as f64 / 3.0]])))
            .collect();
        let r = build(&plan(1, steps)).unwrap_err();
        assert!(
            r.to_string()
                .starts_with("start: step 3 (p) at 0.000 s: a starts 0.0132"),
            "{r}"
        );
    }

    #[test]
    fn the_first_segment_of_a_step_counts() {
        // Offset 0.009 absorbed into a 1 ms first segment: 9 rad/s.
        let t = traj(&["a"], &[0.0, 0.001, 2.0], &[&[0.009], &[0.009], &[0.5]]);
        let r = build(&plan(1, vec![motion("m", t)])).unwrap_err();
        assert!(
            r.to_string()
                .starts_with("velocity: step 0 (m) at 0.000 s: a moves at 9"),
            "{r}"
        );
    }

    #[test]
    fn acceleration_is_checked_across_steps_and_at_rest() {
        // From rest to 0.5 rad/s at once: 0.5 / 0.1 = 5 rad/s² at the first knot, within the
        // toy limits (10), but a reversal across two steps is not.
        let go = traj(&["a"], &[0.0, 1.0], &[&[0.0], &[0.5]]);
        assert!(build(&plan(1, vec![motion("go", go.clone())])).is_ok());
        let fast = traj(&["a"], &[0.0, 0.1], &[&[0.0], &[0.09]]);
        let back = traj(&["a"], &[0.0, 0.1], &[&[0.09], &[0.0]]);
        let r = build(&plan(1, vec![motion("f", fast), motion("b", back)])).unwrap_err();
        assert!(
            r.to_string()
                .starts_with("acceleration: step 0 (f) at 0.000 s: a accelerates at 18"),
            "{r}"
        );
    }

    #[test]
    fn long_segments_do_not_hide_a_reversal() {
        // a at its full 1 rad/s for 0.5 s, then back at once: the velocity changes by 2 rad/s
        // within a tick. Spread over half the two segments (0.5 s) that would be 4 rad/s²,
        // within the limit (10); spread over the 0.1 s window at most, it is 20.
        let t = traj(&["a"], &[0.0, 0.5, 1.0], &[&[0.0], &[0.5], &[0.0]]);
        let r = build(&plan(1, vec![motion("m", t)])).unwrap_err();
        assert!(
            r.to_string()
                .starts_with("acceleration: step 0 (m) at 0.500 s: a accelerates at 20"),
            "{r}"
        );
    }

    #[test]
    fn an_endless_plan_is_refused() {
        let t = traj(&["a"], &[0.0, 1e9], &[&[0.0], &[0.5]]);
        let r = build(&plan(1, vec![motion("m", t)])).unwrap_err();
        assert_eq!(
            r.to_string(),
            "duration: the plan lasts 1000000000 s, limit 300 s"
        );
    }
}
