#!/usr/bin/env python3
"""Publishes sample messages of the grasp message contract on the system's channels.

An independent LCM peer (the PyPI `lcm` binding, classes from `lcm-gen -p` of
lcmtypes/lcm/*.lcm) for tests and for trying out tools such as scripts/lcm-spy:

    python3 tests/peers/publish_samples.py --lcm-url 'udpm://239.255.76.67:7667?ttl=0'

Every --period seconds it publishes one message on each channel below, for --duration
seconds (or --count rounds), then exits. Field values are fixed (only utime and seq
change), so that a test can check what a receiver decoded: `--describe` prints every
channel's type and message (utime and seq 0) as JSON and exits.

The messages with an `auth` field (MOCAP_SCENE, ROBOT_STATE, TASK_REQUEST, PLAN,
EXECUTOR_STATUS, TASK_STATUS) go out
unsigned (empty sender, counter 0, utime 0, a zero tag: what --describe prints), unless
--key-file names the stack's key (`lcmtool keygen`): then each is signed afresh with it
(tests/peers/lcm_auth.py, as sender --sender), and only `auth` changes from round to round.

Channels and types (docs/lcm-spy.md):
    MOCAP_SCENE      grasp.mocap_scene_t   (nests body_t, pose_t)
    ROBOT_STATE      grasp.robot_state_t   (nests pose_t)
    TASK_REQUEST     grasp.task_request_t  (nests pose_t)
    PLAN             grasp.plan_t          (nests plan_step_t, joint_trajectory_t)
    PLANNER_STATUS   grasp.planner_status_t
    EXECUTOR_STATUS  grasp.executor_status_t
    TASK_STATUS      grasp.task_status_t       (nests task_state_t)
and, with --unknown, SPY_UNKNOWN_TYPE: 8 bytes of a fingerprint no type has, then junk, which a
receiver must not decode.

Needs: `pip install lcm` (the binding, and the lcm-gen used to write the Python classes unless
--types-dir names a directory that already holds the output of `lcm-gen -p`: a `grasp`
package).
"""

import argparse
import atexit
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lcm_auth  # noqa: E402  (beside this file)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))



def is_signed(msg):
    """Whether the message carries `auth` (signed with --key-file, else unsigned)."""
    return hasattr(msg, "auth")


UNKNOWN_CHANNEL = "SPY_UNKNOWN_TYPE"
UNKNOWN_PAYLOAD = struct.pack(">Q", 0x0123456789ABCDEF) + b"not a grasp message"

JOINTS = ["RARM_JOINT0", "RARM_JOINT1", "RARM_JOINT2", "RARM_JOINT3", "RARM_JOINT4",
          "RARM_JOINT5", "RARM_JOINT6"]


def find_lcm_gen():
    """PyPI's lcm-gen (beside this Python), whose output matches PyPI's binding; else any."""
    gen = os.environ.get("LCM_GEN")
    if gen:
        return gen
    return (shutil.which("lcm-gen", path=os.path.join(sys.prefix, "bin"))
            or shutil.which("lcm-gen") or shutil.which("/usr/bin/lcm-gen"))


def load_types(types_dir):
    """Imports the `grasp` package from types_dir, generating it first when types_dir is None."""
    if types_dir is None:
        gen = find_lcm_gen()
        if gen is None:
            sys.exit("publish_samples: lcm-gen not found: apt-get install liblcm-bin "
                     "(or pip install lcm), or pass --types-dir")
        types_dir = tempfile.mkdtemp(prefix="grasp-py-types-")
        atexit.register(shutil.rmtree, types_dir, True)
        lcm_dir = os.path.join(ROOT, "lcmtypes", "lcm")
        files = sorted(os.path.join(lcm_dir, f) for f in os.listdir(lcm_dir) if f.endswith(".lcm"))
        subprocess.run([gen, "-p", "--ppath", types_dir] + files, check=True)
    sys.path.insert(0, types_dir)
    import grasp  # noqa: E402  (generated)
    return grasp


def pose(grasp, p, q=(1.0, 0.0, 0.0, 0.0)):
    m = grasp.pose_t()
    m.position = list(p)
    m.orientation = list(q)
    return m


def body(grasp, name, kind, p, model):
    b = grasp.body_t()
    b.name = name
    b.kind = kind
    b.pose = pose(grasp, p)
    b.model = model
    return b


def samples(grasp, utime, seq):
    """The messages of one round, as (channel, message) pairs."""
    B = grasp.body_t
    scene = grasp.mocap_scene_t()
    scene.utime = utime
    scene.seq = seq
    scene.bodies = [
        body(grasp, "hrp2_base", B.KIND_ROBOT_BASE, (0.0, 0.0, 0.0), "hrp2"),
        body(grasp, "object1", B.KIND_TARGET_OBJECT, (0.45, -0.20, 0.78), "object_t"),
        body(grasp, "obstacle3", B.KIND_OBSTACLE, (0.55, 0.05, 0.80), "box_obstacle"),
        body(grasp, "table", B.KIND_TABLE, (0.60, 0.0, 0.70), "table"),
        body(grasp, "trash_can", B.KIND_CONTAINER, (0.30, -0.60, 0.0), "trash_can"),
    ]
    scene.num_bodies = len(scene.bodies)

    state = grasp.robot_state_t()
    state.utime = utime
    state.robot = "hrp2"
    state.base_pose = pose(grasp, (0.0, 0.0, 0.0))
    state.joint_names = list(JOINTS)
    state.num_joints = len(JOINTS)
    state.positions = [0.0, -0.17, 0.0, -0.52, 0.0, 0.0, 0.0]
    state.velocities = [0.0] * len(JOINTS)
    state.hand_names = ["right_hand", "left_hand"]
    state.held_objects = ["", ""]
    state.num_hands = 2
    state.plan_id = 7
    state.task_id = 42
    state.step_index = 1
    state.mode = grasp.robot_state_t.MODE_EXECUTING

    task = grasp.task_request_t()
    task.utime = utime
    task.task_id = 42
    task.task = grasp.task_request_t.TASK_PICK_AND_DROP
    task.object = "object1"
    task.container = "trash_can"
    task.place_pose = pose(grasp, (0.0, 0.0, 0.0))
    task.hand = "right_hand"
    task.to_hand = ""

    traj = grasp.joint_trajectory_t()
    traj.joint_names = JOINTS[:3]
    traj.num_joints = 3
    traj.times = [0.0, 0.5, 1.0]
    traj.num_points = 3
    traj.positions = [[0.0, 0.0, 0.0], [0.1, -0.2, 0.05], [0.2, -0.4, 0.1]]
    steps = []
    for kind, label, hand, obj in [
        (grasp.plan_step_t.STEP_TRAJECTORY, "approach", "", ""),
        (grasp.plan_step_t.STEP_CLOSE_HAND, "grasp", "right_hand", "object1"),
        (grasp.plan_step_t.STEP_ATTACH, "attach", "right_hand", "object1"),
    ]:
        s = grasp.plan_step_t()
        s.step = kind
        s.label = label
        s.trajectory = traj if kind == grasp.plan_step_t.STEP_TRAJECTORY else grasp.joint_trajectory_t()
        s.hand = hand
        s.object = obj
        steps.append(s)
    plan = grasp.plan_t()
    plan.utime = utime
    plan.plan_id = 7
    plan.task_id = 42
    plan.steps = steps
    plan.num_steps = len(steps)

    ps = grasp.planner_status_t()
    ps.utime = utime
    ps.state = grasp.planner_status_t.STATE_PLANNING
    ps.task_id = 42
    ps.plan_id = 7
    ps.queue_length = 0
    ps.progress = 0.5
    ps.tasks_received = 1
    ps.plans_published = 1
    ps.tasks_failed = 0
    ps.bad_messages = 0
    ps.last_rank_ms = 12.5
    ps.last_plan_ms = 340.25
    ps.grasps_tested = 3
    ps.reason = ""

    es = grasp.executor_status_t()
    es.utime = utime
    es.state = grasp.executor_status_t.STATE_EXECUTING
    es.plan_id = 7
    es.task_id = 42
    es.step_index = 1
    es.num_steps = 3
    es.plans_accepted = 1
    es.plans_rejected = 0
    es.plans_completed = 0
    es.bad_messages = 0
    es.control_period_us = 5000.0
    es.jitter_p99_us = 85.5
    es.reason = ""

    ts = grasp.task_status_t()
    ts.utime = utime
    ts.generation = 1765649990000000
    entry = grasp.task_state_t()
    entry.requester = "lcmtool"
    entry.task_id = 42
    entry.state = grasp.task_state_t.STATE_EXECUTING
    entry.plan_id = 7
    entry.received_utime = 1765650000000000
    entry.changed_utime = 1765650000060000
    entry.reason = ""
    ts.tasks = [entry]
    ts.num_tasks = 1

    out = [
        ("MOCAP_SCENE", scene),
        ("ROBOT_STATE", state),
        ("TASK_REQUEST", task),
        ("PLAN", plan),
        ("PLANNER_STATUS", ps),
        ("EXECUTOR_STATUS", es),
        ("TASK_STATUS", ts),
    ]
    # lcm-gen -p leaves the tag b"", which encodes 32 bytes short: make it an unsigned auth.
    for channel, msg in out:
        if is_signed(msg):
            lcm_auth.unsigned(msg)
    return out


def to_json(v):
    """A message as plain JSON: fields by name (from __slots__), lists, numbers, strings."""
    if isinstance(v, (list, tuple)):
        return [to_json(x) for x in v]
    if isinstance(v, (bytes, bytearray)):
        return list(v)
    if hasattr(v, "__slots__"):
        return {name: to_json(getattr(v, name)) for name in v.__slots__}
    return v


def describe(grasp):
    """Channel -> {"type", "message"} of one round (utime and seq 0), for tests."""
    return {
        channel: {"type": "grasp." + type(msg).__name__, "message": to_json(msg)}
        for channel, msg in samples(grasp, 0, 0)
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", ""),
                    help="LCM URL (default: $LCM_DEFAULT_URL, else LCM's default)")
    ap.add_argument("--types-dir", help="directory holding `lcm-gen -p` output (default: generate)")
    ap.add_argument("--period", type=float, default=0.1, help="seconds between rounds")
    ap.add_argument("--duration", type=float, default=30.0, help="seconds to publish for")
    ap.add_argument("--count", type=int, default=0, help="rounds to publish (0: by --duration)")
    ap.add_argument("--unknown", action="store_true",
                    help=f"also publish undecodable bytes on {UNKNOWN_CHANNEL}")
    ap.add_argument("--describe", action="store_true", help="print channels and types, exit")
    ap.add_argument("--key-file", help="sign the messages with auth with this key (default: "
                    "unsigned; $GRASP_STACK_KEY_FILE is not read)")
    ap.add_argument("--sender", default="publish_samples", help="the sender name when signing")
    args = ap.parse_args()
    key = lcm_auth.read_key(args.key_file) if args.key_file else None

    grasp = load_types(args.types_dir)
    if args.describe:
        json.dump(describe(grasp), sys.stdout, indent=2)
        print()
        return

    try:
        import lcm
    except ImportError:
        sys.exit("publish_samples: the Python LCM binding is missing: pip install lcm")
    lc = lcm.LCM(args.lcm_url) if args.lcm_url else lcm.LCM()

    start = time.monotonic()
    seq = 0
    sys.stdout.write("publish_samples: publishing on %s\n" % (args.lcm_url or "LCM's default URL"))
    sys.stdout.flush()
    while True:
        if args.count and seq >= args.count:
            break
        if not args.count and time.monotonic() - start >= args.duration:
            break
        utime = int(time.time() * 1e6)
        for channel, msg in samples(grasp, utime, seq):
            if key is not None and is_signed(msg):
                lc.publish(channel, lcm_auth.sign(msg, channel, key, args.sender))
            else:
                lc.publish(channel, msg.encode())
        if args.unknown:
            lc.publish(UNKNOWN_CHANNEL, UNKNOWN_PAYLOAD)
        seq += 1
        # A steady rate: sleep until the next round is due.
        time.sleep(max(0.0, start + seq * args.period - time.monotonic()))
    sys.stdout.write("publish_samples: published %d rounds\n" % seq)


if __name__ == "__main__":
    main()
