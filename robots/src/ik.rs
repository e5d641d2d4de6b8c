//! Inverse kinematics: damped least squares with joint limits and seeded random restarts for
//! any chain, and the closed-form Puma 560 solver for chains marked `solver = "puma560"`.

use nalgebra::{Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::kinematics::{Chain, ChainSolver};
use crate::model::{JointKind, Model};
use crate::puma_ik::{expand_within_limits, PumaDh};
use crate::Pose;

/// Which solutions to return.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum IkMode {
    /// The first solution found (the start configuration is tried first), for the numeric
    /// solver; the one nearest the start configuration for the closed-form solver.
    #[default]
    First,
    /// The solution nearest (Euclidean distance over the chain's joints) to this full
    /// configuration, among all solutions found.
    Nearest(Vec<f64>),
    /// Every distinct solution found, nearest to the start configuration first.
    All,
}

/// Options of an IK query. Every random choice is drawn from `seed`.
#[derive(Debug, Clone)]
pub struct IkOptions {
    /// Largest accepted position error (m).
    pub position_tolerance: f64,
    /// Largest accepted rotation error (rad).
    pub rotation_tolerance: f64,
    /// Iterations per start of the numeric solver.
    pub max_iterations: usize,
    /// Random restarts after the start configuration (numeric solver).
    pub restarts: usize,
    /// Damping factor λ of the damped least squares step.
    pub damping: f64,
    /// Seed of the random restarts.
    pub seed: u64,
    /// Frame in the chain's tip link whose pose is the target (e.g. the palm frame).
    pub tool: Pose,
    /// Which solutions to return.
    pub mode: IkMode,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            position_tolerance: 1e-4,
            rotation_tolerance: 1e-3,
            max_iterations: 150,
            restarts: 60,
            damping: 0.03,
            seed: 0,
            tool: Pose::identity(),
            mode: IkMode::First,
        }
    }
}

/// One IK solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Full configuration (joints outside the chain keep the start values).
    pub q: Vec<f64>,
    /// Position error of the solution (m).
    pub position_error: f64,
    /// Rotation error of the solution (rad).
    pub rotation_error: f64,
    /// Analytic branch index (closed-form solver only).
    pub branch: Option<usize>,
}

/// Position and rotation error between two poses.
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        (a.rotation * b.rotation.inverse()).angle(),
    )
}

fn check_pose(p: &Pose) -> Result<()> {
    let q = p.rotation.quaternion();
    if !(p.translation.vector.iter().all(|x| x.is_finite())
        && q.coords.iter().all(|x| x.is_finite()))
    {
        return Err(Error::Input("target pose has non-finite values".into()));
    }
    Ok(())
}

fn chain_distance(chain: &Chain, a: &[f64], b: &[f64]) -> f64 {
    chain
        .dofs
        .iter()
        .map(|&d| (a[d] - b[d]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Solves IK for `chain` so that its tip frame times `opts.tool` reaches `target` (root frame).
/// `start` is a full configuration: the first seed, and the values of joints outside the chain.
/// Returns at least one solution within the tolerances and joint limits, or
/// [`Error::Unreachable`] saying why none was found.
pub fn solve(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    start: &[f64],
    opts: &IkOptions,
) -> Result<Vec<IkSolution>> {
    model.check_config(start)?;
    check_pose(target)?;
    check_pose(&opts.tool)?;
    if let IkMode::Nearest(r) = &opts.mode {
        model.check_config(r)?;
    }
    if !(opts.position_tolerance > 0.0 && opts.rotation_tolerance > 0.0) {
        return Err(Error::Input("IK tolerances must be positive".into()));
    }
    let mut sols = match chain.solver {
        ChainSolver::Puma560 => solve_puma(model, chain, target, start, opts)?,
        ChainSolver::Numeric => solve_numeric(model, chain, target, start, opts)?,
    };
    let reference: &[f64] = match &opts.mode {
        IkMode::Nearest(r) => r,
        _ => start,
    };
    sols.sort_by(|a, b| {
        chain_distance(chain, &a.q, reference).total_cmp(&chain_distance(chain, &b.q, reference))
    });
    match opts.mode {
        IkMode::All => {}
        _ => sols.truncate(1),
    }
    Ok(sols)
}

fn solve_puma(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    start: &[f64],
    opts: &IkOptions,
) -> Result<Vec<IkSolution>> {
    let dh = PumaDh::from_chain(model, chain)?;
    let base = model.link_pose(start, chain.base)?;
    let tip_target = base.inverse() * target * opts.tool.inverse();
    let branches = dh.solve(&tip_target);
    if branches.is_empty() {
        return Err(Error::Unreachable {
            chain: chain.name.clone(),
            reason: "the wrist centre is out of the arm's reach (no analytic branch exists)".into(),
        });
    }
    let cands = expand_within_limits(model, &dh.dofs, &branches);
    if cands.is_empty() {
        return Err(Error::Unreachable {
            chain: chain.name.clone(),
            reason: format!(
                "all {} analytic branches violate joint limits",
                branches.len()
            ),
        });
    }
    let mut out = Vec::new();
    for (bi, s) in cands {
        let mut q = start.to_vec();
        for k in 0..6 {
            q[dh.dofs[k]] = s[k];
        }
        let got = base * model.chain_pose_from_base(chain, &q) * opts.tool;
        let (pe, re) = pose_error(&got, target);
        if pe <= opts.position_tolerance && re <= opts.rotation_tolerance {
            out.push(IkSolution {
                q,
                position_error: pe,
                rotation_error: re,
                branch: Some(bi),
            });
        }
    }
    if out.is_empty() {
        return Err(Error::Unreachable {
            chain: chain.name.clone(),
            reason: "no analytic branch within joint limits reaches the pose within tolerance"
                .into(),
        });
    }
    Ok(out)
}

/// Where the chain's first moving joint is (its origin does not move with it), and how far
/// from there the tool can ever be: the sum of the distances between consecutive joint frames,
/// plus the prismatic travel, plus the tool's offset (the triangle inequality). `None` for a
/// chain without moving joints.
fn reach_bound(
    model: &Model,
    chain: &Chain,
    start: &[f64],
    tool: &Pose,
) -> Result<Option<(Vector3<f64>, f64)>> {
    let Some(first) = chain
        .path
        .iter()
        .position(|&j| model.joints[j].kind != JointKind::Fixed)
    else {
        return Ok(None);
    };
    let j0 = &model.joints[chain.path[first]];
    let shoulder = (model.link_pose(start, j0.parent)? * j0.origin)
        .translation
        .vector;
    let mut reach = tool.translation.vector.norm();
    for (k, &j) in chain.path.iter().enumerate().skip(first) {
        let joint = &model.joints[j];
        if k > first {
            reach += joint.origin.translation.vector.norm();
        }
        if joint.kind == JointKind::Prismatic {
            reach += joint.limits.lower.abs().max(joint.limits.upper.abs());
        }
    }
    Ok(reach.is_finite().then_some((shoulder, reach)))
}

fn solve_numeric(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    start: &[f64],
    opts: &IkOptions,
) -> Result<Vec<IkSolution>> {
    // A target farther than the chain can ever reach fails at once, not after every restart.
    if let Some((shoulder, reach)) = reach_bound(model, chain, start, &opts.tool)? {
        let distance = (target.translation.vector - shoulder).norm();
        if distance > reach + opts.position_tolerance {
            return Err(Error::Unreachable {
                chain: chain.name.clone(),
                reason: format!(
                    "the target is {distance:.3} m from the chain's first joint, beyond its reach of {reach:.3} m"
                ),
            });
        }
    }
    let base = model.link_pose(start, chain.base)?;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let limits: Vec<_> = chain
        .dofs
        .iter()
        .map(|&d| model.joints[model.dofs[d]].limits)
        .collect();
    let mut out: Vec<IkSolution> = Vec::new();
    let mut best = (f64::INFINITY, f64::INFINITY);
    let want_all = !matches!(opts.mode, IkMode::First);
    let mut q = start.to_vec();
    for attempt in 0..=opts.restarts {
        if attempt > 0 {
            for (k, &d) in chain.dofs.iter().enumerate() {
                let l = limits[k];
                let (lo, hi) = (
                    l.lower.max(-std::f64::consts::PI),
                    l.upper.min(std::f64::consts::PI),
                );
                q[d] = if hi > lo { rng.gen_range(lo..=hi) } else { lo };
            }
        } else {
            q.copy_from_slice(start);
            // Only the chain's joints move; clamp them into their limits.
            for (k, &d) in chain.dofs.iter().enumerate() {
                q[d] = q[d].clamp(limits[k].lower, limits[k].upper);
            }
        }
        let (pe, re) = dls(model, chain, target, &base, &mut q, opts);
        if pe <= opts.position_tolerance && re <= opts.rotation_tolerance {
            let dup = out
                .iter()
                .any(|s| chain.dofs.iter().all(|&d| (s.q[d] - q[d]).abs() < 1e-3));
            if !dup {
                out.push(IkSolution {
                    q: q.clone(),
                    position_error: pe,
                    rotation_error: re,
                    branch: None,
                });
            }
            if !want_all {
                break;
            }
        } else if pe + 0.1 * re < best.0 + 0.1 * best.1 {
            best = (pe, re);
        }
    }
    if out.is_empty() {
        return Err(Error::Unreachable {
            chain: chain.name.clone(),
            reason: format!(
                "damped least squares did not converge from {} starts (seed {}); closest: position error {:.4} m, rotation error {:.4} rad",
                opts.restarts + 1,
                opts.seed,
                best.0,
                best.1
            ),
        });
    }
    Ok(out)
}

/// Damped-least-squares iterations from `q` (modified in place); returns the final errors.
fn dls(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    base: &Pose,
    q: &mut [f64],
    opts: &IkOptions,
) -> (f64, f64) {
    let mut last = f64::INFINITY;
    let mut stall = 0;
    let mut err;
    for _ in 0..opts.max_iterations {
        let (tip, jac) = model.chain_jacobian_unchecked(chain, q, base, &opts.tool);
        let ep = target.translation.vector - tip.translation.vector;
        let er = (target.rotation * tip.rotation.inverse()).scaled_axis();
        err = (ep.norm(), er.norm());
        if err.0 <= opts.position_tolerance && err.1 <= opts.rotation_tolerance {
            return err;
        }
        let total = err.0 + 0.2 * err.1;
        if total > last * 0.999 {
            stall += 1;
            if stall > 15 {
                break;
            }
        } else {
            stall = 0;
        }
        last = last.min(total);
        // Limit the Cartesian step so that the linearisation stays valid.
        let scale = (0.15 / err.0.max(1e-12))
            .min(0.5 / err.1.max(1e-12))
            .min(1.0);
        let e = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z) * scale;
        let lambda = opts.damping * (10.0 * total).min(1.0);
        let jjt: Matrix6<f64> =
            &jac * jac.transpose() + Matrix6::identity() * (lambda * lambda + 1e-12);
        let Some(chol) = jjt.cholesky() else { break };
        let dq = jac.transpose() * chol.solve(&e);
        let maxstep = dq.amax();
        let f = if maxstep > 0.4 { 0.4 / maxstep } else { 1.0 };
        for (k, &d) in chain.dofs.iter().enumerate() {
            let l = model.joints[model.dofs[d]].limits;
            q[d] = (q[d] + f * dq[k]).clamp(l.lower, l.upper);
        }
    }
    let _ = err;
    let tip = base * model.chain_pose_from_base(chain, q) * opts.tool;
    pose_error(&tip, target)
}
