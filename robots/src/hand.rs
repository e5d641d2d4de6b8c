//! Hands: palm frame, finger joints with closing directions, preshapes, contacts with an
//! object and finger closing (the grasping policy's "close until contact").

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;

use crate::collision::{contact_points, Contact};
use crate::config::HandConfig;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::Pose;

/// One finger joint of a hand.
#[derive(Debug, Clone)]
pub struct Finger {
    /// Joint name.
    pub joint: String,
    /// Configuration index of the joint.
    pub dof: usize,
    /// +1 when increasing the value closes the finger, -1 otherwise.
    pub closing: f64,
    /// Links moved by this finger joint (its subtree).
    pub links: Vec<usize>,
}

/// A named preshape.
#[derive(Debug, Clone)]
pub struct Preshape {
    /// Name.
    pub name: String,
    /// (configuration index, value) pairs.
    pub values: Vec<(usize, f64)>,
}

/// A hand of a robot.
#[derive(Debug, Clone)]
pub struct Hand {
    /// Hand name (from the config).
    pub name: String,
    /// Name of the arm chain that carries the hand.
    pub chain: String,
    /// The palm link.
    pub palm_link: usize,
    /// The palm frame in the palm link: origin at the palm centre, z = palm normal (approach
    /// direction), x = roll axis.
    pub palm_frame: Pose,
    /// Finger joints.
    pub fingers: Vec<Finger>,
    /// All links of the hand (the palm link's subtree).
    pub links: Vec<usize>,
    /// Preshapes.
    pub preshapes: Vec<Preshape>,
    /// Clearance kept above the plane an object stands on when its grasps are precomputed
    /// (see [`crate::config::HandConfig::support_clearance`]); `None`: no plane.
    pub support_clearance: Option<f64>,
}

/// A contact between a hand link and an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkContact {
    /// The hand link.
    pub link: usize,
    /// Contact: shape 1 is the link, shape 2 the object. `point2`/`normal2` are the contact
    /// point on the object and the object's outward normal there.
    pub contact: Contact,
}

fn unit(v: [f64; 3], what: &str, hand: &str) -> Result<Vector3<f64>> {
    let v = Vector3::from(v);
    if !v.iter().all(|x| x.is_finite()) || v.norm() < 1e-9 {
        return Err(Error::Input(format!(
            "hand '{hand}': {what} must be a finite non-zero vector"
        )));
    }
    Ok(v.normalize())
}

impl Hand {
    /// Builds a hand from its configuration.
    pub fn from_config(model: &Model, name: &str, cfg: &HandConfig) -> Result<Self> {
        let palm_link = model.link_id(&cfg.palm_link)?;
        let n = unit(cfg.normal, "normal", name)?;
        let r = unit(cfg.roll_axis, "roll_axis", name)?;
        let x = r - n * r.dot(&n);
        if x.norm() < 1e-6 {
            return Err(Error::Input(format!(
                "hand '{name}': roll_axis is parallel to the normal"
            )));
        }
        let x = x.normalize();
        let y = n.cross(&x);
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, n]));
        if !cfg.origin.iter().all(|v| v.is_finite()) {
            return Err(Error::Input(format!(
                "hand '{name}': origin must be finite"
            )));
        }
        let palm_frame = Pose::from_parts(
            Translation3::from(Vector3::from(cfg.origin)),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        let links = model.subtree(palm_link);
        let mut fingers = Vec::new();
        for f in &cfg.fingers {
            let dof = model.dof_id(&f.joint)?;
            if f.closing != 1.0 && f.closing != -1.0 {
                return Err(Error::Input(format!(
                    "hand '{name}': closing of '{}' must be 1.0 or -1.0",
                    f.joint
                )));
            }
            let j = model.joint_id(&f.joint)?;
            let child = model.joints[j].child;
            if !links.contains(&child) {
                return Err(Error::Input(format!(
                    "hand '{name}': finger joint '{}' is not below the palm link",
                    f.joint
                )));
            }
            fingers.push(Finger {
                joint: f.joint.clone(),
                dof,
                closing: f.closing,
                links: model.subtree(child),
            });
        }
        let mut preshapes = Vec::new();
        for p in &cfg.preshapes {
            let mut values = Vec::new();
            for (jn, &v) in &p.joints {
                let d = model.dof_id(jn)?;
                let l = model.joints[model.dofs[d]].limits;
                if !l.contains(v, 1e-9) {
                    return Err(Error::OutOfLimits {
                        joint: jn.clone(),
                        value: v,
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
                values.push((d, v));
            }
            preshapes.push(Preshape {
                name: p.name.clone(),
                values,
            });
        }
        if let Some(c) = cfg.support_clearance {
            if !(c.is_finite() && c >= 0.0) {
                return Err(Error::Input(format!(
                    "hand '{name}': support_clearance must be finite and non-negative, got {c}"
                )));
            }
        }
        Ok(Hand {
            support_clearance: cfg.support_clearance,
            name: name.to_string(),
            chain: cfg.chain.clone(),
            palm_link,
            palm_frame,
            fingers,
            links,
            preshapes,
        })
    }

    /// A preshape by name.
    pub fn preshape(&self, model: &Model, name: &str) -> Result<&Preshape> {
        self.preshapes
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "preshape",
                name: name.to_string(),
                model: model.name.clone(),
                known: Model::known(self.preshapes.iter().map(|p| p.name.as_str())),
            })
    }

    /// Applies a preshape to `q`: its joint values, and every finger not set by it fully open.
    pub fn apply_preshape(&self, model: &Model, q: &mut [f64], name: &str) -> Result<()> {
        model.check_config(q)?;
        let p = self.preshape(model, name)?;
        for f in &self.fingers {
            let l = model.joints[model.dofs[f.dof]].limits;
            q[f.dof] = if f.closing > 0.0 { l.lower } else { l.upper };
        }
        for &(d, v) in &p.values {
            q[d] = v;
        }
        Ok(())
    }

    /// Contacts (closer than `prediction`) between each hand link and an object shape at
    /// `object_pose`, given link poses from FK: every point of each contact patch
    /// ([`contact_points`]), so one link may contribute several.
    pub fn contacts(
        &self,
        shapes: &[Option<SharedShape>],
        poses: &[Pose],
        object: &SharedShape,
        object_pose: &Pose,
        prediction: f64,
    ) -> Result<Vec<LinkContact>> {
        if self
            .links
            .iter()
            .any(|&l| l >= shapes.len() || l >= poses.len())
        {
            return Err(Error::Input(format!(
                "hand '{}': shapes or poses do not match the model",
                self.name
            )));
        }
        let mut out = Vec::new();
        for &l in &self.links {
            if let Some(s) = &shapes[l] {
                for c in contact_points(&poses[l], s, object_pose, object, prediction)? {
                    out.push(LinkContact {
                        link: l,
                        contact: c,
                    });
                }
            }
        }
        Ok(out)
    }
}
