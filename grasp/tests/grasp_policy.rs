//! The grasping policy and the precomputation on real hand models.

use grasp::grasp_policy::{run, GraspParams, PolicyParams};
use grasp::precompute::{model_hashes, precompute, CandidatePolicy, PrecomputeParams};
use grasp::GraspSet;
use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{Cuboid, SharedShape};

fn opposing(normals: &[Vector3<f64>]) -> bool {
    normals
        .iter()
        .any(|a| normals.iter().any(|b| a.dot(b) < -0.9))
}

#[test]
fn policy_on_a_box_ends_in_contact_on_both_sides() {
    let object = SharedShape::new(Cuboid::new(Vector3::new(0.02, 0.02, 0.05)));
    // The HRP2 gripper (the paper's hand) on a box it can straddle; the Barrett hand's open
    // fingers point along the approach, so from the top of so slim a box it backs off past it.
    for (robot_name, hand) in [("hrp2", "right"), ("hrp2", "left")] {
        let robot = robots::load_robot(robot_name).unwrap();
        let q0 = robot.model.zero_config();
        // From the top of a 4 x 4 x 10 cm box, with the fingers closing across it.
        let mut any = false;
        let preshapes = robot.hand(hand).unwrap().preshapes.len();
        for (roll_deg, preshape) in [0.0f64, 45.0, 90.0, 135.0]
            .into_iter()
            .flat_map(|r| (0..preshapes).map(move |p| (r, p)))
        {
            let g = GraspParams {
                target: Point3::new(0.0, 0.0, 0.05),
                approach: -Vector3::z(),
                roll: roll_deg.to_radians(),
                preshape,
            };
            let r = run(&robot, hand, &q0, &object, &g, &PolicyParams::default())
                .unwrap()
                .expect("the hand backs out of the box");
            let normals: Vec<_> = r.contacts.iter().map(|c| c.contact.normal2).collect();
            // Never inside the object: every contact within the prediction distance.
            assert!(
                r.contacts.iter().all(|c| c.contact.distance > -1e-6),
                "{robot_name}"
            );
            any |= opposing(&normals);
        }
        assert!(
            any,
            "{robot_name}/{hand}: no roll ends with contacts on opposite sides"
        );
    }
}

#[test]
fn unknown_preshape_and_bad_inputs_are_errors() {
    let robot = robots::load_robot("hrp2").unwrap();
    let object = robots::load_object("object2").unwrap();
    let params = PrecomputeParams {
        preshapes: vec!["fist".into()],
        ..Default::default()
    };
    let err = precompute(&robot, "right", &object, &params, &|_, _| {}).unwrap_err();
    assert!(err.to_string().contains("no preshape \"fist\""), "{err}");
    let err = precompute(
        &robot,
        "nose",
        &object,
        &PrecomputeParams::default(),
        &|_, _| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("nose"), "{err}");
    let params = PrecomputeParams {
        spacing: f64::NAN,
        ..Default::default()
    };
    assert!(precompute(&robot, "right", &object, &params, &|_, _| {}).is_err());
}

#[test]
fn the_same_file_whatever_the_thread_count() {
    let robot = robots::load_robot("puma560_barrett").unwrap();
    let object = robots::load_object("object2").unwrap();
    let params = PrecomputeParams {
        spacing: 0.03,
        rolls: 4,
        ..Default::default()
    };
    let run_with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| precompute(&robot, "barrett", &object, &params, &|_, _| {}).unwrap())
    };
    let (a, ra) = run_with(1);
    let (b, _) = run_with(2);
    assert!(ra.force_closure > 0, "{ra:?}");
    assert_eq!(a.to_bytes().unwrap(), b.to_bytes().unwrap());
    // Every kept grasp is force closure, and the file reads back with the models' hashes.
    assert!(a
        .grasps
        .iter()
        .all(|g| g.epsilon > 0.0 && !g.contacts.is_empty()));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.grasps");
    a.write_to(&path).unwrap();
    let (hand_hash, object_hash) = model_hashes("puma560_barrett", "object2").unwrap();
    assert_eq!(
        GraspSet::read_from(&path, Some(hand_hash), Some(object_hash)).unwrap(),
        a
    );
    let (_, other_object) = model_hashes("puma560_barrett", "object3").unwrap();
    assert!(GraspSet::read_from(&path, Some(hand_hash), Some(other_object)).is_err());
}

#[test]
fn the_surface_policy_finds_more_force_closure_than_the_centre_policy() {
    // The paper's claim (section II-B) for the Barrett hand on the T-shaped object, floating
    // free with the open preshapes, as in the paper (on its plane the T has only a few pinches).
    let robot = robots::load_robot("puma560_barrett").unwrap();
    let object = robots::load_object("object1").unwrap();
    let share = |policy| {
        let params = PrecomputeParams {
            spacing: 0.03,
            rolls: 4,
            policy,
            preshapes: ["spread_0", "spread_45", "spread_90", "spread_180"]
                .map(String::from)
                .to_vec(),
            policy_params: grasp::grasp_policy::PolicyParams {
                support_plane: false,
                ..Default::default()
            },
            ..Default::default()
        };
        precompute(&robot, "barrett", &object, &params, &|_, _| {})
            .unwrap()
            .1
            .force_closure_share()
    };
    let (surface, centre) = (
        share(CandidatePolicy::SurfaceNormal),
        share(CandidatePolicy::CentreApproach),
    );
    assert!(surface > centre, "surface {surface}, centre {centre}");
}

#[test]
fn the_cache_computes_once_and_then_loads() {
    let robot = robots::load_robot("puma560_barrett").unwrap();
    let object = robots::load_object("object2").unwrap();
    let params = PrecomputeParams {
        spacing: 0.04,
        rolls: 2,
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let cache = grasp::GraspCache::new(dir.path());
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let count = |_: usize, _: usize| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let a = grasp::precompute::cached(&cache, &robot, "barrett", &object, &params, &count).unwrap();
    let computed = calls.load(std::sync::atomic::Ordering::Relaxed);
    assert!(computed > 0);
    let b = grasp::precompute::cached(&cache, &robot, "barrett", &object, &params, &count).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        calls.load(std::sync::atomic::Ordering::Relaxed),
        computed,
        "second call loaded"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // Other settings: another file.
    let other = PrecomputeParams { rolls: 3, ..params };
    grasp::precompute::cached(&cache, &robot, "barrett", &object, &other, &|_, _| {}).unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn the_shipped_grasp_sets_match_the_models() {
    // planner/grasps/ holds the sets of every hand on the three objects (scripts/grasp-sets);
    // a model change without recomputing them fails here, naming the model.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/grasps");
    let mut n = 0;
    for (robot, hand) in [
        ("hrp2", "right"),
        ("hrp2", "left"),
        ("puma560_barrett", "barrett"),
    ] {
        for object in ["object1", "object2", "object3"] {
            let path = dir.join(format!("{robot}_{hand}_{object}.grasps"));
            let (hh, oh) = model_hashes(robot, object).unwrap();
            let set = GraspSet::read_from(&path, Some(hh), Some(oh))
                .unwrap_or_else(|e| panic!("{e} (rerun scripts/grasp-sets)"));
            assert!(!set.grasps.is_empty(), "{}", path.display());
            assert!(set.grasps.iter().all(|g| g.epsilon > 0.0));
            assert_eq!(set.header.object_name, object);
            n += 1;
        }
    }
    assert_eq!(n, 9);
}

/// The hull-free force-closure screen changes nothing: on a small HRP2 set, every contact set
/// it excludes has ε = 0 by its hull too (`check_screen` builds those hulls), and the set is
/// byte for byte the one computed with the check.
#[test]
fn the_screen_excludes_only_sets_without_force_closure() {
    use grasp::precompute::{precompute_with_options, PrecomputeOptions};
    let robot = robots::load_robot("hrp2").unwrap();
    let object = robots::load_object("object2").unwrap();
    let params = PrecomputeParams {
        spacing: 0.04,
        rolls: 4,
        ..Default::default()
    };
    let check = PrecomputeOptions { check_screen: true };
    let (checked, r) =
        precompute_with_options(&robot, "right", &object, &params, &check, &|_, _| {}).unwrap();
    let (plain, _) = precompute(&robot, "right", &object, &params, &|_, _| {}).unwrap();
    assert_eq!(checked.to_bytes().unwrap(), plain.to_bytes().unwrap());
    let s = r.stages;
    assert_eq!(s.screen_disagreements, 0, "{r:?}");
    assert!(s.excluded > 0 && r.force_closure > 0, "{r:?}");
    assert_eq!(s.excluded + s.hulls + s.reused_hulls, r.placed, "{r:?}");
}

/// The screen against the hull on every candidate of the nine shipped sets, with the settings
/// they were computed with (planner/planner.toml: 2 cm grids for the HRP2 hands, 1 cm for the
/// Barrett hand): no excluded set has ε > 0, and each recomputed set is byte for byte the
/// shipped file. Slow (it builds the hulls the screen skips, about a minute in release mode):
/// `cargo test --release -p grasp --test grasp_policy -- --ignored`.
#[test]
#[ignore = "slow: builds every hull of the nine shipped sets"]
fn the_screen_agrees_with_the_hull_on_the_shipped_sets() {
    use grasp::precompute::{precompute_with_options, PrecomputeOptions};
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let check = PrecomputeOptions { check_screen: true };
    for (robot_name, hand, spacing) in [
        ("hrp2", "right", 0.02),
        ("hrp2", "left", 0.02),
        ("puma560_barrett", "barrett", 0.01),
    ] {
        let robot = robots::load_robot(robot_name).unwrap();
        for object_name in ["object1", "object2", "object3"] {
            let object = robots::load_object(object_name).unwrap();
            let params = PrecomputeParams {
                spacing,
                ..Default::default()
            };
            let (set, r) =
                precompute_with_options(&robot, hand, &object, &params, &check, &|_, _| {})
                    .unwrap();
            let shipped = root.join(format!(
                "planner/grasps/{robot_name}_{hand}_{object_name}.grasps"
            ));
            eprintln!(
                "{robot_name}/{hand} {object_name}: {} candidates, {} excluded, {} hulls, {} \
                 reused, {} force closure, {} disagreements",
                r.candidates,
                r.stages.excluded,
                r.stages.hulls,
                r.stages.reused_hulls,
                r.force_closure,
                r.stages.screen_disagreements
            );
            assert_eq!(r.stages.screen_disagreements, 0, "{shipped:?}");
            assert!(
                set.to_bytes().unwrap() == std::fs::read(&shipped).unwrap(),
                "{} differs from the recomputed set",
                shipped.display()
            );
        }
    }
}
