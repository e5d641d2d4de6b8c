//! The environment-clearance distance map (paper section II-D, equation 2).
//!
//! For finely sampled surface points p of the target object, with outward normal n, the map
//! holds the shortest distance at which a ray from p, within a cone of half-angle θ about n,
//! hits an obstacle of the scene (the target object itself excluded), capped at a maximum.
//! Grasps whose target point lies where the map is small approach into clutter.

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use robots::{Environment, ObjectModel, Pose};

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
    let a = axis.normalize();
    let mut out = vec![a];
    if rays <= 1 {
        return out;
    }
    // Any unit vector normal to the axis, then rotate it around the axis.
    let helper = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = a.cross(&helper).normalize();
    let tilted = UnitQuaternion::from_axis_angle(&Unit::new_normalize(u), half_angle) * a;
    let k = rays - 1;
    for i in 0..k {
        let spin = UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(a),
            i as f64 * std::f64::consts::TAU / k as f64,
        );
        out.push(spin * tilted);
    }
    out
}

/// Computes the distance map of `object` at `object_pose` among the bodies of `obstacles`
/// (which must not contain the object itself).
pub fn compute(
    object: &ObjectModel,
    object_pose: &Pose,
    obstacles: &Environment,
    params: &DistanceMapParams,
) -> Result<DistanceMap> {
    if !(params.half_angle.is_finite() && params.half_angle >= 0.0 && params.half_angle < 1.5)
        || params.rays == 0
        || !(params.max_distance.is_finite() && params.max_distance > 0.0)
    {
        return Err(Error::InvalidInput(format!(
            "distance map: half angle in [0, 1.5) rad, at least one ray and a positive cap needed, got {params:?}"
        )));
    }
    // The grids start 5 mm off the bounding box: rays from on the surface would hit at 0.
    let samples = object.sample_surface(params.spacing, 0.005)?;
    let mut map = DistanceMap {
        points: Vec::with_capacity(samples.len()),
        normals: Vec::with_capacity(samples.len()),
        distances: Vec::with_capacity(samples.len()),
        max_distance: params.max_distance,
    };
    for s in &samples {
        let p = object_pose * s.point;
        let n = object_pose.rotation * s.normal;
        // Start a hair off the surface so that a body touching the object at p counts as 0.
        let origin = p + n * 1e-9;
        let mut best = params.max_distance;
        for d in cone_directions(&n, params.half_angle, params.rays) {
            if let Some(hit) = obstacles.cast_ray(&origin, &d, best) {
                best = best.min(hit.distance);
            }
        }
        map.points.push(s.point);
        map.normals.push(s.normal);
        map.distances.push(best.max(0.0));
    }
    Ok(map)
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
