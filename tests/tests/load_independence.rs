//! A plan depends on its inputs alone, not on the machine: `planner plan` (a pick-and-place
//! and the regrasp hand-over) and `planner benchmark` give the same bytes when run quietly,
//! squeezed onto one CPU beside two busy loops, and with one or two rayon threads. (The
//! planner's budgets count RRT iterations; its one wall-clock limit, the safety deadline, fails
//! the task instead of choosing another grasp, which the last test checks.)
//!
//! The loaded runs need `taskset` (util-linux); without it that test says so and passes
//! without running.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use integration_tests::{
    built_bin, command_fails, command_ok, workspace_root, PICK_AND_PLACE_PLAN,
};
use serde_json::Value;

/// One way of running the planner.
#[derive(Debug, Clone, Copy)]
enum Condition {
    /// Nothing special: every CPU, rayon's own thread count.
    Quiet,
    /// Pinned to one CPU (`taskset -c CPU`) that two busy loops also run on.
    Loaded { cpu: usize },
    /// `RAYON_NUM_THREADS=n`.
    RayonThreads(usize),
}

impl Condition {
    /// `program` run under this condition.
    fn command(self, program: &Path) -> Command {
        let mut cmd = match self {
            Condition::Loaded { cpu } => {
                let mut c = Command::new("taskset");
                c.args(["-c", &cpu.to_string()]).arg(program);
                c
            }
            _ => Command::new(program),
        };
        cmd.env_remove("RAYON_NUM_THREADS")
            .env_remove("PLANNER_CONFIG")
            .stdin(Stdio::null());
        if let Condition::RayonThreads(n) = self {
            cmd.env("RAYON_NUM_THREADS", n.to_string());
        }
        cmd
    }
}

/// The `planner plan` runs compared: name and arguments (as `scripts/check-outputs` runs them).
fn plans() -> Vec<(&'static str, Vec<String>)> {
    let scenes = workspace_root().join("planner/scenes");
    let scene = |name: &str| scenes.join(name).display().to_string();
    let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut pick = args(&["plan", "--scene"]);
    pick.push(scene("pick_and_place.toml"));
    pick.extend(args(&PICK_AND_PLACE_PLAN));
    let mut regrasp = args(&["plan", "--scene"]);
    regrasp.push(scene("regrasp.toml"));
    regrasp.extend(args(&[
        "--robot",
        "hrp2",
        "--hand",
        "right",
        "--object",
        "object2",
        "--task",
        "hand-over",
        "--to-hand",
        "left",
        "--place",
        "0.38,0.15,0.8",
        "--upside-down",
    ]));
    vec![("pick_and_place", pick), ("regrasp", regrasp)]
}

/// `value` without the measured times: keys ending in `_s` or named `seconds`.
fn without_times(value: Value) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.into_iter()
                .filter(|(k, _)| !(k.ends_with("_s") || k == "seconds"))
                .map(|(k, v)| (k, without_times(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.into_iter().map(without_times).collect()),
        other => other,
    }
}

/// What one condition produced: each plan's JSON bytes, and each benchmark JSON file without
/// its measured times.
#[derive(Debug)]
struct Outputs {
    plans: BTreeMap<&'static str, Vec<u8>>,
    benchmark: BTreeMap<String, Value>,
}

fn outputs_under(condition: Condition, dir: &Path) -> Outputs {
    let planner = built_bin("planner");
    let mut plans_out = BTreeMap::new();
    for (name, args) in plans() {
        let ran = command_ok(condition.command(&planner).args(&args));
        assert!(
            !ran.stdout.is_empty(),
            "{name} under {condition:?}: no plan"
        );
        plans_out.insert(name, ran.stdout.into_bytes());
    }
    let out: PathBuf =
        dir.join(format!("{condition:?}").replace(|c: char| !c.is_alphanumeric(), "_"));
    command_ok(
        condition
            .command(&planner)
            .args(["benchmark", "--scenes", "3", "--seed", "1"])
            .args(["--robot", "hrp2", "--object", "object1", "--out"])
            .arg(&out),
    );
    let mut benchmark = BTreeMap::new();
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&path).unwrap();
            let value: Value =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            benchmark.insert(name, without_times(value));
        }
    }
    assert!(
        benchmark.contains_key("hrp2_object1.json"),
        "no per-scene results in {}: {:?}",
        out.display(),
        benchmark.keys()
    );
    Outputs {
        plans: plans_out,
        benchmark,
    }
}

/// Busy loops pinned to one CPU, killed (by their own process ids) and reaped when dropped,
/// also when the test panics.
struct BusyLoops(Vec<Child>);

impl BusyLoops {
    fn start(cpu: usize, count: usize) -> BusyLoops {
        let mut loops = BusyLoops(Vec::new());
        for _ in 0..count {
            let child = Command::new("taskset")
                .args(["-c", &cpu.to_string(), "sh", "-c", "while :; do :; done"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("taskset starts a busy loop");
            loops.0.push(child);
        }
        for child in &mut loops.0 {
            assert!(
                child.try_wait().unwrap().is_none(),
                "a busy loop ended at once (taskset -c {cpu} refused?)"
            );
        }
        loops
    }
}

impl Drop for BusyLoops {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// The first CPU this process may run on (from `Cpus_allowed_list` in /proc/self/status), if
/// `taskset` can pin a process to it; `None` (and why) otherwise.
fn pinnable_cpu() -> Result<usize, String> {
    let status = std::fs::read_to_string("/proc/self/status").map_err(|e| e.to_string())?;
    let cpu = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .and_then(|list| {
            let first = list.trim().split([',', '-']).next()?;
            first.parse::<usize>().ok()
        })
        .unwrap_or(0);
    match Command::new("taskset")
        .args(["-c", &cpu.to_string(), "true"])
        .output()
    {
        Ok(o) if o.status.success() => Ok(cpu),
        Ok(o) => Err(format!(
            "taskset -c {cpu} true failed: {}",
            String::from_utf8_lossy(&o.stderr)
        )),
        Err(e) => Err(format!("taskset cannot be run ({e}); install util-linux")),
    }
}

#[test]
fn plans_and_benchmark_do_not_depend_on_the_load_or_the_thread_count() {
    let cpu = match pinnable_cpu() {
        Ok(cpu) => Some(cpu),
        Err(why) => {
            eprintln!("SKIPPED the loaded runs (the others run): {why}");
            None
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let quiet = outputs_under(Condition::Quiet, dir.path());
    let mut others = vec![Condition::RayonThreads(1), Condition::RayonThreads(2)];
    others.extend(cpu.map(|cpu| Condition::Loaded { cpu }));
    for condition in others {
        let _busy = match condition {
            Condition::Loaded { cpu } => Some(BusyLoops::start(cpu, 2)),
            _ => None,
        };
        let got = outputs_under(condition, dir.path());
        for (name, bytes) in &quiet.plans {
            assert!(
                got.plans[name] == *bytes,
                "the {name} plan under {condition:?} differs from the quiet run's"
            );
        }
        for (name, value) in &quiet.benchmark {
            assert_eq!(
                got.benchmark.get(name),
                Some(value),
                "benchmark {name} under {condition:?} differs from the quiet run's (times left out)"
            );
        }
        assert!(
            got.benchmark.keys().eq(quiet.benchmark.keys()),
            "benchmark files under {condition:?}: {:?}, quiet: {:?}",
            got.benchmark.keys(),
            quiet.benchmark.keys()
        );
    }
}

/// The wall-clock safety deadline, when hit, fails the task with an error that says so, instead
/// of moving on to another grasp (which would make the grasp depend on the machine's speed).
#[test]
fn the_safety_deadline_fails_the_task() {
    let root = workspace_root();
    let shipped = std::fs::read_to_string(root.join("planner/planner.toml")).unwrap();
    let line = shipped
        .lines()
        .find(|l| l.starts_with("safety_deadline_s"))
        .expect("planner.toml sets motion.safety_deadline_s");
    // 1 ns: over before the first RRT iteration of any search that needs one.
    let config = shipped.replace(line, "safety_deadline_s = 1e-9");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("planner.toml");
    std::fs::write(&path, config).unwrap();
    let (_, args) = plans().remove(1);
    let ran = command_fails(
        Condition::Quiet
            .command(&built_bin("planner"))
            .args(&args)
            .arg("--config")
            .arg(&path),
    );
    assert!(
        ran.stderr
            .contains("planning took longer than the safety deadline of 0.000000001 s"),
        "{}",
        ran.stderr
    );
    assert!(!ran.stderr.contains("no valid grasp"), "{}", ran.stderr);
}
