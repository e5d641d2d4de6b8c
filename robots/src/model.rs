//! Kinematic tree loaded from URDF: links, joints, limits, mimic joints and geometry.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::mesh::TriMeshData;
use crate::Pose;

/// The motion a joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute` or `continuous`).
    Revolute,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
}

/// Position and velocity limits of a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest position (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Highest position (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Largest speed (rad/s or m/s).
    pub velocity: f64,
    /// Largest effort (N m or N).
    pub effort: f64,
}

impl Limits {
    /// True when `q` lies within `[lower - tol, upper + tol]`.
    pub fn contains(&self, q: f64, tol: f64) -> bool {
        q >= self.lower - tol && q <= self.upper + tol
    }
}

/// A mimic relation: `q_joint = multiplier * q[dof] + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// Index of the driving degree of freedom in the configuration vector.
    pub dof: usize,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

/// One joint of the tree.
#[derive(Debug, Clone)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Joint frame in the parent link frame (URDF `<origin>`).
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits (for fixed joints: zero range).
    pub limits: Limits,
    /// Index in the configuration vector, for actuated (moving, non-mimic) joints.
    pub dof: Option<usize>,
    /// Mimic relation, for joints that follow another one.
    pub mimic: Option<Mimic>,
}

impl Joint {
    /// The joint position for the configuration `q` (mimic joints computed from their driver,
    /// fixed joints zero; a value missing from a too-short `q` counts as zero).
    #[inline]
    pub fn position(&self, q: &[f64]) -> f64 {
        if let Some(d) = self.dof {
            q.get(d).copied().unwrap_or(0.0)
        } else if let Some(m) = self.mimic {
            m.multiplier * q.get(m.dof).copied().unwrap_or(0.0) + m.offset
        } else {
            0.0
        }
    }

    /// The motion of the joint at position `v` (in the joint frame).
    #[inline]
    pub fn motion(&self, v: f64) -> Pose {
        match self.kind {
            JointKind::Revolute => Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, v),
            ),
            JointKind::Prismatic => Pose::from_parts(
                Translation3::from(self.axis.into_inner() * v),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Pose::identity(),
        }
    }
}

/// A primitive or mesh shape, in its own frame (URDF conventions: box centred, cylinder and
/// capsule along z and centred).
#[derive(Debug, Clone)]
pub enum GeometryShape {
    /// Box with half extents.
    Box {
        /// Half extents along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length.
        length: f64,
    },
    /// Capsule along z (length of the cylindrical part).
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part.
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Triangle mesh, already scaled.
    Mesh(TriMeshData),
}

/// A shape placed in a link frame, with an optional colour.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Shape frame in the link frame.
    pub origin: Pose,
    /// The shape.
    pub shape: GeometryShape,
    /// RGBA colour from the URDF material, if any.
    pub color: Option<[f64; 4]>,
}

/// One link of the tree.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF name.
    pub name: String,
    /// Index of the joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Visual shapes.
    pub visuals: Vec<Geometry>,
    /// Collision shapes.
    pub collisions: Vec<Geometry>,
}

/// A kinematic tree with its configuration space.
///
/// Joints are stored in topological order (a joint's parent link is the root or the child of an
/// earlier joint), so forward kinematics is one pass. The configuration vector `q` holds one
/// value per actuated joint ([`Model::dof_names`]); mimic joints follow their driver.
#[derive(Debug, Clone)]
pub struct Model {
    /// Robot name from the URDF.
    pub name: String,
    /// Links; index 0 is the root.
    pub links: Vec<Link>,
    /// Joints in topological order.
    pub joints: Vec<Joint>,
    /// For each degree of freedom, the index of its joint.
    pub dofs: Vec<usize>,
    /// The file the model came from, if any.
    pub source: Option<PathBuf>,
    link_index: HashMap<String, usize>,
    joint_index: HashMap<String, usize>,
}

fn pose_from_urdf(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

fn finite_all(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

impl Model {
    /// Loads a URDF file. Mesh file names are resolved relative to the file's directory
    /// (`package://` and `file://` prefixes are stripped).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut m = Self::from_urdf_str_in(&text, dir, &path.display().to_string())?;
        m.source = Some(path.to_path_buf());
        Ok(m)
    }

    /// Parses URDF text; meshes are resolved relative to the current directory.
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        Self::from_urdf_str_in(text, Path::new("."), "<string>")
    }

    fn from_urdf_str_in(text: &str, dir: &Path, source_name: &str) -> Result<Self> {
        let bad = |message: String| Error::Urdf {
            source_name: source_name.to_string(),
            message,
        };
        let urdf = urdf_rs::read_from_string(text).map_err(|e| bad(e.to_string()))?;
        if urdf.links.is_empty() {
            return Err(bad("the robot has no links".into()));
        }
        let materials: HashMap<String, [f64; 4]> = urdf
            .materials
            .iter()
            .filter_map(|m| m.color.as_ref().map(|c| (m.name.clone(), c.rgba.0)))
            .collect();

        // Links.
        let mut link_index = HashMap::new();
        for (i, l) in urdf.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(bad(format!("duplicate link '{}'", l.name)));
            }
        }
        let mut parent_of: Vec<Option<usize>> = vec![None; urdf.links.len()];
        let mut joint_by_name = HashMap::new();
        for (ji, j) in urdf.joints.iter().enumerate() {
            if joint_by_name.insert(j.name.clone(), ji).is_some() {
                return Err(bad(format!("duplicate joint '{}'", j.name)));
            }
            let c = *link_index.get(&j.child.link).ok_or_else(|| {
                bad(format!(
                    "joint '{}' has unknown child link '{}'",
                    j.name, j.child.link
                ))
            })?;
            if !link_index.contains_key(&j.parent.link) {
                return Err(bad(format!(
                    "joint '{}' has unknown parent link '{}'",
                    j.name, j.parent.link
                )));
            }
            if parent_of[c].is_some() {
                return Err(bad(format!(
                    "link '{}' has two parent joints",
                    j.child.link
                )));
            }
            parent_of[c] = Some(ji);
        }
        let roots: Vec<usize> = (0..urdf.links.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&i| urdf.links[i].name.as_str()).collect();
            return Err(bad(format!(
                "expected exactly one root link, found {}: {}",
                roots.len(),
                names.join(", ")
            )));
        }
        let root = roots[0];

        // Breadth-first order from the root: new link indices and joint order.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
        for (ji, j) in urdf.joints.iter().enumerate() {
            children[link_index[&j.parent.link]].push(ji);
        }
        let mut link_order = vec![root];
        let mut joint_order = Vec::new();
        let mut k = 0;
        while k < link_order.len() {
            let l = link_order[k];
            for &ji in &children[l] {
                joint_order.push(ji);
                link_order.push(link_index[&urdf.joints[ji].child.link]);
            }
            k += 1;
        }
        if link_order.len() != urdf.links.len() {
            return Err(bad("the link graph has a cycle".into()));
        }
        let mut new_link = vec![0usize; urdf.links.len()];
        for (n, &old) in link_order.iter().enumerate() {
            new_link[old] = n;
        }

        // Joints and degrees of freedom.
        let mut joints = Vec::with_capacity(joint_order.len());
        let mut joint_index = HashMap::new();
        let mut dofs = Vec::new();
        for (n, &ji) in joint_order.iter().enumerate() {
            let j = &urdf.joints[ji];
            let kind = match j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    JointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                ref t => return Err(bad(format!("joint '{}': unsupported type {:?}", j.name, t))),
            };
            if !finite_all(&j.origin.xyz.0)
                || !finite_all(&j.origin.rpy.0)
                || !finite_all(&j.axis.xyz.0)
            {
                return Err(bad(format!(
                    "joint '{}' has a non-finite origin or axis",
                    j.name
                )));
            }
            let axis_v = Vector3::from(j.axis.xyz.0);
            let axis = if kind == JointKind::Fixed {
                Unit::new_normalize(if axis_v.norm() > 0.0 {
                    axis_v
                } else {
                    Vector3::x()
                })
            } else {
                Unit::try_new(axis_v, 1e-9)
                    .ok_or_else(|| bad(format!("joint '{}' has a zero axis", j.name)))?
            };
            let limits = match (kind, &j.joint_type) {
                (JointKind::Fixed, _) => Limits {
                    lower: 0.0,
                    upper: 0.0,
                    velocity: 0.0,
                    effort: 0.0,
                },
                (_, urdf_rs::JointType::Continuous) => Limits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    velocity: j.limit.velocity,
                    effort: j.limit.effort,
                },
                _ => {
                    let l = &j.limit;
                    if !(l.lower.is_finite() && l.upper.is_finite()) || l.lower > l.upper {
                        return Err(bad(format!(
                            "joint '{}' has invalid limits [{}, {}]",
                            j.name, l.lower, l.upper
                        )));
                    }
                    if !(l.velocity.is_finite() && l.velocity >= 0.0) {
                        return Err(bad(format!(
                            "joint '{}' has an invalid velocity limit {}",
                            j.name, l.velocity
                        )));
                    }
                    Limits {
                        lower: l.lower,
                        upper: l.upper,
                        velocity: l.velocity,
                        effort: l.effort,
                    }
                }
            };
            let is_mimic = j.mimic.is_some() && kind != JointKind::Fixed;
            if kind != JointKind::Fixed && !is_mimic {
                dofs.push((ji, n));
            }
            joint_index.insert(j.name.clone(), n);
            joints.push(Joint {
                name: j.name.clone(),
                kind,
                parent: new_link[link_index[&j.parent.link]],
                child: new_link[link_index[&j.child.link]],
                origin: pose_from_urdf(&j.origin),
                axis,
                limits,
                dof: None,
                mimic: None,
            });
        }
        // Degrees of freedom numbered in URDF document order.
        dofs.sort_unstable();
        let dofs: Vec<usize> = dofs.into_iter().map(|(_, n)| n).collect();
        for (d, &n) in dofs.iter().enumerate() {
            joints[n].dof = Some(d);
        }
        // Resolve mimic relations (possibly chained) to a driving degree of freedom.
        for (n, &ji) in joint_order.iter().enumerate() {
            let j = &urdf.joints[ji];
            let Some(m) = &j.mimic else { continue };
            if joints[n].kind == JointKind::Fixed {
                continue;
            }
            let (mut mult, mut off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            let mut target = m.joint.clone();
            let mut steps = 0;
            let dof = loop {
                let t = *joint_index.get(&target).ok_or_else(|| {
                    bad(format!(
                        "joint '{}' mimics unknown joint '{}'",
                        j.name, target
                    ))
                })?;
                if let Some(d) = joints[t].dof {
                    break d;
                }
                let tj = &urdf.joints[joint_order[t]];
                let Some(tm) = &tj.mimic else {
                    return Err(bad(format!(
                        "joint '{}' mimics the fixed joint '{}'",
                        j.name, target
                    )));
                };
                let (m2, o2) = (tm.multiplier.unwrap_or(1.0), tm.offset.unwrap_or(0.0));
                // q = mult * (m2 * q_d + o2) + off
                off += mult * o2;
                mult *= m2;
                target = tm.joint.clone();
                steps += 1;
                if steps > joints.len() {
                    return Err(bad(format!("mimic cycle through joint '{}'", j.name)));
                }
            };
            if !(mult.is_finite() && off.is_finite()) {
                return Err(bad(format!(
                    "joint '{}' has a non-finite mimic relation",
                    j.name
                )));
            }
            joints[n].mimic = Some(Mimic {
                dof,
                multiplier: mult,
                offset: off,
            });
        }

        // Links with geometry.
        let mut links = Vec::with_capacity(urdf.links.len());
        for &old in &link_order {
            let l = &urdf.links[old];
            let conv_geom = |g: &urdf_rs::Geometry,
                             origin: &urdf_rs::Pose,
                             color: Option<[f64; 4]>|
             -> Result<Geometry> {
                if !finite_all(&origin.xyz.0) || !finite_all(&origin.rpy.0) {
                    return Err(bad(format!(
                        "link '{}' has a non-finite geometry origin",
                        l.name
                    )));
                }
                let shape = convert_geometry(g, dir)
                    .map_err(|m| bad(format!("link '{}': {}", l.name, m)))?;
                Ok(Geometry {
                    origin: pose_from_urdf(origin),
                    shape,
                    color,
                })
            };
            let mut visuals = Vec::new();
            for vis in &l.visual {
                let color = vis.material.as_ref().and_then(|m| {
                    m.color
                        .as_ref()
                        .map(|c| c.rgba.0)
                        .or_else(|| materials.get(&m.name).copied())
                });
                visuals.push(conv_geom(&vis.geometry, &vis.origin, color)?);
            }
            let mut collisions = Vec::new();
            for col in &l.collision {
                collisions.push(conv_geom(&col.geometry, &col.origin, None)?);
            }
            links.push(Link {
                name: l.name.clone(),
                parent_joint: parent_of[old]
                    .map(|ji| joint_order.iter().position(|&x| x == ji).unwrap_or(0)),
                visuals,
                collisions,
            });
        }
        let link_index = links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.clone(), i))
            .collect();
        Ok(Model {
            name: urdf.name,
            links,
            joints,
            dofs,
            source: None,
            link_index,
            joint_index,
        })
    }

    /// Number of degrees of freedom (length of a configuration vector).
    pub fn dof(&self) -> usize {
        self.dofs.len()
    }

    /// Names of the actuated joints, in configuration order.
    pub fn dof_names(&self) -> Vec<&str> {
        self.dofs
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Limits of each degree of freedom, in configuration order.
    pub fn dof_limits(&self) -> Vec<Limits> {
        self.dofs.iter().map(|&j| self.joints[j].limits).collect()
    }

    /// The all-zero configuration.
    pub fn zero_config(&self) -> Vec<f64> {
        vec![0.0; self.dof()]
    }

    /// Names joined for an error message ("a, b, c").
    pub(crate) fn known<'a>(names: impl Iterator<Item = &'a str>) -> String {
        let v: Vec<&str> = names.collect();
        v.join(", ")
    }

    /// Index of a link by name.
    pub fn link_id(&self, name: &str) -> Result<usize> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownName {
                kind: "link",
                name: name.to_string(),
                model: self.name.clone(),
                known: Self::known(self.links.iter().map(|l| l.name.as_str())),
            })
    }

    /// Index of a joint by name.
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        self.joint_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::UnknownName {
                kind: "joint",
                name: name.to_string(),
                model: self.name.clone(),
                known: Self::known(self.joints.iter().map(|j| j.name.as_str())),
            })
    }

    /// Index in the configuration vector of an actuated joint.
    pub fn dof_id(&self, joint: &str) -> Result<usize> {
        let j = self.joint_id(joint)?;
        self.joints[j].dof.ok_or_else(|| {
            Error::Input(format!(
                "joint '{}' of model '{}' is not an actuated joint (fixed or mimic); actuated joints: {}",
                joint,
                self.name,
                self.dof_names().join(", ")
            ))
        })
    }

    /// Checks length and finiteness of a configuration.
    pub fn check_config(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::WrongLength {
                expected: self.dof(),
                got: q.len(),
            });
        }
        for (i, &v) in q.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    joint: self.joints[self.dofs[i]].name.clone(),
                    value: v,
                });
            }
        }
        Ok(())
    }

    /// Checks a configuration (length, finiteness) and that every actuated joint is within its
    /// position limits (with a tolerance of 1e-9).
    pub fn check_limits(&self, q: &[f64]) -> Result<()> {
        self.check_config(q)?;
        for (i, &v) in q.iter().enumerate() {
            let j = &self.joints[self.dofs[i]];
            if !j.limits.contains(v, 1e-9) {
                return Err(Error::OutOfLimits {
                    joint: j.name.clone(),
                    value: v,
                    lower: j.limits.lower,
                    upper: j.limits.upper,
                });
            }
        }
        Ok(())
    }

    /// Checks a joint-velocity vector (length, finiteness, |qd| ≤ velocity limit + 1e-9).
    pub fn check_velocities(&self, qd: &[f64]) -> Result<()> {
        self.check_config(qd)?;
        for (i, &v) in qd.iter().enumerate() {
            let j = &self.joints[self.dofs[i]];
            if v.abs() > j.limits.velocity + 1e-9 {
                return Err(Error::OutOfLimits {
                    joint: format!("{} (velocity)", j.name),
                    value: v,
                    lower: -j.limits.velocity,
                    upper: j.limits.velocity,
                });
            }
        }
        Ok(())
    }

    /// Shortest time (s) to move from `a` to `b` with every joint within its velocity limit
    /// (joints moving linearly and arriving together). Joints with a zero velocity limit that
    /// must move make this an error.
    pub fn min_duration(&self, a: &[f64], b: &[f64]) -> Result<f64> {
        self.check_config(a)?;
        self.check_config(b)?;
        let mut t: f64 = 0.0;
        for i in 0..self.dof() {
            let j = &self.joints[self.dofs[i]];
            let d = (b[i] - a[i]).abs();
            if d == 0.0 {
                continue;
            }
            if j.limits.velocity <= 0.0 {
                return Err(Error::Input(format!(
                    "joint '{}' has no velocity limit but must move",
                    j.name
                )));
            }
            t = t.max(d / j.limits.velocity);
        }
        Ok(t)
    }

    /// Clamps each value to its joint's limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (i, v) in q.iter_mut().enumerate() {
            let l = &self.joints[self.dofs[i]].limits;
            *v = v.clamp(l.lower, l.upper);
        }
    }

    /// Builds a configuration from (joint name, value) pairs; joints not named stay at the
    /// values of `base` (or zero when `base` is `None`). Unknown, fixed or mimic joints and
    /// non-finite values are errors.
    pub fn config_from_pairs<'a>(
        &self,
        pairs: impl IntoIterator<Item = (&'a str, f64)>,
        base: Option<&[f64]>,
    ) -> Result<Vec<f64>> {
        let mut q = match base {
            Some(b) => {
                self.check_config(b)?;
                b.to_vec()
            }
            None => self.zero_config(),
        };
        for (name, v) in pairs {
            let d = self.dof_id(name)?;
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    joint: name.to_string(),
                    value: v,
                });
            }
            q[d] = v;
        }
        Ok(q)
    }

    /// Values of every moving joint (actuated and mimic) by name, for a configuration.
    pub fn joint_positions(&self, q: &[f64]) -> Result<Vec<(String, f64)>> {
        self.check_config(q)?;
        Ok(self
            .joints
            .iter()
            .filter(|j| j.kind != JointKind::Fixed)
            .map(|j| (j.name.clone(), j.position(q)))
            .collect())
    }

    /// Indices of all links in the subtree rooted at `link` (including it).
    pub fn subtree(&self, link: usize) -> Vec<usize> {
        let mut in_tree = vec![false; self.links.len()];
        in_tree[link] = true;
        for j in &self.joints {
            if in_tree[j.parent] {
                in_tree[j.child] = true;
            }
        }
        (0..self.links.len()).filter(|&i| in_tree[i]).collect()
    }

    /// The joints from `base` down to `tip` (in order), or an error when `tip` is not below
    /// `base`.
    pub fn path(&self, base: usize, tip: usize) -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut l = tip;
        while l != base {
            match self.links[l].parent_joint {
                Some(j) => {
                    path.push(j);
                    l = self.joints[j].parent;
                }
                None => {
                    return Err(Error::Input(format!(
                        "link '{}' is not below link '{}' in model '{}'",
                        self.links[tip].name, self.links[base].name, self.name
                    )))
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}

fn convert_geometry(
    g: &urdf_rs::Geometry,
    dir: &Path,
) -> std::result::Result<GeometryShape, String> {
    let pos = |x: f64, what: &str| {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(format!("invalid {what} {x}"))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            let [x, y, z] = size.0;
            GeometryShape::Box {
                half_extents: Vector3::new(
                    pos(x, "box size")?,
                    pos(y, "box size")?,
                    pos(z, "box size")?,
                ) / 2.0,
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => GeometryShape::Cylinder {
            radius: pos(*radius, "cylinder radius")?,
            length: pos(*length, "cylinder length")?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => GeometryShape::Capsule {
            radius: pos(*radius, "capsule radius")?,
            length: pos(*length, "capsule length")?,
        },
        urdf_rs::Geometry::Sphere { radius } => GeometryShape::Sphere {
            radius: pos(*radius, "sphere radius")?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let rel = filename
                .trim_start_matches("package://")
                .trim_start_matches("file://");
            let p = if Path::new(rel).is_absolute() {
                PathBuf::from(rel)
            } else {
                dir.join(rel)
            };
            let s = scale.map(|s| s.0).unwrap_or([1.0, 1.0, 1.0]);
            if !finite_all(&s) {
                return Err("non-finite mesh scale".into());
            }
            let mesh = TriMeshData::load(&p).map_err(|e| e.to_string())?;
            GeometryShape::Mesh(mesh.scaled(Vector3::from(s)))
        }
    })
}
