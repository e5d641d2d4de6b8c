//! Collision geometry with parry3d-f64: link shapes placed by forward kinematics, an
//! environment of bodies behind a bounding-volume hierarchy, intersection, contact, distance
//! and ray-cast queries.

use nalgebra::{Point3, Unit, Vector3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{self, Ray};
use parry3d_f64::shape::{Ball, Capsule, Compound, Cuboid, Cylinder, SharedShape};

use crate::error::{Error, Result};
use crate::model::{Geometry, GeometryShape, Model};
use crate::Pose;

/// Converts one URDF geometry to a parry shape in its own frame (meshes become their convex
/// hull).
pub fn geometry_shape(shape: &GeometryShape) -> Result<SharedShape> {
    Ok(match shape {
        GeometryShape::Box { half_extents } => SharedShape::new(Cuboid::new(*half_extents)),
        GeometryShape::Cylinder { radius, length } => {
            // parry cylinders run along y; URDF cylinders along z. The caller applies the
            // rotation through `urdf_to_parry`.
            SharedShape::new(Cylinder::new(length / 2.0, *radius))
        }
        GeometryShape::Capsule { radius, length } => {
            SharedShape::new(Capsule::new_y(length / 2.0, *radius))
        }
        GeometryShape::Sphere { radius } => SharedShape::new(Ball::new(*radius)),
        GeometryShape::Mesh(m) => {
            // Link and object shapes are compounds, which cannot nest a triangle mesh: meshes
            // collide as their convex hull (rendering uses the full mesh).
            SharedShape::convex_hull(&m.vertices)
                .ok_or_else(|| Error::Input("mesh is degenerate (no convex hull)".into()))?
        }
    })
}

/// The rotation from parry's y-axis convention to URDF's z-axis convention for cylinders and
/// capsules (identity for other shapes).
pub fn urdf_to_parry(shape: &GeometryShape) -> Pose {
    match shape {
        GeometryShape::Cylinder { .. } | GeometryShape::Capsule { .. } => {
            Pose::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2)
        }
        _ => Pose::identity(),
    }
}

/// A compound shape of several geometries (in one frame), or `None` if the list is empty.
pub fn compound_of(geoms: &[Geometry]) -> Result<Option<SharedShape>> {
    if geoms.is_empty() {
        return Ok(None);
    }
    let mut parts = Vec::with_capacity(geoms.len());
    for g in geoms {
        parts.push((
            g.origin * urdf_to_parry(&g.shape),
            geometry_shape(&g.shape)?,
        ));
    }
    Ok(Some(SharedShape::new(Compound::new(parts))))
}

/// A contact between two shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point on the first shape (world frame).
    pub point1: Point3<f64>,
    /// Contact point on the second shape (world frame).
    pub point2: Point3<f64>,
    /// Outward normal of the first shape at `point1` (world frame).
    pub normal1: Vector3<f64>,
    /// Outward normal of the second shape at `point2` (world frame).
    pub normal2: Vector3<f64>,
    /// Signed distance: negative when penetrating.
    pub distance: f64,
}

/// The contact between two placed shapes, if closer than `prediction`.
pub fn contact(
    pose1: &Pose,
    shape1: &SharedShape,
    pose2: &Pose,
    shape2: &SharedShape,
    prediction: f64,
) -> Result<Option<Contact>> {
    let c = query::contact(pose1, shape1.as_ref(), pose2, shape2.as_ref(), prediction)
        .map_err(|e| Error::Input(format!("contact query unsupported: {e:?}")))?;
    Ok(c.map(|c| Contact {
        point1: c.point1,
        point2: c.point2,
        normal1: c.normal1.into_inner(),
        normal2: c.normal2.into_inner(),
        distance: c.dist,
    }))
}

/// Every contact point between two placed shapes closer than `prediction`: a face resting on
/// a face gives the corners of the touching patch (parry's contact manifolds), not one point,
/// which is what friction-cone grasp analysis needs (a parallel-jaw grip on a flat face is force
/// closure only through its patch).
pub fn contact_points(
    pose1: &Pose,
    shape1: &SharedShape,
    pose2: &Pose,
    shape2: &SharedShape,
    prediction: f64,
) -> Result<Vec<Contact>> {
    use parry3d_f64::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
    let pos12 = pose1.inv_mul(pose2);
    let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
    DefaultQueryDispatcher
        .contact_manifolds(
            &pos12,
            shape1.as_ref(),
            shape2.as_ref(),
            prediction,
            &mut manifolds,
            &mut None,
        )
        .map_err(|e| Error::Input(format!("contact query unsupported: {e:?}")))?;
    let mut out = Vec::new();
    for m in &manifolds {
        let sub1 = pose1 * m.subshape_pos1.unwrap_or_else(Pose::identity);
        let sub2 = pose2 * m.subshape_pos2.unwrap_or_else(Pose::identity);
        for p in &m.points {
            if p.dist > prediction {
                continue;
            }
            out.push(Contact {
                point1: sub1 * p.local_p1,
                point2: sub2 * p.local_p2,
                normal1: (sub1.rotation * m.local_n1).normalize(),
                normal2: (sub2.rotation * m.local_n2).normalize(),
                distance: p.dist,
            });
        }
    }
    Ok(out)
}

/// Shapes of every link with collision geometry.
#[derive(Debug, Clone)]
pub struct CollisionModel {
    /// For each link (indexed like [`Model::links`]), its compound collision shape.
    pub shapes: Vec<Option<SharedShape>>,
}

impl CollisionModel {
    /// Builds the link shapes of a model from its `<collision>` elements.
    pub fn new(model: &Model) -> Result<Self> {
        let mut shapes = Vec::with_capacity(model.links.len());
        for l in &model.links {
            shapes.push(compound_of(&l.collisions)?);
        }
        Ok(CollisionModel { shapes })
    }

    /// Indices of links that have collision geometry.
    pub fn links_with_geometry(&self) -> Vec<usize> {
        (0..self.shapes.len())
            .filter(|&i| self.shapes[i].is_some())
            .collect()
    }

    /// World AABB of a link at `pose`, if it has geometry.
    pub fn link_aabb(&self, link: usize, pose: &Pose) -> Option<Aabb> {
        self.shapes
            .get(link)?
            .as_ref()
            .map(|s| s.compute_aabb(pose))
    }

    /// World AABBs of the links at `poses` (`None` for a link without geometry), computed once
    /// for the many pair tests of one configuration ([`CollisionModel::links_intersect`]).
    pub fn link_aabbs(&self, poses: &[Pose]) -> Vec<Option<Aabb>> {
        self.shapes
            .iter()
            .zip(poses)
            .map(|(s, p)| s.as_ref().map(|s| s.compute_aabb(p)))
            .collect()
    }

    /// True when links `a` and `b` intersect at the given link poses; `aabbs` are the links'
    /// world AABBs at those poses ([`CollisionModel::link_aabbs`], computed once for all the
    /// pairs of a configuration). Out-of-range indices count as no intersection.
    pub fn links_intersect(
        &self,
        poses: &[Pose],
        aabbs: &[Option<Aabb>],
        a: usize,
        b: usize,
    ) -> bool {
        let (Some(Some(box_a)), Some(Some(box_b))) = (aabbs.get(a), aabbs.get(b)) else {
            return false;
        };
        if !box_a.intersects(box_b) {
            return false;
        }
        match (
            self.shapes.get(a).and_then(|s| s.as_ref()),
            self.shapes.get(b).and_then(|s| s.as_ref()),
            poses.get(a),
            poses.get(b),
        ) {
            (Some(sa), Some(sb), Some(pa), Some(pb)) => {
                query::intersection_test(pa, sa.as_ref(), pb, sb.as_ref()).unwrap_or(false)
            }
            _ => false,
        }
    }

    /// True when links `a` and `b` are closer than `margin` (or intersect).
    /// Out-of-range indices count as not within.
    pub fn links_within(&self, poses: &[Pose], a: usize, b: usize, margin: f64) -> bool {
        if a >= poses.len() || b >= poses.len() {
            return false;
        }
        match (
            self.shapes.get(a).and_then(|s| s.as_ref()),
            self.shapes.get(b).and_then(|s| s.as_ref()),
        ) {
            (Some(sa), Some(sb)) => {
                if !sa
                    .compute_aabb(&poses[a])
                    .loosened(margin)
                    .intersects(&sb.compute_aabb(&poses[b]))
                {
                    return false;
                }
                query::distance(&poses[a], sa.as_ref(), &poses[b], sb.as_ref())
                    .is_ok_and(|d| d < margin)
            }
            _ => false,
        }
    }

    /// The link pairs among `pairs` that intersect.
    pub fn colliding_pairs(&self, poses: &[Pose], pairs: &[(usize, usize)]) -> Vec<(usize, usize)> {
        let aabbs = self.link_aabbs(poses);
        pairs
            .iter()
            .copied()
            .filter(|&(a, b)| self.links_intersect(poses, &aabbs, a, b))
            .collect()
    }
}

/// A rigid body of the environment.
#[derive(Debug, Clone)]
pub struct Body {
    /// Name (unique in the environment).
    pub name: String,
    /// Shape in the body frame.
    pub shape: SharedShape,
    /// Body pose in the world frame.
    pub pose: Pose,
}

/// A ray-cast hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Index of the body hit.
    pub body: usize,
    /// Distance along the (unit) ray direction.
    pub distance: f64,
    /// Hit point (world frame).
    pub point: Point3<f64>,
    /// Outward surface normal at the hit (world frame).
    pub normal: Vector3<f64>,
}

/// Many bodies behind a bounding-volume hierarchy.
#[derive(Debug, Clone)]
pub struct Environment {
    bodies: Vec<Body>,
    aabbs: Vec<Aabb>,
    bvh: Bvh,
}

impl Default for Environment {
    fn default() -> Self {
        Self::new()
    }
}

impl Environment {
    /// An empty environment.
    pub fn new() -> Self {
        Environment {
            bodies: Vec::new(),
            aabbs: Vec::new(),
            bvh: Bvh::new(),
        }
    }

    /// Builds an environment from bodies.
    pub fn from_bodies(bodies: Vec<Body>) -> Result<Self> {
        let mut e = Self::new();
        for b in bodies {
            e.push(b)?;
        }
        e.rebuild();
        Ok(e)
    }

    fn push(&mut self, body: Body) -> Result<()> {
        if self.bodies.iter().any(|b| b.name == body.name) {
            return Err(Error::Input(format!(
                "environment already has a body named '{}'",
                body.name
            )));
        }
        let p = &body.pose;
        if !(p.translation.vector.iter().all(|x| x.is_finite())
            && p.rotation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(Error::Input(format!(
                "body '{}' has a non-finite pose",
                body.name
            )));
        }
        self.aabbs.push(body.shape.compute_aabb(&body.pose));
        self.bodies.push(body);
        Ok(())
    }

    fn rebuild(&mut self) {
        self.bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &self.aabbs);
    }

    /// Adds a body and returns its index.
    pub fn add(&mut self, name: &str, shape: SharedShape, pose: Pose) -> Result<usize> {
        self.push(Body {
            name: name.to_string(),
            shape,
            pose,
        })?;
        self.rebuild();
        Ok(self.bodies.len() - 1)
    }

    /// Moves a body.
    pub fn set_pose(&mut self, body: usize, pose: Pose) -> Result<()> {
        let b = self
            .bodies
            .get_mut(body)
            .ok_or_else(|| Error::Input(format!("no body with index {body}")))?;
        b.pose = pose;
        self.aabbs[body] = b.shape.compute_aabb(&pose);
        self.rebuild();
        Ok(())
    }

    /// The bodies.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Index of a body by name.
    pub fn body_id(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Indices of bodies (except those in `ignore`) that intersect `shape` at `pose`.
    pub fn intersecting(&self, shape: &SharedShape, pose: &Pose, ignore: &[usize]) -> Vec<usize> {
        self.intersecting_in(shape, pose, &shape.compute_aabb(pose), ignore)
    }

    /// [`Environment::intersecting`] for a caller that already has the world AABB `aabb` of
    /// `shape` at `pose` (a link's, from [`CollisionModel::link_aabbs`]).
    pub fn intersecting_in(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        aabb: &Aabb,
        ignore: &[usize],
    ) -> Vec<usize> {
        let mut out: Vec<usize> = self
            .bvh
            .intersect_aabb(aabb)
            .map(|i| i as usize)
            .filter(|&i| !ignore.contains(&i) && self.body_intersects(i, shape, pose))
            .collect();
        out.sort_unstable();
        out
    }

    /// The lowest-numbered body not in `ignore` that `shape` at `pose` intersects (the first of
    /// [`Environment::intersecting_in`], without building the list); `aabb` is the world AABB
    /// of `shape` at `pose`.
    pub fn first_intersecting_in(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        aabb: &Aabb,
        ignore: &[usize],
    ) -> Option<usize> {
        self.bvh
            .intersect_aabb(aabb)
            .map(|i| i as usize)
            .filter(|&i| !ignore.contains(&i) && self.body_intersects(i, shape, pose))
            .min()
    }

    /// True when `shape` at `pose` intersects any body not in `ignore`.
    pub fn collides(&self, shape: &SharedShape, pose: &Pose, ignore: &[usize]) -> bool {
        self.collides_in(shape, pose, &shape.compute_aabb(pose), ignore)
    }

    /// [`Environment::collides`] for a caller that already has the world AABB `aabb` of
    /// `shape` at `pose`; it stops at the first body hit, whichever that is.
    pub fn collides_in(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        aabb: &Aabb,
        ignore: &[usize],
    ) -> bool {
        let hit = self
            .bvh
            .intersect_aabb(aabb)
            .map(|i| i as usize)
            .any(|i| !ignore.contains(&i) && self.body_intersects(i, shape, pose));
        hit
    }

    /// The narrow phase of body `i` against `shape` at `pose` (a failed query is no hit, as
    /// [`Environment::intersecting`] has always counted it).
    fn body_intersects(&self, i: usize, shape: &SharedShape, pose: &Pose) -> bool {
        let b = &self.bodies[i];
        query::intersection_test(pose, shape.as_ref(), &b.pose, b.shape.as_ref()).unwrap_or(false)
    }

    /// Whether body `i` is closer than `margin` (> 0) to `shape` at `pose`; a failed query
    /// counts as too close, for a clearance is a safety margin.
    fn body_within(&self, i: usize, shape: &SharedShape, pose: &Pose, margin: f64) -> bool {
        let b = &self.bodies[i];
        query::distance(pose, shape.as_ref(), &b.pose, b.shape.as_ref())
            .map_or(true, |d| d < margin)
    }

    /// The lowest-numbered body not in `ignore` that `shape` at `pose` comes closer to than
    /// `margin` (touching and penetrating included); `None` when it keeps that clearance from
    /// all of them. With a `margin` of 0 it is the first of [`Environment::intersecting`].
    pub fn first_within(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        margin: f64,
        ignore: &[usize],
    ) -> Option<usize> {
        let aabb = shape.compute_aabb(pose).loosened(margin.max(0.0));
        let hit = self
            .bvh
            .intersect_aabb(&aabb)
            .map(|i| i as usize)
            .filter(|&i| !ignore.contains(&i) && self.within(i, shape, pose, margin));
        hit.min()
    }

    /// True when `shape` at `pose` comes closer than `margin` to any body not in `ignore`
    /// (whether [`Environment::first_within`] finds one, stopping at the first it finds).
    pub fn any_within(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        margin: f64,
        ignore: &[usize],
    ) -> bool {
        let aabb = shape.compute_aabb(pose).loosened(margin.max(0.0));
        let hit = self
            .bvh
            .intersect_aabb(&aabb)
            .map(|i| i as usize)
            .any(|i| !ignore.contains(&i) && self.within(i, shape, pose, margin));
        hit
    }

    /// Body `i` within `margin` of `shape` at `pose`: by distance for a positive margin, by
    /// intersection otherwise.
    fn within(&self, i: usize, shape: &SharedShape, pose: &Pose, margin: f64) -> bool {
        if margin > 0.0 {
            self.body_within(i, shape, pose, margin)
        } else {
            self.body_intersects(i, shape, pose)
        }
    }

    /// Smallest distance from `shape` at `pose` to any body not in `ignore` (0 when touching or
    /// penetrating), with the body index; `None` for an empty environment.
    pub fn distance(
        &self,
        shape: &SharedShape,
        pose: &Pose,
        ignore: &[usize],
    ) -> Option<(usize, f64)> {
        let aabb = shape.compute_aabb(pose);
        let mut order: Vec<(f64, usize)> = (0..self.bodies.len())
            .filter(|i| !ignore.contains(i))
            .map(|i| (aabb_distance(&aabb, &self.aabbs[i]), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best: Option<(usize, f64)> = None;
        for (lb, i) in order {
            if let Some((_, d)) = best {
                if lb >= d {
                    break;
                }
            }
            let b = &self.bodies[i];
            if let Ok(d) = query::distance(pose, shape.as_ref(), &b.pose, b.shape.as_ref()) {
                if !matches!(best, Some((_, bd)) if d >= bd) {
                    best = Some((i, d));
                }
            }
        }
        best
    }

    /// First hit of the ray `origin + t·dir` (dir normalised here), `t ≤ max_distance`.
    pub fn cast_ray(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_distance: f64,
    ) -> Option<RayHit> {
        let d = Unit::try_new(*dir, 1e-12)?;
        let ray = Ray::new(*origin, d.into_inner());
        let (i, _) = self.bvh.cast_ray(&ray, max_distance, |leaf, best| {
            let b = &self.bodies[leaf as usize];
            b.shape.cast_ray(&b.pose, &ray, best, true)
        })?;
        let b = &self.bodies[i as usize];
        let hit = b
            .shape
            .cast_ray_and_get_normal(&b.pose, &ray, max_distance, true)?;
        Some(RayHit {
            body: i as usize,
            distance: hit.time_of_impact,
            point: ray.point_at(hit.time_of_impact),
            normal: hit.normal,
        })
    }
}

fn aabb_distance(a: &Aabb, b: &Aabb) -> f64 {
    let mut s = 0.0;
    for k in 0..3 {
        let gap = (a.mins[k] - b.maxs[k]).max(b.mins[k] - a.maxs[k]).max(0.0);
        s += gap * gap;
    }
    s.sqrt()
}

/// How deep one shape may reach into another and still count as touching, not colliding (m):
/// collisions along a motion are checked at samples (0.005 rad apart per joint, which moves a
/// held object up to about 5 mm), and two checkers (the planner's, the executor's, the log
/// replay's) sample the same path at different points, so a path one found free may graze a
/// body between its samples, by up to half a sample's motion: 1.2 mm was seen on the demos'
/// plans. The planner checks its paths without this tolerance; a real collision (an arm through
/// a table, an obstacle moved into the path) is far deeper.
pub const GRAZE_TOLERANCE: f64 = 0.005;

/// How deep `a` at `pose_a` and `b` at `pose_b` reach into each other (m; 0 when they do not
/// touch). When the depth cannot be computed for this pair of shapes it is infinite: a caller
/// that tolerates a graze then still counts the contact as a collision.
pub fn penetration_depth(a: &SharedShape, pose_a: &Pose, b: &SharedShape, pose_b: &Pose) -> f64 {
    match query::contact(pose_a, a.as_ref(), pose_b, b.as_ref(), 0.0) {
        Ok(Some(c)) => (-c.dist).max(0.0),
        Ok(None) => 0.0,
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random balls among overlapping boxes: the first-hit queries answer what the queries
    /// that test every body answer.
    #[test]
    fn first_hit_queries_agree_with_the_full_ones() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let bodies = (0..12)
            .map(|k| Body {
                name: format!("b{k}"),
                shape: SharedShape::new(Cuboid::new(Vector3::repeat(0.1))),
                pose: Pose::translation(
                    rng.gen_range(-0.5..0.5),
                    rng.gen_range(-0.5..0.5),
                    rng.gen_range(-0.2..0.2),
                ),
            })
            .collect();
        let env = Environment::from_bodies(bodies).unwrap();
        let ball = SharedShape::new(Ball::new(0.08));
        let (mut hits, mut near) = (0, 0);
        for _ in 0..500 {
            let pose = Pose::translation(
                rng.gen_range(-0.7..0.7),
                rng.gen_range(-0.7..0.7),
                rng.gen_range(-0.3..0.3),
            );
            let ignore = [rng.gen_range(0..12)];
            let all = env.intersecting(&ball, &pose, &ignore);
            let aabb = ball.compute_aabb(&pose);
            assert_eq!(
                env.collides_in(&ball, &pose, &aabb, &ignore),
                !all.is_empty()
            );
            assert_eq!(env.collides(&ball, &pose, &ignore), !all.is_empty());
            assert_eq!(
                env.first_intersecting_in(&ball, &pose, &aabb, &ignore),
                all.first().copied()
            );
            assert_eq!(env.intersecting_in(&ball, &pose, &aabb, &ignore), all);
            for margin in [0.0, 0.03] {
                let first = env.first_within(&ball, &pose, margin, &ignore);
                assert_eq!(
                    env.any_within(&ball, &pose, margin, &ignore),
                    first.is_some()
                );
                near += usize::from(first.is_some());
            }
            hits += usize::from(!all.is_empty());
        }
        assert!(hits > 50 && near > hits, "{hits} hits, {near} within");
    }
}
