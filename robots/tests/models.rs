//! Every model file passes `check_urdf`, loads, and has the structure the issue asks for.

mod common;

use std::process::Command;

use robots::{list_models, load_object, load_robot, ModelKind};

#[test]
fn every_urdf_passes_check_urdf() {
    common::require_command(
        "check_urdf",
        &["--help"],
        "install the Debian package liburdfdom-tools",
    );
    let all = list_models().unwrap();
    assert!(
        all.len() >= 13,
        "expected 2 robots and at least 11 objects, found {}",
        all.len()
    );
    for e in all {
        let out = Command::new("check_urdf").arg(&e.urdf).output().unwrap();
        assert!(
            out.status.success(),
            "check_urdf failed on {}: {}{}",
            e.urdf.display(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The total DOF of each robot in docs/robots.md's model table (`| `name` | files | N: … |`).
fn documented_dofs() -> Vec<(String, usize)> {
    let doc = std::fs::read_to_string(common::model_path("../../docs/robots.md")).unwrap();
    doc.lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            // ["", "`name`", "files", "N: …", ""]
            let name = cells.get(1)?.strip_prefix('`')?.strip_suffix('`')?;
            let dof = cells.get(3)?.split(':').next()?.parse().ok()?;
            Some((name.to_string(), dof))
        })
        .collect()
}

#[test]
fn all_models_load() {
    // docs/robots.md: hrp2 18 DOF (chest 2, neck 2, arms 2 × 6, hands 2 × 1), puma560_barrett
    // 10 (arm 6, hand 4; 4 mimic joints), objects none.
    let documented = documented_dofs();
    assert_eq!(
        documented,
        [
            ("hrp2".to_string(), 18),
            ("puma560_barrett".to_string(), 10)
        ],
        "docs/robots.md's model table"
    );
    let (mut robots, mut objects) = (Vec::new(), 0);
    for e in list_models().unwrap() {
        match e.kind {
            ModelKind::Robot => {
                let r = load_robot(&e.name).unwrap();
                assert_eq!(r.name(), e.name);
                assert!(e.config.is_some(), "{}: a robot has a config file", e.name);
                let dof = documented
                    .iter()
                    .find(|(n, _)| *n == e.name)
                    .unwrap_or_else(|| panic!("{} is not in docs/robots.md's table", e.name))
                    .1;
                assert_eq!(r.model.dof(), dof, "{}: DOF as docs/robots.md says", e.name);
                assert_eq!(r.model.zero_config().len(), dof);
                // Every chain moves joints, every hand has a chain, fingers, preshapes and
                // collision geometry.
                assert!(!r.chains.is_empty(), "{}: no chains", e.name);
                for c in &r.chains {
                    assert!(
                        !c.dofs.is_empty(),
                        "{}: chain {} moves nothing",
                        e.name,
                        c.name
                    );
                }
                assert!(!r.hands.is_empty(), "{}: no hands", e.name);
                for h in &r.hands {
                    r.chain(&h.chain)
                        .unwrap_or_else(|err| panic!("{}: hand {}'s chain: {err}", e.name, h.name));
                    assert!(
                        !h.fingers.is_empty(),
                        "{}: hand {} has no fingers",
                        e.name,
                        h.name
                    );
                    assert!(
                        !h.preshapes.is_empty(),
                        "{}: hand {} has no preshapes",
                        e.name,
                        h.name
                    );
                    assert!(
                        h.links.iter().any(|&l| r.collision.shapes[l].is_some()),
                        "{}: hand {} has no collision geometry",
                        e.name,
                        h.name
                    );
                }
                robots.push(e.name.clone());
            }
            ModelKind::Object => {
                let o = load_object(&e.name).unwrap();
                assert_eq!(o.name, e.name);
                assert_eq!(o.model.dof(), 0, "{}: objects have no joints", e.name);
                // A shape with a volume, within a 2 m box.
                let aabb = o.shape.compute_local_aabb();
                let ext = aabb.maxs - aabb.mins;
                assert!(
                    ext.iter().all(|&d| d > 1e-3 && d < 2.0),
                    "{}: bounding box {ext:?}",
                    e.name
                );
                objects += 1;
            }
        }
    }
    assert_eq!(robots, ["hrp2", "puma560_barrett"]);
    assert!(objects >= 11, "{objects} objects");
    let chain_counts = |name: &str| {
        let r = load_robot(name).unwrap();
        (r.chains.len(), r.hands.len())
    };
    assert_eq!(chain_counts("hrp2"), (6, 2));
    assert_eq!(chain_counts("puma560_barrett").1, 1);
    let puma = load_robot("puma560_barrett").unwrap();
    let mimics = puma
        .model
        .joints
        .iter()
        .filter(|j| j.mimic.is_some())
        .count();
    assert_eq!(mimics, 4, "docs/robots.md: 4 mimic joints");
}

/// Copies the tree `from` into `to` (files other than `*.py`).
fn copy_models(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_models(&p, &dest);
        } else if p.extension().is_some_and(|x| x != "py") {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// `robots ARGS` (this package's binary) with `$ROBOTS_MODELS_DIR` set to `dir` (or removed):
/// stdout, or a panic with stderr. A subprocess, so that the variable never reaches the other
/// tests of this process.
fn robots_with_models_dir(dir: Option<&std::path::Path>, args: &[&str]) -> String {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_robots"));
    cmd.args(args);
    match dir {
        Some(d) => cmd.env(robots::registry::MODELS_DIR_ENV, d),
        None => cmd.env_remove(robots::registry::MODELS_DIR_ENV),
    };
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "robots {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn follows_the_environment_variable() {
    // A copy of robots/models with the obstacles removed, an object added under a new name and
    // a chain of hrp2 renamed: `robots list` and `robots info` show the copy, not the
    // built-in models.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("my models");
    copy_models(&common::model_path(""), &dir);
    for e in std::fs::read_dir(dir.join("objects")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("obstacle_")
        {
            std::fs::remove_file(p).unwrap();
        }
    }
    std::fs::copy(
        common::model_path("objects/object2.urdf"),
        dir.join("objects/my_cup.urdf"),
    )
    .unwrap();
    let toml = dir.join("hrp2/hrp2.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    assert_eq!(text.matches("[chains.neck]").count(), 1);
    std::fs::write(&toml, text.replace("[chains.neck]", "[chains.head_turn]")).unwrap();

    let listing = robots_with_models_dir(Some(&dir), &["list"]);
    let rows: Vec<(String, String, std::path::PathBuf)> = listing
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert!(f.len() >= 3, "{l}");
            (f[0].into(), f[1].into(), f[2..].join(" ").into())
        })
        .collect();
    let mut names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "hrp2",
            "my_cup",
            "object1",
            "object2",
            "object3",
            "puma560_barrett",
            "table",
            "trash_can"
        ],
        "{listing}"
    );
    for (name, kind, urdf) in &rows {
        assert!(urdf.starts_with(&dir), "{name}: {}", urdf.display());
        assert!(urdf.is_file(), "{}", urdf.display());
        let want = if name == "hrp2" || name == "puma560_barrett" {
            "robot"
        } else {
            "object"
        };
        assert_eq!(kind, want, "{name}");
    }
    let info: serde_json::Value =
        serde_json::from_str(&robots_with_models_dir(Some(&dir), &["info", "hrp2"])).unwrap();
    let chains: Vec<&str> = info["chains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert!(
        chains.contains(&"head_turn") && !chains.contains(&"neck"),
        "{chains:?}"
    );
    assert!(
        info["urdf"]
            .as_str()
            .unwrap()
            .starts_with(dir.to_str().unwrap()),
        "{info}"
    );

    // Without the variable: the built-in models again.
    let builtin = robots_with_models_dir(None, &["list"]);
    assert!(!builtin.contains("my_cup"), "{builtin}");
    assert!(builtin.contains("obstacle_box_small"), "{builtin}");
    assert!(!builtin.contains(dir.to_str().unwrap()), "{builtin}");
}

#[test]
fn hrp2_structure() {
    let r = load_robot("hrp2").unwrap();
    let m = &r.model;
    for c in ["right_arm", "left_arm"] {
        assert_eq!(r.chain(c).unwrap().dofs.len(), 6, "{c} must have 6 DOF");
    }
    assert_eq!(r.chain("chest").unwrap().dofs.len(), 2);
    assert_eq!(r.chain("neck").unwrap().dofs.len(), 2);
    assert_eq!(r.chain("right_arm_chest").unwrap().dofs.len(), 8);
    assert_eq!(m.dof(), 2 + 2 + 6 + 6 + 1 + 1);
    for h in ["right", "left"] {
        let hand = r.hand(h).unwrap();
        assert_eq!(hand.fingers.len(), 1);
        let with_geometry = hand
            .links
            .iter()
            .filter(|&&l| r.collision.shapes[l].is_some())
            .count();
        assert!(
            with_geometry >= 2,
            "hand {h} needs palm and finger collision bodies"
        );
    }
    // Height: top of the head at 1.539 m in the zero pose.
    let poses = m.fk(&m.zero_config()).unwrap();
    let mut top = f64::MIN;
    for (l, s) in r.collision.shapes.iter().enumerate() {
        if let Some(s) = s {
            top = top.max(s.compute_aabb(&poses[l]).maxs.z);
        }
    }
    assert!((top - 1.539).abs() < 1e-6, "model height {top}");
}

#[test]
fn barrett_hand_couplings() {
    let r = load_robot("puma560_barrett").unwrap();
    let m = &r.model;
    let spread2 = &m.joints[m.joint_id("bh_j21_spread").unwrap()];
    let mm = spread2.mimic.expect("finger 2 spread mimics finger 1");
    assert_eq!(m.dof_names()[mm.dof], "bh_j11_spread");
    assert_eq!(mm.multiplier, -1.0);
    for f in 1..=3 {
        let d = &m.joints[m.joint_id(&format!("bh_j{f}3_distal")).unwrap()];
        let mm = d.mimic.expect("distal mimics proximal");
        assert_eq!(m.dof_names()[mm.dof], format!("bh_j{f}2_proximal"));
        assert!((mm.multiplier - 1.0 / 3.0).abs() < 1e-12);
        assert!((mm.offset - 42f64.to_radians()).abs() < 1e-12);
    }
    assert_eq!(m.dof(), 6 + 4);
    // Four open spreads and four with the third finger curled (pinches of low objects).
    assert_eq!(r.hand("barrett").unwrap().preshapes.len(), 8);
}

#[test]
fn unknown_names_are_errors() {
    assert!(load_robot("nope").is_err());
    assert!(load_object("hrp2").is_err(), "a robot is not an object");
    let r = load_robot("hrp2").unwrap();
    assert!(r.chain("tail").is_err());
    assert!(r.hand("third").is_err());
    assert!(r.named_pose("dance").is_err());
}

#[test]
fn bad_configs_are_errors() {
    use robots::{AllowedCollisions, CollisionModel, Model, Robot, RobotConfig};
    let p = std::path::Path::new("x.toml");
    assert!(RobotConfig::parse("name = 1", p).is_err());
    assert!(
        RobotConfig::parse(
            "name = \"a\"\nurdf = \"a\"\nacl = \"a\"\nchains = {}\nbogus = 2",
            p
        )
        .is_err(),
        "unknown keys are rejected"
    );
    let model = Model::from_urdf_file(common::model_path("hrp2/hrp2.urdf")).unwrap();
    let coll = CollisionModel::new(&model).unwrap();
    let acl = AllowedCollisions::default();
    let bad_chain = "name = \"hrp2\"\nurdf = \"hrp2.urdf\"\nacl = \"x\"\n[chains.arm]\nbase = \"chest\"\ntip = \"no_link\"\n";
    let cfg = RobotConfig::parse(bad_chain, p).unwrap();
    assert!(Robot::assemble(model.clone(), cfg, coll.clone(), acl.clone(), ".".into()).is_err());
    let reversed = "name = \"hrp2\"\nurdf = \"hrp2.urdf\"\nacl = \"x\"\n[chains.arm]\nbase = \"r_hand\"\ntip = \"chest\"\n";
    let cfg = RobotConfig::parse(reversed, p).unwrap();
    assert!(
        Robot::assemble(model.clone(), cfg, coll.clone(), acl.clone(), ".".into()).is_err(),
        "tip must be below base"
    );
    let bad_solver = "name = \"hrp2\"\nurdf = \"hrp2.urdf\"\nacl = \"x\"\n[chains.arm]\nbase = \"chest\"\ntip = \"r_hand\"\nsolver = \"puma560\"\n";
    let cfg = RobotConfig::parse(bad_solver, p).unwrap();
    let r = Robot::assemble(model.clone(), cfg, coll.clone(), acl.clone(), ".".into()).unwrap();
    let err = r
        .ik(
            "arm",
            &robots::Pose::identity(),
            &model.zero_config(),
            &Default::default(),
        )
        .unwrap_err();
    assert!(err.to_string().contains("not a Puma-560-like arm"), "{err}");
}

#[test]
fn the_default_models_are_the_built_in_ones_unpacked_into_the_cache() {
    // Only checks the default (the variable is not set by the test runner).
    if robots::registry::models_dir_from_env().is_none() {
        let dir = robots::models_dir().unwrap();
        assert_eq!(dir, robots::registry::builtin_models_dir().unwrap());
        assert!(
            !dir.starts_with(common::model_path("")),
            "{}",
            dir.display()
        );
        assert_eq!(
            dir,
            assets::cache_dir()
                .unwrap()
                .join(robots::registry::BUILTIN_MODELS.dir_name())
        );
        assert!(dir.join("hrp2/hrp2.urdf").is_file());
    }
}

#[test]
fn the_built_in_models_are_the_shipped_files() {
    // Every shipped model file (not the generator) is built in, byte for byte, so that the
    // model hashes of the shipped grasp sets still match.
    let root = common::model_path("");
    let mut on_disk = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x != "py") {
                on_disk.push(p);
            }
        }
    }
    let files = robots::registry::BUILTIN_MODELS.files();
    assert_eq!(files.len(), on_disk.len());
    for p in &on_disk {
        let name = p.strip_prefix(&root).unwrap().to_str().unwrap();
        assert_eq!(
            robots::registry::BUILTIN_MODELS.get(name),
            Some(std::fs::read(p).unwrap().as_slice()),
            "{name}"
        );
    }
    assert!(robots::registry::BUILTIN_MODELS
        .get("generate_models.py")
        .is_none());
    let dir = robots::registry::builtin_models_dir().unwrap();
    for (name, bytes) in files {
        assert_eq!(std::fs::read(dir.join(name)).unwrap(), *bytes, "{name}");
    }
}

#[test]
fn urdf_files_match_their_generator() {
    // The URDFs are written by models/generate_models.py; a hand edit of one side only fails.
    let dir = std::env::temp_dir().join(format!("robots-gen-{}", std::process::id()));
    let out = Command::new(common::python())
        .arg(common::model_path("generate_models.py"))
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("python3 must be installed");
    assert!(
        out.status.success(),
        "generator failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for e in list_models().unwrap() {
        let rel = e.urdf.strip_prefix(robots::models_dir().unwrap()).unwrap();
        let generated = std::fs::read_to_string(dir.join(rel)).unwrap();
        let shipped = std::fs::read_to_string(&e.urdf).unwrap();
        assert!(
            generated == shipped,
            "{} differs from generate_models.py's output",
            rel.display()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stored_allowed_collision_lists_are_up_to_date() {
    // Recomputing with the stored sample count, seed and margin gives the stored list.
    for name in ["hrp2", "puma560_barrett"] {
        let r = load_robot(name).unwrap();
        let stored = &r.acl;
        assert!(stored.samples >= 10_000, "{name}: ACL from too few samples");
        let fresh = robots::AllowedCollisions::compute(
            &r.model,
            &r.collision,
            stored.samples,
            stored.seed,
            stored.margin,
        )
        .unwrap();
        assert!(
            &fresh == stored,
            "{name}: stored ACL is stale; run `robots acl {name} --write`"
        );
    }
}
