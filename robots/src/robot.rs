//! A robot: its URDF model with the TOML configuration (chains, hands, poses), collision model
//! and allowed-collision list.

use std::path::{Path, PathBuf};

use parry3d_f64::shape::SharedShape;

use crate::acl::AllowedCollisions;
use crate::collision::{CollisionModel, Environment};
use crate::config::{LimitsConfig, RobotConfig, DEFAULT_ACCELERATION};
use crate::error::{Error, Result};
use crate::hand::{Hand, LinkContact};
use crate::ik::{self, IkOptions, IkSolution};
use crate::kinematics::{Chain, ChainSolver};
use crate::model::Model;
use crate::Pose;

/// A robot model ready for kinematics and collision queries.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The kinematic model.
    pub model: Model,
    /// The configuration file contents.
    pub config: RobotConfig,
    /// Named chains.
    pub chains: Vec<Chain>,
    /// Hands.
    pub hands: Vec<Hand>,
    /// Link collision shapes.
    pub collision: CollisionModel,
    /// Allowed-collision list.
    pub acl: AllowedCollisions,
    /// Link pairs tested by self-collision checks.
    pub self_pairs: Vec<(usize, usize)>,
    /// Directory of the config file.
    pub dir: PathBuf,
    /// Acceleration limit of each degree of freedom, in configuration order, resolved from
    /// `config.limits` by [`Robot::assemble`] (so that a bad override fails at load).
    accelerations: Vec<f64>,
}

impl Robot {
    /// Loads a robot from its config file (which names the URDF and the allowed-collision list).
    /// A missing allowed-collision file is replaced by the adjacent pairs only (with a warning).
    ///
    /// # Errors
    ///
    /// Those of reading and parsing the config, the URDF and the allowed-collision list, and
    /// of [`Robot::assemble`].
    pub fn load(config_path: &Path) -> Result<Self> {
        let config = RobotConfig::load(config_path)?;
        let dir = config_path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let model = Model::from_urdf_file(dir.join(&config.urdf))?;
        let collision = CollisionModel::new(&model)?;
        let acl_path = dir.join(&config.acl);
        let acl = if acl_path.is_file() {
            AllowedCollisions::load(&acl_path)?
        } else {
            tracing::warn!(
                "no allowed-collision list at {}; using adjacent pairs only",
                acl_path.display()
            );
            AllowedCollisions::compute(&model, &collision, 0, 0, 0.0)?
        };
        Self::assemble(model, config, collision, acl, dir)
    }

    /// Builds a robot from parts (e.g. a model loaded from a string in tests).
    ///
    /// # Errors
    ///
    /// [`Error::Input`] for an unknown IK solver, a hand on an unknown chain, an acceleration
    /// override naming no actuated joint or an acceleration limit that is not a finite positive
    /// number; the errors of [`Chain::new`] and [`Hand::from_config`] (unknown links, joints).
    pub fn assemble(
        model: Model,
        config: RobotConfig,
        collision: CollisionModel,
        acl: AllowedCollisions,
        dir: PathBuf,
    ) -> Result<Self> {
        let mut chains = Vec::new();
        for (name, c) in &config.chains {
            let solver = match c.solver.as_deref() {
                None | Some("numeric") => ChainSolver::Numeric,
                Some("puma560") => ChainSolver::Puma560,
                Some(s) => {
                    return Err(Error::Input(format!(
                        "chain '{name}': unknown solver '{s}' (numeric, puma560)"
                    )))
                }
            };
            chains.push(Chain::new(&model, name, &c.base, &c.tip, solver)?);
        }
        let mut hands = Vec::new();
        for (name, h) in &config.hands {
            let hand = Hand::from_config(&model, name, h)?;
            if !config.chains.contains_key(&hand.chain) {
                return Err(Error::Input(format!(
                    "hand '{name}' names unknown chain '{}'",
                    hand.chain
                )));
            }
            hands.push(hand);
        }
        let self_pairs = acl.pairs_to_check(&model, &collision);
        let accelerations = resolve_accelerations(&model, &config.limits)?;
        Ok(Robot {
            model,
            config,
            chains,
            hands,
            collision,
            acl,
            self_pairs,
            dir,
            accelerations,
        })
    }

    /// The acceleration limit (largest |acceleration|, rad/s² or m/s²) of each degree of
    /// freedom, in configuration order (`model.dof_names()`): the `[limits.joints]` override
    /// of the joint, else `[limits] acceleration`, else [`crate::config::DEFAULT_ACCELERATION`].
    /// Every value is finite and positive ([`Robot::assemble`] refuses others).
    pub fn dof_accelerations(&self) -> Vec<f64> {
        self.accelerations.clone()
    }

    /// The robot name.
    pub fn name(&self) -> &str {
        &self.model.name
    }

    /// A chain by name.
    pub fn chain(&self, name: &str) -> Result<&Chain> {
        self.chains
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "chain",
                name: name.to_string(),
                model: self.model.name.clone(),
                known: Model::known(self.chains.iter().map(|c| c.name.as_str())),
            })
    }

    /// A hand by name.
    pub fn hand(&self, name: &str) -> Result<&Hand> {
        self.hands
            .iter()
            .find(|h| h.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "hand",
                name: name.to_string(),
                model: self.model.name.clone(),
                known: Model::known(self.hands.iter().map(|h| h.name.as_str())),
            })
    }

    /// A named configuration from the config file (`"home"`, ...); `"zero"` is always defined.
    pub fn named_pose(&self, name: &str) -> Result<Vec<f64>> {
        if name == "zero" {
            return Ok(self.model.zero_config());
        }
        let p = self
            .config
            .poses
            .get(name)
            .ok_or_else(|| Error::UnknownName {
                kind: "pose",
                name: name.to_string(),
                model: self.model.name.clone(),
                known: Model::known(
                    std::iter::once("zero").chain(self.config.poses.keys().map(|s| s.as_str())),
                ),
            })?;
        self.model
            .config_from_pairs(p.iter().map(|(k, v)| (k.as_str(), *v)), None)
    }

    /// Link poses (root frame) for a configuration.
    pub fn fk(&self, q: &[f64]) -> Result<Vec<Pose>> {
        self.model.fk(q)
    }

    /// IK for a named chain (target = pose of the chain tip times `opts.tool`, root frame).
    pub fn ik(
        &self,
        chain: &str,
        target: &Pose,
        start: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>> {
        let c = self.chain(chain)?;
        ik::solve(&self.model, c, target, start, opts)
    }

    /// The palm frame of a hand in the frame of `chain`'s tip (the IK tool for palm targets)
    /// at configuration `q`. The palm link must be the tip or below it, with no joint of the
    /// chain in between.
    pub fn palm_tool(&self, hand: &Hand, chain: &str, q: &[f64]) -> Result<Pose> {
        let c = self.chain(chain)?;
        let below = self.model.path(c.tip, hand.palm_link).map_err(|_| {
            Error::Input(format!(
                "hand '{}' (palm link '{}') is not carried by chain '{chain}' (tip '{}')",
                hand.name, self.model.links[hand.palm_link].name, self.model.links[c.tip].name
            ))
        })?;
        if below.iter().any(|j| c.path.contains(j)) {
            return Err(Error::Input(format!(
                "chain '{chain}' moves joints below its tip"
            )));
        }
        let tip = self.model.link_pose(q, c.tip)?;
        let palm = self.model.link_pose(q, hand.palm_link)?;
        Ok(tip.inverse() * palm * hand.palm_frame)
    }

    /// World pose of a hand's palm frame.
    pub fn palm_pose(&self, hand: &str, q: &[f64]) -> Result<Pose> {
        let h = self.hand(hand)?;
        Ok(self.model.link_pose(q, h.palm_link)? * h.palm_frame)
    }

    /// IK that puts a hand's palm frame at `target` (root frame), using the hand's chain
    /// (from the config).
    pub fn ik_palm(
        &self,
        hand: &str,
        target: &Pose,
        start: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>> {
        let h = self.hand(hand)?;
        self.ik_palm_on(hand, &h.chain, target, start, opts)
    }

    /// IK that puts a hand's palm frame at `target` using another chain that carries the hand
    /// (e.g. HRP2's `right_arm_chest` to include the chest joints).
    pub fn ik_palm_on(
        &self,
        hand: &str,
        chain: &str,
        target: &Pose,
        start: &[f64],
        opts: &IkOptions,
    ) -> Result<Vec<IkSolution>> {
        let h = self.hand(hand)?;
        self.model.check_config(start)?;
        let mut o = opts.clone();
        o.tool = self.palm_tool(h, chain, start)? * opts.tool;
        self.ik(chain, target, start, &o)
    }

    /// Self-colliding link pairs (names) at `q`, skipping allowed pairs.
    pub fn self_collisions(&self, q: &[f64]) -> Result<Vec<(String, String)>> {
        let poses = self.model.fk(q)?;
        Ok(self
            .collision
            .colliding_pairs(&poses, &self.self_pairs)
            .into_iter()
            .map(|(a, b)| {
                (
                    self.model.links[a].name.clone(),
                    self.model.links[b].name.clone(),
                )
            })
            .collect())
    }

    /// True when `q` is in self-collision.
    pub fn in_self_collision(&self, q: &[f64]) -> Result<bool> {
        let poses = self.model.fk(q)?;
        let aabbs = self.collision.link_aabbs(&poses);
        Ok(self
            .self_pairs
            .iter()
            .any(|&(a, b)| self.collision.links_intersect(&poses, &aabbs, a, b)))
    }

    /// (link, body) pairs in collision between the robot at `q` and the environment; links in
    /// `skip_links` and bodies in `skip_bodies` are ignored.
    pub fn env_collisions(
        &self,
        q: &[f64],
        env: &Environment,
        skip_links: &[usize],
        skip_bodies: &[usize],
    ) -> Result<Vec<(usize, usize)>> {
        let poses = self.model.fk(q)?;
        Ok(self.env_collisions_at(&poses, env, skip_links, skip_bodies))
    }

    /// Like [`Robot::env_collisions`] for precomputed link poses (from [`Model::fk`]; links
    /// beyond the end of `poses` are skipped).
    pub fn env_collisions_at(
        &self,
        poses: &[Pose],
        env: &Environment,
        skip_links: &[usize],
        skip_bodies: &[usize],
    ) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (l, s) in self.collision.shapes.iter().enumerate() {
            let (Some(s), Some(pose)) = (s, poses.get(l)) else {
                continue;
            };
            if skip_links.contains(&l) {
                continue;
            }
            for b in env.intersecting(s, pose, skip_bodies) {
                out.push((l, b));
            }
        }
        out
    }

    /// True when the robot at `q` hits the environment or itself.
    pub fn in_collision(&self, q: &[f64], env: &Environment) -> Result<bool> {
        let poses = self.model.fk(q)?;
        let aabbs = self.collision.link_aabbs(&poses);
        if self
            .self_pairs
            .iter()
            .any(|&(a, b)| self.collision.links_intersect(&poses, &aabbs, a, b))
        {
            return Ok(true);
        }
        Ok(self
            .collision
            .shapes
            .iter()
            .enumerate()
            .any(|(l, s)| s.as_ref().is_some_and(|s| env.collides(s, &poses[l], &[]))))
    }

    /// Smallest distance between any robot link and any body: (link, body, distance).
    pub fn env_distance(
        &self,
        q: &[f64],
        env: &Environment,
    ) -> Result<Option<(usize, usize, f64)>> {
        let poses = self.model.fk(q)?;
        let mut best: Option<(usize, usize, f64)> = None;
        for (l, s) in self.collision.shapes.iter().enumerate() {
            let Some(s) = s else { continue };
            if let Some((b, d)) = env.distance(s, &poses[l], &[]) {
                if !matches!(best, Some((_, _, bd)) if d >= bd) {
                    best = Some((l, b, d));
                }
            }
        }
        Ok(best)
    }

    /// Contacts between a hand's links and an object at `object_pose` (within `prediction`).
    pub fn hand_contacts(
        &self,
        hand: &str,
        q: &[f64],
        object: &SharedShape,
        object_pose: &Pose,
        prediction: f64,
    ) -> Result<Vec<LinkContact>> {
        let h = self.hand(hand)?;
        let poses = self.model.fk(q)?;
        h.contacts(
            &self.collision.shapes,
            &poses,
            object,
            object_pose,
            prediction,
        )
    }

    /// Link poses with the hand detached from the arm: every link's FK pose at `q`, moved
    /// rigidly so that the hand's palm frame is at `palm` (world). Only the hand's links
    /// ([`Hand::links`]) are meaningful. This is how grasps are precomputed with a floating hand.
    pub fn floating_hand_poses(&self, hand: &str, q: &[f64], palm: &Pose) -> Result<Vec<Pose>> {
        let h = self.hand(hand)?;
        check_pose(palm)?;
        let mut poses = self.model.fk(q)?;
        let t = palm * (poses[h.palm_link] * h.palm_frame).inverse();
        for p in poses.iter_mut() {
            *p = t * *p;
        }
        Ok(poses)
    }

    /// Contacts between a floating hand (palm frame at `palm`) and an object.
    pub fn floating_hand_contacts(
        &self,
        hand: &str,
        q: &[f64],
        palm: &Pose,
        object: &SharedShape,
        object_pose: &Pose,
        prediction: f64,
    ) -> Result<Vec<LinkContact>> {
        let h = self.hand(hand)?;
        let poses = self.floating_hand_poses(hand, q, palm)?;
        h.contacts(
            &self.collision.shapes,
            &poses,
            object,
            object_pose,
            prediction,
        )
    }

    /// Environment bodies (not in `skip_bodies`) hit by the hand's links, the hand attached to
    /// the arm at `q` (`palm = None`) or floating with its palm frame at `palm`: the paper's
    /// "the hand must not hit anything but the object" test. Returns (link, body) pairs.
    pub fn hand_env_collisions(
        &self,
        hand: &str,
        q: &[f64],
        palm: Option<&Pose>,
        env: &Environment,
        skip_bodies: &[usize],
    ) -> Result<Vec<(usize, usize)>> {
        let h = self.hand(hand)?;
        let poses = match palm {
            Some(p) => self.floating_hand_poses(hand, q, p)?,
            None => self.model.fk(q)?,
        };
        let mut out = Vec::new();
        for &l in &h.links {
            if let Some(s) = &self.collision.shapes[l] {
                for b in env.intersecting(s, &poses[l], skip_bodies) {
                    out.push((l, b));
                }
            }
        }
        Ok(out)
    }

    /// Closes each finger of `hand` from `q` in steps of `step` (rad) until one of its links
    /// touches the object or the joint reaches its closing limit (contact bisected to 1e-4
    /// rad). Returns the closed configuration and the final contacts (within 1 mm).
    pub fn close_hand(
        &self,
        hand: &str,
        q: &[f64],
        object: &SharedShape,
        object_pose: &Pose,
        step: f64,
    ) -> Result<(Vec<f64>, Vec<LinkContact>)> {
        self.close_hand_impl(hand, q, None, object, object_pose, step)
    }

    /// [`Robot::close_hand`] for a floating hand whose palm frame is at `palm` (world).
    pub fn close_floating_hand(
        &self,
        hand: &str,
        q: &[f64],
        palm: &Pose,
        object: &SharedShape,
        object_pose: &Pose,
        step: f64,
    ) -> Result<(Vec<f64>, Vec<LinkContact>)> {
        check_pose(palm)?;
        self.close_hand_impl(hand, q, Some(palm), object, object_pose, step)
    }

    fn close_hand_impl(
        &self,
        hand: &str,
        q: &[f64],
        palm: Option<&Pose>,
        object: &SharedShape,
        object_pose: &Pose,
        step: f64,
    ) -> Result<(Vec<f64>, Vec<LinkContact>)> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::Input(format!(
                "close_hand: step must be positive, got {step}"
            )));
        }
        check_pose(object_pose)?;
        let h = self.hand(hand)?;
        self.model.check_config(q)?;
        let mut q = q.to_vec();
        let pose_at = |q: &[f64]| -> Result<Vec<Pose>> {
            match palm {
                Some(p) => self.floating_hand_poses(hand, q, p),
                None => self.model.fk(q),
            }
        };
        let touches = |poses: &[Pose], links: &[usize]| {
            links.iter().any(|&k| {
                self.collision.shapes[k].as_ref().is_some_and(|s| {
                    parry3d_f64::query::intersection_test(
                        &poses[k],
                        s.as_ref(),
                        object_pose,
                        object.as_ref(),
                    )
                    .unwrap_or(false)
                })
            })
        };
        for f in &h.fingers {
            let l = self.model.joints[self.model.dofs[f.dof]].limits;
            let end = if f.closing > 0.0 { l.upper } else { l.lower };
            loop {
                let prev = q[f.dof];
                let next = if f.closing > 0.0 {
                    (prev + step).min(end)
                } else {
                    (prev - step).max(end)
                };
                q[f.dof] = next;
                if touches(&pose_at(&q)?, &f.links) {
                    // Bisect between prev (free) and next (touching).
                    let (mut lo, mut hi) = (prev, next);
                    while (hi - lo).abs() > 1e-4 {
                        let mid = 0.5 * (lo + hi);
                        q[f.dof] = mid;
                        if touches(&pose_at(&q)?, &f.links) {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    q[f.dof] = lo;
                    break;
                }
                if next == end {
                    break;
                }
            }
        }
        let poses = pose_at(&q)?;
        let contacts = h.contacts(&self.collision.shapes, &poses, object, object_pose, 1e-3)?;
        Ok((q, contacts))
    }
}

fn check_pose(p: &Pose) -> Result<()> {
    if p.translation
        .vector
        .iter()
        .chain(p.rotation.coords.iter())
        .all(|x| x.is_finite())
    {
        Ok(())
    } else {
        Err(Error::Input("pose has non-finite values".into()))
    }
}

/// The acceleration limit of each degree of freedom of `model` from the `[limits]` table.
///
/// # Errors
///
/// [`Error::Input`] for an override naming no actuated joint (a mimic or fixed joint has no
/// acceleration of its own to limit) or a limit that is not a finite positive number.
fn resolve_accelerations(model: &Model, limits: &LimitsConfig) -> Result<Vec<f64>> {
    let names = model.dof_names();
    let default = limits.acceleration.unwrap_or(DEFAULT_ACCELERATION);
    // A zero limit would make every motion of the joint impossible to time, and the planner
    // would divide by it; an infinite one is "unlimited", which this file cannot mean.
    let valid = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(Error::Input(format!(
                "{what}: acceleration limit must be a finite positive number, got {v}"
            )))
        }
    };
    valid(
        &format!("robot '{}' [limits] acceleration", model.name),
        default,
    )?;
    let mut out = vec![default; names.len()];
    for (joint, &v) in &limits.joints {
        let Some(d) = names.iter().position(|n| n == joint) else {
            return Err(Error::Input(format!(
                "robot '{}' [limits.joints] names '{joint}', which is not an actuated joint (actuated joints: {})",
                model.name,
                Model::known(names.iter().copied())
            )));
        };
        out[d] = valid(
            &format!("robot '{}' [limits.joints] {joint}", model.name),
            v,
        )?;
    }
    Ok(out)
}
