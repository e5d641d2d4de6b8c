//! The environment-clearance distance map (paper section II-D, equation 2).
//!
//! For finely sampled surface points p of the target object, with outward normal n, the map
//! holds the shortest distance at which a ray from p, within a cone of half-angle θ about n,
//! hits an obstacle of the scene (the target object itself excluded), capped at a maximum.
//! Grasps whose target point lies where the map is small approach into clutter.

use nalgebra::{Point3, Quaternion, Unit, UnitQuaternion, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::query::{Ray, RayCast};
use robots::{Environment, ObjectModel, Pose, SurfacePoint};

use crate::{Error, Result};

/// Settings of the distance map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceMapParams {
    /// Spacing of the surface samples, metres (finer than the grasp set's 2 cm).
    pub spacing: f64,
    /// Cone half-angle θ, radians (the paper: π/12).
    pub half_angle: f64,
    /// Rays per point: one along the normal, the rest evenly around the cone at θ (OpenRAVE
    /// casts 64).
    pub rays: usize,
    /// Distances are capped here, metres; also the value of a point that sees no obstacle.
    pub max_distance: f64,
}

impl Default for DistanceMapParams {
    fn default() -> Self {
        DistanceMapParams {
            spacing: 0.01,
            half_angle: std::f64::consts::PI / 12.0,
            rays: 64,
            max_distance: 0.3,
        }
    }
}

/// The map: surface points (object frame) and their clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceMap {
    /// Surface points, object frame.
    pub points: Vec<Point3<f64>>,
    /// Outward normals, object frame.
    pub normals: Vec<Vector3<f64>>,
    /// Clearance of each point, metres, in [0, max_distance].
    pub distances: Vec<f64>,
    /// The cap used.
    pub max_distance: f64,
}

/// Unit directions of the cone about `axis`: the axis, then `rays − 1` at `half_angle` around it.
pub fn cone_directions(axis: &Vector3<f64>, half_angle: f64, rays: usize) -> Vec<Vector3<f64>> {
    let mut out = Vec::with_capacity(rays.max(1));
    Cone::new(half_angle, rays).directions_into(axis, &mut out);
    out
}

/// A cone of rays with the sines and cosines of its rotations computed once: the map turns
/// the same cone to every surface normal, and the trigonometry was a third of its time.
/// The directions are those of `UnitQuaternion::from_axis_angle` for the same angles, to the
/// bit (it computes the half angle's sine and cosine and scales the axis, as here).
struct Cone {
    /// (sin, cos) of half of `half_angle`: the tilt off the axis.
    tilt: (f64, f64),
    /// (sin, cos) of half of each spin `i·τ/k` about the axis, i < k = rays − 1.
    spins: Vec<(f64, f64)>,
}

impl Cone {
    fn new(half_angle: f64, rays: usize) -> Cone {
        let k = rays.saturating_sub(1);
        Cone {
            tilt: (half_angle / 2.0).sin_cos(),
            spins: (0..k)
                .map(|i| (i as f64 * std::f64::consts::TAU / k as f64 / 2.0).sin_cos())
                .collect(),
        }
    }

    /// Replaces `out` with the directions about `axis`: the axis, then the tilted one spun
    /// around it.
    fn directions_into(&self, axis: &Vector3<f64>, out: &mut Vec<Vector3<f64>>) {
        let rotation = |about: &Unit<Vector3<f64>>, (sin, cos): (f64, f64)| {
            UnitQuaternion::new_unchecked(Quaternion::from_parts(cos, about.as_ref() * sin))
        };
        let a = axis.normalize();
        out.clear();
        out.push(a);
        if self.spins.is_empty() {
            return;
        }
        // Any unit vector normal to the axis, then rotate it around the axis.
        let helper = if a.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = a.cross(&helper).normalize();
        let tilted = rotation(&Unit::new_normalize(u), self.tilt) * a;
        let about = Unit::new_normalize(a);
        out.extend(
            self.spins
                .iter()
                .map(|&spin| rotation(&about, spin) * tilted),
        );
    }
}

/// Computes the distance map of `object` at `object_pose` among the bodies of `obstacles`
/// (which must not contain the object itself).
///
/// # Errors
///
/// Parameters out of range (a half angle outside [0, 1.5) rad, no ray, a cap that is not
/// positive and finite) and a surface that cannot be sampled.
pub fn compute(
    object: &ObjectModel,
    object_pose: &Pose,
    obstacles: &Environment,
    params: &DistanceMapParams,
) -> Result<DistanceMap> {
    check(params)?;
    // The grids start 5 mm off the bounding box: rays from on the surface would hit at 0.
    let samples = object.sample_surface(params.spacing, 0.005)?;
    compute_at(&samples, object_pose, obstacles, params)
}

/// The distance map at given surface samples (object frame) of an object at `object_pose`:
/// [`compute`] without the sampling, for a caller that keeps an object's samples (they depend
/// on the object and the spacing alone).
///
/// # Errors
///
/// Parameters out of range (as [`compute`]).
pub fn compute_at(
    samples: &[SurfacePoint],
    object_pose: &Pose,
    obstacles: &Environment,
    params: &DistanceMapParams,
) -> Result<DistanceMap> {
    check(params)?;
    let mut map = DistanceMap {
        points: Vec::with_capacity(samples.len()),
        normals: Vec::with_capacity(samples.len()),
        distances: Vec::with_capacity(samples.len()),
        max_distance: params.max_distance,
    };
    let bodies = obstacles.bodies();
    let boxes: Vec<Aabb> = bodies
        .iter()
        .map(|b| b.shape.compute_aabb(&b.pose))
        .collect();
    let mut near: Vec<usize> = Vec::with_capacity(bodies.len());
    let cone = Cone::new(params.half_angle, params.rays);
    let mut directions = Vec::with_capacity(params.rays);
    for s in samples {
        let p = object_pose * s.point;
        let n = object_pose.rotation * s.normal;
        // Start a hair off the surface so that a body touching the object at p counts as 0.
        let origin = p + n * 1e-9;
        let mut best = params.max_distance;
        // Only bodies that a ray of the cone can reach within the cap; most points see none,
        // and their value is the cap without a single ray cast.
        let reach = cone_aabb(&origin, &n, params.half_angle, params.max_distance);
        near.clear();
        near.extend((0..bodies.len()).filter(|&i| reach.intersects(&boxes[i])));
        if !near.is_empty() {
            cone.directions_into(&n, &mut directions);
            for d in &directions {
                if let Some(t) = first_hit(bodies, &boxes, &near, &origin, d, best) {
                    best = best.min(t);
                }
            }
        }
        map.points.push(s.point);
        map.normals.push(s.normal);
        map.distances.push(best.max(0.0));
    }
    Ok(map)
}

/// Rejects parameters out of range, naming them.
fn check(params: &DistanceMapParams) -> Result<()> {
    if !(params.half_angle.is_finite() && params.half_angle >= 0.0 && params.half_angle < 1.5)
        || params.rays == 0
        || !(params.max_distance.is_finite() && params.max_distance > 0.0)
    {
        return Err(Error::InvalidInput(format!(
            "distance map: half angle in [0, 1.5) rad, at least one ray and a positive cap needed, got {params:?}"
        )));
    }
    Ok(())
}

/// The bounding box of every ray from `origin` within `half_angle` of the unit `axis` and up
/// to `length` long: along each world axis e, a ray reaches as far as `length` times the
/// largest cosine between e and a direction of the cone, cos(max(0, ∠(axis, e) − half_angle)).
/// Grown by 1e-9 m, so that it is conservative: a body outside it is hit by no ray of the cone.
fn cone_aabb(origin: &Point3<f64>, axis: &Vector3<f64>, half_angle: f64, length: f64) -> Aabb {
    let reach = |c: f64| {
        let angle = c.clamp(-1.0, 1.0).acos();
        (angle - half_angle).max(0.0).cos().max(0.0) * length
    };
    let mut mins = *origin;
    let mut maxs = *origin;
    for k in 0..3 {
        maxs[k] += reach(axis[k]);
        mins[k] -= reach(-axis[k]);
    }
    Aabb::new(mins, maxs).loosened(1e-9)
}

/// The distance at which the ray `origin + t·dir` first hits one of the bodies `near`
/// (`t ≤ max_distance`), as [`Environment::cast_ray`] measures it: the nearest body by its
/// ray cast, then its distance with the surface normal, so that the map is the same to the
/// bit as one cast against the whole environment.
fn first_hit(
    bodies: &[robots::Body],
    boxes: &[Aabb],
    near: &[usize],
    origin: &Point3<f64>,
    dir: &Vector3<f64>,
    max_distance: f64,
) -> Option<f64> {
    let d = Unit::try_new(*dir, 1e-12)?;
    let ray = Ray::new(*origin, d.into_inner());
    let mut nearest: Option<(usize, f64)> = None;
    for &i in near {
        let b = &bodies[i];
        let limit = nearest.map_or(max_distance, |(_, t)| t);
        // The box first: most rays pass beside a body, and its slab test is far cheaper than
        // the shape's own cast (a cylinder's is an iterative support-map search).
        if boxes[i].cast_local_ray(&ray, limit, true).is_none() {
            continue;
        }
        if let Some(t) = b.shape.cast_ray(&b.pose, &ray, limit, true) {
            if nearest.is_none_or(|(_, best)| t < best) {
                nearest = Some((i, t));
            }
        }
    }
    let (i, _) = nearest?;
    let b = &bodies[i];
    b.shape
        .cast_ray_and_get_normal(&b.pose, &ray, max_distance, true)
        .map(|hit| hit.time_of_impact)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_directions_are_unit_and_at_the_half_angle() {
        let axis = Vector3::new(0.3, -0.2, 0.9);
        let dirs = cone_directions(&axis, 0.3, 9);
        assert_eq!(dirs.len(), 9);
        for d in &dirs[1..] {
            assert!((d.norm() - 1.0).abs() < 1e-12);
            assert!((d.angle(&axis) - 0.3).abs() < 1e-9);
        }
        assert!(dirs[0].angle(&axis) < 1e-12);
    }
}
