//! IK round trips (random reachable pose → IK → FK) and the HRP2 reachability claims.

use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::ik::pose_error;
use robots::{load_robot, Error, IkMode, IkOptions, Pose, Robot};

fn random_chain_config(r: &Robot, chain: &str, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let m = &r.model;
    let c = r.chain(chain).unwrap();
    let mut q = m.zero_config();
    for &d in &c.dofs {
        let l = m.joints[m.dofs[d]].limits;
        q[d] = rng.gen_range(l.lower..=l.upper);
    }
    q
}

/// Runs `n` round trips; returns the success ratio. A success must be within limits and
/// reach the pose within 1 mm and 0.01 rad, checked by an independent FK call.
fn round_trips(r: &Robot, chain: &str, n: usize, seed: u64) -> f64 {
    let m = &r.model;
    let c = r.chain(chain).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ok = 0;
    for k in 0..n {
        let q = random_chain_config(r, chain, &mut rng);
        let target = m.fk(&q).unwrap()[c.tip];
        let opts = IkOptions {
            seed: k as u64,
            ..Default::default()
        };
        match r.ik(chain, &target, &m.zero_config(), &opts) {
            Ok(sols) => {
                let s = &sols[0];
                m.check_limits(&s.q).expect("IK solutions respect limits");
                let got = m.fk(&s.q).unwrap()[c.tip];
                let (pe, re) = pose_error(&got, &target);
                if pe <= 1e-3 && re <= 0.01 {
                    ok += 1;
                }
            }
            Err(Error::Unreachable { .. }) => {}
            Err(e) => panic!("unexpected error {e}"),
        }
    }
    ok as f64 / n as f64
}

#[test]
fn puma_round_trips_99_percent() {
    let r = load_robot("puma560_barrett").unwrap();
    let ratio = round_trips(&r, "arm", 2000, 1);
    eprintln!("puma560 arm: {:.2}% of round trips succeed", ratio * 100.0);
    assert!(ratio >= 0.99, "puma success {ratio}");
}

#[test]
fn puma_gives_eight_branches() {
    let r = load_robot("puma560_barrett").unwrap();
    let m = &r.model;
    let c = r.chain("arm").unwrap();
    // A generic pose in the middle of the workspace, away from singularities.
    let q = m
        .config_from_pairs(
            [
                ("joint1", 0.3),
                ("joint2", 0.6),
                ("joint3", -2.6),
                ("joint4", 0.4),
                ("joint5", 0.7),
                ("joint6", 0.2),
            ],
            None,
        )
        .unwrap();
    let target = m.fk(&q).unwrap()[c.tip];
    let dh = robots::puma_ik::PumaDh::from_chain(m, c).unwrap();
    let branches = dh.solve(&target);
    assert_eq!(branches.len(), 8);
    for b in &branches {
        let mut qq = q.clone();
        for k in 0..6 {
            qq[dh.dofs[k]] = b[k];
        }
        let (pe, re) = pose_error(&m.fk(&qq).unwrap()[c.tip], &target);
        assert!(pe < 1e-9 && re < 1e-9, "branch {b:?}: {pe} {re}");
    }
    let all = r
        .ik(
            "arm",
            &target,
            &q,
            &IkOptions {
                mode: IkMode::All,
                ..Default::default()
            },
        )
        .unwrap();
    assert!(!all.is_empty());
    // The nearest to the original configuration is the original configuration.
    let near = r
        .ik(
            "arm",
            &target,
            &m.zero_config(),
            &IkOptions {
                mode: IkMode::Nearest(q.clone()),
                ..Default::default()
            },
        )
        .unwrap();
    assert_eq!(near.len(), 1);
    let d: f64 = c
        .dofs
        .iter()
        .map(|&k| (near[0].q[k] - q[k]).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "nearest solution differs by {d}");
}

#[test]
fn hrp2_arm_round_trips_95_percent() {
    let r = load_robot("hrp2").unwrap();
    for chain in ["right_arm", "left_arm"] {
        let ratio = round_trips(&r, chain, 300, 2);
        eprintln!("hrp2 {chain}: {:.2}% of round trips succeed", ratio * 100.0);
        assert!(ratio >= 0.95, "{chain} success {ratio}");
    }
}

#[test]
fn hrp2_arm_with_chest_round_trips() {
    let r = load_robot("hrp2").unwrap();
    let ratio = round_trips(&r, "right_arm_chest", 100, 3);
    eprintln!("hrp2 right_arm_chest: {:.2}%", ratio * 100.0);
    assert!(ratio >= 0.95, "success {ratio}");
}

#[test]
fn unreachable_pose_is_a_clear_error() {
    let r = load_robot("hrp2").unwrap();
    let far = Pose::translation(2.0, 0.0, 1.0);
    let opts = IkOptions {
        restarts: 5,
        ..Default::default()
    };
    // Beyond the arm's length: refused at once, saying how far.
    match r.ik("right_arm", &far, &r.model.zero_config(), &opts) {
        Err(Error::Unreachable { chain, reason }) => {
            assert_eq!(chain, "right_arm");
            assert!(reason.contains("beyond its reach"), "{reason}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // Within the arm's length but behind the robot's back: the solver tries and says how close
    // it came.
    let behind = Pose::translation(-0.25, -0.2, 0.9);
    match r.ik("right_arm", &behind, &r.model.zero_config(), &opts) {
        Err(Error::Unreachable { reason, .. }) => {
            assert!(reason.contains("position error"), "{reason}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    let p = load_robot("puma560_barrett").unwrap();
    let err = p
        .ik(
            "arm",
            &Pose::translation(3.0, 0.0, 0.5),
            &p.model.zero_config(),
            &IkOptions::default(),
        )
        .unwrap_err();
    assert!(err.to_string().contains("out of the arm's reach"), "{err}");
    // Bad input.
    let nan = Pose::translation(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        r.ik("right_arm", &nan, &r.model.zero_config(), &opts),
        Err(Error::Input(_))
    ));
    assert!(r.ik("tail", &far, &r.model.zero_config(), &opts).is_err());
    assert!(matches!(
        r.ik("right_arm", &far, &[0.0; 2], &opts),
        Err(Error::WrongLength { .. })
    ));
}

#[test]
fn ik_is_deterministic_for_a_seed() {
    let r = load_robot("hrp2").unwrap();
    let target = r
        .palm_pose("right", &r.named_pose("ready").unwrap())
        .unwrap();
    let opts = IkOptions {
        seed: 42,
        mode: IkMode::All,
        restarts: 20,
        ..Default::default()
    };
    let a = r
        .ik_palm("right", &target, &r.model.zero_config(), &opts)
        .unwrap();
    let b = r
        .ik_palm("right", &target, &r.model.zero_config(), &opts)
        .unwrap();
    assert_eq!(a, b);
}

fn palm_target(pos: [f64; 3], normal: Vector3<f64>, roll: Vector3<f64>) -> Pose {
    let z = normal.normalize();
    let x = (roll - z * roll.dot(&z)).normalize();
    let y = z.cross(&x);
    let rot = Rotation3::from_basis_unchecked(&[x, y, z]);
    Pose::from_parts(
        Translation3::new(pos[0], pos[1], pos[2]),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

/// True when the hand's palm reaches `pos` with its normal along one of `normals` and some
/// roll about the normal (8 rolls tried), within 1 mm / 0.01 rad and within limits, using
/// `chain` (`None`: the hand's own chain).
fn reach(
    r: &Robot,
    hand: &str,
    chain: Option<&str>,
    pos: [f64; 3],
    normals: &[Vector3<f64>],
) -> bool {
    let opts = IkOptions {
        restarts: 30,
        ..Default::default()
    };
    let start = r.named_pose("home").unwrap();
    for n in normals {
        let helper = if n.z.abs() > 0.9 {
            Vector3::x()
        } else {
            Vector3::z()
        };
        let x0 = helper.cross(n).normalize();
        for k in 0..8 {
            let roll = UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(*n),
                k as f64 * std::f64::consts::FRAC_PI_4,
            ) * x0;
            let target = palm_target(pos, *n, roll);
            let own = r.hand(hand).unwrap().chain.clone();
            if let Ok(s) = r.ik_palm_on(hand, chain.unwrap_or(&own), &target, &start, &opts) {
                let got = r.palm_pose(hand, &s[0].q).unwrap();
                let (pe, re) = pose_error(&got, &target);
                if pe < 1e-3 && re < 0.01 && r.model.check_limits(&s[0].q).is_ok() {
                    return true;
                }
            }
        }
    }
    false
}

#[test]
fn hrp2_both_hands_reach_the_hand_over_region() {
    // Hand-over region: a 10 x 10 x 10 cm box in front of the chest (x 0.25-0.35 m,
    // y -0.05-0.05 m, z 1.00-1.10 m; the chest frame is at z = 1.00 m). Each hand reaches every point with its palm facing the
    // other hand or facing forward.
    let r = load_robot("hrp2").unwrap();
    let mut failures = Vec::new();
    for x in [0.25, 0.30, 0.35] {
        for y in [-0.05, 0.0, 0.05] {
            for z in [1.00, 1.05, 1.10] {
                if !reach(&r, "right", None, [x, y, z], &[Vector3::y(), Vector3::x()]) {
                    failures.push(("right", x, y, z));
                }
                if !reach(&r, "left", None, [x, y, z], &[-Vector3::y(), Vector3::x()]) {
                    failures.push(("left", x, y, z));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "unreachable hand-over points: {failures:?}"
    );
}

#[test]
fn hrp2_reaches_the_table_top() {
    // Table top at 0.70 m, 0.3-0.5 m in front of the robot: palm pointing down 0.10 m above
    // the surface (the short jaw and finger end well above it), on each hand's side. The far edge
    // uses the chest joints (chains *_arm_chest); the near part is reached by the arms alone.
    let r = load_robot("hrp2").unwrap();
    let mut failures = Vec::new();
    for x in [0.30, 0.40, 0.50] {
        for y in [0.0, 0.1, 0.2] {
            for (hand, sy) in [("right", -1.0), ("left", 1.0)] {
                let chain = format!("{hand}_arm_chest");
                if !reach(&r, hand, Some(&chain), [x, sy * y, 0.80], &[-Vector3::z()]) {
                    failures.push(("chest", hand, x, sy * y));
                }
            }
        }
    }
    for (x, y) in [(0.30, 0.1), (0.35, 0.1), (0.30, 0.2)] {
        for (hand, sy) in [("right", -1.0), ("left", 1.0)] {
            if !reach(&r, hand, None, [x, sy * y, 0.80], &[-Vector3::z()]) {
                failures.push(("arm", hand, x, sy * y));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "unreachable table points: {failures:?}"
    );
}

#[test]
fn the_reach_limit_never_refuses_a_pose_the_arm_reaches() {
    // Every tip pose of a random configuration is within the chain's reach bound: the solver
    // may or may not find it from its starts, but never refuses it as too far.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (robot, chain) in [
        ("hrp2", "right_arm"),
        ("hrp2", "right_arm_chest"),
        ("hrp2", "left_arm"),
    ] {
        let r = load_robot(robot).unwrap();
        let c = r.chain(chain).unwrap().clone();
        let opts = IkOptions {
            restarts: 0,
            max_iterations: 1,
            ..Default::default()
        };
        for _ in 0..300 {
            let q = random_chain_config(&r, chain, &mut rng);
            let tip = r.model.link_pose(&q, c.tip).unwrap();
            if let Err(Error::Unreachable { reason, .. }) =
                r.ik(chain, &tip, &r.model.zero_config(), &opts)
            {
                assert!(
                    !reason.contains("beyond its reach"),
                    "{chain} {q:?}: {reason}"
                );
            }
        }
    }
}
