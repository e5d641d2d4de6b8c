//! The binaries run without the source tree: copied to a temporary directory and run from `/`
//! with the workspace hidden under an empty tmpfs (a private mount namespace made by
//! `unshare --mount`), with a fresh cache directory, they find the built-in models,
//! configuration and grasp sets, plan exactly as the source tree's files make them plan, and
//! write nothing into the checkout. The processes get the test key (outside the checkout)
//! through `$GRASP_STACK_KEY_FILE`.
//!
//! Needs root (mount namespaces); without it every test says so and passes without running.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use integration_tests::{
    built_bin, is_root, test_key_file, workspace_root, KillOnDrop, PICK_AND_PLACE_PLAN,
};

/// The binaries copied out of the target directory.
const BINARIES: [&str; 5] = ["robots", "planner", "executor", "sim_bridge", "lcmtool"];

/// Variables that would point the binaries at other files than the built-in ones.
const OVERRIDES: [&str; 4] = [
    "ROBOTS_MODELS_DIR",
    "PLANNER_CONFIG",
    "PLANNER_GRASPS_DIR",
    "PLANNER_GRASP_CACHE",
];

/// The `planner plan` arguments of the pick-and-place check, after `--scene FILE`.
const PLAN_ARGS: [&str; 10] = PICK_AND_PLACE_PLAN;

/// False, with a message, when the test cannot run for want of root.
fn can_hide_the_checkout(test: &str) -> bool {
    if is_root() {
        return true;
    }
    eprintln!(
        "SKIPPED {test}: hiding the checkout needs root (unshare --mount, mount -t tmpfs); \
         run the tests as root (scripts/test does)"
    );
    false
}

/// The binaries copied to a temporary directory outside the workspace, a copy of the
/// pick-and-place scene, and an empty home and cache directory.
struct Moved {
    _tmp: tempfile::TempDir,
    bin: PathBuf,
    scene: PathBuf,
    home: PathBuf,
    cache: PathBuf,
}

impl Moved {
    fn new() -> Moved {
        let root = workspace_root();
        let tmp = tempfile::Builder::new()
            .prefix("moved-binaries-")
            .tempdir_in("/tmp")
            .unwrap();
        assert!(!tmp.path().starts_with(&root));
        assert!(
            !test_key_file().starts_with(&root),
            "the test key must stay visible with the checkout hidden"
        );
        let bin = tmp.path().join("bin");
        let home = tmp.path().join("home");
        let cache = tmp.path().join("cache");
        for d in [&bin, &home, &cache] {
            std::fs::create_dir_all(d).unwrap();
        }
        for name in BINARIES {
            std::fs::copy(built_bin(name), bin.join(name)).unwrap();
        }
        let scene = tmp.path().join("pick_and_place.toml");
        std::fs::copy(root.join("planner/scenes/pick_and_place.toml"), &scene).unwrap();
        Moved {
            _tmp: tmp,
            bin,
            scene,
            home,
            cache,
        }
    }

    /// `sh -c SCRIPT` from `/` in a private mount namespace where the workspace is an empty
    /// tmpfs, with the copied binaries first on `PATH`, `HOME` and `XDG_CACHE_HOME` in the
    /// temporary directory, the test key in `$GRASP_STACK_KEY_FILE`, and none of the override
    /// variables set. The script fails if the checkout is still visible, and, at the end, if
    /// anything was written into it.
    fn hidden(&self, script: &str) -> Command {
        let root = workspace_root();
        let root = root.display();
        let full = format!(
            "{{ mount --make-rprivate / && mount -t tmpfs none '{root}' && cd / && \
             test ! -e '{root}/Cargo.toml'; }} || {{ echo 'CANNOT HIDE THE CHECKOUT' >&2; exit 98; }}; \
             {script}"
        );
        let mut cmd = Command::new("unshare");
        cmd.args(["--mount", "sh", "-c", &full])
            .env(
                "PATH",
                format!("{}:/usr/sbin:/usr/bin:/sbin:/bin", self.bin.display()),
            )
            .env("HOME", &self.home)
            .env("XDG_CACHE_HOME", &self.cache)
            .env(auth::KEY_ENV, test_key_file())
            .env("RUST_LOG", "warn")
            .current_dir("/");
        for v in OVERRIDES {
            cmd.env_remove(v);
        }
        cmd
    }

    /// Runs `script` hidden ([`Moved::hidden`]), then checks that the checkout's tmpfs is
    /// still empty (nothing tried to write into the source tree).
    fn run_hidden(&self, script: &str) -> Output {
        let root = workspace_root();
        let script = format!(
            "{script}; rc=$?; if [ -n \"$(ls -A '{}')\" ]; then echo 'WROTE INTO THE CHECKOUT' >&2; exit 99; fi; exit $rc",
            root.display()
        );
        let out = self.hidden(&script).output().unwrap();
        assert_ne!(
            out.status.code(),
            Some(98),
            "cannot hide the checkout (a mount namespace needs root and CAP_SYS_ADMIN): {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_ne!(
            out.status.code(),
            Some(99),
            "something wrote into the checkout: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(out: &Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed ({}):\nstdout: {}\nstderr: {}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// The first line of `lines` that contains `needle` within `timeout`, or all lines seen.
fn wait_for(
    lines: &std::sync::mpsc::Receiver<String>,
    needle: &str,
    timeout: Duration,
) -> Result<String, Vec<String>> {
    let end = std::time::Instant::now() + timeout;
    let mut seen = Vec::new();
    while let Some(left) = end.checked_duration_since(std::time::Instant::now()) {
        match lines.recv_timeout(left) {
            Ok(l) if l.contains(needle) => return Ok(l),
            Ok(l) => seen.push(l),
            Err(_) => break,
        }
    }
    Err(seen)
}

/// Lines of a child's stderr, read on a thread.
fn stderr_lines(child: &mut std::process::Child) -> std::sync::mpsc::Receiver<String> {
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for l in std::io::BufReader::new(err).lines() {
            let Ok(l) = l else { break };
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    rx
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

#[test]
fn moved_robots_lists_and_describes_the_built_in_models() {
    if !can_hide_the_checkout("moved_robots_lists_and_describes_the_built_in_models") {
        return;
    }
    let m = Moved::new();
    let list = ok(&m.run_hidden("robots list"), "robots list");
    let models = m.cache.join("grasp-stack");
    for (name, kind) in [("hrp2", "robot"), ("object1", "object")] {
        let line = list
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("{name} missing from robots list:\n{list}"));
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields[1], kind, "{line}");
        assert!(
            Path::new(fields[2]).starts_with(&models),
            "{name}'s URDF should be in the cache: {line}"
        );
    }
    // The cache took XDG_CACHE_HOME, not HOME.
    assert_eq!(std::fs::read_dir(&m.home).unwrap().count(), 0);

    // `robots info` says the same as the source tree's models, but for the URDF's path.
    let moved = json(&ok(&m.run_hidden("robots info hrp2"), "robots info hrp2"));
    let in_tree = Command::new(built_bin("robots"))
        .args(["info", "hrp2"])
        .env("ROBOTS_MODELS_DIR", workspace_root().join("robots/models"))
        .output()
        .unwrap();
    let in_tree = json(&ok(&in_tree, "robots info hrp2 in the tree"));
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("urdf");
        v
    };
    assert_eq!(strip(moved), strip(in_tree));

    // Without a cache directory the error says what to set.
    let out = m.run_hidden("env -u HOME -u XDG_CACHE_HOME robots list");
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("ROBOTS_MODELS_DIR"), "{err}");
}

#[test]
fn moved_planner_plans_as_the_source_tree_makes_it_plan() {
    if !can_hide_the_checkout("moved_planner_plans_as_the_source_tree_makes_it_plan") {
        return;
    }
    let m = Moved::new();
    let scene = m.scene.display().to_string();
    let script = format!("planner plan --scene '{scene}' {}", PLAN_ARGS.join(" "));
    let moved = ok(&m.run_hidden(&script), "planner plan (moved)");
    // In the tree, from the source files themselves (the same scene copy, so that nothing
    // but the models, configuration and grasp sets could differ).
    let root = workspace_root();
    let in_tree = Command::new(built_bin("planner"))
        .arg("plan")
        .arg("--config")
        .arg(root.join("planner/planner.toml"))
        .arg("--grasps")
        .arg(root.join("planner/grasps"))
        .arg("--scene")
        .arg(&m.scene)
        .args(PLAN_ARGS)
        .env("ROBOTS_MODELS_DIR", root.join("robots/models"))
        .current_dir(&root)
        .output()
        .unwrap();
    let in_tree = ok(&in_tree, "planner plan (in the tree)");
    json(&moved);
    assert!(
        moved == in_tree,
        "the plans differ:\nmoved: {moved}\nin the tree: {in_tree}"
    );
    let cache: Vec<String> = std::fs::read_dir(m.cache.join("grasp-stack"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for prefix in ["models-", "grasps-"] {
        assert!(
            cache.iter().any(|n| n.starts_with(prefix)),
            "no {prefix}* in the cache: {cache:?}"
        );
    }

    // Without a cache directory the error names the variables to set instead.
    let out = m.run_hidden(&format!("env -u HOME -u XDG_CACHE_HOME {script}"));
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("ROBOTS_MODELS_DIR") || err.contains("PLANNER_"),
        "{err}"
    );
}

#[test]
fn moved_processes_start_on_the_built_in_files() {
    if !can_hide_the_checkout("moved_processes_start_on_the_built_in_files") {
        return;
    }
    let m = Moved::new();
    // planner serve loads every hrp2 grasp set from the built-in ones (none computed).
    let mut child = m
        .hidden("exec planner serve --lcm-url memq:// --robot hrp2")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = stderr_lines(&mut child);
    let child = KillOnDrop(child);
    let serving = wait_for(&lines, "planner: serving", Duration::from_secs(120))
        .unwrap_or_else(|seen| panic!("planner serve did not start:\n{}", seen.join("\n")));
    child.kill();
    assert!(serving.contains("serving hrp2 (6 grasp sets)"), "{serving}");
    let problems: Vec<String> = lines.try_iter().collect();
    assert!(
        !problems
            .iter()
            .any(|l| l.contains("cannot be used") || l.contains("no grasp set")),
        "{problems:?}"
    );
    assert!(
        !m.cache.join("grasp-stack/grasp-sets").exists(),
        "planner serve computed grasp sets instead of loading the built-in ones"
    );

    // executor serve loads the robot model.
    let mut child = m
        .hidden("exec executor serve --lcm-url memq:// --robot hrp2")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = stderr_lines(&mut child);
    let child = KillOnDrop(child);
    wait_for(&lines, "executor: serving hrp2", Duration::from_secs(60))
        .unwrap_or_else(|seen| panic!("executor serve did not start:\n{}", seen.join("\n")));
    child.kill();

    // sim_bridge plays the copied scene (its models come from the built-in ones).
    let out = m.run_hidden(&format!(
        "sim_bridge play '{}' --duration 0.5 --lcm-url memq://",
        m.scene.display()
    ));
    ok(&out, "sim_bridge play");
    assert!(text(&out.stderr).contains("sim_bridge: playing"));

    // lcmtool needs no files.
    let types = ok(&m.run_hidden("lcmtool types"), "lcmtool types");
    assert!(types.contains("task_request_t"), "{types}");
}

#[test]
fn moved_binaries_help_names_no_checkout_path() {
    if !can_hide_the_checkout("moved_binaries_help_names_no_checkout_path") {
        return;
    }
    let m = Moved::new();
    let root = workspace_root().display().to_string();
    let cases: &[(&str, &[&str])] = &[
        ("robots --help", &["ROBOTS_MODELS_DIR"]),
        ("robots list --help", &["ROBOTS_MODELS_DIR"]),
        ("robots info --help", &["ROBOTS_MODELS_DIR"]),
        ("planner --help", &[]),
        (
            "planner serve --help",
            &[
                "PLANNER_CONFIG",
                "PLANNER_GRASPS_DIR",
                "PLANNER_GRASP_CACHE",
            ],
        ),
        (
            "planner plan --help",
            &["PLANNER_CONFIG", "PLANNER_GRASPS_DIR"],
        ),
        (
            "planner rank --help",
            &["PLANNER_CONFIG", "PLANNER_GRASPS_DIR"],
        ),
        ("executor --help", &[]),
        ("executor serve --help", &[]),
        ("sim_bridge --help", &[]),
        ("lcmtool --help", &[]),
    ];
    for (cmd, names) in cases {
        let help = ok(&m.run_hidden(cmd), cmd);
        assert!(
            !help.contains(&root),
            "{cmd} shows a checkout path:\n{help}"
        );
        for n in *names {
            assert!(help.contains(n), "{cmd} should name {n}:\n{help}");
        }
    }
}
