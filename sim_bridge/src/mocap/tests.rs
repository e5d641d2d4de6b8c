use super::*;

/// The shipped trash-can scene (`planner/scenes/trash_can.toml`, the paper's section IV-B)
/// with the box and the can where the file had them when the known answers below were
/// worked out, so that they stay put.
fn trash_can_scene() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../planner/scenes/trash_can.toml");
    let mut scene = Scene::read(&path).unwrap();
    for (name, position) in [
        ("box", [0.55, -0.08, 0.7]),
        ("trash_can", [0.55, -0.35, 0.7]),
    ] {
        let body = scene.bodies.iter_mut().find(|b| b.name == name).unwrap();
        body.position = position;
    }
    scene
}

fn trash_can_world(fall: FallModel) -> SimWorld {
    SimWorld::from_scene(
        &trash_can_scene(),
        WorldOptions {
            fall,
            ..Default::default()
        },
    )
    .unwrap()
}

fn z(world: &SimWorld, name: &str) -> f64 {
    world.body(name).unwrap().pose().translation.vector.z
}

/// Steps at 100 Hz until nothing falls (at most `max_s` seconds); the events and the
/// time it took.
fn settle(world: &mut SimWorld, max_s: f64) -> (Vec<WorldEvent>, f64) {
    let mut events = Vec::new();
    let mut t = 0.0;
    while world.is_falling() && t < max_s {
        events.extend(world.step(0.01).unwrap());
        t += 0.01;
    }
    (events, t)
}

fn state(joints: &[(&str, f64)], hands: &[(&str, &str)]) -> RobotStateInput {
    RobotStateInput {
        robot: "hrp2".into(),
        joint_names: joints.iter().map(|(n, _)| n.to_string()).collect(),
        positions: joints.iter().map(|(_, v)| *v).collect(),
        hand_names: hands.iter().map(|(h, _)| h.to_string()).collect(),
        held_objects: hands.iter().map(|(_, o)| o.to_string()).collect(),
    }
}

fn close(a: &Pose, b: &Pose, tol: f64) -> bool {
    (a.translation.vector - b.translation.vector).norm() < tol
        && a.rotation.angle_to(&b.rotation) < tol
}

#[test]
fn loads_every_body_of_the_scenario() {
    let w = trash_can_world(FallModel::default());
    assert_eq!(w.bodies().len(), 7);
    assert_eq!(w.robot().unwrap().name(), "hrp2");
    assert!(w.body("hrp2").unwrap().shape().is_none());
    assert!(w.body("trash_can").unwrap().shape().is_some());
    assert!(!w.is_falling());
}

#[test]
fn released_10_cm_above_the_table_it_lands_on_the_top() {
    let mut w = trash_can_world(FallModel::default());
    // Object 1's frame is on its underside; the table top is at z = 0.70.
    let mut p = *w.body("object1").unwrap().pose();
    p.translation.vector = Vector3::new(0.75, 0.35, 0.80);
    w.set_pose("object1", p).unwrap();
    w.drop_body("object1").unwrap();
    let (events, t) = settle(&mut w, 5.0);
    assert!(
        (z(&w, "object1") - 0.70).abs() < 1e-3,
        "{}",
        z(&w, "object1")
    );
    // Free fall of 0.1 m takes sqrt(2 · 0.1 / 9.81) = 0.143 s.
    assert!((0.13..0.17).contains(&t), "{t}");
    assert!(matches!(
        &events[..],
        [WorldEvent::Landed { object, on: Some(on), .. }] if object == "object1" && on == "table"
    ));
    // Its orientation did not change, nor did its x, y.
    let q0 = *trash_can_world(FallModel::default())
        .body("object1")
        .unwrap()
        .pose();
    let now = *w.body("object1").unwrap().pose();
    assert!(now.rotation.angle_to(&q0.rotation) < 1e-12);
    assert_eq!(now.translation.vector.x, 0.75);
}

#[test]
fn released_over_the_trash_can_it_lands_on_the_can_floor() {
    for fall in [FallModel::default(), FallModel::Instant] {
        let mut w = trash_can_world(fall);
        // The can stands on the table at (0.55, -0.35, 0.70): open top at 1.10, floor
        // (1 cm) top at 0.71.
        w.set_pose("object2", Pose::translation(0.55, -0.35, 1.2))
            .unwrap();
        w.drop_body("object2").unwrap();
        let (events, _) = settle(&mut w, 5.0);
        assert!(
            (z(&w, "object2") - 0.71).abs() < 1e-3,
            "{}",
            z(&w, "object2")
        );
        assert!(matches!(
            &events[..],
            [WorldEvent::Landed { on: Some(on), .. }] if on == "trash_can"
        ));
    }
    // With nothing below, it stops on the floor.
    let mut w = trash_can_world(FallModel::Instant);
    w.set_pose("object2", Pose::translation(3.0, 0.0, 1.0))
        .unwrap();
    w.drop_body("object2").unwrap();
    let events = w.step(0.0).unwrap();
    assert!(z(&w, "object2").abs() < 1e-9);
    assert!(matches!(&events[..], [WorldEvent::Landed { on: None, .. }]));
}

#[test]
fn a_held_object_keeps_its_offset_to_the_moving_palm_and_falls_when_released() {
    let mut w = trash_can_world(FallModel::default());
    let start = *w.body("object1").unwrap().pose();
    let e = w
        .apply_robot_state(&state(&[("r_elbow", -0.6)], &[("right_hand", "object1")]))
        .unwrap();
    assert_eq!(
        e,
        vec![WorldEvent::Grasped {
            object: "object1".into(),
            hand: "right".into()
        }]
    );
    // Taking it does not move it.
    assert!(close(w.body("object1").unwrap().pose(), &start, 1e-12));
    let offset = w.palm_pose("right").unwrap().inverse() * start;
    let mut palm_moved = 0.0;
    for k in 1..=20 {
        let a = k as f64 * 0.05;
        let before = w.palm_pose("right").unwrap();
        w.apply_robot_state(&state(
            &[
                ("r_elbow", -0.6 - a),
                ("r_shoulder_pitch", -a),
                ("r_wrist_yaw", a),
                ("chest_yaw", 0.2 * a),
            ],
            &[("right_hand", "object1"), ("left_hand", "")],
        ))
        .unwrap();
        let palm = w.palm_pose("right").unwrap();
        palm_moved += (palm.translation.vector - before.translation.vector).norm();
        let obj = *w.body("object1").unwrap().pose();
        assert!(close(&(palm.inverse() * obj), &offset, 1e-9));
        assert!(matches!(
            w.body("object1").unwrap().motion(),
            Motion::Held { .. }
        ));
    }
    assert!(palm_moved > 0.2, "{palm_moved}");
    // The other bodies did not move.
    let fresh = trash_can_world(FallModel::default());
    assert!(close(
        w.body("object2").unwrap().pose(),
        fresh.body("object2").unwrap().pose(),
        1e-15
    ));
    // Released: it falls.
    let held_at = *w.body("object1").unwrap().pose();
    let e = w
        .apply_robot_state(&state(&[], &[("right_hand", "")]))
        .unwrap();
    assert!(matches!(&e[..], [WorldEvent::Released { .. }]));
    assert!(w.is_falling());
    w.step(0.05).unwrap();
    let after = *w.body("object1").unwrap().pose();
    assert!(after.translation.vector.z < held_at.translation.vector.z);
    assert_eq!(after.translation.vector.x, held_at.translation.vector.x);
}

#[test]
fn hand_over_reanchors_to_the_new_hand() {
    let mut w = trash_can_world(FallModel::default());
    w.apply_robot_state(&state(&[], &[("right", "object2")]))
        .unwrap();
    let e = w
        .apply_robot_state(&state(&[], &[("right", "object2"), ("left", "object2")]))
        .unwrap();
    assert!(e.is_empty(), "{e:?}");
    let e = w
        .apply_robot_state(&state(&[], &[("right", ""), ("left", "object2")]))
        .unwrap();
    assert_eq!(
        e,
        vec![WorldEvent::HandedOver {
            object: "object2".into(),
            from: "right".into(),
            to: "left".into()
        }]
    );
    let offset = w.palm_pose("left").unwrap().inverse() * w.body("object2").unwrap().pose();
    w.apply_robot_state(&state(&[("l_elbow", -1.0)], &[("left", "object2")]))
        .unwrap();
    let now = w.palm_pose("left").unwrap().inverse() * w.body("object2").unwrap().pose();
    assert!(close(&now, &offset, 1e-9));
}

#[test]
fn bad_states_are_errors_and_change_nothing() {
    let mut w = trash_can_world(FallModel::default());
    let q0 = w.joint_positions().unwrap().to_vec();
    let cases = [
        state(&[("no_such_joint", 0.1)], &[]),
        state(&[("r_elbow", f64::NAN)], &[]),
        state(&[("r_elbow", f64::INFINITY)], &[]),
        state(&[("r_elbow", 0.1)], &[("tentacle", "object1")]),
        RobotStateInput {
            robot: "puma560_barrett".into(),
            ..state(&[("r_elbow", 0.1)], &[])
        },
        RobotStateInput {
            positions: vec![],
            ..state(&[("r_elbow", 0.1)], &[])
        },
        RobotStateInput {
            held_objects: vec![],
            ..state(&[], &[("right", "object1")])
        },
    ];
    for c in &cases {
        assert!(w.apply_robot_state(c).is_err(), "{c:?}");
        assert_eq!(w.joint_positions().unwrap(), &q0[..]);
        assert_eq!(w.body("object1").unwrap().motion(), Motion::Resting);
    }
    // A fixed joint of the model is not an actuated joint either.
    assert!(matches!(
        w.apply_robot_state(&state(&[("waist_fixed", 0.0)], &[])),
        Err(Error::UnknownJoint { .. })
    ));
    assert!(w.step(f64::NAN).is_err());
}

/// Every body's pose, by name.
fn poses(world: &SimWorld) -> Vec<(String, Pose)> {
    world
        .bodies()
        .iter()
        .map(|b| (b.name.clone(), *b.pose()))
        .collect()
}

#[test]
fn attaching_an_unknown_name_is_refused_and_the_world_goes_on() {
    let mut w = trash_can_world(FallModel::default());
    let mocap = Mocap::new(MocapOptions::default()).unwrap();
    let before = poses(&w);
    let palm0 = w.palm_pose("right").unwrap();
    // The right hand "holds" ghost_object: refused, reported once, and the arm still moves.
    let e = w
        .apply_robot_state(&state(
            &[("r_elbow", -0.6)],
            &[("right_hand", "ghost_object"), ("left_hand", "")],
        ))
        .unwrap();
    assert_eq!(
        e,
        vec![WorldEvent::AttachRefused {
            hand: "right".into(),
            object: "ghost_object".into(),
            why: AttachRefusal::NoSuchBody,
        }]
    );
    assert_eq!(AttachRefusal::NoSuchBody.to_string(), "no such body");
    let palm1 = w.palm_pose("right").unwrap();
    assert!((palm1.translation.vector - palm0.translation.vector).norm() > 0.01);
    // The following states repeat the claim: no new report, and every one of them applies
    // (the robot keeps moving, the left hand takes object 2 and carries it).
    let frame0 = mocap.capture(&w, 0).unwrap();
    let mut taken = false;
    for k in 1..=10 {
        let elbow = -0.6 - 0.05 * k as f64;
        let e = w
            .apply_robot_state(&state(
                &[("r_elbow", elbow), ("l_elbow", elbow)],
                &[("right_hand", "ghost_object"), ("left_hand", "object2")],
            ))
            .unwrap();
        assert!(
            e.iter()
                .all(|e| !matches!(e, WorldEvent::AttachRefused { .. })),
            "{e:?}"
        );
        taken |= e.contains(&WorldEvent::Grasped {
            object: "object2".into(),
            hand: "left".into(),
        });
        assert_eq!(
            w.joint_positions().unwrap()[w.robot().unwrap().model.dof_id("r_elbow").unwrap()],
            elbow
        );
        assert!(matches!(
            w.body("object2").unwrap().motion(),
            Motion::Held { .. }
        ));
    }
    assert!(taken);
    // The scene updates: the carried object moved in the frames; nothing else did.
    let frame = mocap.capture(&w, 11).unwrap();
    let at = |f: &Frame, name: &str| f.bodies.iter().find(|b| b.name == name).unwrap().pose;
    assert!(!close(
        &at(&frame, "object2"),
        &at(&frame0, "object2"),
        1e-6
    ));
    for (name, pose) in &before {
        if name != "object2" {
            assert!(
                close(w.body(name).unwrap().pose(), pose, 1e-15),
                "{name} moved"
            );
        }
    }
    // Let go, then claimed again: a new claim, reported again.
    w.apply_robot_state(&state(&[], &[("right_hand", "")]))
        .unwrap();
    let e = w
        .apply_robot_state(&state(&[], &[("right_hand", "ghost_object")]))
        .unwrap();
    assert!(e
        .iter()
        .any(|e| matches!(e, WorldEvent::AttachRefused { .. })));
}

#[test]
fn attaching_a_fixed_body_is_refused_and_it_stays_put() {
    let mut w = trash_can_world(FallModel::default());
    let mocap = Mocap::new(MocapOptions::default()).unwrap();
    let table = *w.body("table").unwrap().pose();
    for (name, why) in [
        ("table", "a table is fixed"),
        ("box", "an obstacle is fixed"),
        ("trash_can", "a container is fixed"),
        ("hrp2", "the robot base is fixed"),
    ] {
        let kind = w.body(name).unwrap().kind;
        let e = w
            .apply_robot_state(&state(&[("r_elbow", -0.6)], &[("right", name)]))
            .unwrap();
        assert_eq!(
            e,
            vec![WorldEvent::AttachRefused {
                hand: "right".into(),
                object: name.into(),
                why: AttachRefusal::Fixed(kind),
            }]
        );
        assert_eq!(AttachRefusal::Fixed(kind).to_string(), why);
        // The arm moves while "holding" it; the body does not follow.
        let mut last = None;
        for k in 1..=5 {
            let e = w
                .apply_robot_state(&state(
                    &[
                        ("r_elbow", -0.6 - 0.1 * k as f64),
                        ("r_shoulder_pitch", -0.1 * k as f64),
                    ],
                    &[("right", name)],
                ))
                .unwrap();
            assert!(e.is_empty(), "{e:?}");
            assert_eq!(w.body(name).unwrap().motion(), Motion::Resting);
            let f = mocap.capture(&w, k).unwrap();
            last = Some(f);
        }
        let f = last.unwrap();
        let t = f.bodies.iter().find(|b| b.name == "table").unwrap();
        assert!(close(&t.pose, &table, 1e-15));
        assert!(!w.is_falling());
        w.apply_robot_state(&state(
            &[("r_elbow", 0.0), ("r_shoulder_pitch", 0.0)],
            &[("right", "")],
        ))
        .unwrap();
    }
    // A target object is still taken by the same hand afterwards.
    let e = w
        .apply_robot_state(&state(&[], &[("right", "object1")]))
        .unwrap();
    assert_eq!(
        e,
        vec![WorldEvent::Grasped {
            object: "object1".into(),
            hand: "right".into()
        }]
    );
}

#[test]
fn noise_repeats_with_its_seed_and_has_the_requested_std() {
    let w = trash_can_world(FallModel::default());
    let opts = MocapOptions {
        noise_std: 0.01,
        drop_probability: 0.0,
        seed: 42,
    };
    let a = Mocap::new(opts).unwrap();
    let b = Mocap::new(opts).unwrap();
    let other = Mocap::new(MocapOptions { seed: 43, ..opts }).unwrap();
    assert_eq!(a.capture(&w, 17), b.capture(&w, 17));
    assert_ne!(a.capture(&w, 17), other.capture(&w, 17));
    assert_ne!(a.capture(&w, 17), a.capture(&w, 18));
    let (mut n, mut sum, mut sq) = (0.0, 0.0, 0.0);
    for seq in 0..2000 {
        let f = a.capture(&w, seq).unwrap();
        assert_eq!(f.seq, seq);
        for (fb, wb) in f.bodies.iter().zip(w.bodies()) {
            assert_eq!(fb.pose.rotation, wb.pose().rotation);
            let d = fb.pose.translation.vector - wb.pose().translation.vector;
            for k in 0..3 {
                n += 1.0;
                sum += d[k];
                sq += d[k] * d[k];
            }
        }
    }
    let mean = sum / n;
    let std = (sq / n - mean * mean).sqrt();
    assert!(mean.abs() < 0.0005, "mean {mean}");
    assert!((std - 0.01).abs() < 0.0005, "std {std}");
    // No noise: exact poses.
    let exact = Mocap::new(MocapOptions::default()).unwrap();
    let f = exact.capture(&w, 3).unwrap();
    for (fb, wb) in f.bodies.iter().zip(w.bodies()) {
        assert_eq!(fb.pose, *wb.pose());
        assert_eq!(fb.name, wb.name);
        assert_eq!(fb.kind, wb.kind);
    }
}

#[test]
fn frames_are_dropped_with_the_requested_probability() {
    let w = trash_can_world(FallModel::default());
    let m = Mocap::new(MocapOptions {
        noise_std: 0.0,
        drop_probability: 0.2,
        seed: 7,
    })
    .unwrap();
    let dropped = (0..5000).filter(|&s| m.capture(&w, s).is_none()).count();
    assert!((850..1150).contains(&dropped), "{dropped}");
    assert_eq!(
        (0..5000).filter(|&s| m.is_dropped(s)).count(),
        dropped,
        "is_dropped agrees with capture"
    );
    // The drops do not depend on the noise.
    let noisy = Mocap::new(MocapOptions {
        noise_std: 0.05,
        ..*m.options()
    })
    .unwrap();
    assert!((0..500).all(|s| m.is_dropped(s) == noisy.is_dropped(s)));
    let none = Mocap::new(MocapOptions::default()).unwrap();
    assert!((0..1000).all(|s| none.capture(&w, s).is_some()));
    let all = Mocap::new(MocapOptions {
        drop_probability: 1.0,
        ..Default::default()
    })
    .unwrap();
    assert!((0..1000).all(|s| all.capture(&w, s).is_none()));
    for bad in [-0.1, 1.5, f64::NAN] {
        assert!(Mocap::new(MocapOptions {
            drop_probability: bad,
            ..Default::default()
        })
        .is_err());
    }
    assert!(Mocap::new(MocapOptions {
        noise_std: -1.0,
        ..Default::default()
    })
    .is_err());
}
