//! Forward kinematics of every link, geometric Jacobians and kinematic chains.

use nalgebra::{Matrix6xX, Vector3};

use crate::error::{Error, Result};
use crate::model::{JointKind, Model};
use crate::Pose;

/// Which IK solver a chain uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainSolver {
    /// Damped least squares with limits and seeded restarts (any chain).
    Numeric,
    /// Closed-form Puma 560 solver (eight branches); the chain must be a Puma-560-like arm.
    Puma560,
}

/// A named serial chain: the joints on the path from a base link to a tip link.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Chain name (from the robot config).
    pub name: String,
    /// Base link index.
    pub base: usize,
    /// Tip link index.
    pub tip: usize,
    /// All joints on the path, base to tip.
    pub path: Vec<usize>,
    /// The degrees of freedom the chain moves (actuated joints on the path), in path order.
    pub dofs: Vec<usize>,
    /// The IK solver.
    pub solver: ChainSolver,
}

impl Chain {
    /// Builds the chain from `base` to `tip` (link names).
    pub fn new(
        model: &Model,
        name: &str,
        base: &str,
        tip: &str,
        solver: ChainSolver,
    ) -> Result<Self> {
        let b = model.link_id(base)?;
        let t = model.link_id(tip)?;
        let path = model.path(b, t)?;
        let dofs: Vec<usize> = path.iter().filter_map(|&j| model.joints[j].dof).collect();
        if dofs.is_empty() {
            return Err(Error::Input(format!(
                "chain '{name}' from '{base}' to '{tip}' has no actuated joint"
            )));
        }
        Ok(Chain {
            name: name.to_string(),
            base: b,
            tip: t,
            path,
            dofs,
            solver,
        })
    }

    /// Names of the chain's actuated joints.
    pub fn joint_names<'a>(&self, model: &'a Model) -> Vec<&'a str> {
        self.dofs
            .iter()
            .map(|&d| model.joints[model.dofs[d]].name.as_str())
            .collect()
    }
}

impl Model {
    /// Pose of every link in the root frame for configuration `q` (indexed like
    /// [`Model::links`]). Errors on wrong length or non-finite values; limits are not checked
    /// (see [`Model::check_limits`]).
    pub fn fk(&self, q: &[f64]) -> Result<Vec<Pose>> {
        let mut out = Vec::new();
        self.fk_into(q, &mut out)?;
        Ok(out)
    }

    /// Like [`Model::fk`], writing into `out` (resized as needed) to avoid allocation.
    pub fn fk_into(&self, q: &[f64], out: &mut Vec<Pose>) -> Result<()> {
        self.check_config(q)?;
        out.resize(self.links.len(), Pose::identity());
        out[0] = Pose::identity();
        for j in &self.joints {
            let parent = out[j.parent];
            out[j.child] = match j.kind {
                JointKind::Fixed => parent * j.origin,
                _ => parent * j.origin * j.motion(j.position(q)),
            };
        }
        Ok(())
    }

    /// Pose of one link in the root frame.
    pub fn link_pose(&self, q: &[f64], link: usize) -> Result<Pose> {
        if link >= self.links.len() {
            return Err(Error::Input(format!("link index {link} out of range")));
        }
        self.check_config(q)?;
        let mut pose = Pose::identity();
        let mut l = link;
        // Walk up to the root, composing on the left.
        while let Some(ji) = self.links[l].parent_joint {
            let j = &self.joints[ji];
            pose = j.origin * j.motion(j.position(q)) * pose;
            l = j.parent;
        }
        Ok(pose)
    }

    /// Geometric Jacobian (6 × dof, rows: linear velocity then angular velocity, in the root
    /// frame) of the point `tool` (a frame in link `link`) given the link poses `poses` from
    /// [`Model::fk`]. Mimic joints add to the column of their driver, scaled by the multiplier.
    pub fn jacobian(&self, poses: &[Pose], link: usize, tool: &Pose) -> Result<Matrix6xX<f64>> {
        if poses.len() != self.links.len() || link >= self.links.len() {
            return Err(Error::Input(
                "jacobian: poses do not match the model".into(),
            ));
        }
        let mut jac = Matrix6xX::zeros(self.dof());
        let p = (poses[link] * tool).translation.vector;
        let mut l = link;
        while let Some(ji) = self.links[l].parent_joint {
            let j = &self.joints[ji];
            l = j.parent;
            let (col, scale) = match (j.dof, j.mimic) {
                (Some(d), _) => (d, 1.0),
                (None, Some(m)) => (m.dof, m.multiplier),
                _ => continue,
            };
            let frame = &poses[j.child];
            let z = frame.rotation * j.axis.into_inner();
            let (lin, ang) = match j.kind {
                JointKind::Revolute => (z.cross(&(p - frame.translation.vector)), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
                JointKind::Fixed => continue,
            };
            for r in 0..3 {
                jac[(r, col)] += scale * lin[r];
                jac[(r + 3, col)] += scale * ang[r];
            }
        }
        Ok(jac)
    }

    /// Pose of a chain's tip (times `tool`) in the root frame; only the chain's path and the
    /// links above its base are computed.
    pub fn chain_pose(&self, chain: &Chain, q: &[f64], tool: &Pose) -> Result<Pose> {
        let base = self.link_pose(q, chain.base)?;
        Ok(base * self.chain_pose_from_base(chain, q) * tool)
    }

    /// Tip pose relative to the chain's base link (no checks; `q` must be valid).
    pub(crate) fn chain_pose_from_base(&self, chain: &Chain, q: &[f64]) -> Pose {
        let mut pose = Pose::identity();
        for &ji in &chain.path {
            let j = &self.joints[ji];
            pose = match j.kind {
                JointKind::Fixed => pose * j.origin,
                _ => pose * j.origin * j.motion(j.position(q)),
            };
        }
        pose
    }

    /// Tip pose (times `tool`) and the chain Jacobian (6 × chain dofs, root frame) for a base
    /// pose `base` of the chain's base link (e.g. from [`Model::link_pose`]). Columns follow
    /// [`Chain::dofs`]; mimic joints on the path whose driver is in the chain add to the
    /// driver's column.
    pub fn chain_jacobian(
        &self,
        chain: &Chain,
        q: &[f64],
        base: &Pose,
        tool: &Pose,
    ) -> Result<(Pose, Matrix6xX<f64>)> {
        self.check_config(q)?;
        if chain.path.iter().any(|&j| j >= self.joints.len())
            || chain.dofs.iter().any(|&d| d >= self.dof())
        {
            return Err(Error::Input(format!(
                "chain '{}' does not belong to model '{}'",
                chain.name, self.name
            )));
        }
        Ok(self.chain_jacobian_unchecked(chain, q, base, tool))
    }

    /// [`Model::chain_jacobian`] without input checks (`q` and `chain` must be valid).
    pub(crate) fn chain_jacobian_unchecked(
        &self,
        chain: &Chain,
        q: &[f64],
        base: &Pose,
        tool: &Pose,
    ) -> (Pose, Matrix6xX<f64>) {
        // One pass without allocation: for a revolute joint, z × (p − o) = z × p − z × o, so
        // the angular rows collect z and the linear rows collect −z × o (and prismatic axes);
        // the tip position p is added at the end.
        let mut jac = Matrix6xX::zeros(chain.dofs.len());
        let mut pose = *base;
        for &ji in &chain.path {
            let j = &self.joints[ji];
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
                jac[(r, col)] += lin[r];
                jac[(r + 3, col)] += ang[r];
            }
        }
        let tip = pose * tool;
        let p = tip.translation.vector;
        for mut c in jac.column_iter_mut() {
            let w = Vector3::new(c[3], c[4], c[5]);
            let add = w.cross(&p);
            c[0] += add.x;
            c[1] += add.y;
            c[2] += add.z;
        }
        (tip, jac)
    }
}
