//! lcm-spy decodes the grasp message contract.
//!
//! `scripts/lcm-spy` runs inside a private network namespace on a virtual X display (Xvfb),
//! while `tests/peers/publish_samples.py` (the PyPI `lcm` binding, classes from `lcm-gen -p`)
//! publishes one message of each of six of our types per 100 ms, plus bytes of an unknown type.
//! What is checked, all by machine (no OCR):
//! - lcm-spy's stdout says `Found N LCM types` with N at least the number of `.lcm` files, and
//!   reports no bad type nor decoding exception;
//! - `tests/peers/SpyProbe.java`, a Java agent loaded into lcm-spy's JVM through `JAVA_OPTS`,
//!   dumps the channel table as lcm-spy shows it (Channel, Type, Num Msgs, …, Undecodable) and
//!   the last message lcm-spy decoded on each channel: every channel shows our type, with
//!   messages counted and none undecodable, and the decoded message is field for field the one
//!   the peer sent (`publish_samples.py --describe`); the unknown type shows as `?? <fingerprint>`
//!   with every message undecodable;
//! - xdotool finds the `LCM Spy` window on the display, double-clicks the `ROBOT_STATE` row,
//!   and finds the viewer window it opens;
//! - a screenshot of the display (`import -window root`), always written to the test's temp
//!   directory (kept when the test fails or `LCM_SPY_TEST_KEEP=1`), and to
//!   `docs/img/lcm-spy.png` when `UPDATE_DOCS_IMAGES=1`.
//!
//! Needs root (network namespaces) and: xvfb, xdotool, imagemagick, a JDK with AWT
//! (openjdk-17-jdk or default-jdk), liblcm-java, libjchart2d-java, liblcm-bin, iproute2, and
//! `pip install lcm`. Every wait is bounded; every child is killed when the test ends.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use integration_tests::{
    expect_success, is_root, pypi_lcm_gen, python, workspace_root, KillOnDrop, Netns, Ran,
    TEST_LCM_URL,
};
use serde_json::Value;

/// Screen of the virtual display: lcm-spy's main window (800×600) and a viewer beside it.
const SCREEN_W: u32 = 1480;
const SCREEN_H: u32 = 600;
/// Where the test puts the viewer window of the `ROBOT_STATE` channel.
const VIEWER_X: i64 = 810;
const VIEWER_W: i64 = 660;

const UNKNOWN_CHANNEL: &str = "SPY_UNKNOWN_TYPE";
const VIEWED_CHANNEL: &str = "ROBOT_STATE";

// ---------------------------------------------------------------------------------------------
// Small helpers: bounded commands, bounded waits, prerequisites.

/// Runs `cmd` to completion within `timeout`, stdin closed, output captured; kills it on timeout.
fn run_bounded(cmd: &mut Command, timeout: Duration) -> Result<Output, String> {
    cmd.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    let readers: Vec<_> = [
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    ]
    .into_iter()
    .map(|r| {
        thread::spawn(move || {
            let mut v = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut v);
            }
            v
        })
    })
    .collect();
    let deadline = Instant::now() + timeout;
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) => {}
            Err(e) => return Err(format!("waiting for {cmd:?}: {e}")),
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("{cmd:?} did not finish within {timeout:?}; killed"));
        }
        thread::sleep(Duration::from_millis(20));
    };
    let mut outs = readers.into_iter().map(|t| t.join().unwrap_or_default());
    Ok(Output {
        status,
        stdout: outs.next().unwrap_or_default(),
        stderr: outs.next().unwrap_or_default(),
    })
}

/// [`run_bounded`], and the command must succeed: what it printed; panics with its output
/// otherwise.
fn run_ok_within(cmd: &mut Command, timeout: Duration) -> Ran {
    let what = format!("{cmd:?}");
    expect_success(
        &what,
        run_bounded(cmd, timeout).unwrap_or_else(|e| panic!("{e}")),
    )
}

/// Polls `probe` every 100 ms until it gives a value; panics after `timeout` with `what` and
/// the text of `context()`.
fn wait_for<T>(
    what: &str,
    timeout: Duration,
    mut probe: impl FnMut() -> Result<T, String>,
    context: impl Fn() -> String,
) -> T {
    let deadline = Instant::now() + timeout;
    loop {
        let last = match probe() {
            Ok(v) => return v,
            Err(e) => e,
        };
        if Instant::now() >= deadline {
            panic!(
                "timed out after {timeout:?} waiting for {what}: {last}\n{}",
                context()
            );
        }
        thread::sleep(Duration::from_millis(100));
    }
}

fn find_in_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

/// The lcm-gen scripts/build-java-types uses: Debian's (the same LCM release as lcm.jar) when
/// there, else the one on PATH.
fn lcm_gen() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("LCM_GEN") {
        return Some(PathBuf::from(p));
    }
    let debian = PathBuf::from("/usr/bin/lcm-gen");
    if debian.is_file() {
        return Some(debian);
    }
    find_in_path("lcm-gen")
}

/// Panics, naming what to install, unless everything the test runs is there.
fn check_prerequisites() {
    assert!(
        is_root(),
        "the lcm-spy test needs root: it makes a private network namespace (ip netns add) \
         for the LCM multicast; run it as root, as CI does"
    );
    let mut missing = Vec::new();
    for (program, package) in [
        ("ip", "iproute2"),
        ("Xvfb", "xvfb"),
        ("xdotool", "xdotool"),
        ("import", "imagemagick"),
        ("convert", "imagemagick"),
        ("java", "openjdk-17-jre (or default-jre)"),
        ("javac", "openjdk-17-jdk-headless (or default-jdk-headless)"),
        ("jar", "openjdk-17-jdk-headless (or default-jdk-headless)"),
    ] {
        if find_in_path(program).is_none() {
            missing.push(format!("{program} (apt-get install {package})"));
        }
    }
    if lcm_gen().is_none() {
        missing.push("lcm-gen (apt-get install liblcm-bin)".into());
    }
    for (jar, package) in [
        ("/usr/share/java/lcm.jar", "liblcm-java"),
        ("/usr/share/java/jchart2d.jar", "libjchart2d-java"),
    ] {
        if !Path::new(jar).is_file() {
            missing.push(format!("{jar} (apt-get install {package})"));
        }
    }
    // From `/`: the workspace's `lcm/` directory would pass for a Python package.
    let binding = run_bounded(
        Command::new(python())
            .args(["-c", "import lcm; lcm.LCM"])
            .current_dir("/"),
        Duration::from_secs(30),
    )
    .map(|o| o.status.success())
    .unwrap_or(false);
    if !binding {
        missing.push(format!(
            "the Python LCM binding for {} (pip install lcm)",
            python()
        ));
    }
    if let Err(e) = pypi_lcm_gen() {
        missing.push(e);
    }
    assert!(
        missing.is_empty(),
        "the lcm-spy test cannot run; missing:\n  {}",
        missing.join("\n  ")
    );
}

/// The test's temporary directory: removed at the end, kept when the test fails or
/// `LCM_SPY_TEST_KEEP=1`.
struct TestDir(Option<tempfile::TempDir>);

impl TestDir {
    fn new() -> TestDir {
        TestDir(Some(
            tempfile::Builder::new()
                .prefix("lcm-spy-test.")
                .tempdir()
                .expect("temp dir"),
        ))
    }
    fn path(&self) -> &Path {
        self.0.as_ref().expect("temp dir").path()
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let keep =
            thread::panicking() || std::env::var_os("LCM_SPY_TEST_KEEP").is_some_and(|v| v == "1");
        if let (true, Some(dir)) = (keep, self.0.take()) {
            eprintln!("lcm_spy: kept the test's files in {}", dir.keep().display());
        }
    }
}

fn read_text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

// ---------------------------------------------------------------------------------------------
// The virtual display.

/// An Xvfb server on a free display number, stopped with SIGTERM (so it removes its lock file
/// and socket) and then killed when dropped.
struct Xvfb {
    child: Option<Child>,
    display: String,
}

impl Xvfb {
    fn start(dir: &Path) -> Xvfb {
        let mut errors = Vec::new();
        for n in 90..190u32 {
            if display_in_use(n) {
                continue;
            }
            let display = format!(":{n}");
            let log = dir.join(format!("xvfb-{n}.log"));
            let child = Command::new("Xvfb")
                .arg(&display)
                .args(["-screen", "0", &format!("{SCREEN_W}x{SCREEN_H}x24")])
                .args(["-nolisten", "tcp", "-noreset"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(File::create(&log).expect("xvfb log"))
                .spawn()
                .expect("start Xvfb");
            let mut x = Xvfb {
                child: Some(child),
                display,
            };
            let deadline = Instant::now() + Duration::from_secs(20);
            loop {
                if let Ok(Some(status)) = x.child.as_mut().expect("child").try_wait() {
                    // Most likely someone else took the display number: try the next one.
                    errors.push(format!(
                        "{}: Xvfb exited ({status}): {}",
                        x.display,
                        read_text(&log)
                    ));
                    x.child = None;
                    break;
                }
                let up = run_bounded(
                    Command::new("xdotool")
                        .arg("getdisplaygeometry")
                        .env("DISPLAY", &x.display),
                    Duration::from_secs(10),
                )
                .map(|o| o.status.success())
                .unwrap_or(false);
                if up {
                    return x;
                }
                if Instant::now() >= deadline {
                    panic!(
                        "Xvfb on {} did not come up within 20 s: {}",
                        x.display,
                        read_text(&log)
                    );
                }
                thread::sleep(Duration::from_millis(100));
            }
            if errors.len() >= 5 {
                break;
            }
        }
        panic!(
            "could not start Xvfb on a free display:\n{}",
            errors.join("\n")
        );
    }
}

/// Whether an X server holds display `n`: a lock file whose process is alive.
fn display_in_use(n: u32) -> bool {
    let lock = format!("/tmp/.X{n}-lock");
    match std::fs::read_to_string(&lock) {
        Ok(pid) => {
            let pid = pid.trim();
            pid.is_empty() || Path::new(&format!("/proc/{pid}")).exists()
        }
        Err(_) => false,
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .stderr(Stdio::null())
                .status();
            let deadline = Instant::now() + Duration::from_secs(3);
            while Instant::now() < deadline {
                if let Ok(Some(_)) = child.try_wait() {
                    return;
                }
                thread::sleep(Duration::from_millis(20));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reading what lcm-spy shows (tests/peers/SpyProbe.java's JSON).

/// Builds the probe agent jar from tests/peers/SpyProbe.java into `dir`.
fn build_probe(dir: &Path) -> PathBuf {
    let src = workspace_root().join("tests/peers/SpyProbe.java");
    let classes = dir.join("probe-classes");
    std::fs::create_dir_all(&classes).unwrap();
    run_ok_within(
        Command::new("javac")
            .args(["-nowarn", "--release", "17", "-d"])
            .arg(&classes)
            .arg(&src),
        Duration::from_secs(180),
    );
    let manifest = dir.join("probe-manifest.txt");
    std::fs::write(&manifest, "Premain-Class: SpyProbe\n").unwrap();
    let jar = dir.join("spyprobe.jar");
    run_ok_within(
        Command::new("jar")
            .arg("cfm")
            .arg(&jar)
            .arg(&manifest)
            .arg("-C")
            .arg(&classes)
            .arg("."),
        Duration::from_secs(60),
    );
    jar
}

/// One snapshot of the probe, if it wrote one yet.
fn probe_snapshot(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("no probe output yet ({}): {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("probe output is not JSON: {e}"))
}

fn windows(snap: &Value) -> Vec<(String, i64, i64, i64, i64)> {
    snap["windows"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|w| {
            (
                w["title"].as_str().unwrap_or("").to_string(),
                w["x"].as_i64().unwrap_or(0),
                w["y"].as_i64().unwrap_or(0),
                w["width"].as_i64().unwrap_or(0),
                w["height"].as_i64().unwrap_or(0),
            )
        })
        .collect()
}

/// lcm-spy's channel table: the table whose first columns are Channel and Type.
fn channel_table(snap: &Value) -> Result<&Value, String> {
    snap["tables"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|t| {
            let cols = &t["columns"];
            cols[0] == "Channel" && cols[1] == "Type"
        })
        .ok_or_else(|| "lcm-spy shows no table with columns Channel, Type".to_string())
}

/// The row of `channel`: column name → cell text, and the row's rectangle on the screen.
fn table_row(table: &Value, channel: &str) -> Option<(BTreeMap<String, String>, [i64; 4])> {
    let columns: Vec<String> = table["columns"]
        .as_array()?
        .iter()
        .map(|c| c.as_str().unwrap_or("").to_string())
        .collect();
    let row = table["rows"]
        .as_array()?
        .iter()
        .find(|r| r["cells"][0] == channel)?;
    let cells = columns
        .iter()
        .zip(row["cells"].as_array()?)
        .map(|(c, v)| (c.clone(), v.as_str().unwrap_or("").trim().to_string()))
        .collect();
    let rect = ["x", "y", "width", "height"].map(|k| row[k].as_i64().unwrap_or(0));
    Some((cells, rect))
}

/// Numbers equal as f64 (Java writes 0.0 where Python writes 0), everything else structurally.
fn json_eq(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| json_eq(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| json_eq(v, w)))
        }
        _ => a == b,
    }
}

/// `msg` with its per-round fields (utime, seq) set to 0, as `--describe` prints them.
fn without_clock(msg: &Value) -> Value {
    let mut m = msg.clone();
    if let Some(o) = m.as_object_mut() {
        for k in ["utime", "seq"] {
            if o.contains_key(k) {
                o.insert(k.into(), Value::from(0));
            }
        }
    }
    m
}

/// Every published channel shows our type, counted and decoded to what was sent, and the
/// unknown type shows undecodable. Err says what is not there yet.
fn check_decoded(snap: &Value, expected: &serde_json::Map<String, Value>) -> Result<(), String> {
    let table = channel_table(snap)?;
    let channels = snap["channels"].as_array().ok_or_else(|| {
        format!(
            "the probe could not read lcm-spy's channels: {}",
            snap["channels"]
        )
    })?;
    let mut problems = Vec::new();
    for (channel, want) in expected {
        let class = want["type"].as_str().unwrap_or("");
        let simple = class.rsplit('.').next().unwrap_or(class);
        let Some((cells, _)) = table_row(table, channel) else {
            problems.push(format!("{channel}: no row in lcm-spy's table"));
            continue;
        };
        if cells["Type"] != simple {
            problems.push(format!(
                "{channel}: Type column is {:?}, not {simple:?}",
                cells["Type"]
            ));
        }
        let n: u64 = cells["Num Msgs"].parse().unwrap_or(0);
        if n < 3 {
            problems.push(format!("{channel}: {n} messages counted"));
        }
        if cells["Undecodable"] != "0" {
            problems.push(format!(
                "{channel}: {} undecodable messages",
                cells["Undecodable"]
            ));
        }
        let Some(cd) = channels.iter().find(|c| c["name"] == channel.as_str()) else {
            problems.push(format!("{channel}: not among lcm-spy's channels"));
            continue;
        };
        if cd["class"] != class {
            problems.push(format!(
                "{channel}: lcm-spy picked class {}, not {class}",
                cd["class"]
            ));
        }
        if cd["nerrors"] != 0 {
            problems.push(format!("{channel}: {} decoding errors", cd["nerrors"]));
        }
        let got = without_clock(&cd["last"]);
        if !json_eq(&got, &want["message"]) {
            problems.push(format!(
                "{channel}: lcm-spy decoded\n    {got}\n  but the peer sent\n    {}",
                want["message"]
            ));
        }
    }
    match table_row(table, UNKNOWN_CHANNEL) {
        None => problems.push(format!("{UNKNOWN_CHANNEL}: no row in lcm-spy's table")),
        Some((cells, _)) => {
            if cells["Type"] != "?? 0123456789abcdef" {
                problems.push(format!(
                    "{UNKNOWN_CHANNEL}: Type column is {:?}",
                    cells["Type"]
                ));
            }
            if cells["Num Msgs"] == "0" || cells["Undecodable"] != cells["Num Msgs"] {
                problems.push(format!(
                    "{UNKNOWN_CHANNEL}: {} messages, {} undecodable",
                    cells["Num Msgs"], cells["Undecodable"]
                ));
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("\n  "))
    }
}

/// X windows with exactly this name, visible on `display`.
fn x_windows(display: &str, name: &str) -> Vec<String> {
    run_bounded(
        Command::new("xdotool")
            .args(["search", "--onlyvisible", "--name", &format!("^{name}$")])
            .env("DISPLAY", display),
        Duration::from_secs(10),
    )
    .map(|o| {
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .map(String::from)
            .collect()
    })
    .unwrap_or_default()
}

fn xdotool(display: &str, args: &[&str]) {
    run_ok_within(
        Command::new("xdotool").args(args).env("DISPLAY", display),
        Duration::from_secs(10),
    );
}

/// Sanity of the screenshot, measured with ImageMagick: its size, and in the table and in the
/// viewer a mostly light background with dark text on it (a blank or black capture fails).
fn check_screenshot(path: &Path) {
    let measure = |args: &[&str]| -> String {
        let out = run_ok_within(
            Command::new("convert").arg(path).args(args).arg("info:"),
            Duration::from_secs(60),
        );
        out.stdout.trim().to_string()
    };
    assert_eq!(
        measure(&["-format", "%w %h"]),
        format!("{SCREEN_W} {SCREEN_H}"),
        "screenshot size"
    );
    for (what, x, w) in [
        ("lcm-spy's table", 0, 800),
        ("the viewer", VIEWER_X, VIEWER_W),
    ] {
        let crop = format!("{w}x{SCREEN_H}+{x}+0");
        let grey = ["-crop", &crop, "+repage", "-colorspace", "Gray"];
        let mean: f64 = measure(&[&grey[..], &["-format", "%[fx:mean]"]].concat())
            .parse()
            .unwrap_or(0.0);
        let dark: f64 = measure(
            &[
                &grey[..],
                &["-threshold", "35%", "-negate", "-format", "%[fx:mean]"],
            ]
            .concat(),
        )
        .parse()
        .unwrap_or(0.0);
        assert!(
            mean > 0.5 && dark > 0.003,
            "the screenshot {} looks empty where {what} should be \
             (mean grey {mean:.3}, dark fraction {dark:.4})",
            path.display()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The tests.

#[test]
fn lcm_spy_decodes_our_messages() {
    check_prerequisites();
    let root = workspace_root();
    let dir = TestDir::new();
    let tmp = dir.path().to_path_buf();
    eprintln!("lcm_spy: files in {}", tmp.display());

    // The Java types, built now so that lcm-spy's start below is quick (the launcher would
    // build them too).
    run_ok_within(
        &mut Command::new(root.join("scripts/build-java-types")),
        Duration::from_secs(300),
    );
    let lcm_files = std::fs::read_dir(root.join("lcmtypes/lcm"))
        .expect("lcmtypes/lcm")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "lcm"))
        })
        .count();

    // Python classes for the peer, and what it will send.
    let py_types = tmp.join("py-types");
    std::fs::create_dir_all(&py_types).unwrap();
    // PyPI's lcm-gen: its Python matches PyPI's binding (see tests/src/lib.rs).
    let mut gen = Command::new(pypi_lcm_gen().unwrap_or_else(|e| panic!("{e}")));
    gen.args(["-p", "--ppath"]).arg(&py_types);
    for e in std::fs::read_dir(root.join("lcmtypes/lcm")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "lcm") {
            gen.arg(p);
        }
    }
    run_ok_within(&mut gen, Duration::from_secs(60));
    let publisher = root.join("tests/peers/publish_samples.py");
    let described = run_ok_within(
        Command::new(python())
            .arg(&publisher)
            .arg("--describe")
            .arg("--types-dir")
            .arg(&py_types),
        Duration::from_secs(60),
    );
    let expected: serde_json::Map<String, Value> =
        serde_json::from_str(&described.stdout).expect("--describe prints JSON");
    assert!(
        expected.len() >= 6,
        "the peer publishes {} channels",
        expected.len()
    );

    let probe_jar = build_probe(&tmp);
    let probe_out = tmp.join("spyprobe.json");
    assert!(
        !tmp.to_string_lossy().contains(char::is_whitespace),
        "JAVA_OPTS cannot carry a path with spaces: {}",
        tmp.display()
    );

    // Drop order is the reverse: publisher, lcm-spy, Xvfb, then the namespace.
    let ns = Netns::new("spy").unwrap_or_else(|e| panic!("{e}"));
    let x = Xvfb::start(&tmp);
    eprintln!("lcm_spy: Xvfb on {}, namespace {}", x.display, ns.name());

    let spy_out = tmp.join("lcm-spy.stdout");
    let spy_err = tmp.join("lcm-spy.stderr");
    let mut spy = KillOnDrop(
        ns.command(root.join("scripts/lcm-spy"))
            .args(["--lcm-url", TEST_LCM_URL])
            .env("DISPLAY", &x.display)
            .env(
                "JAVA_OPTS",
                format!("-javaagent:{}={}", probe_jar.display(), probe_out.display()),
            )
            .current_dir(&tmp)
            .stdin(Stdio::null())
            .stdout(File::create(&spy_out).unwrap())
            .stderr(File::create(&spy_err).unwrap())
            .spawn()
            .expect("start scripts/lcm-spy"),
    );
    let spy_logs = || {
        format!(
            "--- lcm-spy stdout\n{}\n--- lcm-spy stderr\n{}\n--- probe\n{}",
            read_text(&spy_out),
            read_text(&spy_err),
            read_text(&probe_out)
        )
    };

    // lcm-spy is up: its window is on the screen with the channel table in it.
    wait_for(
        "lcm-spy's window",
        Duration::from_secs(120),
        || {
            if let Ok(Some(status)) = spy.0.try_wait() {
                panic!("scripts/lcm-spy exited ({status})\n{}", spy_logs());
            }
            let snap = probe_snapshot(&probe_out)?;
            if !windows(&snap).iter().any(|w| w.0 == "LCM Spy") {
                return Err("no window titled LCM Spy".into());
            }
            channel_table(&snap).map(|_| ())
        },
        spy_logs,
    );
    // The process is lcm-spy itself (the launcher execs java), with our URL.
    let cmdline = std::fs::read(format!("/proc/{}/cmdline", spy.0.id())).unwrap_or_default();
    let args: Vec<String> = cmdline
        .split(|&b| b == 0)
        .map(|a| String::from_utf8_lossy(a).into_owned())
        .collect();
    assert!(
        args.windows(3)
            .any(|w| w[0] == "lcm.spy.Spy" && w[1] == "--lcm-url" && w[2] == TEST_LCM_URL),
        "lcm-spy runs as {args:?}"
    );
    assert!(
        !x_windows(&x.display, "LCM Spy").is_empty(),
        "xdotool finds no visible window named LCM Spy on {}",
        x.display
    );

    // What lcm-spy printed about the types it found on its class path.
    let found = wait_for(
        "lcm-spy's 'Found N LCM types'",
        Duration::from_secs(30),
        || {
            read_text(&spy_out)
                .lines()
                .find_map(|l| {
                    l.strip_prefix("Found ")?
                        .strip_suffix(" LCM types")?
                        .parse::<usize>()
                        .ok()
                })
                .ok_or_else(|| "not printed yet".to_string())
        },
        spy_logs,
    );
    assert!(
        found >= lcm_files,
        "lcm-spy found {found} LCM types on its class path, fewer than the {lcm_files} .lcm files\n{}",
        spy_logs()
    );

    // The peer publishes in the namespace; lcm-spy must decode every channel.
    let pub_out = tmp.join("publisher.log");
    let _publisher = KillOnDrop(
        ns.command(python())
            .arg(&publisher)
            .args([
                "--lcm-url",
                TEST_LCM_URL,
                "--period",
                "0.1",
                "--duration",
                "120",
                "--unknown",
            ])
            .arg("--types-dir")
            .arg(&py_types)
            .stdin(Stdio::null())
            .stdout(File::create(&pub_out).unwrap())
            .stderr(Stdio::from(
                File::options().append(true).open(&pub_out).unwrap(),
            ))
            .spawn()
            .expect("start the publisher"),
    );
    let logs_all = || format!("{}\n--- publisher\n{}", spy_logs(), read_text(&pub_out));
    let snap = wait_for(
        "lcm-spy to decode every channel",
        Duration::from_secs(60),
        || {
            let snap = probe_snapshot(&probe_out)?;
            check_decoded(&snap, &expected).map(|_| snap)
        },
        logs_all,
    );
    let out = read_text(&spy_out);
    for bad in [
        "Bad LCM Type",
        "ClassDiscoverer ERR",
        "Spy.messageReceived ex",
        "WARNING: Class changed",
    ] {
        assert!(
            !out.contains(bad),
            "lcm-spy printed {bad:?}\n{}",
            logs_all()
        );
    }
    eprintln!("lcm_spy: lcm-spy shows:");
    let table = channel_table(&snap).unwrap();
    for row in table["rows"].as_array().unwrap() {
        eprintln!("  {}", row["cells"]);
    }

    // Open the viewer of one channel the way a person does (double-click on its row), and put
    // it beside the table for the screenshot.
    let viewer_open = |snap: &Value| windows(snap).iter().any(|w| w.0 == VIEWED_CHANNEL);
    for attempt in 0..3 {
        let snap = probe_snapshot(&probe_out).unwrap_or(Value::Null);
        if viewer_open(&snap) {
            break;
        }
        let (_, [rx, ry, _, rh]) = table_row(channel_table(&snap).unwrap(), VIEWED_CHANNEL)
            .expect("the viewed channel's row");
        let (cx, cy) = ((rx + 60).to_string(), (ry + rh / 2).to_string());
        xdotool(&x.display, &["mousemove", "--sync", &cx, &cy]);
        xdotool(
            &x.display,
            &["click", "--repeat", "2", "--delay", "80", "1"],
        );
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline
            && !viewer_open(&probe_snapshot(&probe_out).unwrap_or(Value::Null))
        {
            thread::sleep(Duration::from_millis(100));
        }
        eprintln!(
            "lcm_spy: double-clicked {VIEWED_CHANNEL} (attempt {})",
            attempt + 1
        );
    }
    let viewer = wait_for(
        "the viewer window of ROBOT_STATE on the display",
        Duration::from_secs(10),
        || {
            x_windows(&x.display, VIEWED_CHANNEL)
                .into_iter()
                .next()
                .ok_or_else(|| "xdotool finds no such window".to_string())
        },
        logs_all,
    );
    xdotool(
        &x.display,
        &[
            "windowmove",
            &viewer,
            &VIEWER_X.to_string(),
            "0",
            "windowsize",
            &viewer,
            &VIEWER_W.to_string(),
            &SCREEN_H.to_string(),
        ],
    );
    wait_for(
        "the viewer to move beside the table",
        Duration::from_secs(10),
        || {
            let snap = probe_snapshot(&probe_out)?;
            windows(&snap)
                .iter()
                .find(|w| w.0 == VIEWED_CHANNEL && w.1 == VIEWER_X)
                .map(|_| ())
                .ok_or_else(|| format!("windows: {:?}", windows(&snap)))
        },
        logs_all,
    );
    // A few repaints (messages arrive at 10 Hz).
    thread::sleep(Duration::from_millis(1500));

    let shot = tmp.join("lcm-spy.png");
    run_ok_within(
        Command::new("import")
            .args(["-display", &x.display, "-window", "root"])
            .arg(&shot),
        Duration::from_secs(30),
    );
    check_screenshot(&shot);
    eprintln!("lcm_spy: screenshot {}", shot.display());
    if std::env::var_os("UPDATE_DOCS_IMAGES").is_some_and(|v| v == "1") {
        let docs = root.join("docs/img/lcm-spy.png");
        std::fs::create_dir_all(docs.parent().unwrap()).unwrap();
        std::fs::copy(&shot, &docs).expect("copy the screenshot to docs/img");
        eprintln!("lcm_spy: updated {}", docs.display());
    }

    // lcm-spy still runs (no crash while viewing).
    assert!(
        matches!(spy.0.try_wait(), Ok(None)),
        "lcm-spy exited\n{}",
        logs_all()
    );
}

#[test]
fn lcm_spy_launcher_options() {
    let script = workspace_root().join("scripts/lcm-spy");
    let help = run_ok_within(Command::new(&script).arg("--help"), Duration::from_secs(30));
    let text = help.stdout;
    assert!(
        text.contains("--lcm-url"),
        "--help does not mention --lcm-url:\n{text}"
    );

    // The java command: our jar first, lcm.jar, jchart2d.jar; the URL from LCM_DEFAULT_URL
    // unless --lcm-url gives one.
    let print = |args: &[&str]| {
        let out = run_ok_within(
            Command::new(&script)
                .arg("--print-command")
                .args(args)
                .env("LCM_DEFAULT_URL", "udpm://239.255.76.67:7668")
                .env_remove("DISPLAY")
                .env_remove("CLASSPATH")
                .current_dir("/"),
            Duration::from_secs(300),
        );
        out.stdout.trim().to_string()
    };
    let cmd = print(&[]);
    let jar = workspace_root().join("build/java/lcmtypes.jar");
    let cp = format!(
        "-cp {}:/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar ",
        jar.display()
    );
    assert!(cmd.contains(&cp), "class path: {cmd}");
    assert!(
        cmd.ends_with("lcm.spy.Spy --lcm-url udpm://239.255.76.67:7668"),
        "LCM_DEFAULT_URL not passed on: {cmd}"
    );
    for args in [
        &["--lcm-url", "memq://"][..],
        &["-l", "memq://"],
        &["--lcm-url=memq://"],
    ] {
        let cmd = print(args);
        assert!(
            cmd.ends_with("lcm.spy.Spy --lcm-url memq://"),
            "{args:?}: {cmd}"
        );
    }

    let out = run_bounded(
        Command::new(&script)
            .args(["--lcm-url", TEST_LCM_URL])
            .env_remove("DISPLAY"),
        Duration::from_secs(30),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "lcm-spy without a display exited {}",
        out.status
    );
    assert!(
        err.contains("DISPLAY") && err.contains("xvfb-run"),
        "lcm-spy without a display should say so and suggest xvfb-run; it said:\n{err}"
    );
}

#[test]
fn build_java_types_is_idempotent() {
    let root = workspace_root();
    let script = root.join("scripts/build-java-types");
    // From another directory: paths are the repository's, not the caller's.
    run_ok_within(
        Command::new(&script).current_dir("/"),
        Duration::from_secs(300),
    );
    let jar = root.join("build/java/lcmtypes.jar");
    let before = std::fs::metadata(&jar)
        .expect("lcmtypes.jar")
        .modified()
        .unwrap();
    let again = run_ok_within(
        Command::new(&script).current_dir("/"),
        Duration::from_secs(60),
    );
    let after = std::fs::metadata(&jar).unwrap().modified().unwrap();
    assert_eq!(before, after, "a second build-java-types rewrote the jar");
    assert!(
        again.stderr.contains("up to date"),
        "a second build-java-types should report up to date: {}",
        again.stderr
    );
    let list = run_ok_within(
        Command::new("jar").arg("tf").arg(&jar),
        Duration::from_secs(60),
    );
    let list = list.stdout;
    for e in std::fs::read_dir(root.join("lcmtypes/lcm")).unwrap() {
        let p = e.unwrap().path();
        if p.extension() != Some(std::ffi::OsStr::new("lcm")) {
            continue;
        }
        // `struct NAME` in the package `grasp` → grasp/NAME.class.
        let text = std::fs::read_to_string(&p).unwrap();
        for line in text.lines() {
            if let Some(rest) = line.trim_start().strip_prefix("struct ") {
                let name = rest
                    .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .next()
                    .unwrap();
                let class = format!("grasp/{name}.class");
                assert!(
                    list.contains(&class),
                    "lcmtypes.jar lacks {class} ({}):\n{list}",
                    p.display()
                );
            }
        }
    }
}

#[test]
fn decoded_messages_compare_numerically() {
    use serde_json::json;
    let sent = json!({"utime": 0, "v": [0, 2.5], "s": "hrp2", "p": {"q": [1, 0]}});
    let decoded = json!({"utime": 1797185766065310_i64, "v": [0.0, 2.5], "s": "hrp2", "p": {"q": [1.0, 0.0]}});
    assert!(json_eq(&without_clock(&decoded), &sent));
    assert!(
        !json_eq(&decoded, &sent),
        "utime differs before without_clock"
    );
    let wrong = json!({"utime": 0, "v": [0.0, 2.4], "s": "hrp2", "p": {"q": [1.0, 0.0]}});
    assert!(!json_eq(&wrong, &sent));
    let missing = json!({"utime": 0, "v": [0.0, 2.5], "s": "hrp2"});
    assert!(!json_eq(&missing, &sent));
    let longer = json!({"utime": 0, "v": [0.0, 2.5, 0.0], "s": "hrp2", "p": {"q": [1.0, 0.0]}});
    assert!(!json_eq(&longer, &sent));
}
