//! The `robots` command line: outputs are JSON that matches the library, errors exit non-zero.

use std::process::Command;

fn robots(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_robots"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

#[test]
fn list_shows_robots_and_objects() {
    let (ok, out, _) = robots(&["list"]);
    assert!(ok);
    for name in [
        "hrp2",
        "puma560_barrett",
        "object1",
        "object2",
        "object3",
        "table",
        "trash_can",
        "obstacle_box_small",
        "obstacle_cylinder_large",
    ] {
        assert!(
            out.lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "{name} missing from list"
        );
    }
}

#[test]
fn info_reports_joints_chains_hands() {
    let (ok, out, _) = robots(&["info", "hrp2"]);
    assert!(ok);
    let v = json(&out);
    assert_eq!(v["dof"], 18);
    let chains: Vec<&str> = v["chains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(chains.contains(&"right_arm") && chains.contains(&"left_arm"));
    assert_eq!(v["hands"].as_array().unwrap().len(), 2);
    let elbow = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == "r_elbow")
        .unwrap();
    assert!(elbow["lower"].as_f64().unwrap() < -2.0);
    let (ok, out, _) = robots(&["info", "object1"]);
    assert!(ok);
    assert_eq!(json(&out)["kind"], "object");
}

#[test]
fn fk_matches_the_library_and_ik_round_trips() {
    let (ok, out, err) = robots(&[
        "fk",
        "puma560_barrett",
        "--joints",
        r#"{"joint2": 0.4, "joint3": -2.0, "joint5": 0.5}"#,
    ]);
    assert!(ok, "{err}");
    let v = json(&out);
    let r = robots::load_robot("puma560_barrett").unwrap();
    let q = r
        .model
        .config_from_pairs([("joint2", 0.4), ("joint3", -2.0), ("joint5", 0.5)], None)
        .unwrap();
    let poses = r.fk(&q).unwrap();
    let flange = &v["links"]["flange"];
    let p = poses[r.model.link_id("flange").unwrap()];
    for k in 0..3 {
        assert!((flange["position"][k].as_f64().unwrap() - p.translation.vector[k]).abs() < 1e-12);
    }
    assert!((flange["quaternion"][0].as_f64().unwrap() - p.rotation.w).abs() < 1e-12);
    // Feed the flange pose back to IK.
    let pose = serde_json::to_string(flange).unwrap();
    let (ok, out, err) = robots(&["ik", "puma560_barrett", "arm", "--pose", &pose, "--all"]);
    assert!(ok, "{err}");
    let v = json(&out);
    let sols = v["solutions"].as_array().unwrap();
    assert!(sols.len() >= 2);
    assert!(sols
        .iter()
        .all(|s| s["position_error"].as_f64().unwrap() < 1e-6));
    // HRP2: the r_hand pose of a configuration, fed back to IK for the right arm.
    let ready = r#"{"r_shoulder_pitch": -0.6, "r_shoulder_roll": -0.3, "r_elbow": -1.1, "r_wrist_pitch": 0.4}"#;
    let (ok, out, err) = robots(&["fk", "hrp2", "--joints", ready]);
    assert!(ok, "{err}");
    let hand = serde_json::to_string(&json(&out)["links"]["r_hand"]).unwrap();
    let (ok, out, err) = robots(&["ik", "hrp2", "right_arm", "--pose", &hand]);
    assert!(ok, "{err}");
    let v = json(&out);
    assert_eq!(v["solutions"].as_array().unwrap().len(), 1);
    assert!(v["solutions"][0]["position_error"].as_f64().unwrap() < 1e-3);
}

#[test]
fn check_reports_self_collisions() {
    let (ok, out, _) = robots(&["check", "hrp2"]);
    assert!(ok);
    assert_eq!(json(&out)["self_collision"], false);
}

#[test]
fn errors_exit_non_zero_with_a_message() {
    let cases: &[(&[&str], &str)] = &[
        (&["info", "nosuch"], "unknown model"),
        (&["fk", "nosuch"], "unknown model"),
        (&["fk", "hrp2", "--joints", "{bad json"], "not valid JSON"),
        (
            &["fk", "hrp2", "--joints", r#"{"r_elbow": 3.0}"#],
            "outside its limits",
        ),
        (
            &["fk", "hrp2", "--joints", r#"{"wing": 0.1}"#],
            "unknown joint",
        ),
        (
            &["fk", "hrp2", "--joints", "[1, 2, 3]"],
            "expected 18 joint values",
        ),
        (
            &[
                "ik",
                "hrp2",
                "tail",
                "--pose",
                r#"{"position": [0, 0, 1], "quaternion": [1, 0, 0, 0]}"#,
            ],
            "unknown chain",
        ),
        (
            &[
                "ik",
                "hrp2",
                "right_arm",
                "--pose",
                r#"{"position": [0, 0, 1]}"#,
            ],
            "pose JSON",
        ),
        (
            &[
                "ik",
                "hrp2",
                "right_arm",
                "--pose",
                r#"{"position": [0, 0, 1], "quaternion": [2, 0, 0, 0]}"#,
            ],
            "not unit length",
        ),
        (
            &[
                "ik",
                "hrp2",
                "right_arm",
                "--pose",
                r#"{"position": [3, 0, 1], "quaternion": [1, 0, 0, 0]}"#,
            ],
            "no IK solution",
        ),
        (
            &[
                "ik",
                "puma560_barrett",
                "arm",
                "--pose",
                r#"{"position": [3, 0, 1], "quaternion": [1, 0, 0, 0]}"#,
            ],
            "no IK solution",
        ),
        (
            &["check", "hrp2", "--joints", r#"{"r_elbow": "x"}"#],
            "not a number",
        ),
        (
            &["render", "nosuch", "--out", "/tmp/x.png"],
            "unknown model",
        ),
        (
            &["render", "hrp2", "--out", "/tmp/x.png", "--add", "table"],
            "--add expects",
        ),
        (
            &[
                "render",
                "hrp2",
                "--out",
                "/tmp/x.png",
                "--add",
                "table@1,2",
            ],
            "--add expects",
        ),
        (
            &["render", "hrp2", "--out", "/tmp/x.png", "--width", "100000"],
            "out of range",
        ),
        (&["acl", "nosuch"], "unknown model"),
        (
            &[
                "ik",
                "hrp2",
                "left_arm",
                "--palm",
                "right",
                "--pose",
                r#"{"position": [0.3, 0, 1], "quaternion": [1, 0, 0, 0]}"#,
            ],
            "not carried by chain",
        ),
    ];
    for (args, msg) in cases {
        let (ok, _, err) = robots(args);
        assert!(!ok, "{args:?} must fail");
        assert!(
            err.contains(msg),
            "{args:?}: stderr {err:?} should mention {msg:?}"
        );
    }
}

#[test]
fn render_writes_a_png() {
    let dir = std::env::temp_dir().join(format!("robots-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("o.png");
    let (ok, _, err) = robots(&[
        "render",
        "object1",
        "--out",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
    ]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // PNG header: width and height are big-endian u32 at bytes 16..24.
    assert_eq!(
        u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]),
        64
    );
    assert_eq!(
        u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]),
        48
    );
    let scene = dir.join("s.png");
    let args = [
        "render",
        "hrp2",
        "--out",
        scene.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
        "--add",
        "table@0.75,0,0",
    ];
    let (ok, _, err) = robots(&args);
    assert!(ok, "{err}");
    assert!(std::fs::metadata(&scene).unwrap().len() > 100);
    std::fs::remove_dir_all(&dir).ok();
}

fn robots_env(
    args: &[&str],
    env: &[(&str, &std::path::Path)],
    remove: &[&str],
) -> (bool, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_robots"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    for k in remove {
        cmd.env_remove(k);
    }
    let out = cmd.output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_built_in_models_are_unpacked_into_the_cache_directory() {
    let cache = tempfile::tempdir().unwrap();
    let (ok, out, err) = robots_env(
        &["list"],
        &[("XDG_CACHE_HOME", cache.path())],
        &["ROBOTS_MODELS_DIR"],
    );
    assert!(ok, "{err}");
    let hrp2 = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some("hrp2"))
        .unwrap();
    let urdf = std::path::PathBuf::from(hrp2.split_whitespace().nth(2).unwrap());
    let dir = cache
        .path()
        .join("grasp-stack")
        .join(robots::registry::BUILTIN_MODELS.dir_name());
    assert_eq!(urdf, dir.join("hrp2/hrp2.urdf"));
    assert!(urdf.is_file());
    // HOME when XDG_CACHE_HOME is not set.
    let (ok, out, err) = robots_env(
        &["info", "object1"],
        &[("HOME", cache.path())],
        &["ROBOTS_MODELS_DIR", "XDG_CACHE_HOME"],
    );
    assert!(ok, "{err}");
    let urdf = json(&out)["urdf"].as_str().unwrap().to_string();
    assert!(
        urdf.starts_with(
            cache
                .path()
                .join(".cache/grasp-stack/models-")
                .to_str()
                .unwrap()
        ),
        "{urdf}"
    );
}

#[test]
fn robots_models_dir_selects_other_models() {
    let d = tempfile::tempdir().unwrap();
    let models = d.path().join("models");
    std::fs::create_dir_all(models.join("objects")).unwrap();
    std::fs::copy(
        common_model("objects/object1.urdf"),
        models.join("objects/mine.urdf"),
    )
    .unwrap();
    let (ok, out, err) = robots_env(&["list"], &[("ROBOTS_MODELS_DIR", &models)], &[]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(out.starts_with("mine "), "{out}");
    // A directory that is not there: the error names the variable.
    let (ok, _, err) = robots_env(
        &["list"],
        &[("ROBOTS_MODELS_DIR", &d.path().join("nope"))],
        &[],
    );
    assert!(!ok);
    assert!(
        err.contains("ROBOTS_MODELS_DIR") && err.contains("nope"),
        "{err}"
    );
}

#[test]
fn without_a_cache_directory_the_error_says_what_to_set() {
    let (ok, _, err) = robots_env(
        &["list"],
        &[],
        &["ROBOTS_MODELS_DIR", "XDG_CACHE_HOME", "HOME"],
    );
    assert!(!ok);
    for word in [
        "ROBOTS_MODELS_DIR",
        "XDG_CACHE_HOME",
        "HOME",
        "built-in models",
    ] {
        assert!(err.contains(word), "{word}: {err}");
    }
}

#[test]
fn help_names_the_environment_variable() {
    for args in [&["--help"][..], &["list", "--help"], &["info", "--help"]] {
        let (ok, out, _) = robots(args);
        assert!(ok);
        assert!(out.contains("ROBOTS_MODELS_DIR"), "{args:?}: {out}");
        assert!(out.contains("grasp-stack"), "{args:?}: {out}");
    }
}

fn common_model(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(rel)
}
