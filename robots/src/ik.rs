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

/// The most chain joints [`dls`] handles on the stack; a longer chain takes the general
/// (allocating) path.
const MAX_FIXED_DOFS: usize = 12;

/// Damped-least-squares iterations from `q` (modified in place); returns the final errors.
fn dls(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    base: &Pose,
    q: &mut [f64],
    opts: &IkOptions,
) -> (f64, f64) {
    if chain.dofs.len() <= MAX_FIXED_DOFS {
        dls_fixed(model, chain, target, base, q, opts)
    } else {
        dls_dynamic(model, chain, target, base, q, opts)
    }
}

/// The tip pose (times `tool`) and the chain Jacobian, column `k` in `jac[k]` (rows: linear,
/// then angular), on the stack: [`Model::chain_jacobian_unchecked`]'s arithmetic, operation for
/// operation, so that the two give the same bits.
fn chain_jacobian_fixed(
    model: &Model,
    chain: &Chain,
    q: &[f64],
    base: &Pose,
    tool: &Pose,
    jac: &mut [[f64; 6]; MAX_FIXED_DOFS],
) -> Pose {
    let n = chain.dofs.len();
    for c in jac.iter_mut().take(n) {
        *c = [0.0; 6];
    }
    let mut pose = *base;
    for &ji in &chain.path {
        let j = &model.joints[ji];
        if j.kind == JointKind::Fixed {
            pose *= j.origin;
            continue;
        }
        pose = pose * j.origin * j.motion(j.position(q));
        let (dof, scale) = match (j.dof, j.mimic) {
            (Some(d), _) => (d, 1.0),
            (None, Some(m)) => (m.dof, m.multiplier),
            _ => continue,
        };
        let Some(col) = chain.dofs.iter().position(|&d| d == dof) else {
            continue;
        };
        let z = pose.rotation * j.axis.into_inner() * scale;
        let (lin, ang) = match j.kind {
            JointKind::Prismatic => (z, Vector3::zeros()),
            _ => (-z.cross(&pose.translation.vector), z),
        };
        for r in 0..3 {
            jac[col][r] += lin[r];
            jac[col][r + 3] += ang[r];
        }
    }
    let tip = pose * tool;
    let p = tip.translation.vector;
    for c in jac.iter_mut().take(n) {
        let w = Vector3::new(c[3], c[4], c[5]);
        let add = w.cross(&p);
        c[0] += add.x;
        c[1] += add.y;
        c[2] += add.z;
    }
    tip
}

/// J Jᵀ of the `n` columns of `jac`, summed as nalgebra's product of a 6 × n and an n × 6
/// matrix sums it, so that the result is the same to the bit: beyond 5 columns nalgebra hands
/// the product to `matrixmultiply`, whose kernel accumulates each entry with one fused
/// multiply-add per column in column order; up to 5 it accumulates unfused products, the first
/// product first.
fn jjt_fixed(jac: &[[f64; 6]; MAX_FIXED_DOFS], n: usize) -> Matrix6<f64> {
    #[cfg(target_arch = "x86_64")]
    if n > 5 && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has FMA, checked just above.
        return unsafe { jjt_with_fma(jac, n) };
    }
    jjt_sum(jac, n)
}

/// [`jjt_sum`] compiled with the FMA instruction: without it `mul_add` is a library call,
/// which made it a quarter of the IK's time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn jjt_with_fma(jac: &[[f64; 6]; MAX_FIXED_DOFS], n: usize) -> Matrix6<f64> {
    jjt_sum(jac, n)
}

/// The sums of [`jjt_fixed`].
#[inline(always)]
fn jjt_sum(jac: &[[f64; 6]; MAX_FIXED_DOFS], n: usize) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for r in 0..6 {
        for c in r..6 {
            let mut acc = 0.0;
            if n > 5 {
                for col in jac.iter().take(n) {
                    acc = col[r].mul_add(col[c], acc);
                }
            } else {
                for (k, col) in jac.iter().take(n).enumerate() {
                    acc = if k == 0 {
                        col[r] * col[c]
                    } else {
                        col[r] * col[c] + acc
                    };
                }
            }
            // The product is symmetric bit for bit: both orders multiply the same pairs.
            m[(r, c)] = acc;
            m[(c, r)] = acc;
        }
    }
    m
}

/// [`dls`] on stack-allocated matrices (no allocation per iteration), for chains of at most
/// [`MAX_FIXED_DOFS`] joints; the same steps as [`dls_dynamic`], bit for bit.
fn dls_fixed(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    base: &Pose,
    q: &mut [f64],
    opts: &IkOptions,
) -> (f64, f64) {
    let mut lin = FixedLinearisation {
        model,
        chain,
        base,
        tool: &opts.tool,
        jac: [[0.0; 6]; MAX_FIXED_DOFS],
        dq: [0.0; MAX_FIXED_DOFS],
    };
    dls_iterations(model, chain, target, q, opts, &mut lin);
    let tip = base * model.chain_pose_from_base(chain, q) * opts.tool;
    pose_error(&tip, target)
}

/// Damped-least-squares iterations on heap matrices, for chains of any length.
fn dls_dynamic(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    base: &Pose,
    q: &mut [f64],
    opts: &IkOptions,
) -> (f64, f64) {
    let mut lin = DynamicLinearisation {
        model,
        chain,
        base,
        tool: &opts.tool,
        jac: nalgebra::Matrix6xX::zeros(chain.dofs.len()),
        dq: nalgebra::DVector::zeros(chain.dofs.len()),
    };
    dls_iterations(model, chain, target, q, opts, &mut lin);
    let tip = base * model.chain_pose_from_base(chain, q) * opts.tool;
    pose_error(&tip, target)
}

/// How [`dls_iterations`] linearises the chain and takes a step: on the stack or on the heap.
trait Linearisation {
    /// The tip pose at `q`; keeps the Jacobian there for [`Linearisation::step`].
    fn tip(&mut self, q: &[f64]) -> Pose;
    /// dq = Jᵀ y with (J Jᵀ + damping·I) y = e; `None` when that system is not positive
    /// definite.
    fn step(&mut self, e: &Vector6<f64>, damping: f64) -> Option<&[f64]>;
}

/// The Jacobian and step on the stack ([`chain_jacobian_fixed`], [`jjt_fixed`]).
struct FixedLinearisation<'a> {
    model: &'a Model,
    chain: &'a Chain,
    base: &'a Pose,
    tool: &'a Pose,
    jac: [[f64; 6]; MAX_FIXED_DOFS],
    dq: [f64; MAX_FIXED_DOFS],
}

impl Linearisation for FixedLinearisation<'_> {
    fn tip(&mut self, q: &[f64]) -> Pose {
        chain_jacobian_fixed(
            self.model,
            self.chain,
            q,
            self.base,
            self.tool,
            &mut self.jac,
        )
    }

    fn step(&mut self, e: &Vector6<f64>, damping: f64) -> Option<&[f64]> {
        let n = self.chain.dofs.len();
        let jjt = jjt_fixed(&self.jac, n) + Matrix6::identity() * damping;
        let y = jjt.cholesky()?.solve(e);
        // dq = Jᵀ y, each entry summed over the rows in order, unfused (nalgebra's gemv).
        for (d, col) in self.dq.iter_mut().zip(&self.jac).take(n) {
            let mut acc = col[0] * y[0];
            for r in 1..6 {
                acc += col[r] * y[r];
            }
            *d = acc;
        }
        Some(&self.dq[..n])
    }
}

/// The Jacobian and step on nalgebra's heap matrices ([`Model::chain_jacobian_unchecked`]).
struct DynamicLinearisation<'a> {
    model: &'a Model,
    chain: &'a Chain,
    base: &'a Pose,
    tool: &'a Pose,
    jac: nalgebra::Matrix6xX<f64>,
    dq: nalgebra::DVector<f64>,
}

impl Linearisation for DynamicLinearisation<'_> {
    fn tip(&mut self, q: &[f64]) -> Pose {
        let (tip, jac) = self
            .model
            .chain_jacobian_unchecked(self.chain, q, self.base, self.tool);
        self.jac = jac;
        tip
    }

    fn step(&mut self, e: &Vector6<f64>, damping: f64) -> Option<&[f64]> {
        let jjt: Matrix6<f64> = &self.jac * self.jac.transpose() + Matrix6::identity() * damping;
        self.dq = self.jac.transpose() * jjt.cholesky()?.solve(e);
        Some(self.dq.as_slice())
    }
}

/// The damped-least-squares loop both [`dls_fixed`] and [`dls_dynamic`] run, with `lin`'s
/// Jacobian and step. Stops when the tolerances are met, after 15 iterations without progress,
/// when the step's system is not positive definite, or at the iteration limit; `q` holds the
/// last configuration.
fn dls_iterations(
    model: &Model,
    chain: &Chain,
    target: &Pose,
    q: &mut [f64],
    opts: &IkOptions,
    lin: &mut impl Linearisation,
) {
    let mut last = f64::INFINITY;
    let mut stall = 0;
    for _ in 0..opts.max_iterations {
        let tip = lin.tip(q);
        let ep = target.translation.vector - tip.translation.vector;
        let er = (target.rotation * tip.rotation.inverse()).scaled_axis();
        let err = (ep.norm(), er.norm());
        if err.0 <= opts.position_tolerance && err.1 <= opts.rotation_tolerance {
            return;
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
        let Some(dq) = lin.step(&e, lambda * lambda + 1e-12) else {
            break;
        };
        let maxstep = dq.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let f = if maxstep > 0.4 { 0.4 / maxstep } else { 1.0 };
        for (k, &d) in chain.dofs.iter().enumerate() {
            let l = model.joints[model.dofs[d]].limits;
            q[d] = (q[d] + f * dq[k]).clamp(l.lower, l.upper);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random targets reached from random starts: the stack-allocated steps give the heap
    /// ones' configurations to the bit, on chains longer than 5 joints (fused sums) and not
    /// (unfused), so that replacing them changed no plan.
    #[test]
    fn fixed_size_dls_gives_the_dynamic_one_s_bits() {
        let robot = crate::load_robot("hrp2").unwrap();
        let model = &robot.model;
        let home = robot.named_pose("home").unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let opts = IkOptions::default();
        let mut lengths = Vec::new();
        for name in ["right_arm", "right_arm_chest", "left_arm", "chest", "neck"] {
            let chain = robot.chain(name).unwrap();
            lengths.push(chain.dofs.len());
            let random = |rng: &mut ChaCha8Rng| {
                let mut q = home.clone();
                for &d in &chain.dofs {
                    let l = model.joints[model.dofs[d]].limits;
                    q[d] = rng.gen_range(l.lower.max(-3.0)..=l.upper.min(3.0));
                }
                q
            };
            let base = model.link_pose(&home, chain.base).unwrap();
            for _ in 0..20 {
                let target = base * model.chain_pose_from_base(chain, &random(&mut rng));
                let start = random(&mut rng);
                let (mut a, mut b) = (start.clone(), start);
                let ea = dls_fixed(model, chain, &target, &base, &mut a, &opts);
                let eb = dls_dynamic(model, chain, &target, &base, &mut b, &opts);
                let bits = |q: &[f64]| q.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "chain {name}");
                assert_eq!(
                    (ea.0.to_bits(), ea.1.to_bits()),
                    (eb.0.to_bits(), eb.1.to_bits())
                );
            }
        }
        assert!(lengths.iter().any(|&n| n > 5) && lengths.iter().any(|&n| n <= 5));
    }
}
