//! Tests of the ε force-closure quality: analytic cases, degenerate sets, invariance, and
//! agreement with two independent computations (an LP test and scipy's Qhull).

use grasp::force_closure::{
    contact_wrenches, epsilon_of_wrenches, exclusion_certificate, force_closure_quality,
    lp_force_closure, max_distance_from, screened_quality, Contact, ForceClosureParams,
    ForceClosureScratch, Screened, Wrench, EXCLUSION_TOLERANCE,
};
use grasp::Error;
use nalgebra::{Point3, Vector3, Vector6};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

fn c(p: [f64; 3], n: [f64; 3]) -> Contact {
    Contact::new(Point3::from(p), Vector3::from(n))
}

/// Cube of half-size 1 centred at the origin; ρ = distance to a corner.
fn cube_params(mu: f64) -> ForceClosureParams {
    ForceClosureParams::new(Point3::origin(), 3f64.sqrt()).with_mu(mu)
}

fn cube_face_centres() -> Vec<Contact> {
    let mut v = Vec::new();
    for axis in 0..3 {
        for s in [1.0, -1.0] {
            let mut n = [0.0; 3];
            n[axis] = s;
            v.push(c(n, n));
        }
    }
    v
}

fn unit(i: usize, s: f64) -> Wrench {
    let mut w = Vector6::zeros();
    w[i] = s;
    w
}

fn cross_polytope() -> Vec<Wrench> {
    (0..6).flat_map(|i| [unit(i, 1.0), unit(i, -1.0)]).collect()
}

#[test]
fn cross_polytope_epsilon_is_one_over_sqrt6() {
    let q = epsilon_of_wrenches(&cross_polytope()).unwrap();
    assert!(q.is_force_closure);
    assert_eq!(q.rank, 6);
    assert_eq!(q.num_wrenches, 12);
    assert!(
        (q.epsilon - 1.0 / 6f64.sqrt()).abs() < 1e-9,
        "ε = {}",
        q.epsilon
    );
    // Volume of the 6-D cross-polytope of radius 1: 2^6 / 6!.
    assert!(
        (q.volume - 64.0 / 720.0).abs() < 1e-9,
        "volume = {}",
        q.volume
    );
}

#[test]
fn hypercube_epsilon_is_one_and_volume_64() {
    let w: Vec<Wrench> = (0..64u32)
        .map(|bits| Vector6::from_fn(|i, _| if bits >> i & 1 == 1 { 1.0 } else { -1.0 }))
        .collect();
    let q = epsilon_of_wrenches(&w).unwrap();
    assert!((q.epsilon - 1.0).abs() < 1e-9, "ε = {}", q.epsilon);
    assert!((q.volume - 64.0).abs() < 1e-9, "volume = {}", q.volume);
}

#[test]
fn origin_outside_or_on_boundary_gives_zero() {
    // Cross-polytope moved by 2 along x: origin outside.
    let shifted: Vec<Wrench> = cross_polytope()
        .into_iter()
        .map(|w| w + unit(0, 2.0))
        .collect();
    let q = epsilon_of_wrenches(&shifted).unwrap();
    assert_eq!(q.epsilon, 0.0);
    assert!(!q.is_force_closure);
    assert!((q.volume - 64.0 / 720.0).abs() < 1e-9);
    // Moved by exactly 1: the origin is a vertex of the hull, not strictly inside.
    let touching: Vec<Wrench> = cross_polytope()
        .into_iter()
        .map(|w| w + unit(0, 1.0))
        .collect();
    assert_eq!(epsilon_of_wrenches(&touching).unwrap().epsilon, 0.0);
    assert!(!lp_force_closure(&touching).unwrap().is_force_closure);
}

#[test]
fn lp_margin_of_cross_polytope_is_uniform_weight() {
    let lp = lp_force_closure(&cross_polytope()).unwrap();
    assert!(lp.is_force_closure);
    assert!(
        (lp.margin - 1.0 / 12.0).abs() < 1e-9,
        "margin {}",
        lp.margin
    );
}

#[test]
fn cube_face_centres_need_friction() {
    let contacts = cube_face_centres();
    // Frictionless: normal forces through the centre give no torque → rank 3, not closure.
    let q0 = force_closure_quality(&contacts, &cube_params(0.0)).unwrap();
    assert_eq!(q0.rank, 3);
    assert_eq!(q0.num_wrenches, 6);
    assert_eq!(q0.epsilon, 0.0);
    assert!(!q0.is_force_closure);
    // With friction every torque axis is reachable from four faces.
    let q = force_closure_quality(&contacts, &cube_params(0.4)).unwrap();
    assert_eq!(q.rank, 6);
    assert_eq!(q.num_wrenches, 48);
    assert!(q.is_force_closure && q.epsilon > 0.05, "ε = {}", q.epsilon);
    // More friction, larger cones, a larger hull: ε grows.
    let q8 = force_closure_quality(&contacts, &cube_params(0.8)).unwrap();
    assert!(q8.epsilon > q.epsilon && q8.volume > q.volume);
    // A torque about an axis needs tangential force of 1/ρ-scaled lever 1: ε ≤ μ / ρ.
    assert!(q.epsilon <= 0.4 / 3f64.sqrt() + 1e-12);
}

#[test]
fn two_antipodal_point_contacts_are_never_force_closure() {
    // Hard-finger point contacts cannot resist torque about the line through them, whatever μ:
    // the wrenches span only 5 dimensions.
    let contacts = [
        c([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        c([-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
    ];
    for mu in [0.01, 0.4, 2.0] {
        let q = force_closure_quality(&contacts, &cube_params(mu)).unwrap();
        assert_eq!(q.rank, 5, "μ = {mu}");
        assert_eq!(q.epsilon, 0.0);
    }
    // Off-axis antipodal pairs (a four-contact pinch) do resist that torque with friction, and
    // the quality grows with μ from nearly nothing.
    let pinch = [
        c([1.0, 0.5, 0.0], [1.0, 0.0, 0.0]),
        c([1.0, -0.5, 0.0], [1.0, 0.0, 0.0]),
        c([-1.0, 0.0, 0.5], [-1.0, 0.0, 0.0]),
        c([-1.0, 0.0, -0.5], [-1.0, 0.0, 0.0]),
    ];
    let small = force_closure_quality(&pinch, &cube_params(0.01)).unwrap();
    let normal = force_closure_quality(&pinch, &cube_params(0.4)).unwrap();
    assert!(small.is_force_closure && normal.is_force_closure);
    assert!(small.epsilon < 0.01 && normal.epsilon > 10.0 * small.epsilon);
    let lp = lp_force_closure(&contact_wrenches(&pinch, &cube_params(0.4)).unwrap()).unwrap();
    assert!(lp.is_force_closure);
}

#[test]
fn contacts_on_one_face_cannot_be_force_closure() {
    // Every force pushes towards -z; nothing can pull the object up.
    let mut contacts = Vec::new();
    for &(x, y) in &[
        (0.5, 0.5),
        (-0.5, 0.5),
        (0.5, -0.5),
        (-0.5, -0.5),
        (0.0, 0.0),
    ] {
        contacts.push(c([x, y, 1.0], [0.0, 0.0, 1.0]));
    }
    let params = cube_params(0.8);
    // Parallel normals: every force has f_z = -1, the wrenches span 6-D linearly but lie in a
    // hyperplane off the origin (a flat hull, which Qhull would reject).
    let q = force_closure_quality(&contacts, &params).unwrap();
    assert_eq!((q.rank, q.hull_dim), (6, 5));
    assert_eq!((q.epsilon, q.volume), (0.0, 0.0));
    let lp = lp_force_closure(&contact_wrenches(&contacts, &params).unwrap()).unwrap();
    assert!(!lp.is_force_closure);
    // Tilted normals make the hull full-dimensional; the origin is still outside.
    let tilted: Vec<Contact> = contacts
        .iter()
        .enumerate()
        .map(|(i, k)| {
            Contact::new(
                k.point,
                Vector3::new(0.05 * i as f64, -0.03 * i as f64, 1.0),
            )
        })
        .collect();
    let q = force_closure_quality(&tilted, &params).unwrap();
    assert_eq!((q.rank, q.hull_dim), (6, 6));
    assert_eq!(q.epsilon, 0.0);
    assert!(q.volume > 0.0);
    let lp = lp_force_closure(&contact_wrenches(&tilted, &params).unwrap()).unwrap();
    assert!(!lp.is_force_closure);
}

#[test]
fn degenerate_sets_are_not_errors() {
    let params = cube_params(0.4);
    // No contact.
    let q = force_closure_quality(&[], &params).unwrap();
    assert_eq!((q.rank, q.num_wrenches, q.epsilon), (0, 0, 0.0));
    // One contact: w = [f; r × f / ρ] is linear in f, rank 3.
    let q = force_closure_quality(&[c([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])], &params).unwrap();
    assert_eq!(q.rank, 3);
    assert_eq!(q.epsilon, 0.0);
    // Coplanar frictionless contacts on the rim of the equator of a sphere: all forces in the
    // xy plane through the centre: rank 2.
    let rim: Vec<Contact> = (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            c([a.cos(), a.sin(), 0.0], [a.cos(), a.sin(), 0.0])
        })
        .collect();
    let q = force_closure_quality(&rim, &cube_params(0.0)).unwrap();
    assert_eq!(q.rank, 2);
    assert_eq!(q.epsilon, 0.0);
    // Wrenches straight in: all zero.
    let q = epsilon_of_wrenches(&[Vector6::zeros(); 10]).unwrap();
    assert_eq!((q.rank, q.epsilon), (0, 0.0));
    assert!(
        !lp_force_closure(&[Vector6::zeros(); 3])
            .unwrap()
            .is_force_closure
    );
}

#[test]
fn invalid_input_is_an_error() {
    let ok = [c([1.0, 0.0, 0.0], [1.0, 0.0, 0.0])];
    let nan = [c([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0])];
    let zero_normal = [c([1.0, 0.0, 0.0], [0.0, 0.0, 0.0])];
    let p = cube_params(0.4);
    assert!(matches!(
        force_closure_quality(&nan, &p),
        Err(Error::InvalidInput(_))
    ));
    assert!(matches!(
        force_closure_quality(&zero_normal, &p),
        Err(Error::InvalidInput(_))
    ));
    for bad in [
        p.with_mu(-0.1),
        p.with_mu(f64::NAN),
        p.with_cone_edges(2),
        ForceClosureParams::new(Point3::origin(), 0.0),
        ForceClosureParams::new(Point3::origin(), f64::INFINITY),
        ForceClosureParams::new(Point3::new(f64::NAN, 0.0, 0.0), 1.0),
    ] {
        assert!(
            matches!(
                force_closure_quality(&ok, &bad),
                Err(Error::InvalidInput(_))
            ),
            "{bad:?}"
        );
    }
    let mut w = cross_polytope();
    w[3][2] = f64::INFINITY;
    assert!(matches!(
        epsilon_of_wrenches(&w),
        Err(Error::InvalidInput(_))
    ));
    assert!(matches!(lp_force_closure(&w), Err(Error::InvalidInput(_))));
}

#[test]
fn normals_are_normalised() {
    let contacts = cube_face_centres();
    let scaled: Vec<Contact> = contacts
        .iter()
        .map(|k| Contact::new(k.point, k.normal * 3.7))
        .collect();
    let a = force_closure_quality(&contacts, &cube_params(0.4)).unwrap();
    let b = force_closure_quality(&scaled, &cube_params(0.4)).unwrap();
    assert!((a.epsilon - b.epsilon).abs() < 1e-12);
}

/// Fibonacci-lattice points on a sphere of radius `r`.
fn sphere_contacts(n: usize, r: f64) -> Vec<Contact> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let s = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            let n = Vector3::new(s * a.cos(), s * a.sin(), z);
            Contact::new(Point3::from(n * r), n)
        })
        .collect()
}

#[test]
fn sphere_with_many_contacts() {
    // With ρ = r, a contact's torque is n × f = μ n × u for a unit tangent u: the support of
    // the wrench set in any pure-torque direction is at most μ, so ε ≤ μ; a dense set of
    // contacts with 8-edge cones approaches that bound (the pure-torque directions are the
    // closest facets, since pure-force directions reach √(1+μ²)).
    let mu = 0.4;
    let r = 0.05;
    let params = ForceClosureParams::new(Point3::origin(), r).with_mu(mu);
    let q = force_closure_quality(&sphere_contacts(60, r), &params).unwrap();
    eprintln!("sphere, 60 contacts: ε = {} (μ = {mu})", q.epsilon);
    assert!(q.is_force_closure);
    assert!(q.epsilon <= mu + 1e-12, "ε = {}", q.epsilon);
    assert!(
        q.epsilon > 0.9 * mu,
        "ε = {} far below the dense limit μ",
        q.epsilon
    );
    // Fewer contacts (quicker hulls) for the invariances: a sparser set is further from μ.
    let sparse = force_closure_quality(&sphere_contacts(20, r), &params).unwrap();
    assert!(sparse.is_force_closure && sparse.epsilon < q.epsilon);
    // The object's size drops out when ρ scales with it.
    let big = ForceClosureParams::new(Point3::origin(), 10.0 * r).with_mu(mu);
    let q_big = force_closure_quality(&sphere_contacts(20, 10.0 * r), &big).unwrap();
    assert!((sparse.epsilon - q_big.epsilon).abs() < 1e-9);
    // A centre-of-mass offset shifts the object, not the quality, when everything moves.
    let offset = Vector3::new(0.3, -0.2, 1.0);
    let moved: Vec<Contact> = sphere_contacts(20, r)
        .into_iter()
        .map(|k| Contact::new(k.point + offset, k.normal))
        .collect();
    let moved_params = ForceClosureParams::new(Point3::from(offset), r).with_mu(mu);
    let q_moved = force_closure_quality(&moved, &moved_params).unwrap();
    assert!((sparse.epsilon - q_moved.epsilon).abs() < 1e-9);
}

#[test]
fn epsilon_is_invariant_to_contact_order() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let params = cube_params(0.5);
    let mut contacts = cube_face_centres();
    contacts.push(c([0.3, 1.0, -0.2], [0.0, 1.0, 0.0]));
    let base = force_closure_quality(&contacts, &params).unwrap();
    for _ in 0..10 {
        contacts.shuffle(&mut rng);
        let q = force_closure_quality(&contacts, &params).unwrap();
        assert!((q.epsilon - base.epsilon).abs() < 1e-9);
        assert!((q.volume - base.volume).abs() < 1e-9 * base.volume);
        // Shuffling the wrenches themselves too.
        let mut w = contact_wrenches(&contacts, &params).unwrap();
        w.shuffle(&mut rng);
        assert!((epsilon_of_wrenches(&w).unwrap().epsilon - base.epsilon).abs() < 1e-9);
    }
}

#[test]
fn max_distance_is_rho() {
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|b| {
            Point3::new(
                if b & 1 == 0 { 1.0 } else { -1.0 },
                if b & 2 == 0 { 1.0 } else { -1.0 },
                if b & 4 == 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    assert!((max_distance_from(&Point3::origin(), &corners) - 3f64.sqrt()).abs() < 1e-15);
    assert_eq!(max_distance_from(&Point3::origin(), &[]), 0.0);
}

/// A random grasp-like contact set: 2–5 contacts on the faces of a random box, normals tilted
/// a little (real meshes are not exact), random μ, centre of mass off the box centre.
struct RandomCase {
    contacts: Vec<Contact>,
    params: ForceClosureParams,
}

fn random_case(rng: &mut ChaCha8Rng) -> RandomCase {
    let half = Vector3::new(
        rng.gen_range(0.02..0.1),
        rng.gen_range(0.02..0.1),
        rng.gen_range(0.02..0.1),
    );
    let com = Point3::new(
        rng.gen_range(-0.3..0.3) * half.x,
        rng.gen_range(-0.3..0.3) * half.y,
        rng.gen_range(-0.3..0.3) * half.z,
    );
    let k = rng.gen_range(2..=5);
    let contacts = (0..k)
        .map(|_| {
            let axis = rng.gen_range(0..3);
            let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            let mut p = Vector3::new(
                rng.gen_range(-1.0..1.0) * half.x,
                rng.gen_range(-1.0..1.0) * half.y,
                rng.gen_range(-1.0..1.0) * half.z,
            );
            p[axis] = sign * half[axis];
            let mut n = Vector3::zeros();
            n[axis] = sign;
            n += Vector3::new(
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
            );
            Contact::new(Point3::from(p), n)
        })
        .collect();
    let corners: Vec<Point3<f64>> = (0..8)
        .map(|b| {
            Point3::new(
                if b & 1 == 0 { half.x } else { -half.x },
                if b & 2 == 0 { half.y } else { -half.y },
                if b & 4 == 0 { half.z } else { -half.z },
            )
        })
        .collect();
    let rho = max_distance_from(&com, &corners);
    let params = ForceClosureParams::new(com, rho).with_mu(rng.gen_range(0.1..1.0));
    RandomCase { contacts, params }
}

#[test]
fn epsilon_agrees_with_lp_on_random_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    let (mut yes, mut no, mut boundary) = (0, 0, 0);
    for i in 0..300 {
        let case = random_case(&mut rng);
        let w = contact_wrenches(&case.contacts, &case.params).unwrap();
        let q = epsilon_of_wrenches(&w).unwrap();
        let lp = lp_force_closure(&w).unwrap();
        assert_eq!(q.rank, lp.rank);
        if q.is_force_closure != lp.is_force_closure {
            // Allowed only where the origin is within a hair of the hull boundary.
            assert!(
                q.epsilon < 1e-6 && lp.margin < 1e-6,
                "case {i}: hull says {} (ε {}), LP says {} (margin {})",
                q.is_force_closure,
                q.epsilon,
                lp.is_force_closure,
                lp.margin
            );
            boundary += 1;
        } else if q.is_force_closure {
            yes += 1;
        } else {
            no += 1;
        }
    }
    eprintln!("LP agreement: {yes} force closure, {no} not, {boundary} boundary cases");
    // The comparison means something only if both answers occur often.
    assert!(
        yes >= 30 && no >= 30,
        "yes {yes}, no {no}, boundary {boundary}"
    );
    assert!(boundary <= 3, "{boundary} boundary cases");
}

/// The Python interpreter, by the rule of the whole workspace (the same as
/// `integration_tests::python` in `tests/src/lib.rs`, which this crate cannot depend on):
/// `$PYTHON` when set and not empty, else the workspace's venv `build/venv/bin/python` when it
/// exists, else `python3` from `PATH`.
fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("PYTHON").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../build/venv/bin/python");
    if venv.exists() {
        return venv;
    }
    PathBuf::from("python3")
}

const SCIPY_EPSILON: &str = r#"
import sys
import numpy as np
from scipy.spatial import ConvexHull
for line in open(sys.argv[1]):
    w = np.array([float(x) for x in line.split()]).reshape(-1, 6)
    hull = ConvexHull(w)
    # equations: [unit outward normal, offset], inside points have normal.x + offset < 0
    worst = hull.equations[:, -1].max()
    eps = -worst if worst < -1e-12 else 0.0
    print(repr(float(eps)), repr(float(hull.volume)))
"#;

#[test]
fn epsilon_matches_scipy_qhull_on_random_sets() {
    let py = python();
    let probe = Command::new(&py)
        .args(["-c", "import scipy.spatial"])
        .output();
    match probe {
        Ok(out) if out.status.success() => {}
        Ok(out) => panic!(
            "{} cannot import scipy ({}); install it with `{} -m pip install scipy` or set PYTHON",
            py.display(),
            String::from_utf8_lossy(&out.stderr).trim(),
            py.display()
        ),
        Err(e) => panic!(
            "Python not found at {} ({e}); create build/venv (scripts/install-deps) or set PYTHON",
            py.display()
        ),
    }
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut ours = Vec::new();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("wrenches.txt");
    let mut f = std::fs::File::create(&input).unwrap();
    while ours.len() < 250 {
        let case = random_case(&mut rng);
        let w = contact_wrenches(&case.contacts, &case.params).unwrap();
        let q = epsilon_of_wrenches(&w).unwrap();
        if q.hull_dim < 6 {
            continue; // scipy raises on such sets; our answer (ε = 0) is tested elsewhere
        }
        let line: Vec<String> = w
            .iter()
            .flat_map(|x| x.iter().map(|v| format!("{v:e}")))
            .collect();
        writeln!(f, "{}", line.join(" ")).unwrap();
        ours.push(q);
    }
    drop(f);
    let out = Command::new(&py)
        .args(["-c", SCIPY_EPSILON])
        .arg(&input)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let theirs: Vec<(f64, f64)> = text
        .lines()
        .map(|l| {
            let mut it = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    assert_eq!(theirs.len(), ours.len());
    let mut closure = 0;
    for (i, (q, (eps, vol))) in ours.iter().zip(&theirs).enumerate() {
        assert!(
            (q.epsilon - eps).abs() < 1e-6,
            "set {i}: ε ours {} scipy {eps}",
            q.epsilon
        );
        assert!(
            (q.volume - vol).abs() <= 1e-6 * vol.max(1e-12),
            "set {i}: volume ours {} scipy {vol}",
            q.volume
        );
        closure += q.is_force_closure as usize;
    }
    eprintln!(
        "scipy agreement on {} sets, {closure} force closure",
        ours.len()
    );
    assert!(
        closure >= 30 && ours.len() - closure >= 30,
        "{closure} of {}",
        ours.len()
    );
}

#[test]
fn hulls_on_several_threads_agree() {
    // The precomputation will run hulls in parallel; Qhull's reentrant library keeps all state
    // in its own instance, so concurrent calls must give the sequential answers.
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let cases: Vec<Vec<Wrench>> = (0..40)
        .map(|_| {
            let case = random_case(&mut rng);
            contact_wrenches(&case.contacts, &case.params).unwrap()
        })
        .collect();
    let sequential: Vec<f64> = cases
        .iter()
        .map(|w| epsilon_of_wrenches(w).unwrap().epsilon)
        .collect();
    let parallel: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    cases
                        .iter()
                        .map(|w| epsilon_of_wrenches(w).unwrap().epsilon)
                        .collect::<Vec<f64>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for p in parallel {
        assert_eq!(p, sequential);
    }
}

#[test]
fn nearly_flat_sets_are_results_not_errors() {
    // Wrench sets a hair away from flat, around the rank threshold: whichever side of it they
    // fall, the answer is a quality (here ε = 0, the origin is outside), never an error, from
    // the hull and from the LP (whose first formulation, with λ ≥ 0, made microlp fail with
    // "Singular matrix" at a perturbation of 1e-7).
    let params = cube_params(0.4);
    let contacts: Vec<Contact> = [(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)]
        .iter()
        .map(|&(x, y)| c([x, y, 1.0], [0.0, 0.0, 1.0]))
        .collect();
    let flat = contact_wrenches(&contacts, &params).unwrap();
    for exp in 3..=14 {
        let mut w = flat.clone();
        w[5][2] += 10f64.powi(-exp);
        let q = epsilon_of_wrenches(&w).unwrap_or_else(|e| panic!("perturbation 1e-{exp}: {e}"));
        assert_eq!(q.epsilon, 0.0, "perturbation 1e-{exp}");
        let lp = lp_force_closure(&w).unwrap_or_else(|e| panic!("LP, perturbation 1e-{exp}: {e}"));
        assert!(!lp.is_force_closure, "perturbation 1e-{exp}");
    }
    // And around a force-closure set: tiny perturbations keep ε.
    let fc = contact_wrenches(&cube_face_centres(), &params).unwrap();
    let base = epsilon_of_wrenches(&fc).unwrap().epsilon;
    for exp in 6..=14 {
        let mut w = fc.clone();
        w[7][4] += 10f64.powi(-exp);
        let q = epsilon_of_wrenches(&w).unwrap();
        assert!((q.epsilon - base).abs() < 10f64.powi(-exp) * 10.0 + 1e-12);
    }
}

/// A set read back from the peer: ε, affine dimension, ε with the cones turned by half a step,
/// the wrenches.
struct PeerEpsilon {
    epsilon: f64,
    hull_dim: usize,
    epsilon_half_step: f64,
    q12: bool,
    support: f64,
    wrenches: Vec<Wrench>,
}

/// Grasps of each shipped grasp-set file that also give sub-sets (without their first or last
/// contact) for the LP comparison, and whose cones the peer also turns by half a step.
const PER_FILE: usize = 12;
/// Relative agreement of ε with the stored ε that most grasps meet ...
const TIGHT: f64 = 1e-6;
/// ... this share of them ...
const TIGHT_SHARE: f64 = 0.9;
/// ... and that every grasp meets: contacts on flat faces give nearly coplanar wrenches, and
/// scipy's Qhull and the qhull crate's Qhull 2020.2 merge them into different facets.
const LOOSE: f64 = 2e-3;

/// ε from first principles on the shipped grasp sets: for **every** grasp of each file in
/// planner/grasps/, `tests/peers/epsilon_from_contacts.py` builds the friction cones and
/// wrenches with numpy from the header's μ, cone edges, centre and ρ and the grasp's scored
/// contacts alone (`Grasp::scored_contacts`, what `planner grasps show --json` exports: the
/// stored contacts without the repeats precompute drops before scoring), following
/// docs/force-closure.md, and computes ε with scipy's ConvexHull. It must equal the stored ε to
/// a relative `TIGHT` for `TIGHT_SHARE` of the grasps and to `LOOSE` for all, and scipy's Qhull
/// must accept every one of them with its default options. For `PER_FILE` grasps per file
/// (evenly spaced), the same contact sets without their first or their last contact give sets
/// with and without force closure; on all of them the LP verdict (`lp_force_closure` on the
/// peer's wrenches) must agree with the peer's ε > 0 (sets with 0 < ε < 1e-9 are not judged),
/// and the hull-free screen (`exclusion_certificate`) must never exclude a set whose ε > 0.
#[test]
fn stored_epsilon_matches_first_principles() {
    let py = python();
    let probe = Command::new(&py)
        .args(["-c", "import numpy, scipy.spatial"])
        .output();
    match probe {
        Ok(out) if out.status.success() => {}
        Ok(out) => panic!(
            "{} cannot import numpy and scipy ({}); install them with `{} -m pip install numpy \
             scipy` or set PYTHON",
            py.display(),
            String::from_utf8_lossy(&out.stderr).trim(),
            py.display()
        ),
        Err(e) => panic!(
            "Python not found at {} ({e}); create build/venv (scripts/install-deps) or set PYTHON",
            py.display()
        ),
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let peer = root.join("tests/peers/epsilon_from_contacts.py");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("planner/grasps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "grasps"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 9, "{files:?}");
    let dir = tempfile::tempdir().unwrap();
    let (mut full, mut lp_yes, mut lp_no, mut boundary) = (0, 0, 0, 0);
    let (mut max_rel, mut max_wrench_diff, mut max_phase_rel) = (0.0f64, 0.0f64, 0.0f64);
    let mut tight = 0;
    let mut outliers = Vec::new();
    let mut scratch = ForceClosureScratch::new();
    for file in &files {
        let set = grasp::GraspSet::read_from(file, None, None).unwrap();
        let h = &set.header;
        let params = ForceClosureParams::new(h.center_of_mass, h.torque_scale)
            .with_mu(h.mu)
            .with_cone_edges(h.cone_edges as usize);
        let n = set.grasps.len();
        let picked: Vec<usize> = (0..n.min(PER_FILE))
            .map(|i| i * n / n.min(PER_FILE))
            .collect();
        // (contacts, stored ε if a whole grasp, whether the peer also turns its cones)
        let mut sets: Vec<(Vec<Contact>, Option<f64>, bool)> = Vec::new();
        let mut grasp_of = Vec::new();
        for (g, grasp) in set.grasps.iter().enumerate() {
            let contacts = grasp.scored_contacts();
            let is_picked = picked.contains(&g);
            sets.push((contacts.clone(), Some(grasp.epsilon), is_picked));
            grasp_of.push(g);
            // Without its first contact, and without its last: sets with and without force
            // closure for the LP comparison.
            if is_picked && contacts.len() > 1 {
                for drop in [0, contacts.len() - 1] {
                    let mut fewer = contacts.clone();
                    fewer.remove(drop);
                    sets.push((fewer, None, false));
                    grasp_of.push(g);
                }
            }
        }
        let input = dir.path().join("contacts.txt");
        let mut f = std::fs::File::create(&input).unwrap();
        let com = h.center_of_mass;
        writeln!(
            f,
            "{:?} {} {:?} {:?} {:?} {:?}",
            h.mu, h.cone_edges, com.x, com.y, com.z, h.torque_scale
        )
        .unwrap();
        for (contacts, _, turn) in &sets {
            // A leading "h": the peer also computes ε with the cones turned by half a step.
            let mut line = format!("{}{}", if *turn { "h " } else { "" }, contacts.len());
            for c in contacts {
                for v in c.point.coords.iter().chain(c.normal.iter()) {
                    line.push_str(&format!(" {v:?}"));
                }
            }
            writeln!(f, "{line}").unwrap();
        }
        drop(f);
        let out = Command::new(&py).arg(&peer).arg(&input).output().unwrap();
        assert!(
            out.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&out.stderr)
        );
        let peer_sets: Vec<PeerEpsilon> = String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| {
                let v: Vec<&str> = l.split_whitespace().collect();
                let nums: Vec<f64> = v[5..].iter().map(|x| x.parse().unwrap()).collect();
                PeerEpsilon {
                    epsilon: v[0].parse().unwrap(),
                    hull_dim: v[1].parse().unwrap(),
                    epsilon_half_step: v[2].parse().unwrap(),
                    q12: v[3] == "1",
                    support: v[4].parse().unwrap(),
                    wrenches: nums.chunks(6).map(Vector6::from_column_slice).collect(),
                }
            })
            .collect();
        assert_eq!(peer_sets.len(), sets.len(), "{}", file.display());
        for (k, ((contacts, stored, turned), p)) in sets.iter().zip(&peer_sets).enumerate() {
            let what = format!("{} set {k} ({} contacts)", file.display(), contacts.len());
            // Diagnostic: the peer's wrenches are ours (same convention, same order).
            let ours = contact_wrenches(contacts, &params).unwrap();
            assert_eq!(ours.len(), p.wrenches.len(), "{what}");
            for (a, b) in ours.iter().zip(&p.wrenches) {
                max_wrench_diff = max_wrench_diff.max((a - b).amax());
            }
            if let Some(stored) = stored {
                full += 1;
                assert!(
                    *stored > 0.0,
                    "{what}: a stored grasp without force closure"
                );
                assert_eq!(p.hull_dim, 6, "{what}");
                let rel = (p.epsilon - stored).abs() / stored;
                max_rel = max_rel.max(rel);
                assert!(
                    rel <= LOOSE,
                    "{what}: stored ε {stored}, from first principles {}",
                    p.epsilon
                );
                // The peer's ε is its own support function along its nearest facet's normal
                // (its facets are the hull's, not merged away from the points).
                assert!((p.support - p.epsilon).abs() <= 1e-9 * stored, "{what}");
                if rel <= TIGHT {
                    tight += 1;
                } else {
                    outliers.push(format!(
                        "{} grasp {} ({} contacts{}): relative {rel:.1e}",
                        file.file_name().unwrap().to_string_lossy(),
                        grasp_of[k],
                        contacts.len(),
                        if p.q12 { ", scipy needed Q12" } else { "" }
                    ));
                }
                assert!(!p.q12, "{what}: scipy's Qhull refused the scored contacts");
                if *turned {
                    max_phase_rel =
                        max_phase_rel.max((p.epsilon_half_step - stored).abs() / stored);
                }
                // The screen sees a force-closure set: it must not exclude it.
                assert_eq!(
                    exclusion_certificate(&ours, &mut scratch),
                    None,
                    "{what}: a stored grasp excluded by the screen"
                );
                continue;
            }
            if p.epsilon > 0.0 {
                assert_eq!(
                    exclusion_certificate(&ours, &mut scratch),
                    None,
                    "{what}: ε {} but excluded by the screen",
                    p.epsilon
                );
            }
            let lp = lp_force_closure(&p.wrenches).unwrap();
            if p.epsilon > 0.0 && p.epsilon < 1e-9 {
                boundary += 1;
                continue;
            }
            assert_eq!(
                lp.is_force_closure,
                p.epsilon > 0.0,
                "{what}: LP margin {} vs ε {}",
                lp.margin,
                p.epsilon
            );
            if lp.is_force_closure {
                lp_yes += 1;
            } else {
                lp_no += 1;
            }
        }
    }
    eprintln!(
        "{full} stored grasps of {} files: ε from first principles within a relative {max_rel:.1e} \
         of the stored ε; wrenches differ from ours by at most {max_wrench_diff:.1e}; cones \
         turned by half an edge step change ε by up to {:.1} %; LP verdicts: {lp_yes} force \
         closure, {lp_no} not, {boundary} boundary",
        files.len(),
        100.0 * max_phase_rel
    );
    eprintln!("grasps beyond a relative {TIGHT:e}: {outliers:#?}");
    let stored_total: usize = files
        .iter()
        .map(|f| grasp::GraspSet::read_from(f, None, None).unwrap().len())
        .sum();
    assert_eq!(full, stored_total, "every stored grasp is checked");
    assert!(
        tight as f64 >= TIGHT_SHARE * full as f64,
        "only {tight} of {full} grasps within a relative {TIGHT:e}"
    );
    assert!(lp_yes >= 50 && lp_no >= 20, "yes {lp_yes}, no {lp_no}");
}

/// The hull-free screen on random contact sets: `screened_quality` gives bit for bit the ε of
/// `force_closure_quality` (and its whole quality when it builds the hull), it excludes only
/// sets with ε = 0, and it excludes most of them (else it would save nothing).
#[test]
fn screen_is_exact_on_random_sets() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut scratch = ForceClosureScratch::new();
    let (mut excluded, mut not_fc, mut fc) = (0, 0, 0);
    for i in 0..400 {
        let case = random_case(&mut rng);
        let q = force_closure_quality(&case.contacts, &case.params).unwrap();
        let s = screened_quality(&case.contacts, &case.params, &mut scratch).unwrap();
        assert_eq!(s.epsilon().to_bits(), q.epsilon.to_bits(), "case {i}");
        match s {
            Screened::Excluded(support) => {
                assert!(support <= EXCLUSION_TOLERANCE, "case {i}");
                assert_eq!(q.epsilon, 0.0, "case {i}");
                excluded += 1;
            }
            // A set the screen lets through gets the very hull `force_closure_quality` builds
            // (an excluded one has no volume: nothing keeps a set without force closure).
            Screened::Hull(h) => assert_eq!(h, q, "case {i}"),
        }
        if q.is_force_closure {
            fc += 1;
        } else {
            not_fc += 1;
        }
    }
    eprintln!("{fc} force closure, {not_fc} not, {excluded} of them excluded without a hull");
    assert!(fc >= 30 && not_fc >= 30, "{fc} {not_fc}");
    assert!(excluded * 10 >= not_fc * 9, "{excluded} of {not_fc}");
}

/// The screen's certificate on hand-made sets: a set on one side of a plane through the origin
/// is excluded, the cross-polytope (ε = 1/√6) is not, and inputs it cannot use (too few,
/// non-finite, centroid at the origin) are answered without a panic.
#[test]
fn exclusion_certificate_cases() {
    let mut scratch = ForceClosureScratch::new();
    // The cross-polytope: origin well inside, not excluded.
    assert_eq!(exclusion_certificate(&cross_polytope(), &mut scratch), None);
    // Shifted by +2 along x: every wrench has x ≥ 1, the origin is outside.
    let shifted: Vec<Wrench> = cross_polytope().iter().map(|w| w + unit(0, 2.0)).collect();
    let s = exclusion_certificate(&shifted, &mut scratch).expect("excluded");
    // Any facet normal at the vertex the ray from the centroid hits (e.g. (−1, ±1, …)/√6)
    // proves it; the origin is at least 1/√6 away from the hull along it.
    assert!(s <= -1.0 / 6f64.sqrt() + 1e-9, "support {s}");
    // Shifted by exactly 1: the origin is a vertex, on the boundary: excluded with support 0.
    let touching: Vec<Wrench> = cross_polytope().iter().map(|w| w + unit(0, 1.0)).collect();
    let s = exclusion_certificate(&touching, &mut scratch).expect("excluded");
    assert!(s.abs() <= 1e-15, "support {s}");
    // Fewer than 7 wrenches: flat, excluded without solving.
    assert_eq!(
        exclusion_certificate(&shifted[..6], &mut scratch),
        Some(0.0)
    );
    // Non-finite: not excluded (epsilon_of_wrenches reports the error).
    let mut bad = cross_polytope();
    bad[3][2] = f64::NAN;
    assert_eq!(exclusion_certificate(&bad, &mut scratch), None);
    // Flat but many points (the face of a cube with parallel normals): excluded.
    let params = cube_params(0.4);
    let face: Vec<Contact> = [(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)]
        .iter()
        .map(|&(x, y)| c([x, y, 1.0], [0.0, 0.0, 1.0]))
        .collect();
    let w = contact_wrenches(&face, &params).unwrap();
    assert!(exclusion_certificate(&w, &mut scratch).is_some());
    // The cube's six face centres with friction: force closure, not excluded.
    let w = contact_wrenches(&cube_face_centres(), &params).unwrap();
    assert_eq!(exclusion_certificate(&w, &mut scratch), None);
}
