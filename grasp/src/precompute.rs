//! Grasp-set precomputation (paper section II-A to II-C): every combination of a sampled
//! surface point (N), a roll (R) and a preshape (M) is run through the grasping policy; the
//! contacts of each final grasp are scored for force closure, and the force-closure grasps are
//! kept in a [`GraspSet`].
//!
//! The candidates are evaluated in parallel (rayon) but collected in candidate order, so the
//! file is the same whatever the number of threads.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use robots::{ObjectModel, Robot};

use crate::force_closure::{force_closure_quality, max_distance_from, Contact, ForceClosureParams};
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
pub fn precompute(
    robot: &Robot,
    hand: &str,
    object: &ObjectModel,
    params: &PrecomputeParams,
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
    let done = AtomicUsize::new(0);
    let total = cands.len();
    let evaluated: Vec<Result<Option<Grasp>>> = cands
        .par_iter()
        .map(|g| {
            let r = grasp_policy::run(robot, hand, &q0, &object.shape, g, &params.policy_params);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            match r? {
                None => Ok(None),
                Some(res) => {
                    let subset = preshapes.iter().position(|&p| p == g.preshape).unwrap_or(0);
                    to_grasp(robot, hand, g, subset, &res, &fc).map(Some)
                }
            }
        })
        .collect();
    let mut placed = 0;
    let mut grasps = Vec::new();
    for e in evaluated {
        if let Some(g) = e? {
            placed += 1;
            if g.epsilon > 0.0 {
                grasps.push(g);
            }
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

fn to_grasp(
    robot: &Robot,
    hand: &str,
    params: &GraspParams,
    preshape_index: usize,
    res: &PolicyResult,
    fc: &ForceClosureParams,
) -> Result<Grasp> {
    let h = robot.hand(hand)?;
    // Touching patches of neighbouring sub-shapes repeat corners; a repeated contact adds no
    // wrench and makes the hull needlessly degenerate for Qhull.
    let mut contacts: Vec<Contact> = Vec::new();
    for c in &res.contacts {
        let k = Contact::new(c.contact.point2, c.contact.normal2);
        if !contacts
            .iter()
            .any(|o| (o.point - k.point).norm() < 1e-6 && (o.normal - k.normal).norm() < 1e-6)
        {
            contacts.push(k);
        }
    }
    // Qhull can still give up on nearly flat wrench sets; such a grasp is not force closure
    // (the rule for degenerate sets) rather than a failed run.
    let quality = match force_closure_quality(&contacts, fc) {
        Ok(q) => q,
        Err(Error::Hull(e)) => {
            tracing::debug!("wrench hull failed, grasp counted as not force closure: {e}");
            crate::force_closure::ForceClosureQuality {
                epsilon: 0.0,
                volume: 0.0,
                is_force_closure: false,
                rank: 0,
                hull_dim: 0,
                num_wrenches: contacts.len(),
            }
        }
        Err(e) => return Err(e),
    };
    let preshape = &h.preshapes[params.preshape];
    let dofs = hand_dofs(robot, hand)?;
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
        contacts: res
            .contacts
            .iter()
            .map(|c| GraspContact {
                point: c.contact.point2,
                normal: c.contact.normal2,
                link: robot.model.links[c.link].name.clone(),
            })
            .collect(),
        epsilon: quality.epsilon,
        volume: quality.volume,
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
