//! Tests of the grasp-set file: round trip, every kind of bad file, and the cache directory.

use grasp::grasp_set::{
    hash_bytes, Grasp, GraspCache, GraspCacheKey, GraspContact, GraspSet, GraspSetHeader,
    SamplingParams, FORMAT_VERSION, PREAMBLE_LEN,
};
use grasp::{Error, HashedModel};
use nalgebra::{Isometry3, Point3, Vector3};
use std::cell::Cell;

fn header() -> GraspSetHeader {
    GraspSetHeader {
        hand_hash: hash_bytes(b"barrett hand urdf"),
        object_hash: hash_bytes(b"mug mesh"),
        tool_version: grasp::grasp_set::tool_version(),
        hand_name: "barrett".into(),
        object_name: "mug".into(),
        sampling: SamplingParams {
            grid_spacing: 0.02,
            num_rolls: 8,
            preshape_names: vec!["spread-0".into(), "spread-90°".into()],
        },
        mu: 0.4,
        cone_edges: 8,
        center_of_mass: Point3::new(0.001, -0.002, 0.05),
        torque_scale: 0.0731,
        finger_joint_names: vec!["j11".into(), "j12".into(), "j21".into(), "j22".into()],
    }
}

fn grasp(i: usize) -> Grasp {
    let x = i as f64;
    Grasp {
        target: Point3::new(0.01 * x, 0.02, -0.03),
        approach: Vector3::new(0.0, -1.0, 0.0),
        roll: 0.785 * x,
        preshape_index: (i % 2) as u32,
        preshape_joints: vec![0.0, 0.1 * x],
        hand_pose: Isometry3::new(Vector3::new(0.1, x, -0.3), Vector3::new(0.3, -0.2, 0.1 * x)),
        finger_joints: vec![0.5, 1.0, 0.25 + x, 1e-300],
        contacts: (0..(i % 4))
            .map(|k| GraspContact {
                point: Point3::new(k as f64, 0.5, -0.5),
                normal: Vector3::new(0.0, 0.0, 1.0),
                link: format!("finger{k}_distal"),
            })
            .collect(),
        epsilon: 0.0123 * x,
        volume: 1e-4 * x,
    }
}

fn set(n: usize) -> GraspSet {
    GraspSet {
        header: header(),
        grasps: (0..n).map(grasp).collect(),
    }
}

#[test]
fn round_trip_is_exact_and_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.grasps");
    let original = set(7);
    original.write_to(&path).unwrap();
    let read = GraspSet::read_from(&path, None, None).unwrap();
    assert_eq!(read, original);
    assert_eq!(read.len(), 7);
    assert_eq!(
        read.header.finger_joint_names,
        original.header.finger_joint_names
    );
    assert_eq!(read.grasps[3].contacts[2].link, "finger2_distal");
    let again = dir.path().join("b.grasps");
    read.write_to(&again).unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
    // With the right expected hashes too; and an empty set.
    let h = original.header.clone();
    GraspSet::read_from(&path, Some(h.hand_hash), Some(h.object_hash)).unwrap();
    let empty = set(0);
    empty.write_to(&path).unwrap();
    assert_eq!(GraspSet::read_from(&path, None, None).unwrap(), empty);
    // No temporary files left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn missing_and_empty_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nope.grasps");
    match GraspSet::read_from(&path, None, None) {
        Err(Error::File(assets::FileError::Missing { path: p })) => assert_eq!(p, path),
        other => panic!("{other:?}"),
    }
    std::fs::write(&path, b"").unwrap();
    let err = GraspSet::read_from(&path, None, None).unwrap_err();
    assert!(matches!(err, Error::Truncated { offset: 0, .. }), "{err:?}");
    assert!(err.to_string().contains("nope.grasps"), "{err}");
}

#[test]
fn every_truncation_is_an_error() {
    let bytes = set(3).to_bytes().unwrap();
    for cut in 0..bytes.len() {
        match GraspSet::from_bytes(&bytes[..cut]) {
            Err(Error::Truncated { offset, .. }) => {
                assert!(offset as usize <= cut, "cut {cut}: offset {offset}")
            }
            other => panic!("cut at {cut} of {}: {other:?}", bytes.len()),
        }
    }
    assert!(GraspSet::from_bytes(&bytes).is_ok());
}

#[test]
fn every_flipped_bit_is_detected() {
    let bytes = set(3).to_bytes().unwrap();
    for byte in 0..bytes.len() {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[byte] ^= 1 << bit;
            let r = GraspSet::from_bytes(&b);
            if byte >= PREAMBLE_LEN {
                assert!(
                    matches!(r, Err(Error::ChecksumMismatch { .. })),
                    "byte {byte} bit {bit}: {r:?}"
                );
            } else {
                assert!(
                    r.is_err(),
                    "byte {byte} bit {bit} in the preamble went unnoticed"
                );
            }
        }
    }
}

#[test]
fn wrong_magic_and_unknown_version() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.grasps");
    std::fs::write(&path, b"PK\x03\x04 this is a zip file, not grasps").unwrap();
    let err = GraspSet::read_from(&path, None, None).unwrap_err();
    assert!(matches!(err, Error::WrongMagic { .. }), "{err:?}");
    assert!(err.to_string().contains("not a grasp-set file"));

    let mut bytes = set(1).to_bytes().unwrap();
    bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    match GraspSet::read_from(&path, None, None) {
        Err(Error::UnknownVersion {
            found, supported, ..
        }) => assert_eq!((found, supported), (FORMAT_VERSION + 1, FORMAT_VERSION)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn trailing_bytes_are_corrupt() {
    let mut bytes = set(1).to_bytes().unwrap();
    bytes.push(0);
    assert!(matches!(
        GraspSet::from_bytes(&bytes),
        Err(Error::Corrupt { .. })
    ));
}

/// Re-frames a body with a valid preamble and checksum, to test the structural checks that
/// the checksum alone does not cover (a writer bug, or a crafted file).
fn frame(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(b"GRASPSET");
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(body).to_le_bytes());
    out.extend_from_slice(body);
    out
}

#[test]
fn huge_counts_with_valid_checksum_do_not_allocate() {
    let bytes = set(1).to_bytes().unwrap();
    let body = &bytes[PREAMBLE_LEN..];
    // The tool-version string length sits right after the two hashes.
    let mut b = body.to_vec();
    b[64..68].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        GraspSet::from_bytes(&frame(&b)),
        Err(Error::Truncated { .. })
    ));
    // An absurd grasp count: the u64 right before the (only) grasp's bytes.
    let n_at = body.len() - grasp_len(&set(1)) - 8;
    assert_eq!(&body[n_at..n_at + 8], &1u64.to_le_bytes());
    let mut b = body.to_vec();
    b[n_at..n_at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(
        GraspSet::from_bytes(&frame(&b)),
        Err(Error::Truncated { .. })
    ));
    // Invalid UTF-8 in a name.
    let mut b = body.to_vec();
    b[68] = 0xff;
    assert!(matches!(
        GraspSet::from_bytes(&frame(&b)),
        Err(Error::Corrupt { .. })
    ));
}

fn grasp_len(s: &GraspSet) -> usize {
    let empty = GraspSet {
        header: s.header.clone(),
        grasps: vec![],
    };
    s.to_bytes().unwrap().len() - empty.to_bytes().unwrap().len()
}

#[test]
fn hash_mismatch_names_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.grasps");
    set(2).write_to(&path).unwrap();
    let other = hash_bytes(b"another object");
    match GraspSet::read_from(&path, Some(header().hand_hash), Some(other)) {
        Err(Error::HashMismatch {
            model,
            expected,
            found,
            ..
        }) => {
            assert_eq!(model, HashedModel::Object);
            assert_eq!(expected, grasp::grasp_set::hex(&other));
            assert_eq!(found, grasp::grasp_set::hex(&header().object_hash));
        }
        other => panic!("{other:?}"),
    }
    let err = GraspSet::read_from(&path, Some(other), None).unwrap_err();
    assert!(matches!(
        err,
        Error::HashMismatch {
            model: HashedModel::Hand,
            ..
        }
    ));
    assert!(
        err.to_string().contains("hand model hash mismatch"),
        "{err}"
    );
}

#[test]
fn inconsistent_sets_are_not_written() {
    let mut s = set(2);
    s.grasps[1].finger_joints.pop();
    assert!(matches!(s.to_bytes(), Err(Error::InvalidInput(_))));
}

fn key() -> GraspCacheKey {
    let h = header();
    GraspCacheKey {
        hand_name: h.hand_name,
        hand_hash: h.hand_hash,
        object_name: h.object_name,
        object_hash: h.object_hash,
        params_hash: hash_bytes(b"grid 0.02, 8 rolls"),
    }
}

#[test]
fn cache_computes_once_then_loads() {
    let dir = tempfile::tempdir().unwrap();
    let cache = GraspCache::new(dir.path().join("cache/grasps"));
    let calls = Cell::new(0);
    let compute = || {
        calls.set(calls.get() + 1);
        Ok(set(5))
    };
    let k = key();
    let first = cache.load_or_compute(&k, compute).unwrap();
    let second = cache
        .load_or_compute(&k, || {
            calls.set(calls.get() + 1);
            Ok(set(5))
        })
        .unwrap();
    assert_eq!(calls.get(), 1);
    assert_eq!(first, second);
    let path = cache.path_for_key(&k);
    assert!(path.exists());
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(name.starts_with("barrett__mug__h"), "{name}");

    // Different parameters: a different file, computed again.
    let mut k2 = k.clone();
    k2.params_hash = hash_bytes(b"grid 0.01");
    assert_ne!(cache.path_for_key(&k2), path);
    cache
        .load_or_compute(&k2, || {
            calls.set(calls.get() + 1);
            Ok(set(1))
        })
        .unwrap();
    assert_eq!(calls.get(), 2);

    // A damaged cache file is recomputed and replaced.
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x10;
    std::fs::write(&path, &bytes).unwrap();
    let healed = cache
        .load_or_compute(&k, || {
            calls.set(calls.get() + 1);
            Ok(set(5))
        })
        .unwrap();
    assert_eq!(calls.get(), 3);
    assert_eq!(healed, first);
    assert!(GraspSet::read_from(&path, None, None).is_ok());

    // A compute error is passed through and nothing is written.
    let mut k3 = k.clone();
    k3.params_hash = hash_bytes(b"failing");
    let r = cache.load_or_compute(&k3, || Err(Error::InvalidInput("no grasps".into())));
    assert!(matches!(r, Err(Error::InvalidInput(_))));
    assert!(!cache.path_for_key(&k3).exists());

    // A computed set for another model is refused rather than cached under the wrong key.
    let mut k4 = k.clone();
    k4.object_hash = hash_bytes(b"other object");
    assert!(cache.load_or_compute(&k4, || Ok(set(1))).is_err());
    assert!(!cache.path_for_key(&k4).exists());
}

#[test]
fn cache_file_names_are_sanitised() {
    let cache = GraspCache::new("/tmp/c");
    let p = cache.path_for(
        "../../etc/hand",
        &[0xab; 32],
        "my mug/ü",
        &[1; 32],
        &[2; 32],
    );
    assert_eq!(p.parent().unwrap(), std::path::Path::new("/tmp/c"));
    let name = p.file_name().unwrap().to_str().unwrap();
    assert_eq!(
        name,
        "______etc_hand__my_mug____habababababababab-o0101010101010101-p0202020202020202.grasps"
    );
}

#[test]
fn non_unit_quaternion_is_corrupt() {
    let good = set(1);
    let bytes = good.to_bytes().unwrap();
    let body = &bytes[PREAMBLE_LEN..];
    // The quaternion's w follows target, approach, roll, preshape index, the preshape joint
    // list and the translation within the grasp.
    let g = &good.grasps[0];
    let w_at =
        body.len() - grasp_len(&good) + 24 + 24 + 8 + 4 + 4 + 8 * g.preshape_joints.len() + 24;
    let w = g.hand_pose.rotation.quaternion().w;
    assert_eq!(&body[w_at..w_at + 8], &w.to_le_bytes());
    for bad in [2.0 * w + 1.0, f64::NAN] {
        let mut b = body.to_vec();
        b[w_at..w_at + 8].copy_from_slice(&bad.to_le_bytes());
        let r = GraspSet::from_bytes(&frame(&b));
        assert!(matches!(r, Err(Error::Corrupt { .. })), "{r:?}");
    }
}

#[test]
fn model_hashes_of_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.urdf");
    std::fs::write(&path, b"<robot/>").unwrap();
    assert_eq!(
        grasp::grasp_set::hash_file(&path).unwrap(),
        hash_bytes(b"<robot/>")
    );
    // SHA-256 of the empty string, a known value.
    assert_eq!(
        grasp::grasp_set::hex(&hash_bytes(b"")),
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    );
    assert!(matches!(
        grasp::grasp_set::hash_file(&dir.path().join("missing")),
        Err(Error::File(assets::FileError::Missing { .. }))
    ));
}

/// `text` with every LF turned into CR LF, as a checkout with `core.autocrlf=true` writes it
/// (which `.gitattributes` prevents for the model files).
fn crlf(text: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len() + text.len() / 20);
    for &b in text {
        if b == b'\n' {
            out.push(b'\r');
        }
        out.push(b);
    }
    out
}

#[test]
fn a_crlf_copy_of_a_model_is_refused_by_the_shipped_grasp_set() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let shipped = root.join("planner/grasps/hrp2_right_object1.grasps");
    // The shipped set was computed for the shipped models: their hashes (as the planner
    // computes them, grasp::precompute::model_hashes) are the ones in its header.
    let (hand_hash, object_hash) = grasp::precompute::model_hashes("hrp2", "object1").unwrap();
    let set = GraspSet::read_from(&shipped, Some(hand_hash), Some(object_hash)).unwrap();
    assert!(!set.grasps.is_empty());
    let urdf = std::fs::read(root.join("robots/models/objects/object1.urdf")).unwrap();
    assert_eq!(hash_bytes(&urdf), object_hash, "the shipped object1.urdf");
    assert!(
        !urdf.contains(&b'\r'),
        "robots/models/objects/object1.urdf has CR bytes: check .gitattributes"
    );

    // The same URDF with CRLF line ends: another hash, and the set refuses it with a hash
    // mismatch naming the file, the model and both hashes.
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("object1.urdf");
    std::fs::write(&copy, crlf(&urdf)).unwrap();
    let crlf_hash = grasp::grasp_set::hash_file(&copy).unwrap();
    assert_ne!(crlf_hash, object_hash);
    let err = GraspSet::read_from(&shipped, Some(hand_hash), Some(crlf_hash)).unwrap_err();
    match &err {
        Error::HashMismatch {
            path,
            model,
            expected,
            found,
        } => {
            assert_eq!(path, &shipped);
            assert_eq!(*model, HashedModel::Object);
            assert_eq!(*expected, grasp::grasp_set::hex(&crlf_hash));
            assert_eq!(*found, grasp::grasp_set::hex(&object_hash));
        }
        other => panic!("expected a hash mismatch, got {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("hrp2_right_object1.grasps")
            && text.contains("object model hash mismatch")
            && text.contains(&grasp::grasp_set::hex(&crlf_hash)),
        "{text}"
    );

    // The hand's hash covers the URDF and the robot's TOML: a CRLF copy of either is refused.
    let hand_urdf = std::fs::read(root.join("robots/models/hrp2/hrp2.urdf")).unwrap();
    let hand_toml = std::fs::read(root.join("robots/models/hrp2/hrp2.toml")).unwrap();
    assert_eq!(
        hash_bytes(&[&hand_urdf[..], &hand_toml[..]].concat()),
        hand_hash
    );
    for crlf_hand in [
        [crlf(&hand_urdf), hand_toml.clone()].concat(),
        [hand_urdf.clone(), crlf(&hand_toml)].concat(),
    ] {
        let err = GraspSet::read_from(&shipped, Some(hash_bytes(&crlf_hand)), Some(object_hash))
            .unwrap_err();
        assert!(
            matches!(
                err,
                Error::HashMismatch {
                    model: HashedModel::Hand,
                    ..
                }
            ),
            "{err:?}"
        );
    }
}
