//! Acceleration limits from the robot's TOML: the built-in default, the per-robot default,
//! per-joint overrides, and the errors for names and values that cannot be limits.

mod common;

use std::path::Path;

use robots::{
    load_robot, AllowedCollisions, CollisionModel, Model, Robot, RobotConfig, DEFAULT_ACCELERATION,
};

const HEAD: &str = "name = \"hrp2\"\nurdf = \"hrp2.urdf\"\nacl = \"x\"\n[chains.arm]\nbase = \"chest\"\ntip = \"r_hand\"\n";

/// HRP2's model with the config text `HEAD` + `limits`.
fn assemble(model_file: &str, head: &str, limits: &str) -> robots::Result<Robot> {
    let model = Model::from_urdf_file(common::model_path(model_file)).unwrap();
    let coll = CollisionModel::new(&model).unwrap();
    let cfg = RobotConfig::parse(&format!("{head}{limits}"), Path::new("x.toml"))?;
    Robot::assemble(model, cfg, coll, AllowedCollisions::default(), ".".into())
}

fn hrp2(limits: &str) -> robots::Result<Robot> {
    assemble("hrp2/hrp2.urdf", HEAD, limits)
}

#[test]
fn without_a_limits_table_every_joint_gets_the_built_in_default() {
    assert_eq!(DEFAULT_ACCELERATION, 10.0);
    for name in ["hrp2", "puma560_barrett"] {
        let r = load_robot(name).unwrap();
        let a = r.dof_accelerations();
        assert_eq!(a.len(), r.model.dof(), "{name}");
        assert!(
            a.iter().all(|&v| v == DEFAULT_ACCELERATION),
            "{name}: {a:?}"
        );
    }
    let r = hrp2("").unwrap();
    assert!(r
        .dof_accelerations()
        .iter()
        .all(|&v| v == DEFAULT_ACCELERATION));
}

#[test]
fn the_robot_default_applies_to_every_joint_an_override_to_its_joint() {
    let r =
        hrp2("[limits]\nacceleration = 7.5\n[limits.joints]\nr_hand_joint = 5.0\nr_elbow = 12\n")
            .unwrap();
    let names = r.model.dof_names();
    for (n, a) in names.iter().zip(r.dof_accelerations()) {
        let want = match *n {
            "r_hand_joint" => 5.0,
            "r_elbow" => 12.0,
            _ => 7.5,
        };
        assert_eq!(a, want, "{n}");
    }
    // Overrides alone keep the built-in default for the other joints.
    let r = hrp2("[limits.joints]\nl_elbow = 3.0\n").unwrap();
    let l_elbow = r.model.dof_id("l_elbow").unwrap();
    for (d, a) in r.dof_accelerations().into_iter().enumerate() {
        assert_eq!(a, if d == l_elbow { 3.0 } else { 10.0 });
    }
}

#[test]
fn an_override_of_an_unknown_or_passive_joint_is_an_error() {
    let err = hrp2("[limits.joints]\nr_ebow = 5.0\n").unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("[limits.joints] names 'r_ebow', which is not an actuated joint")
            && text.contains("r_elbow"),
        "{text}"
    );
    // A fixed joint of HRP2's legs and a mimic finger joint of the Barrett hand have no
    // acceleration of their own.
    assert!(hrp2("[limits.joints]\nr_knee_fixed = 5.0\n").is_err());
    let puma = "name = \"puma560_barrett\"\nurdf = \"x\"\nacl = \"x\"\nchains = {}\n";
    assert!(assemble("puma560_barrett/puma560_barrett.urdf", puma, "").is_ok());
    let err = assemble(
        "puma560_barrett/puma560_barrett.urdf",
        puma,
        "[limits.joints]\nbh_j13_distal = 5.0\n",
    )
    .unwrap_err();
    assert!(err.to_string().contains("'bh_j13_distal'"), "{err}");
}

#[test]
fn a_limit_must_be_a_finite_positive_number() {
    for bad in [
        "[limits]\nacceleration = 0.0\n",
        "[limits]\nacceleration = -1.0\n",
        "[limits]\nacceleration = nan\n",
        "[limits]\nacceleration = inf\n",
        "[limits.joints]\nr_elbow = 0\n",
    ] {
        let err = hrp2(bad).unwrap_err();
        assert!(
            err.to_string()
                .contains("acceleration limit must be a finite positive number"),
            "{bad}: {err}"
        );
    }
    // A misspelt key is refused, not ignored.
    let err = hrp2("[limits]\naccel = 5.0\n").unwrap_err();
    assert!(err.to_string().contains("accel"), "{err}");
    let err = hrp2("[limits]\nacceleration = \"fast\"\n").unwrap_err();
    assert!(matches!(err, robots::Error::Config { .. }), "{err}");
}
