//! Scene objects (graspable objects, table, trash can, obstacles) loaded from URDF.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::Ray;
use parry3d_f64::shape::{Compound, SharedShape};

use crate::collision::{geometry_shape, urdf_to_parry, Body};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::Pose;

/// A point on an object's surface with its outward unit normal (object frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The point.
    pub point: Point3<f64>,
    /// Outward unit normal.
    pub normal: Vector3<f64>,
}

/// A rigid object: all collision geometry of its URDF (links joined by fixed joints, or a
/// moving model at its zero configuration) as one compound shape in the object frame.
#[derive(Debug, Clone)]
pub struct ObjectModel {
    /// Object name.
    pub name: String,
    /// The URDF model.
    pub model: Model,
    /// Compound collision shape in the object frame (the root link frame).
    pub shape: SharedShape,
}

impl ObjectModel {
    /// Loads an object URDF.
    pub fn load(path: &Path) -> Result<Self> {
        let model = Model::from_urdf_file(path)?;
        Self::from_model(model)
    }

    /// Builds the object from a loaded model.
    pub fn from_model(model: Model) -> Result<Self> {
        let poses = model.fk(&model.zero_config())?;
        let mut parts = Vec::new();
        for (l, link) in model.links.iter().enumerate() {
            for g in &link.collisions {
                parts.push((
                    poses[l] * g.origin * urdf_to_parry(&g.shape),
                    geometry_shape(&g.shape)?,
                ));
            }
        }
        if parts.is_empty() {
            return Err(Error::Urdf {
                source_name: model.name.clone(),
                message: "object has no collision geometry".into(),
            });
        }
        Ok(ObjectModel {
            name: model.name.clone(),
            shape: SharedShape::new(Compound::new(parts)),
            model,
        })
    }

    /// Bounding box in the object frame.
    pub fn local_aabb(&self) -> Aabb {
        self.shape.compute_local_aabb()
    }

    /// Samples the surface with six ray grids, one per side of the bounding box grown by
    /// `margin` (m), rays `spacing` (m) apart cast inwards (the paper's grasp-target sampling;
    /// OpenRAVE uses 2 cm spacing and a 1 cm margin). Returns the first hit of each ray: the
    /// point and the outward unit normal, in the object frame.
    pub fn sample_surface(&self, spacing: f64, margin: f64) -> Result<Vec<SurfacePoint>> {
        if !(spacing.is_finite() && spacing > 1e-4 && margin.is_finite() && margin >= 0.0) {
            return Err(Error::Input(format!(
                "sample_surface: spacing must be > 0.1 mm and margin >= 0 (got {spacing}, {margin})"
            )));
        }
        let a = self.local_aabb().loosened(margin);
        let ext = a.maxs - a.mins;
        let mut out = Vec::new();
        let id = Pose::identity();
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let nu = (ext[u] / spacing).floor() as usize;
            let nv = (ext[v] / spacing).floor() as usize;
            if nu > 10_000 || nv > 10_000 {
                return Err(Error::Input(
                    "sample_surface: spacing too small for the object".into(),
                ));
            }
            // Centre the grid on the face.
            let off_u = (ext[u] - nu as f64 * spacing) / 2.0;
            let off_v = (ext[v] - nv as f64 * spacing) / 2.0;
            for side in [-1.0, 1.0] {
                let mut dir = Vector3::zeros();
                dir[axis] = -side;
                for i in 0..=nu {
                    for j in 0..=nv {
                        let mut o = Point3::origin();
                        o[axis] = if side > 0.0 {
                            a.maxs[axis]
                        } else {
                            a.mins[axis]
                        };
                        o[u] = a.mins[u] + off_u + i as f64 * spacing;
                        o[v] = a.mins[v] + off_v + j as f64 * spacing;
                        let ray = Ray::new(o, dir);
                        if let Some(hit) =
                            self.shape
                                .cast_ray_and_get_normal(&id, &ray, ext[axis] + 1.0, true)
                        {
                            if hit.time_of_impact > 0.0 {
                                out.push(SurfacePoint {
                                    point: ray.point_at(hit.time_of_impact),
                                    normal: hit.normal,
                                });
                            }
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// The object placed at `pose`, as an environment body named `name`.
    pub fn body(&self, name: &str, pose: Pose) -> Body {
        Body {
            name: name.to_string(),
            shape: self.shape.clone(),
            pose,
        }
    }
}
