//! Grasp-set precomputation (paper section II-A to II-C): every combination of a sampled
//! surface point (N), a roll (R) and a preshape (M) is run through the grasping policy; the
//! contacts of each final grasp are scored for force closure, and the force-closure grasps are
//! kept in a [`GraspSet`].
//!
//! The candidates are evaluated in parallel (rayon) but collected in candidate order, so the
//! file is the same whatever the number of threads.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use robots::{ObjectModel, Robot};

use crate::force_closure::{
    contact_wrenches_into, distinct_contacts_into, epsilon_of_wrenches, exclusion_certificate,
    max_distance_from, ForceClosureParams, ForceClosureScratch, Wrench,
};
use crate::grasp_policy::{self, GraspParams, PolicyParams, PolicyResult};
use crate::grasp_set::{hash_bytes, Grasp, GraspContact, GraspSet, GraspSetHeader, SamplingParams};
use crate::{Error, Result};

/// Which policy turns a sampled direction into a grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CandidatePolicy {
    /// The paper's: palm at a target point P_t on the surface, approaching along the inward
    /// surface normal.
    SurfaceNormal,
    /// The policy of the paper's reference [1]: approach the object's centre of mass along a
    /// direction, with no target point (the directions are the same inward normals).
    CentreApproach,
}

/// Settings of a precomputation.
#[derive(Debug, Clone, PartialEq)]
pub struct PrecomputeParams {
    /// Ray-grid spacing, metres (OpenRAVE's default 2 cm).
    pub spacing: f64,
    /// Bounding-box growth before the grids are laid, metres.
    pub margin: f64,
    /// Number of roll bins R over [0, 2π).
    pub rolls: u32,
    /// Preshapes to use, by name; empty means all of the hand's.
    pub preshapes: Vec<String>,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Friction-cone edges.
    pub cone_edges: usize,
    /// Candidate policy.
    pub policy: CandidatePolicy,
    /// Back-off and closing steps of the grasping policy.
    pub policy_params: PolicyParams,
}

impl Default for PrecomputeParams {
    fn default() -> Self {
        PrecomputeParams {
            spacing: 0.02,
            margin: 0.01,
            rolls: 8,
            preshapes: Vec::new(),
            mu: crate::force_closure::DEFAULT_MU,
            cone_edges: crate::force_closure::DEFAULT_CONE_EDGES,
            policy: CandidatePolicy::SurfaceNormal,
            policy_params: PolicyParams::default(),
        }
    }
}

/// Counts and timing of a precomputation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecomputeReport {
    /// Surface points N.
    pub points: usize,
    /// Candidates N·R·M.
    pub candidates: usize,
    /// Candidates for which the policy found a collision-free hand pose.
    pub placed: usize,
    /// Force-closure grasps kept.
    pub force_closure: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Per-stage times and counts.
    pub stages: StageTimes,
}

/// Where a precomputation's time went. The stage times are thread seconds summed over the
/// worker threads (with T threads they add up to about T × the parallel part of the wall time;
/// on a loaded machine they include time a thread waited for a core).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Seconds of surface sampling, centre of mass and ρ before the candidates run (wall).
    pub setup: f64,
    /// Seconds in the grasping policy (placing the hand, closing the fingers).
    pub policy: f64,
    /// Seconds building contacts and wrenches and running the force-closure screen
    /// ([`crate::force_closure::exclusion_certificate`]).
    pub screen: f64,
    /// Seconds in the rank test and Qhull (ε, volume) for the sets the screen did not exclude
    /// (and in looking up repeated sets).
    pub hull: f64,
    /// Seconds turning force-closure results into grasps and collecting them.
    pub collect: f64,
    /// Contact sets the screen proved not force closure (no hull built).
    pub excluded: usize,
    /// Contact sets that went on to the rank test and the hull.
    pub hulls: usize,
    /// Contact sets not excluded whose wrenches were bit for bit those of an earlier set, so
    /// its ε and volume were reused instead of a new hull.
    pub reused_hulls: usize,
    /// With [`PrecomputeOptions::check_screen`]: excluded sets whose hull nevertheless gave
    /// ε > 0 (must be 0; the excluded set is still reported with ε = 0 as without the check).
    pub screen_disagreements: usize,
}

/// Diagnostics of a precomputation that do not change its result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PrecomputeOptions {
    /// Also build the hull of every set the screen excluded and count those with ε > 0 in
    /// [`StageTimes::screen_disagreements`] (slow: the hulls the screen exists to skip).
    pub check_screen: bool,
}

impl PrecomputeReport {
    /// Share of candidates that are force closure.
    pub fn force_closure_share(&self) -> f64 {
        if self.candidates == 0 {
            0.0
        } else {
            self.force_closure as f64 / self.candidates as f64
        }
    }
}

/// The object's centre of mass (uniform density) and ρ, its largest distance from it (over a
/// fine surface sample, 2 mm apart).
pub fn mass_centre_and_radius(object: &ObjectModel) -> Result<(Point3<f64>, f64)> {
    let c = object.shape.mass_properties(1.0).local_com;
    // The grids start 5 mm off the bounding box: rays from on the surface would hit at 0.
    let fine = object.sample_surface(0.002, 0.005)?;
    let points: Vec<Point3<f64>> = fine.iter().map(|s| s.point).collect();
    let rho = max_distance_from(&c, &points);
    if rho.is_nan() || rho <= 0.0 {
        return Err(Error::InvalidInput(format!(
            "object {} has no surface to sample",
            object.name
        )));
    }
    Ok((c, rho))
}

/// The hashes that identify the hand model (robot URDF and config) and the object model (its
/// URDF), for grasp-set headers and the cache.
pub fn model_hashes(robot_name: &str, object_name: &str) -> Result<([u8; 32], [u8; 32])> {
    let robot = robots::registry::find_model(robot_name)?;
    let object = robots::registry::find_model(object_name)?;
    let read = |p: &std::path::Path| {
        std::fs::read(p).map_err(|e| Error::InvalidInput(format!("{}: {e}", p.display())))
    };
    let mut hand_bytes = read(&robot.urdf)?;
    if let Some(cfg) = &robot.config {
        hand_bytes.extend(read(cfg)?);
    }
    Ok((hash_bytes(&hand_bytes), hash_bytes(&read(&object.urdf)?)))
}

/// The candidate grasps P = (P_t, P_d, P_r, P_p), surface point by surface point, then roll,
/// then preshape.
pub fn candidates(
    object: &ObjectModel,
    centre: &Point3<f64>,
    params: &PrecomputeParams,
    preshapes: &[usize],
) -> Result<(usize, Vec<GraspParams>)> {
    let points = object.sample_surface(params.spacing, params.margin)?;
    let mut out = Vec::with_capacity(points.len() * params.rolls as usize * preshapes.len());
    for p in &points {
        let approach: Vector3<f64> = -p.normal;
        let target = match params.policy {
            CandidatePolicy::SurfaceNormal => p.point,
            CandidatePolicy::CentreApproach => *centre,
        };
        for r in 0..params.rolls {
            let roll = r as f64 * std::f64::consts::TAU / params.rolls as f64;
            for &preshape in preshapes {
                out.push(GraspParams {
                    target,
                    approach,
                    roll,
                    preshape,
                });
            }
        }
    }
    Ok((points.len(), out))
}

/// Computes the force-closure grasp set of `hand` of `robot` on `object`. `progress(done,
/// total)` is called from worker threads as candidates finish.
///
/// # Errors
/// Unknown hand or preshape, `rolls == 0`, an object without surface, a failure of the policy
/// or invalid force-closure parameters (a Qhull failure on one grasp is not an error: that
/// grasp counts as not force closure).
pub fn precompute(
    robot: &Robot,
    hand: &str,
    object: &ObjectModel,
    params: &PrecomputeParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(GraspSet, PrecomputeReport)> {
    precompute_with_options(
        robot,
        hand,
        object,
        params,
        &PrecomputeOptions::default(),
        progress,
    )
}

/// [`precompute`] with diagnostics ([`PrecomputeOptions`]); the set is the same whatever the
/// options.
///
/// # Errors
/// As [`precompute`].
pub fn precompute_with_options(
    robot: &Robot,
    hand: &str,
    object: &ObjectModel,
    params: &PrecomputeParams,
    options: &PrecomputeOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(GraspSet, PrecomputeReport)> {
    let start = Instant::now();
    if params.rolls == 0 {
        return Err(Error::InvalidInput("rolls must be at least 1".into()));
    }
    let h = robot.hand(hand)?;
    let preshapes: Vec<usize> = if params.preshapes.is_empty() {
        (0..h.preshapes.len()).collect()
    } else {
        params
            .preshapes
            .iter()
            .map(|n| {
                h.preshapes
                    .iter()
                    .position(|p| &p.name == n)
                    .ok_or_else(|| {
                        Error::InvalidInput(format!(
                            "hand {hand} has no preshape {n:?} (it has: {})",
                            h.preshapes
                                .iter()
                                .map(|p| p.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })
            })
            .collect::<Result<_>>()?
    };
    let (centre, rho) = mass_centre_and_radius(object)?;
    let fc = ForceClosureParams::new(centre, rho)
        .with_mu(params.mu)
        .with_cone_edges(params.cone_edges);
    let (points, cands) = candidates(object, &centre, params, &preshapes)?;
    let q0 = robot.model.zero_config();
    let dofs = hand_dofs(robot, hand)?;
    let done = AtomicUsize::new(0);
    let total = cands.len();
    let timers = StageTimers::default();
    let setup = start.elapsed().as_secs_f64();
    let evaluated: Vec<Result<Option<Option<Grasp>>>> = cands
        .par_iter()
        .map_init(ForceClosureScratch::new, |scratch, g| {
            let t0 = Instant::now();
            let r = grasp_policy::run(robot, hand, &q0, &object.shape, g, &params.policy_params);
            timers.policy.add(t0);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            match r? {
                None => Ok(None),
                Some(res) => {
                    let (epsilon, volume) = score(&res, &fc, scratch, &timers, options)?;
                    if epsilon > 0.0 {
                        let t = Instant::now();
                        let subset = preshapes.iter().position(|&p| p == g.preshape).unwrap_or(0);
                        let grasp = to_grasp(robot, hand, g, subset, &dofs, &res, epsilon, volume)?;
                        timers.collect.add(t);
                        Ok(Some(Some(grasp)))
                    } else {
                        Ok(Some(None))
                    }
                }
            }
        })
        .collect();
    let mut placed = 0;
    let mut grasps = Vec::new();
    for e in evaluated {
        if let Some(g) = e? {
            placed += 1;
            grasps.extend(g);
        }
    }
    let (hand_hash, object_hash) = model_hashes(robot.name(), &object.name)?;
    let header = GraspSetHeader {
        hand_hash,
        object_hash,
        tool_version: crate::grasp_set::tool_version(),
        hand_name: format!("{}/{}", robot.name(), hand),
        object_name: object.name.clone(),
        sampling: SamplingParams {
            grid_spacing: params.spacing,
            num_rolls: params.rolls,
            preshape_names: preshapes
                .iter()
                .map(|&i| h.preshapes[i].name.clone())
                .collect(),
        },
        mu: params.mu,
        cone_edges: params.cone_edges as u32,
        center_of_mass: centre,
        torque_scale: rho,
        finger_joint_names: hand_dofs(robot, hand)?
            .iter()
            .map(|&d| robot.model.joints[robot.model.dofs[d]].name.clone())
            .collect(),
    };
    let report = PrecomputeReport {
        points,
        candidates: total,
        placed,
        force_closure: grasps.len(),
        seconds: start.elapsed().as_secs_f64(),
        stages: StageTimes {
            setup,
            policy: timers.policy.seconds(),
            screen: timers.screen.seconds(),
            hull: timers.hull.seconds(),
            collect: timers.collect.seconds(),
            excluded: timers.excluded.load(Ordering::Relaxed),
            hulls: timers.hulls.load(Ordering::Relaxed),
            reused_hulls: timers.reused.load(Ordering::Relaxed),
            screen_disagreements: timers.disagreements.load(Ordering::Relaxed),
        },
    };
    Ok((GraspSet { header, grasps }, report))
}

/// The configuration indices of a hand's actuated joints (spread and fingers; mimic joints
/// follow them), in model order: the joints that move links of the hand below its palm link
/// (the joint carrying the palm itself is the arm's wrist).
pub fn hand_dofs(robot: &Robot, hand: &str) -> Result<Vec<usize>> {
    let h = robot.hand(hand)?;
    Ok((0..robot.model.dof())
        .filter(|&d| {
            let child = robot.model.joints[robot.model.dofs[d]].child;
            child != h.palm_link && h.links.contains(&child)
        })
        .collect())
}

/// Nanoseconds accumulated by several threads.
#[derive(Default)]
struct Timer(AtomicU64);

impl Timer {
    fn add(&self, since: Instant) {
        self.0
            .fetch_add(since.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }
    fn seconds(&self) -> f64 {
        self.0.load(Ordering::Relaxed) as f64 * 1e-9
    }
}

/// The stage clocks and counters the worker threads share.
#[derive(Default)]
struct StageTimers {
    policy: Timer,
    screen: Timer,
    hull: Timer,
    collect: Timer,
    excluded: AtomicUsize,
    hulls: AtomicUsize,
    reused: AtomicUsize,
    disagreements: AtomicUsize,
    /// (ε, volume) by the exact bits of the wrenches.
    memo: Mutex<HashMap<Vec<u64>, (f64, f64)>>,
}

/// ε and hull volume of a policy result: the distinct contacts, their wrenches, the exclusion
/// screen, and the rank test and hull only for the sets the screen cannot exclude. The result
/// is bit for bit [`crate::force_closure::force_closure_quality`]'s on the distinct contacts:
/// an excluded set has ε = 0 (and is not kept) either way.
fn score(
    res: &PolicyResult,
    fc: &ForceClosureParams,
    scratch: &mut ForceClosureScratch,
    timers: &StageTimers,
    options: &PrecomputeOptions,
) -> Result<(f64, f64)> {
    let t = Instant::now();
    let mut contacts = std::mem::take(&mut scratch.contacts);
    let mut wrenches = std::mem::take(&mut scratch.wrenches);
    distinct_contacts_into(
        res.contacts
            .iter()
            .map(|c| (c.contact.point2, c.contact.normal2)),
        &mut contacts,
    );
    let built = contact_wrenches_into(&contacts, fc, &mut wrenches);
    let excluded = built.is_ok() && exclusion_certificate(&wrenches, scratch).is_some();
    timers.screen.add(t);
    let result = built.and_then(|()| {
        if excluded {
            timers.excluded.fetch_add(1, Ordering::Relaxed);
            if options.check_screen && hull_quality(&wrenches)?.0 > 0.0 {
                timers.disagreements.fetch_add(1, Ordering::Relaxed);
            }
            return Ok((0.0, 0.0));
        }
        let t = Instant::now();
        // Candidates that differ only in roll or preshape often end in the very same contacts
        // (up to 2.6× repeats in the shipped Barrett sets); Qhull is deterministic, so the
        // same wrench bits give the same ε and volume bits and one hull serves them all.
        let key: Vec<u64> = wrenches
            .iter()
            .flat_map(|w| w.iter().map(|x| x.to_bits()))
            .collect();
        let known = timers.memo.lock().ok().and_then(|m| m.get(&key).copied());
        let q = match known {
            Some(q) => {
                timers.reused.fetch_add(1, Ordering::Relaxed);
                Ok(q)
            }
            None => {
                timers.hulls.fetch_add(1, Ordering::Relaxed);
                let q = hull_quality(&wrenches);
                if let (Ok(q), Ok(mut m)) = (&q, timers.memo.lock()) {
                    m.insert(key, *q);
                }
                q
            }
        };
        timers.hull.add(t);
        q
    });
    scratch.contacts = contacts;
    scratch.wrenches = wrenches;
    result
}

/// (ε, volume) by the rank test and Qhull. Qhull can still give up on nearly flat wrench sets;
/// such a grasp is not force closure (the rule for degenerate sets) rather than a failed run.
fn hull_quality(wrenches: &[Wrench]) -> Result<(f64, f64)> {
    match epsilon_of_wrenches(wrenches) {
        Ok(q) => Ok((q.epsilon, q.volume)),
        Err(Error::Hull(e)) => {
            tracing::debug!("wrench hull failed, grasp counted as not force closure: {e}");
            Ok((0.0, 0.0))
        }
        Err(e) => Err(e),
    }
}

#[allow(clippy::too_many_arguments)] // one private call site; a struct would only rename them
fn to_grasp(
    robot: &Robot,
    hand: &str,
    params: &GraspParams,
    preshape_index: usize,
    dofs: &[usize],
    res: &PolicyResult,
    epsilon: f64,
    volume: f64,
) -> Result<Grasp> {
    let h = robot.hand(hand)?;
    let preshape = &h.preshapes[params.preshape];
    let mut preshape_q = robot.model.zero_config();
    h.apply_preshape(&robot.model, &mut preshape_q, &preshape.name)?;
    Ok(Grasp {
        target: params.target,
        approach: params.approach,
        roll: params.roll,
        preshape_index: preshape_index as u32,
        preshape_joints: dofs.iter().map(|&d| preshape_q[d]).collect(),
        hand_pose: res.palm,
        finger_joints: dofs.iter().map(|&d| res.q[d]).collect(),
        // All the policy's contacts, repeats included: the file format stores them so (ε is
        // computed from `Grasp::scored_contacts`, the distinct ones).
        contacts: res
            .contacts
            .iter()
            .map(|c| GraspContact {
                point: c.contact.point2,
                normal: c.contact.normal2,
                link: robot.model.links[c.link].name.clone(),
            })
            .collect(),
        epsilon,
        volume,
    })
}

/// The grasp set of `hand` on `object` from the cache directory, computed and stored there on
/// first use. The cache key holds the hand and object model hashes and a hash of `params`, so a
/// changed model or setting never returns a stale set.
pub fn cached(
    cache: &crate::grasp_set::GraspCache,
    robot: &Robot,
    hand: &str,
    object: &ObjectModel,
    params: &PrecomputeParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<GraspSet> {
    let (hand_hash, object_hash) = model_hashes(robot.name(), &object.name)?;
    let key = crate::grasp_set::GraspCacheKey {
        hand_name: format!("{}_{}", robot.name(), hand),
        hand_hash,
        object_name: object.name.clone(),
        object_hash,
        // Debug formatting of the parameters is canonical enough: same settings, same text.
        params_hash: hash_bytes(format!("{params:?}").as_bytes()),
    };
    cache.load_or_compute(&key, || {
        precompute(robot, hand, object, params, progress).map(|(set, _)| set)
    })
}
