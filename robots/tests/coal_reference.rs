//! Collision against an independent library: Coal (the successor of hpp-fcl, Pinocchio's
//! collision library; `pip install coal`), run by `tests/peers/coal_collision.py` on the same
//! geometry, exported to JSON from the URDF primitives (boxes, cylinders, spheres), not from
//! parry's shapes. parry and Coal both treat cylinders exactly (support-function GJK / EPA on
//! the true cylinder, no polyhedral approximation), so the shapes compared are the same.
//!
//! Verdicts are judged only outside a margin: a pair whose Coal signed distance is within
//! ±`MARGIN` of 0 is not judged (both libraries stop GJK at a tolerance, and a grazing contact
//! may go either way). Distances are compared where Coal says the pair is more than `MARGIN`
//! apart (parry reports 0 for penetration, Coal a negative depth).
//!
//! Finding: parry 0.25's cuboid–cuboid distance overestimates some separations (by up to 1 m on
//! these samples; upstream dimforge/parry#431), so box–box distances are only checked not to be
//! underestimates; every verdict, and every other distance, agrees with Coal.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::process::Command;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::collision::{geometry_shape, urdf_to_parry};
use robots::parry3d_f64::query;
use robots::parry3d_f64::shape::SharedShape;
use robots::{
    load_object, load_robot, AllowedReason, Environment, GeometryShape, Model, Pose, Robot,
};
use serde_json::{json, Value};

/// Pairs whose Coal distance is within ±1 mm of contact are not judged.
const MARGIN: f64 = 1e-3;
/// Distances of separated pairs agree to 50 µm (both libraries stop GJK at a tolerance; the
/// largest difference seen on these samples is 18 µm).
const DISTANCE_TOLERANCE: f64 = 5e-5;

/// Panics with an install hint when the Python of the peers cannot import coal.
fn require_coal() {
    let out = Command::new(common::python())
        .args(["-c", "import coal, numpy"])
        .output();
    match out {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "Python package coal is missing for {}: install it with `pip install coal` or set \
             PYTHON to the project's venv, build/venv/bin/python ({})",
            common::python(),
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => panic!(
            "{} not found ({e}): install python3 and `pip install coal numpy`",
            common::python()
        ),
    }
}

fn pose_json(p: &Pose) -> Value {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    let t = p.translation.vector;
    json!([
        t.x,
        t.y,
        t.z,
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)]
    ])
}

/// One URDF primitive in its object's frame, in the peer's format (URDF conventions: cylinders
/// along z, full lengths; boxes by half extents).
fn geometry_json(origin: &Pose, shape: &GeometryShape) -> Value {
    let mut g = match shape {
        GeometryShape::Box { half_extents } => {
            json!({"type": "box", "half_extents": [half_extents.x, half_extents.y, half_extents.z]})
        }
        GeometryShape::Cylinder { radius, length } => {
            json!({"type": "cylinder", "radius": radius, "length": length})
        }
        GeometryShape::Capsule { radius, length } => {
            json!({"type": "capsule", "radius": radius, "length": length})
        }
        GeometryShape::Sphere { radius } => json!({"type": "sphere", "radius": radius}),
        GeometryShape::Mesh(_) => panic!("the shipped models are primitives only"),
    };
    g["origin"] = pose_json(origin);
    g
}

/// An object's primitives (geometry frame in the object frame, shape).
type Prims = Vec<(Pose, GeometryShape)>;

fn prims_json(p: &Prims) -> Value {
    Value::Array(p.iter().map(|(o, s)| geometry_json(o, s)).collect())
}

/// The primitives of every link with collision geometry, with the link index of each.
fn link_prims(m: &Model) -> (Vec<Prims>, Vec<usize>) {
    let mut shapes = Vec::new();
    let mut links = Vec::new();
    for (l, link) in m.links.iter().enumerate() {
        if link.collisions.is_empty() {
            continue;
        }
        shapes.push(
            link.collisions
                .iter()
                .map(|g| (g.origin, g.shape.clone()))
                .collect(),
        );
        links.push(l);
    }
    (shapes, links)
}

/// An object's primitives in the object frame (its links at the zero configuration).
fn object_prims(name: &str) -> Prims {
    let o = load_object(name).unwrap();
    let poses = o.model.fk(&o.model.zero_config()).unwrap();
    let mut out = Vec::new();
    for (l, link) in o.model.links.iter().enumerate() {
        for g in &link.collisions {
            out.push((poses[l] * g.origin, g.shape.clone()));
        }
    }
    out
}

/// The primitives placed at `frame`, as parry shapes by the library's own conversion
/// (`geometry_shape`, `urdf_to_parry`), with whether each is a box.
fn placed(p: &Prims, frame: &Pose) -> Vec<(Pose, SharedShape, bool)> {
    p.iter()
        .map(|(o, s)| {
            (
                frame * o * urdf_to_parry(s),
                geometry_shape(s).unwrap(),
                matches!(s, GeometryShape::Box { .. }),
            )
        })
        .collect()
}

/// A configuration drawn uniformly within the limits (clamped to ±π, as the ACL sampling does).
fn random_config(m: &Model, rng: &mut ChaCha8Rng) -> Vec<f64> {
    m.dof_limits()
        .iter()
        .map(|l| {
            let (lo, hi) = (
                l.lower.max(-std::f64::consts::PI),
                l.upper.min(std::f64::consts::PI),
            );
            if hi > lo {
                rng.gen_range(lo..=hi)
            } else {
                lo
            }
        })
        .collect()
}

fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    // Uniform over SO(3) (Shoemake).
    let (u1, u2, u3): (f64, f64, f64) = (rng.gen(), rng.gen(), rng.gen());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Objects that scenes are made of; the table and trash can stand upright, the rest at random.
const SCENE_OBJECTS: [&str; 9] = [
    "obstacle_box_small",
    "obstacle_box_medium",
    "obstacle_box_large",
    "obstacle_cylinder_small",
    "obstacle_cylinder_medium",
    "obstacle_cylinder_large",
    "object1",
    "object2",
    "object3",
];

/// A random scene around the robot: with `furniture`, a table (upright, random position and
/// heading) and a trash can on the floor; `n` objects in `region` (min, max corners) at random
/// orientations.
fn random_scene(
    rng: &mut ChaCha8Rng,
    n: usize,
    furniture: bool,
    region: ([f64; 3], [f64; 3]),
) -> Vec<(String, Pose)> {
    let mut out = Vec::new();
    let yaw = |rng: &mut ChaCha8Rng| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rng.gen_range(-3.2..3.2))
    };
    let at = |rng: &mut ChaCha8Rng, lo: [f64; 3], hi: [f64; 3]| {
        Vector3::new(
            rng.gen_range(lo[0]..=hi[0]),
            rng.gen_range(lo[1]..=hi[1]),
            rng.gen_range(lo[2]..=hi[2]),
        )
    };
    if furniture {
        // Far enough that no heading puts the table (0.80 × 1.20 m) or the trash can into the
        // robot's trunk or base.
        let t = at(rng, [0.85, -0.3, 0.0], [1.1, 0.3, 0.0]);
        out.push(("table".to_string(), Pose::from_parts(t.into(), yaw(rng))));
        let t = loop {
            let t = at(rng, [-0.6, -0.8, 0.0], [0.6, 0.8, 0.0]);
            if t.xy().norm() > 0.5 {
                break t;
            }
        };
        out.push((
            "trash_can".to_string(),
            Pose::from_parts(t.into(), yaw(rng)),
        ));
    }
    for _ in 0..n {
        let name = SCENE_OBJECTS[rng.gen_range(0..SCENE_OBJECTS.len())];
        // Not inside the robot's trunk or base column (which no configuration could clear).
        let t = loop {
            let t = at(rng, region.0, region.1);
            if t.xy().norm() > 0.3 {
                break t;
            }
        };
        out.push((
            name.to_string(),
            Pose::from_parts(t.into(), random_rotation(rng)),
        ));
    }
    out
}

/// Coal's answer for one query.
#[derive(Debug, Clone)]
struct CoalAnswer {
    /// Smallest signed distance over the primitive pairs (None: all skipped as far).
    distance: Option<f64>,
    /// Coal's collide() verdict.
    collide: bool,
    /// Signed distance of each primitive pair (row-major), None when skipped as far.
    prims: Vec<Option<f64>>,
}

/// Runs the peer on `input` and returns its answers, per case and query.
fn run_coal(input: &Value) -> Vec<Vec<CoalAnswer>> {
    require_coal();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("geometry.json");
    let mut f = std::fs::File::create(&path).unwrap();
    f.write_all(serde_json::to_string(input).unwrap().as_bytes())
        .unwrap();
    drop(f);
    let out = Command::new(common::python())
        .arg(common::peers_dir().join("coal_collision.py"))
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "coal peer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|case| {
            case.as_array()
                .unwrap()
                .iter()
                .map(|r| CoalAnswer {
                    distance: r[0].as_f64(),
                    collide: r[1].as_bool().unwrap(),
                    prims: r[2].as_array().unwrap().iter().map(Value::as_f64).collect(),
                })
                .collect()
        })
        .collect()
}

/// Counts of one comparison.
#[derive(Default, Debug)]
struct Tally {
    /// Verdicts judged (Coal more than MARGIN inside / outside) and not judged.
    judged_colliding: usize,
    judged_free: usize,
    unjudged: usize,
    /// Primitive-pair distances compared, pairs without two boxes: count, largest error.
    prim_distances: usize,
    prim_max_error: f64,
    /// Box–box primitive pairs: compared, off by more than the tolerance, largest
    /// over- and underestimate by parry (ours − Coal).
    box_box: usize,
    box_box_off: usize,
    box_box_max_over: f64,
    box_box_max_under: f64,
    /// Link-level distances (the compound / environment queries): compared where no box–box
    /// pair is involved, largest error; and where one is, how many are off.
    link_distances: usize,
    link_max_error: f64,
    link_box_box: usize,
    link_box_box_off: usize,
}

/// Compares one query (object 1 at its placed primitives `p1`, object 2 at `p2`, our link-level
/// verdict and distance); panics with `what` on a disagreement that is not parry's known
/// box–box distance error.
fn judge(
    t: &mut Tally,
    what: &str,
    colliding: bool,
    distance: f64,
    p1: &[(Pose, SharedShape, bool)],
    p2: &[(Pose, SharedShape, bool)],
    coal: &CoalAnswer,
) {
    let d = coal.distance.expect("every query is computed");
    assert_eq!(coal.prims.len(), p1.len() * p2.len());
    // Primitive pairs: parry's distance on the same primitives.
    let mut any_box_box = false;
    for (i, (pa, sa, ba)) in p1.iter().enumerate() {
        for (j, (pb, sb, bb)) in p2.iter().enumerate() {
            let cd = coal.prims[i * p2.len() + j].unwrap();
            if cd <= MARGIN {
                continue;
            }
            let ours = query::distance(pa, sa.as_ref(), pb, sb.as_ref()).unwrap();
            let e = ours - cd;
            if *ba && *bb {
                any_box_box = true;
                t.box_box += 1;
                t.box_box_off += (e.abs() > DISTANCE_TOLERANCE) as usize;
                t.box_box_max_over = t.box_box_max_over.max(e);
                t.box_box_max_under = t.box_box_max_under.max(-e);
                // parry 0.25's cuboid–cuboid distance (`distance_cuboid_cuboid`, from its
                // SAT-based closest points) overestimates some separations, by up to tens of
                // centimetres (upstream dimforge/parry#431); it never underestimates them.
                assert!(
                    e >= -DISTANCE_TOLERANCE,
                    "{what}: box-box primitives {i}, {j}: distance ours {ours} below Coal's {cd}"
                );
            } else {
                t.prim_distances += 1;
                t.prim_max_error = t.prim_max_error.max(e.abs());
                assert!(
                    e.abs() <= DISTANCE_TOLERANCE,
                    "{what}: primitives {i}, {j}: distance ours {ours} Coal {cd}"
                );
            }
        }
    }
    if d.abs() <= MARGIN {
        t.unjudged += 1;
        return;
    }
    let coal_colliding = d < 0.0;
    assert_eq!(
        coal.collide, coal_colliding,
        "{what}: Coal's collide() and distance ({d}) disagree"
    );
    assert_eq!(
        colliding, coal_colliding,
        "{what}: ours {colliding} colliding, Coal distance {d}"
    );
    if coal_colliding {
        t.judged_colliding += 1;
        assert!(
            distance == 0.0,
            "{what}: parry distance {distance} for a penetration"
        );
    } else {
        t.judged_free += 1;
        let e = (distance - d).abs();
        if any_box_box {
            t.link_box_box += 1;
            t.link_box_box_off += (e > DISTANCE_TOLERANCE) as usize;
            assert!(
                distance >= d - DISTANCE_TOLERANCE,
                "{what}: distance ours {distance} below Coal's {d}"
            );
        } else {
            t.link_distances += 1;
            t.link_max_error = t.link_max_error.max(e);
            assert!(
                e <= DISTANCE_TOLERANCE,
                "{what}: distance ours {distance} Coal {d}"
            );
        }
    }
}

struct RobotCase {
    name: &'static str,
    configs: usize,
    seed: u64,
    /// Region where scene objects are placed (min, max corners), around the arm's reach.
    region: ([f64; 3], [f64; 3]),
}

fn compare_with_coal(case: &RobotCase) {
    let r: Robot = load_robot(case.name).unwrap();
    let m = &r.model;
    let (mut shapes, links) = link_prims(m);
    let mut rng = ChaCha8Rng::seed_from_u64(case.seed);
    // Four random scenes, two with furniture; configuration k is checked against scene k mod 4.
    let mut scenes: Vec<(Environment, Vec<usize>)> = Vec::new();
    for (n, furniture) in [(12, true), (4, false), (10, true), (2, false)] {
        let mut env = Environment::new();
        let mut ids = Vec::new();
        for (k, (name, pose)) in random_scene(&mut rng, n, furniture, case.region)
            .into_iter()
            .enumerate()
        {
            let o = load_object(&name).unwrap();
            env.add(&format!("{k}_{name}"), o.shape.clone(), pose)
                .unwrap();
            ids.push(shapes.len());
            shapes.push(object_prims(&name));
        }
        scenes.push((env, ids));
    }
    let pairs: Vec<(usize, usize)> = (0..links.len())
        .flat_map(|i| (i + 1..links.len()).map(move |j| (i, j)))
        .collect();
    let mut configs = Vec::new();
    let mut cases = Vec::new();
    let home = r.named_pose("home").unwrap();
    let limits = m.dof_limits();
    for k in 0..case.configs {
        // Uniform within the limits; every other one near the home pose (within ±0.4 rad), so
        // that collision-free configurations occur as well.
        let mut q = random_config(m, &mut rng);
        if k % 2 == 1 {
            for (i, l) in limits.iter().enumerate() {
                q[i] = (home[i] + rng.gen_range(-0.4..=0.4)).clamp(l.lower, l.upper);
            }
        }
        let poses = m.fk(&q).unwrap();
        let (env, ids) = &scenes[k % scenes.len()];
        let mut p = serde_json::Map::new();
        for (i, &l) in links.iter().enumerate() {
            p.insert(i.to_string(), pose_json(&poses[l]));
        }
        for (b, &id) in ids.iter().enumerate() {
            p.insert(id.to_string(), pose_json(&env.bodies()[b].pose));
        }
        let mut queries: Vec<[usize; 2]> = pairs.iter().map(|&(i, j)| [i, j]).collect();
        for i in 0..links.len() {
            for &id in ids {
                queries.push([i, id]);
            }
        }
        cases.push(json!({"poses": p, "queries": queries}));
        configs.push(q);
    }
    let shapes_json: Vec<Value> = shapes.iter().map(prims_json).collect();
    let coal = run_coal(&json!({"shapes": shapes_json, "cases": cases}));
    assert_eq!(coal.len(), configs.len());
    let (mut self_tally, mut env_tally) = (Tally::default(), Tally::default());
    let (mut robot_judged, mut robot_colliding) = (0, 0);
    let (mut env_distance_judged, mut env_distance_off, mut env_distance_max_error) =
        (0, 0, 0.0f64);
    let checked: BTreeSet<(usize, usize)> = r.self_pairs.iter().copied().collect();
    for (k, q) in configs.iter().enumerate() {
        let poses = m.fk(q).unwrap();
        let aabbs = r.collision.link_aabbs(&poses);
        let (env, ids) = &scenes[k % scenes.len()];
        let res = &coal[k];
        let link_placed: Vec<_> = links
            .iter()
            .enumerate()
            .map(|(i, &l)| placed(&shapes[i], &poses[l]))
            .collect();
        // Coal's verdict for the whole robot: the self pairs the ACL checks, and the scene.
        let mut any_near = false;
        let mut any_hit = false;
        let mut coal_min_env = f64::INFINITY;
        let mut coal_self: BTreeSet<(String, String)> = BTreeSet::new();
        for (qi, &(i, j)) in pairs.iter().enumerate() {
            let (a, b) = (links[i], links[j]);
            let sa = r.collision.shapes[a].as_ref().unwrap();
            let sb = r.collision.shapes[b].as_ref().unwrap();
            let what = format!(
                "{} config {k} self pair {}-{}",
                case.name, m.links[a].name, m.links[b].name
            );
            judge(
                &mut self_tally,
                &what,
                r.collision.links_intersect(&poses, &aabbs, a, b),
                query::distance(&poses[a], sa.as_ref(), &poses[b], sb.as_ref()).unwrap(),
                &link_placed[i],
                &link_placed[j],
                &res[qi],
            );
            if checked.contains(&(a, b)) {
                let d = res[qi].distance.unwrap();
                any_near |= d.abs() <= MARGIN;
                if d < 0.0 {
                    any_hit = true;
                    coal_self.insert((m.links[a].name.clone(), m.links[b].name.clone()));
                }
            }
        }
        let mut qi = pairs.len();
        for (i, &l) in links.iter().enumerate() {
            let s = r.collision.shapes[l].as_ref().unwrap();
            let hits = env.intersecting(s, &poses[l], &[]);
            for (b, &id) in ids.iter().enumerate() {
                let others: Vec<usize> = (0..ids.len()).filter(|&o| o != b).collect();
                let (_, d) = env.distance(s, &poses[l], &others).unwrap();
                let what = format!(
                    "{} config {k} link {} body {}",
                    case.name,
                    m.links[l].name,
                    env.bodies()[b].name
                );
                judge(
                    &mut env_tally,
                    &what,
                    hits.contains(&b),
                    d,
                    &link_placed[i],
                    &placed(&shapes[id], &env.bodies()[b].pose),
                    &res[qi],
                );
                let cd = res[qi].distance.unwrap();
                any_near |= cd.abs() <= MARGIN;
                any_hit |= cd < 0.0;
                coal_min_env = coal_min_env.min(cd);
                qi += 1;
            }
        }
        // The robot-level queries users call.
        if !any_near {
            robot_judged += 1;
            robot_colliding += any_hit as usize;
            assert_eq!(
                r.in_collision(q, env).unwrap(),
                any_hit,
                "{} config {k}: in_collision",
                case.name
            );
            let ours: BTreeSet<(String, String)> =
                r.self_collisions(q).unwrap().into_iter().collect();
            assert_eq!(ours, coal_self, "{} config {k}: self_collisions", case.name);
        }
        if coal_min_env > MARGIN {
            let (_, _, d) = r.env_distance(q, env).unwrap().unwrap();
            env_distance_judged += 1;
            let e = (d - coal_min_env).abs();
            env_distance_max_error = env_distance_max_error.max(e);
            env_distance_off += (e > DISTANCE_TOLERANCE) as usize;
            assert!(
                d >= coal_min_env - DISTANCE_TOLERANCE,
                "{} config {k}: env_distance ours {d} below Coal's {coal_min_env}",
                case.name
            );
        }
    }
    eprintln!(
        "{}: {} configs\n  self pairs {self_tally:?}\n  robot-scene pairs {env_tally:?}\n  \
         whole-robot verdicts judged {robot_judged} ({robot_colliding} colliding); \
         env_distance judged {env_distance_judged}, off {env_distance_off}, max error \
         {env_distance_max_error:.2e} m",
        case.name, case.configs
    );
    // The comparison means something only if both answers occur often.
    for (what, t) in [("self", &self_tally), ("scene", &env_tally)] {
        assert!(
            t.judged_colliding >= 50 && t.judged_free >= 1000,
            "{}: too few {what} cases: {t:?}",
            case.name
        );
    }
    assert!(robot_judged >= case.configs / 2 && robot_colliding >= 10);
    assert!(
        robot_judged - robot_colliding >= 5,
        "too few free configurations"
    );
}

#[test]
fn hrp2_collisions_and_distances_match_coal() {
    compare_with_coal(&RobotCase {
        name: "hrp2",
        configs: 200,
        seed: 11,
        region: ([0.0, -0.6, 0.6], [0.7, 0.6, 1.4]),
    });
}

#[test]
fn puma560_barrett_collisions_and_distances_match_coal() {
    compare_with_coal(&RobotCase {
        name: "puma560_barrett",
        configs: 200,
        seed: 12,
        region: ([-0.7, -0.7, 0.2], [0.7, 0.7, 1.1]),
    });
}

/// Per allowed pair: what Coal saw over a sample.
#[derive(Default, Debug, Clone)]
struct PairSeen {
    /// Configurations where Coal's distance is below −MARGIN / within ±MARGIN.
    colliding: usize,
    grazing: usize,
    /// Configurations where our check says the links intersect.
    ours_colliding: usize,
    /// Smallest Coal distance over the sample (∞ when the links never came within the
    /// prefilter's margin).
    min_distance: f64,
}

/// Link pairs (indices into `links`) over `qs`: Coal's distances where the links' AABBs, grown
/// by `near`, overlap (elsewhere the links are more than `near` apart, and our check must say
/// free), and our verdicts; panics on a verdict disagreement outside ±MARGIN.
fn survey(
    r: &Robot,
    links: &[usize],
    shapes: &[Prims],
    pairs: &[(usize, usize)],
    qs: &[Vec<f64>],
    near: f64,
) -> Vec<PairSeen> {
    use robots::parry3d_f64::bounding_volume::BoundingVolume;
    let m = &r.model;
    let mut seen = vec![
        PairSeen {
            min_distance: f64::INFINITY,
            ..PairSeen::default()
        };
        pairs.len()
    ];
    let mut cases = Vec::new();
    let mut asked: Vec<Vec<(usize, bool)>> = Vec::new();
    for q in qs {
        let poses = m.fk(q).unwrap();
        let aabbs = r.collision.link_aabbs(&poses);
        let mut p = serde_json::Map::new();
        let mut queries = Vec::new();
        let mut ours = Vec::new();
        for (k, &(i, j)) in pairs.iter().enumerate() {
            let (a, b) = (links[i], links[j]);
            let hit = r.collision.links_intersect(&poses, &aabbs, a, b);
            seen[k].ours_colliding += hit as usize;
            let (ba, bb) = (aabbs[a].unwrap(), aabbs[b].unwrap());
            if !ba.loosened(near).intersects(&bb) {
                assert!(
                    !hit,
                    "{}: {} and {} far apart yet colliding",
                    m.name, m.links[a].name, m.links[b].name
                );
                continue;
            }
            p.insert(i.to_string(), pose_json(&poses[a]));
            p.insert(j.to_string(), pose_json(&poses[b]));
            queries.push([i, j]);
            ours.push((k, hit));
        }
        if !queries.is_empty() {
            cases.push(json!({"poses": p, "queries": queries}));
            asked.push(ours);
        }
    }
    let shapes_json: Vec<Value> = shapes.iter().map(prims_json).collect();
    let coal = run_coal(&json!({"shapes": shapes_json, "cases": cases}));
    for (answers, ours) in coal.iter().zip(&asked) {
        for (a, &(k, hit)) in answers.iter().zip(ours) {
            let d = a.distance.unwrap();
            let s = &mut seen[k];
            s.min_distance = s.min_distance.min(d);
            if d.abs() <= MARGIN {
                s.grazing += 1;
                continue;
            }
            let (la, lb) = (links[pairs[k].0], links[pairs[k].1]);
            assert_eq!(
                hit,
                d < 0.0,
                "{}: pair {}-{}: ours {hit}, Coal distance {d}",
                m.name,
                m.links[la].name,
                m.links[lb].name
            );
            s.colliding += (d < 0.0) as usize;
        }
    }
    seen
}

/// The allowed-collision list audited with Coal. On a fresh sample (3000 configurations drawn
/// as the list's own sampling draws them, another seed): every "never" pair stays apart, every
/// "always" pair collides in every configuration, and the adjacent pairs are reported (they are
/// joined by a joint and may overlap by design). On the list's own sample (its seed and sample
/// count, reproduced exactly: `AllowedCollisions::compute` draws each DOF uniformly within its
/// limits clamped to ±π, in order, from ChaCha8 seeded with the list's seed), Coal's distances
/// say whether each "never" pair truly never came within the list's margin.
fn audit_acl(name: &str, fresh_seed: u64) {
    let r = load_robot(name).unwrap();
    let m = &r.model;
    let (shapes, links) = link_prims(m);
    let index = |n: &str| {
        let l = m.link_id(n).unwrap();
        links.iter().position(|&x| x == l).unwrap()
    };
    let allowed: Vec<((usize, usize), AllowedReason, String)> = r
        .acl
        .allowed
        .iter()
        .map(|p| {
            let (i, j) = (index(&p.a), index(&p.b));
            ((i.min(j), i.max(j)), p.reason, format!("{}-{}", p.a, p.b))
        })
        .collect();
    let pairs: Vec<(usize, usize)> = allowed.iter().map(|a| a.0).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(fresh_seed);
    let qs: Vec<Vec<f64>> = (0..3000).map(|_| random_config(m, &mut rng)).collect();
    let seen = survey(&r, &links, &shapes, &pairs, &qs, 0.06);
    let mut by_reason: BTreeMap<AllowedReason, Vec<String>> = BTreeMap::new();
    for ((_, reason, label), s) in allowed.iter().zip(&seen) {
        match reason {
            AllowedReason::Never => {
                assert!(
                    s.colliding == 0 && s.grazing == 0 && s.ours_colliding == 0,
                    "{name}: 'never' pair {label} collides: {s:?}"
                );
            }
            AllowedReason::Always => {
                assert_eq!(
                    s.colliding,
                    qs.len(),
                    "{name}: 'always' pair {label}: {s:?}"
                );
                assert_eq!(s.ours_colliding, qs.len());
            }
            AllowedReason::Adjacent => {}
        }
        if s.colliding + s.grazing > 0 {
            by_reason.entry(*reason).or_default().push(format!(
                "{label} ({} of {})",
                s.colliding + s.grazing,
                qs.len()
            ));
        }
    }
    let count = |r: AllowedReason| allowed.iter().filter(|a| a.1 == r).count();
    eprintln!(
        "{name}: fresh sample of {} (seed {fresh_seed}): {} adjacent, {} never, {} always pairs; \
         pairs seen touching or overlapping (configurations): {by_reason:#?}",
        qs.len(),
        count(AllowedReason::Adjacent),
        count(AllowedReason::Never),
        count(AllowedReason::Always)
    );
    // The list's own sample: "never" means never closer than the margin.
    let never: Vec<usize> = (0..allowed.len())
        .filter(|&k| allowed[k].1 == AllowedReason::Never)
        .collect();
    let never_pairs: Vec<(usize, usize)> = never.iter().map(|&k| pairs[k]).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(r.acl.seed);
    let qs: Vec<Vec<f64>> = (0..r.acl.samples)
        .map(|_| random_config(m, &mut rng))
        .collect();
    let seen = survey(&r, &links, &shapes, &never_pairs, &qs, r.acl.margin);
    let closer: Vec<String> = never
        .iter()
        .zip(&seen)
        .filter(|(_, s)| s.min_distance < r.acl.margin)
        .map(|(&k, s)| format!("{} (Coal {:.4} m)", allowed[k].2, s.min_distance))
        .collect();
    eprintln!(
        "{name}: ACL sample ({} configurations, seed {}, margin {} m): 'never' pairs that Coal \
         puts closer than the margin: {closer:?}",
        r.acl.samples, r.acl.seed, r.acl.margin
    );
    assert!(closer.is_empty(), "{name}: {closer:?}");
}

/// `random_config` draws what `AllowedCollisions::compute` draws: classifying 300 samples of
/// seed 3 ourselves gives the list that `compute` gives for them.
#[test]
fn the_audit_reproduces_the_acl_sampling() {
    for name in ["hrp2", "puma560_barrett"] {
        let r = load_robot(name).unwrap();
        let m = &r.model;
        let (samples, seed, margin) = (300, 3, r.acl.margin);
        let theirs =
            robots::AllowedCollisions::compute(m, &r.collision, samples, seed, margin).unwrap();
        let adjacent =
            robots::AllowedCollisions::compute(m, &r.collision, 0, seed, margin).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let qs: Vec<Vec<f64>> = (0..samples).map(|_| random_config(m, &mut rng)).collect();
        let geo = r.collision.links_with_geometry();
        let mut ours = BTreeSet::new();
        for (i, &a) in geo.iter().enumerate() {
            for &b in &geo[i + 1..] {
                let (na, nb) = (&m.links[a].name, &m.links[b].name);
                if adjacent.allows(na, nb) {
                    continue;
                }
                let (mut hits, mut near) = (0, false);
                for q in &qs {
                    let poses = m.fk(q).unwrap();
                    let aabbs = r.collision.link_aabbs(&poses);
                    if r.collision.links_intersect(&poses, &aabbs, a, b) {
                        hits += 1;
                        near = true;
                    } else if r.collision.links_within(&poses, a, b, margin) {
                        near = true;
                    }
                }
                if !near || hits == samples {
                    ours.insert((na.min(nb).clone(), na.max(nb).clone()));
                }
            }
        }
        let theirs: BTreeSet<(String, String)> = theirs
            .allowed
            .iter()
            .filter(|p| p.reason != AllowedReason::Adjacent)
            .map(|p| (p.a.clone(), p.b.clone()))
            .collect();
        assert_eq!(ours, theirs, "{name}");
    }
}

#[test]
fn hrp2_allowed_collision_list_audit() {
    audit_acl("hrp2", 2026);
}

#[test]
fn puma560_barrett_allowed_collision_list_audit() {
    audit_acl("puma560_barrett", 2027);
}
