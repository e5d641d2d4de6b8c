//! Forward kinematics against the DH table and against Pinocchio; Jacobians against finite
//! differences; bad models and bad joint values give errors.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use nalgebra::{Matrix4, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{load_robot, Error, Model, Pose};

fn random_config(m: &Model, rng: &mut ChaCha8Rng) -> Vec<f64> {
    m.dof_limits()
        .iter()
        .map(|l| rng.gen_range(l.lower..=l.upper))
        .collect()
}

/// Corke's standard DH table of the Puma 560 with d1 = 0.672 m, written out independently.
fn puma_dh(q: &[f64]) -> Vec<Matrix4<f64>> {
    let a = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0];
    let d = [0.672, 0.0, 0.15005, 0.4318, 0.0, 0.0];
    let al = [
        std::f64::consts::FRAC_PI_2,
        0.0,
        -std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        0.0,
    ];
    let mut t = Matrix4::identity();
    let mut out = Vec::new();
    for i in 0..6 {
        let (ct, st, ca, sa) = (q[i].cos(), q[i].sin(), al[i].cos(), al[i].sin());
        #[rustfmt::skip]
        let a_i = Matrix4::new(
            ct, -st * ca,  st * sa, a[i] * ct,
            st,  ct * ca, -ct * sa, a[i] * st,
            0.0,      sa,       ca,      d[i],
            0.0,     0.0,      0.0,       1.0);
        t *= a_i;
        out.push(t);
    }
    out
}

#[test]
fn puma_fk_equals_dh_table() {
    let r = load_robot("puma560_barrett").unwrap();
    let m = &r.model;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let links: Vec<usize> = (1..=6)
        .map(|i| m.link_id(&format!("link{i}")).unwrap())
        .collect();
    let flange = m.link_id("flange").unwrap();
    let arm: Vec<usize> = (1..=6)
        .map(|i| m.dof_id(&format!("joint{i}")).unwrap())
        .collect();
    for _ in 0..500 {
        let q = random_config(m, &mut rng);
        let qa: Vec<f64> = arm.iter().map(|&d| q[d]).collect();
        let dh = puma_dh(&qa);
        let poses = m.fk(&q).unwrap();
        let f = poses[flange].to_homogeneous();
        assert!(
            (f - dh[5]).abs().max() < 1e-9,
            "flange differs from DH frame 6:\n{f}\n{}",
            dh[5]
        );
        // DH frame i-1 origin = origin of URDF link i (joint i axis passes through it).
        for i in 1..6 {
            let p = poses[links[i]].translation.vector;
            let o = dh[i - 1].fixed_view::<3, 1>(0, 3).into_owned();
            assert!(
                (p - o).norm() < 1e-9,
                "link{} origin differs from DH frame {}",
                i + 1,
                i
            );
            let z = poses[links[i]].rotation * Vector3::z();
            let zdh = dh[i - 1].fixed_view::<3, 1>(0, 2).into_owned();
            assert!((z - zdh).norm() < 1e-9, "joint {} axis differs", i + 1);
        }
    }
}

fn pinocchio_poses(
    urdf: &std::path::Path,
    configs: &[serde_json::Value],
) -> Vec<serde_json::Map<String, serde_json::Value>> {
    common::require_pinocchio();
    let req = serde_json::json!({"urdf": urdf, "configs": configs});
    let mut child = Command::new(common::python())
        .arg(common::peers_dir().join("pinocchio_fk.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 must be installed");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(req.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "pinocchio peer failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_object().unwrap().clone())
        .collect()
}

#[test]
fn fk_agrees_with_pinocchio_on_every_model() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let entries = robots::list_models().unwrap();
    assert!(entries.len() >= 13);
    for e in entries {
        let m = Model::from_urdf_file(&e.urdf).unwrap();
        let mut qs = Vec::new();
        let mut cfgs = Vec::new();
        for _ in 0..50 {
            let q = random_config(&m, &mut rng);
            cfgs.push(robots::json::joints_to_json(&m, &q));
            qs.push(q);
        }
        let peer = pinocchio_poses(&e.urdf, &cfgs);
        assert_eq!(peer.len(), qs.len());
        let mut worst: f64 = 0.0;
        for (q, pp) in qs.iter().zip(&peer) {
            let poses = m.fk(q).unwrap();
            assert_eq!(pp.len(), m.links.len(), "{}: link count differs", e.name);
            for (l, p) in m.links.iter().zip(&poses) {
                let v: Vec<f64> = pp[&l.name]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                let dp = (p.translation.vector - Vector3::new(v[0], v[1], v[2])).norm();
                let qp = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    v[3], v[4], v[5], v[6],
                ));
                let dr = p.rotation.angle_to(&qp);
                worst = worst.max(dp);
                assert!(
                    dp < 1e-9,
                    "{}: link {} position differs by {dp} m",
                    e.name,
                    l.name
                );
                assert!(
                    dr < 1e-9,
                    "{}: link {} rotation differs by {dr} rad",
                    e.name,
                    l.name
                );
            }
        }
        eprintln!(
            "{}: worst position difference to Pinocchio {worst:e} m",
            e.name
        );
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    for name in ["hrp2", "puma560_barrett"] {
        let r = load_robot(name).unwrap();
        let m = &r.model;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let q = random_config(m, &mut rng);
            let poses = m.fk(&q).unwrap();
            for link in 1..m.links.len() {
                let tool = Pose::translation(0.01, 0.02, 0.03);
                let jac = m.jacobian(&poses, link, &tool).unwrap();
                let p0 = poses[link] * tool;
                for d in 0..m.dof() {
                    let h = 1e-6;
                    let mut q1 = q.clone();
                    q1[d] += h;
                    let p1 = m.fk(&q1).unwrap()[link] * tool;
                    let v = (p1.translation.vector - p0.translation.vector) / h;
                    let w = (p1.rotation * p0.rotation.inverse()).scaled_axis() / h;
                    let col = jac.column(d);
                    assert!(
                        (col.fixed_rows::<3>(0) - v).norm() < 1e-5,
                        "{name} link {link} dof {d} linear"
                    );
                    assert!(
                        (col.fixed_rows::<3>(3) - w).norm() < 1e-5,
                        "{name} link {link} dof {d} angular"
                    );
                }
            }
            // Chain Jacobian equals the matching columns of the full Jacobian.
            for c in &r.chains {
                let base = poses[c.base];
                let (tip, jc) = m.chain_jacobian(c, &q, &base, &Pose::identity()).unwrap();
                assert!((tip.translation.vector - poses[c.tip].translation.vector).norm() < 1e-12);
                let jf = m.jacobian(&poses, c.tip, &Pose::identity()).unwrap();
                for (k, &d) in c.dofs.iter().enumerate() {
                    assert!(
                        (jc.column(k) - jf.column(d)).norm() < 1e-12,
                        "{name} chain {}",
                        c.name
                    );
                }
            }
        }
    }
}

#[test]
fn mimic_joints_follow_their_driver() {
    let r = load_robot("puma560_barrett").unwrap();
    let m = &r.model;
    let q = m
        .config_from_pairs([("bh_j12_proximal", 0.9), ("bh_j11_spread", 0.4)], None)
        .unwrap();
    let pos: std::collections::HashMap<String, f64> =
        m.joint_positions(&q).unwrap().into_iter().collect();
    assert!((pos["bh_j13_distal"] - (0.9 / 3.0 + 42f64.to_radians())).abs() < 1e-12);
    assert!((pos["bh_j21_spread"] + 0.4).abs() < 1e-12);
    assert!((pos["bh_j23_distal"] - 42f64.to_radians()).abs() < 1e-12);
}

#[test]
fn link_pose_equals_full_fk() {
    let r = load_robot("hrp2").unwrap();
    let m = &r.model;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let q = random_config(m, &mut rng);
    let poses = m.fk(&q).unwrap();
    for (l, full) in poses.iter().enumerate() {
        let p = m.link_pose(&q, l).unwrap();
        assert!((p.to_homogeneous() - full.to_homogeneous()).abs().max() < 1e-12);
    }
}

#[test]
fn bad_joint_values_are_errors() {
    let r = load_robot("hrp2").unwrap();
    let m = &r.model;
    let mut q = m.zero_config();
    q[0] = f64::NAN;
    assert!(matches!(m.fk(&q), Err(Error::NotFinite { .. })));
    q[0] = f64::INFINITY;
    assert!(matches!(m.fk(&q), Err(Error::NotFinite { .. })));
    assert!(matches!(
        m.fk(&[0.0; 3]),
        Err(Error::WrongLength {
            expected: 18,
            got: 3
        })
    ));
    let c = r.chain("right_arm").unwrap();
    assert!(m
        .chain_jacobian(c, &[0.0; 3], &Pose::identity(), &Pose::identity())
        .is_err());
    assert!(m.link_pose(&[0.0; 3], 1).is_err());
    assert!(m.link_pose(&m.zero_config(), 10_000).is_err());
    let mut q = m.zero_config();
    q[m.dof_id("r_elbow").unwrap()] = 1.0;
    assert!(matches!(m.check_limits(&q), Err(Error::OutOfLimits { .. })));
    assert!(m.config_from_pairs([("no_such_joint", 0.0)], None).is_err());
    assert!(
        m.config_from_pairs([("waist_fixed", 0.0)], None).is_err(),
        "fixed joints are not settable"
    );
    let p = load_robot("puma560_barrett").unwrap();
    assert!(
        p.model
            .config_from_pairs([("bh_j13_distal", 0.0)], None)
            .is_err(),
        "mimic joints are not settable"
    );
    assert!(robots::json::parse_joints(m, "{\"r_elbow\": \"x\"}", None).is_err());
    assert!(robots::json::parse_joints(m, "[1, 2]", None).is_err());
    assert!(robots::json::parse_joints(m, "not json", None).is_err());
}

#[test]
fn velocity_limits() {
    let r = load_robot("hrp2").unwrap();
    let m = &r.model;
    let e = m.dof_id("r_elbow").unwrap();
    let vmax = m.dof_limits()[e].velocity;
    assert_eq!(vmax, 4.0);
    let mut qd = m.zero_config();
    qd[e] = vmax;
    m.check_velocities(&qd).unwrap();
    qd[e] = -vmax * 1.01;
    assert!(matches!(
        m.check_velocities(&qd),
        Err(Error::OutOfLimits { .. })
    ));
    let a = m.zero_config();
    let mut b = a.clone();
    b[e] = -2.0;
    b[m.dof_id("chest_yaw").unwrap()] = 0.6; // 3 rad/s limit: 0.2 s, the elbow needs 0.5 s
    assert!((m.min_duration(&a, &b).unwrap() - 0.5).abs() < 1e-12);
    assert!(m.min_duration(&a, &[0.0]).is_err());
}

#[test]
fn bad_urdf_is_an_error() {
    let cases = [
        ("", "empty", "No elements found"),
        ("<robot name=\"x\"></robot>", "no links", "the robot has no links"),
        ("<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/></robot>", "two roots", "expected exactly one root link, found 2: a, b"),
        (
            "<robot name=\"x\"><link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"zz\"/><limit lower=\"0\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint></robot>",
            "unknown child",
            "joint 'j' has unknown child link 'zz'",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 0\"/><limit lower=\"0\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint></robot>",
            "zero axis",
            "joint 'j' has a zero axis",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><limit lower=\"2\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint></robot>",
            "inverted limits",
            "joint 'j' has invalid limits [2, 1]",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>",
            "floating joint",
            "joint 'j': unsupported type Floating",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><limit lower=\"0\" upper=\"1\" velocity=\"1\" effort=\"1\"/><mimic joint=\"nope\"/></joint></robot>",
            "mimic of unknown joint",
            "joint 'j' mimics unknown joint 'nope'",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"><collision><geometry><mesh filename=\"missing.stl\"/></geometry></collision></link></robot>",
            "missing mesh",
            "link 'a': cannot access ./missing.stl: No such file",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"><collision><geometry><box size=\"1 -1 1\"/></geometry></collision></link></robot>",
            "negative size",
            "link 'a': invalid box size -1",
        ),
    ];
    // Each is a bad-URDF error (not an I/O or input error) naming the string source and
    // saying what is wrong.
    for (text, what, message) in cases {
        match Model::from_urdf_str(text) {
            Err(Error::Urdf {
                source_name,
                message: got,
            }) => {
                assert_eq!(source_name, "<string>", "{what}");
                assert!(
                    got.contains(message),
                    "{what}: expected a message with {message:?}, got {got:?}"
                );
            }
            other => panic!("{what} must be rejected as a bad URDF, got {other:?}"),
        }
    }
    match Model::from_urdf_file("/no/such/file.urdf") {
        Err(Error::Io { path, source }) => {
            assert_eq!(path, std::path::Path::new("/no/such/file.urdf"));
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        other => panic!("a missing file is an I/O error naming it, got {other:?}"),
    }
}

#[test]
fn stl_mesh_loads() {
    // A binary STL tetrahedron written here, loaded through a URDF mesh element.
    let dir = std::env::temp_dir().join(format!("robots-stl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let v = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let tris = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut bytes = vec![0u8; 80];
    bytes.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        bytes.extend_from_slice(&[0u8; 12]);
        for &i in &t {
            for c in v[i] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(dir.join("tet.stl"), &bytes).unwrap();
    let urdf = "<robot name=\"m\"><link name=\"a\"><collision><geometry><mesh filename=\"tet.stl\" scale=\"0.5 0.5 0.5\"/></geometry></collision></link></robot>";
    std::fs::write(dir.join("m.urdf"), urdf).unwrap();
    let m = Model::from_urdf_file(dir.join("m.urdf")).unwrap();
    let obj = robots::ObjectModel::from_model(m).unwrap();
    let a = obj.local_aabb();
    assert!((a.maxs.x - 0.5).abs() < 1e-6 && a.mins.x.abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();
}
