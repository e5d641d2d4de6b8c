"""Shared helpers of the peers/<row>/run runners (scripts/peer-benchmarks runs them).

A runner builds our side (the `peers` crate's binaries, release profile), runs it once (it
writes the row's inputs and times our implementation), runs the peer on the same inputs in
another process, and prints one JSON object per row on stdout:
  {"row": ..., "ours": ..., "peer": ..., "ours_ns": [...], "peer_ns": [...], "note": ...}
(ns per operation, one figure per repetition). Progress goes to stderr.
"""
import hashlib
import json
import os
import site
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV_PY = os.path.join(ROOT, "build", "venv", "bin", "python")
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
BUILD = os.path.join(TARGET, "peers")


def use_venv():
    """Re-executes the runner under the project's venv (build/venv) when it exists."""
    if os.path.exists(VENV_PY) and os.path.realpath(sys.prefix) != os.path.realpath(os.path.join(ROOT, "build", "venv")):
        os.execv(VENV_PY, [VENV_PY] + sys.argv)


def say(*a):
    print(os.path.basename(os.path.dirname(sys.argv[0])) + ":", *a, file=sys.stderr, flush=True)


def reps():
    """Repetitions: --reps N, else $PEER_REPS, else 7."""
    if "--reps" in sys.argv:
        return int(sys.argv[sys.argv.index("--reps") + 1])
    return int(os.environ.get("PEER_REPS", "7"))


def workdir():
    """A temporary directory for the row's inputs, removed when the runner exits (kept with
    PEER_KEEP=1)."""
    d = tempfile.mkdtemp(prefix="peer-bench-")
    if os.environ.get("PEER_KEEP") != "1":
        import atexit
        import shutil
        atexit.register(shutil.rmtree, d, True)
    return d


def cargo_build():
    if os.environ.get("PEERS_BUILT") == "1":
        return
    say("building our side (cargo build --release -p peers)")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "peers"], cwd=ROOT, check=True,
                   stdout=sys.stderr)


def run_ours(binary, inputs, n, env=None):
    """Runs target/release/<binary> --inputs INPUTS --reps N; returns its (last) JSON result."""
    return run_ours_all(binary, inputs, n, env)[-1]


def run_ours_all(binary, inputs, n, env=None):
    """Like run_ours, all result lines."""
    cargo_build()
    exe = os.path.join(TARGET, "release", binary)
    say(f"our side: {binary}")
    e = dict(os.environ)
    e.update(env or {})
    out = subprocess.run([exe, "--inputs", inputs, "--reps", str(n)], check=True,
                         stdout=subprocess.PIPE, env=e).stdout
    return [json.loads(line) for line in out.decode().strip().splitlines()]


def cmeel_prefix():
    for s in site.getsitepackages():
        p = os.path.join(s, "cmeel.prefix")
        if os.path.isdir(p):
            return p
    raise SystemExit("cmeel.prefix not found: pip install pin coal into build/venv (scripts/install-deps)")


def site_packages():
    return site.getsitepackages()[0]


def compile_native(src, name, flags):
    """Compiles `src` (C or C++) with `flags` into target/peers/<name>, cached on the hash of
    the source and the flags; returns the binary's path."""
    os.makedirs(BUILD, exist_ok=True)
    cc = "g++" if src.endswith(".cpp") else "gcc"
    # No -march=native: Eigen's alignment must match the prebuilt Pinocchio and Coal libraries.
    opts = ["-O3", "-DNDEBUG"] + ([] if cc == "gcc" else ["-std=c++17"])
    key = hashlib.sha256(open(src, "rb").read() + " ".join([cc] + opts + flags).encode()).hexdigest()[:16]
    exe = os.path.join(BUILD, f"{name}-{key}")
    if not os.path.exists(exe):
        say(f"compiling {os.path.relpath(src, ROOT)} ({cc} -O3; a C++ Pinocchio build takes one to two minutes)")
        subprocess.run([cc] + opts + [src, "-o", exe + ".tmp"] + flags, check=True)
        os.replace(exe + ".tmp", exe)
    return exe


def pinocchio_flags(extra_libs=()):
    p = cmeel_prefix()
    return ["-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
            "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", f"-I{p}/include", "-I/usr/include/eigen3",
            f"-L{p}/lib", *extra_libs, "-lpinocchio_default", "-lpinocchio_parsers",
            f"-Wl,-rpath,{p}/lib"]


def emit(row, ours, peer, note="", **extra):
    line = {"row": row, "ours": ours["ours"], "peer": peer["peer"], "ours_ns": ours["ours_ns"],
            "peer_ns": peer["peer_ns"], "note": note}
    line.update(extra)
    print(json.dumps(line), flush=True)


def load_pin_mimic():
    """The mimic-joint helpers of robots/tests/peers/pinocchio_fk.py (read-only reuse)."""
    sys.path.insert(0, os.path.join(ROOT, "robots", "tests", "peers"))
    import pinocchio_fk  # noqa: E402
    return pinocchio_fk.mimic_table, pinocchio_fk.full_values


def pin_configs(model, urdf, configs):
    """Our configurations (JSON objects by actuated joint name) as Pinocchio q vectors, mimic
    joints computed from the URDF's own <mimic> tags."""
    import pinocchio as pin
    mimic_table, full_values = load_pin_mimic()
    mimics = mimic_table(urdf)
    if any(model.joints[i].nq != 1 for i in range(1, model.njoints)):
        raise SystemExit("only 1-DOF joints are supported")
    out = []
    for cfg in configs:
        vals = full_values(cfg, mimics)
        q = pin.neutral(model)
        for i in range(1, model.njoints):
            q[model.joints[i].idx_q] = vals.get(model.names[i], 0.0)
        out.append(q)
    return out
