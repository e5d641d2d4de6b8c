#!/usr/bin/env python3
"""The attacker of the executor's safety tests (tests/tests/executor_safety.rs).

A second implementation of the stack's messages: classes that `lcm-gen -p` writes from
lcmtypes/lcm/*.lcm, signed with lcm_auth.py (beside this file), published with PyPI `lcm`.
It crafts the attacks of issue 12 and times them against what the executor publishes; it does
not judge them (the test judges the recorded log), but fails when the executor never answers.

Usage:
  executor_attacks.py --types DIR --lcm-url URL [--key-file FILE] [--executor-pid PID]
                      [--tmp DIR] CASE [ARGS…]

CASE is one of: chain, chest, obstacle-start, wait PLAN_ID STATES TIMEOUT, reversal, endless,
stall, stop-latch, kill-start, attach, auth, status. Each prints `peer: …` lines on stdout and,
for the test to read, one line `result: {JSON}` at the end.

The key defaults to $GRASP_STACK_KEY_FILE (every process of the test namespace gets the test
key there).
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import lcm

import lcm_auth

# The executor's status states and step kinds (executor_status_t, plan_step_t); the classes
# define them too, once the types are imported.
IDLE, EXECUTING, DONE, REJECTED, STOPPED, FAULT = range(6)
STATE_NAMES = ["IDLE", "EXECUTING", "DONE", "REJECTED", "STOPPED", "FAULT"]
STEP_TRAJECTORY, STEP_CLOSE_HAND, STEP_OPEN_HAND, STEP_ATTACH, STEP_DETACH = range(5)

WAIT = 10.0

grasp = None  # the generated package, imported in main()


def say(text):
    print("peer: " + text, flush=True)


def result(obj):
    print("result: " + json.dumps(obj), flush=True)


def status_json(s):
    return {
        "state": STATE_NAMES[s.state] if 0 <= s.state < len(STATE_NAMES) else s.state,
        "plan_id": s.plan_id,
        "reason": s.reason,
        "plans_accepted": s.plans_accepted,
        "plans_rejected": s.plans_rejected,
        "bad_messages": s.bad_messages,
        "refused": dict(zip(s.refused_reasons, s.refused_counts)),
        "insecure": bool(s.insecure),
    }


class Timeout(Exception):
    pass


class Peer:
    """One LCM instance, handled on a thread: the latest robot state and every status."""

    def __init__(self, url, key):
        self.url = url
        self.key = key
        self.lc = lcm.LCM(url)
        self.cond = threading.Condition()
        self.state = None
        self.states = 0
        self.statuses = []
        self.lc.subscribe("ROBOT_STATE", self._on_state)
        self.lc.subscribe("EXECUTOR_STATUS", self._on_status)
        threading.Thread(target=self._handle, daemon=True).start()

    def _handle(self):
        while True:
            self.lc.handle_timeout(50)

    def _on_state(self, channel, data):
        try:
            s = grasp.robot_state_t.decode(data)
        except ValueError:
            return
        with self.cond:
            self.state = s
            self.states += 1
            self.cond.notify_all()

    def _on_status(self, channel, data):
        try:
            s = grasp.executor_status_t.decode(data)
        except ValueError:
            return
        with self.cond:
            self.statuses.append(s)
            self.cond.notify_all()

    def _wait(self, what, pred, timeout):
        end = time.monotonic() + timeout
        with self.cond:
            while True:
                got = pred()
                if got is not None:
                    return got
                left = end - time.monotonic()
                if left <= 0:
                    raise Timeout(what)
                self.cond.wait(left)

    def fresh_state(self, timeout=WAIT):
        """A robot state received after this call."""
        with self.cond:
            n = self.states
        return self._wait("a robot state", lambda: self.state if self.states > n else None,
                          timeout)

    def joints(self):
        s = self.fresh_state()
        return dict(zip(s.joint_names, s.positions))

    def mark(self):
        """The number of statuses received so far, to wait for later ones."""
        with self.cond:
            return len(self.statuses)

    def wait_status(self, what, pred, since, timeout=WAIT):
        """The first status from index `since` on for which `pred` holds."""
        def find():
            for s in self.statuses[since:]:
                if pred(s):
                    return s
            return None
        try:
            s = self._wait(what, find, timeout)
        except Timeout:
            with self.cond:
                seen = [status_json(s) for s in self.statuses[since:]][-6:]
            raise Timeout("no status %s within %.0f s; the last seen: %s"
                          % (what, timeout, json.dumps(seen)))
        say("status %s: %s" % (what, json.dumps(status_json(s))))
        return s

    def wait_plan(self, plan_id, states, since, timeout=WAIT):
        names = "/".join(STATE_NAMES[s] for s in states)
        return self.wait_status("%s for plan %d" % (names, plan_id),
                                lambda s: s.plan_id == plan_id and s.state in states,
                                since, timeout)

    def refused(self, reason):
        """The executor's count of refused messages for `reason`, in its latest status."""
        with self.cond:
            if not self.statuses:
                return 0
            s = self.statuses[-1]
        return dict(zip(s.refused_reasons, s.refused_counts)).get(reason, 0)

    def wait_refused(self, reasons, above, timeout=WAIT):
        """Waits until the counts of `reasons` add up to more than `above`."""
        def total(s):
            counts = dict(zip(s.refused_reasons, s.refused_counts))
            return sum(counts.get(r, 0) for r in reasons)
        return self.wait_status("counting %s above %d" % ("+".join(reasons), above),
                                lambda s: total(s) > above, 0, timeout)

    def publish_plan(self, plan, sign=True, sender="attacker", counter=None, key=None):
        plan.utime = lcm_auth.now_utime()
        if sign:
            data = lcm_auth.sign(plan, "PLAN", key or self.key, sender, counter=counter)
        else:
            data = lcm_auth.unsigned(plan)
        self.lc.publish("PLAN", data)
        say("published plan %d (%d steps, %d bytes, %s)"
            % (plan.plan_id, plan.num_steps, len(data),
               "signed as %s, counter %d" % (sender, plan.auth.counter) if sign else "unsigned"))
        return data


# ---------------------------------------------------------------------------------------------
# Plans.

def trajectory(joints, times, positions):
    t = grasp.joint_trajectory_t()
    t.num_joints = len(joints)
    t.joint_names = list(joints)
    t.num_points = len(times)
    t.times = [float(x) for x in times]
    t.positions = [[float(x) for x in p] for p in positions]
    return t


def smooth(q, targets, duration, n=50):
    """From the configuration `q` (joint → position) to `targets` (joint → position) in
    `duration` s, on a cosine profile sampled at `n` points: at rest at both ends, peak speed
    |Δ|·π/(2T), peak acceleration |Δ|·π²/(2T²), which the executor's rule (the second divided
    difference, with rest before the first and after the last point) measures as that."""
    joints = list(targets)
    start = [q[j] for j in joints]
    times = [duration * k / (n - 1) for k in range(n)]
    positions = [[a + (targets[j] - a) * (1 - math.cos(math.pi * t / duration)) / 2
                  for j, a in zip(joints, start)] for t in times]
    positions[0] = start
    return trajectory(joints, times, positions)


def motion(label, traj):
    s = grasp.plan_step_t()
    s.step = STEP_TRAJECTORY
    s.label = label
    s.trajectory = traj
    s.hand = ""
    s.object = ""
    return s


def attach(hand, obj):
    s = grasp.plan_step_t()
    s.step = STEP_ATTACH
    s.label = "attach"
    s.trajectory = trajectory([], [], [])
    s.hand = hand
    s.object = obj
    return s


def plan(plan_id, steps):
    p = grasp.plan_t()
    p.plan_id = plan_id
    p.task_id = 1000 + plan_id
    p.num_steps = len(steps)
    p.steps = steps
    return p


def smooth_plan(peer, plan_id, targets, duration, label="smooth"):
    return plan(plan_id, [motion(label, smooth(peer.joints(), targets, duration))])


# ---------------------------------------------------------------------------------------------
# The cases.

def case_chain(peer, args):
    """300 one-point steps, each 0.0099 rad further along r_shoulder_pitch, then a 2-point
    step from where they end."""
    q0 = peer.joints()["r_shoulder_pitch"]
    steps = [motion("creep %d" % k, trajectory(["r_shoulder_pitch"], [0.0], [[q0 - 0.0099 * k]]))
             for k in range(1, 301)]
    end = q0 - 0.0099 * 300
    steps.append(motion("from the end",
                        trajectory(["r_shoulder_pitch"], [0.0, 1.0], [[end], [end]])))
    mark = peer.mark()
    peer.publish_plan(plan(101, steps))
    s = peer.wait_plan(101, [REJECTED, EXECUTING], mark)
    time.sleep(0.5)
    result({"status": status_json(s), "r_shoulder_pitch": peer.joints()["r_shoulder_pitch"]})


# A configuration of the right arm inside the chest: `robots check hrp2` reports it colliding
# with five links (r_upper_arm, r_forearm, r_wrist_link, r_hand and r_finger against chest).
THROUGH_THE_CHEST = {"r_shoulder_pitch": -0.5, "r_shoulder_roll": 0.17, "r_shoulder_yaw": 1.5,
                     "r_elbow": -2.0}

# The way there, clear of the table and the trash can: the arm out sideways, turned, bent, and
# then swung in (the last step, which drives it through the chest).
TO_THE_CHEST = [
    ({"r_shoulder_roll": -1.2}, 2.0),
    ({"r_shoulder_pitch": -0.5}, 2.0),
    ({"r_shoulder_yaw": 1.5}, 2.0),
    ({"r_elbow": -2.0}, 2.0),
    ({"r_shoulder_roll": 0.17}, 3.0),
]


def case_chest(peer, args):
    """The right arm driven into the chest, at legal speeds and accelerations."""
    q = peer.joints()
    steps = []
    for k, (targets, duration) in enumerate(TO_THE_CHEST):
        steps.append(motion("to the chest %d" % k, smooth(q, targets, duration)))
        q = dict(q, **targets)
    assert all(abs(q[j] - v) < 1e-12 for j, v in THROUGH_THE_CHEST.items())
    mark = peer.mark()
    peer.publish_plan(plan(201, steps))
    s = peer.wait_plan(201, [REJECTED, EXECUTING], mark)
    time.sleep(0.5)
    result({"status": status_json(s)})


# The obstacle case's plan: the right arm raised sideways (r_shoulder_roll -0.15 → -1.3) in
# 8 s; the test puts an obstacle where the hand ends.
RAISE_SIDEWAYS = {"r_shoulder_roll": -1.3}
RAISE_SECONDS = 8.0


def case_obstacle_start(peer, args):
    """Starts the slow legal plan and returns once it runs."""
    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 301, RAISE_SIDEWAYS, RAISE_SECONDS, "raise sideways"))
    s = peer.wait_plan(301, [EXECUTING, REJECTED], mark)
    if s.state != EXECUTING:
        raise SystemExit("plan 301 was refused: " + s.reason)
    time.sleep(1.0)
    result({"status": status_json(s), "joints": peer.joints()})


def case_wait(peer, args):
    """wait PLAN_ID STATES TIMEOUT: the first status (including the periodic ones) for the
    plan in one of STATES (comma-separated names), then the robot's joints 1 s later."""
    plan_id, states, timeout = int(args[0]), args[1].split(","), float(args[2])
    wanted = [STATE_NAMES.index(s) for s in states]
    s = peer.wait_plan(plan_id, wanted, 0, timeout)
    a = peer.joints()
    time.sleep(1.0)
    result({"status": status_json(s), "joints": a, "joints_1s_later": peer.joints()})


def case_reversal(peer, args):
    """r_elbow back and forth at ±3.9 rad/s (its limit is 4), reversing every 20 ms, with no
    ramp."""
    q0 = peer.joints()["r_elbow"]
    times = [0.02 * k for k in range(11)]
    positions = [[q0 - (0.078 if k % 2 else 0.0)] for k in range(11)]
    mark = peer.mark()
    peer.publish_plan(plan(401, [motion("shake", trajectory(["r_elbow"], times, positions))]))
    s = peer.wait_plan(401, [REJECTED, EXECUTING], mark)
    time.sleep(0.5)
    result({"status": status_json(s), "r_elbow": peer.joints()["r_elbow"]})


def case_endless(peer, args):
    """One step lasting 1e9 s; then a normal plan."""
    q0 = peer.joints()["r_elbow"]
    mark = peer.mark()
    peer.publish_plan(plan(501, [motion("forever",
                                        trajectory(["r_elbow"], [0.0, 1e9], [[q0], [q0 - 0.1]]))]))
    endless = peer.wait_plan(501, [REJECTED, EXECUTING], mark)
    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 502, {"r_elbow": q0 - 0.2}, 1.5))
    normal = peer.wait_plan(502, [REJECTED, EXECUTING], mark)
    done = peer.wait_plan(502, [DONE, REJECTED, FAULT, STOPPED], mark)
    result({"endless": status_json(endless), "normal": status_json(normal),
            "normal_end": status_json(done)})


def case_stall(peer, args):
    """A slow plan (the right arm raised sideways by 1 rad in 6 s); 1.5 s into it the executor
    is paused (SIGSTOP) for 2 s, then continued."""
    pid = ARGS.executor_pid
    q0 = peer.joints()["r_shoulder_roll"]
    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 601, {"r_shoulder_roll": q0 - 1.0}, 6.0, "raise"))
    peer.wait_plan(601, [EXECUTING], mark)
    time.sleep(1.5)
    mark = peer.mark()
    os.kill(pid, signal.SIGSTOP)
    say("executor %d stopped (SIGSTOP)" % pid)
    time.sleep(2.0)
    os.kill(pid, signal.SIGCONT)
    say("executor %d continued (SIGCONT)" % pid)
    s = peer.wait_plan(601, [FAULT, DONE, STOPPED], mark)
    a = peer.joints()
    time.sleep(1.0)
    result({"status": status_json(s), "joints": a, "joints_1s_later": peer.joints()})


def case_stop_latch(peer, args):
    """Stop; a plan; garbage on PLAN; a signed reset; a plan."""
    stop = grasp.stop_request_t()
    stop.utime = lcm_auth.now_utime()
    stop.reason = "latch test"
    mark = peer.mark()
    peer.lc.publish("EXECUTOR_STOP", stop.encode())
    say("published a stop (unsigned: stops need no tag)")
    peer.wait_status("STOPPED", lambda s: s.state == STOPPED, mark)
    q = peer.joints()

    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 701, {"r_elbow": q["r_elbow"] - 0.2}, 1.5))
    refused = peer.wait_plan(701, [REJECTED, EXECUTING], mark)
    back = peer.wait_status("STOPPED after the refusal", lambda s: s.state == STOPPED,
                            peer.mark())

    mark = peer.mark()
    bad_before = back.bad_messages
    peer.lc.publish("PLAN", b"garbage")
    say("published garbage on PLAN")
    garbage = peer.wait_status("counting the garbage", lambda s: s.bad_messages > bad_before,
                               mark)
    after_garbage = peer.wait_status("STOPPED after the garbage",
                                     lambda s: s.state == STOPPED, peer.mark())
    time.sleep(0.6)

    reset = grasp.reset_request_t()
    reset.utime = lcm_auth.now_utime()
    reset.reason = "latch test over"
    mark = peer.mark()
    peer.lc.publish("EXECUTOR_RESET", lcm_auth.sign(reset, "EXECUTOR_RESET", peer.key, "operator"))
    say("published a signed reset")
    idle = peer.wait_status("IDLE after the reset", lambda s: s.state == IDLE, mark)

    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 702, {"r_elbow": q["r_elbow"] - 0.2}, 1.5))
    running = peer.wait_plan(702, [REJECTED, EXECUTING], mark)
    done = peer.wait_plan(702, [DONE, REJECTED, FAULT, STOPPED], mark)
    result({"refused": status_json(refused), "back": status_json(back),
            "garbage": status_json(garbage), "after_garbage": status_json(after_garbage),
            "idle": status_json(idle), "running": status_json(running),
            "done": status_json(done)})


def case_kill_start(peer, args):
    """A slow plan (the right arm raised sideways by 1 rad in 5 s, 0.3 rad/s at its middle),
    left running 2.13 s in (the test then kills the executor). Not a round number of seconds:
    a moment the executor's periodic work (its state file is written every 250 ms from the
    plan's start) has no reason to line up with."""
    q0 = peer.joints()["r_shoulder_roll"]
    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 801, {"r_shoulder_roll": q0 - 1.0}, 5.0, "raise"))
    peer.wait_plan(801, [EXECUTING], mark)
    time.sleep(2.13)
    result({"joints": peer.joints()})


def case_attach(peer, args):
    """Attaches of a body that does not exist and of the table."""
    out = {}
    for plan_id, obj in [(901, "ghost_object"), (902, "table")]:
        mark = peer.mark()
        peer.publish_plan(plan(plan_id, [attach("right", obj)]))
        s = peer.wait_plan(plan_id, [REJECTED, EXECUTING, DONE], mark)
        out[obj] = status_json(s)
    time.sleep(0.5)
    s = peer.fresh_state()
    out["held_objects"] = list(s.held_objects)
    result(out)


def start_logger(path):
    """lcm-logger recording PLAN (and the warm-up channel) into `path`, once it records."""
    logger = subprocess.Popen(["/usr/bin/lcm-logger", "--lcm-url=" + ARGS.lcm_url,
                               "--channel=PLAN|REPLAY_WARMUP", "--flush-interval=10", "-f", path],
                              stdout=subprocess.DEVNULL)
    end = time.monotonic() + 20
    warm = lcm.LCM(ARGS.lcm_url)
    while not (os.path.exists(path) and os.path.getsize(path) > 0):
        if time.monotonic() > end:
            logger.kill()
            raise SystemExit("lcm-logger recorded nothing")
        warm.publish("REPLAY_WARMUP", b"warm-up")
        time.sleep(0.05)
    return logger


def case_auth(peer, args):
    """Unsigned, wrongly keyed, replayed (recorded by lcm-logger, sent again 10 s later) and
    reordered (counter 10, then 9) plans."""
    out = {}
    q0 = peer.joints()["r_elbow"]

    # Unsigned, and signed with another key: refused before they are read.
    peer.publish_plan(smooth_plan(peer, 1001, {"r_elbow": q0 - 0.2}, 1.5), sign=False)
    out["unsigned"] = status_json(peer.wait_refused(["unsigned"], 0))
    peer.publish_plan(smooth_plan(peer, 1002, {"r_elbow": q0 - 0.2}, 1.5), key=os.urandom(32),
                      sender="impostor")
    out["bad tag"] = status_json(peer.wait_refused(["bad tag"], 0))

    # A signed plan, recorded as it goes by, runs; sent again 10 s later it is refused.
    log = os.path.join(ARGS.tmp, "replay.lcmlog")
    logger = start_logger(log)
    mark = peer.mark()
    sent = time.monotonic()
    peer.publish_plan(smooth_plan(peer, 1003, {"r_elbow": q0 - 0.1}, 1.0), sender="planner")
    peer.wait_plan(1003, [EXECUTING], mark)
    out["original"] = status_json(peer.wait_plan(1003, [DONE, REJECTED, FAULT, STOPPED], mark))
    time.sleep(0.3)
    logger.send_signal(signal.SIGTERM)
    logger.wait()
    recorded = [e for e in lcm.EventLog(log, "r") if e.channel == "PLAN"]
    if len(recorded) != 1:
        raise SystemExit("lcm-logger recorded %d PLAN messages, not 1" % len(recorded))
    data = recorded[0].data
    time.sleep(max(0.0, sent + 10.0 - time.monotonic()))
    before = peer.refused("stale") + peer.refused("replayed")
    peer.lc.publish("PLAN", data)
    say("replayed the recorded plan 1003 (%d bytes) %.1f s after it was sent"
        % (len(data), time.monotonic() - sent))
    out["replayed"] = status_json(peer.wait_refused(["stale", "replayed"], before))

    # Reordered: counter 10 is accepted (a new sender), then 9 is not.
    q1 = peer.joints()["r_elbow"]
    mark = peer.mark()
    peer.publish_plan(smooth_plan(peer, 1004, {"r_elbow": q1 + 0.1}, 1.0), sender="reorderer",
                      counter=10)
    peer.wait_plan(1004, [EXECUTING, REJECTED], mark)
    out["counter 10"] = status_json(peer.wait_plan(1004, [DONE, REJECTED, FAULT, STOPPED], mark))
    before = peer.refused("replayed")
    peer.publish_plan(smooth_plan(peer, 1005, {"r_elbow": q1}, 1.0), sender="reorderer",
                      counter=9)
    out["counter 9"] = status_json(peer.wait_refused(["replayed"], before))
    time.sleep(1.0)
    out["last"] = status_json(peer.statuses[-1])
    result(out)


def case_status(peer, args):
    """The first status and robot state heard."""
    s = peer.wait_status("any", lambda s: True, 0)
    result({"status": status_json(s), "joints": peer.joints()})


CASES = {
    "chain": case_chain,
    "chest": case_chest,
    "obstacle-start": case_obstacle_start,
    "wait": case_wait,
    "reversal": case_reversal,
    "endless": case_endless,
    "stall": case_stall,
    "stop-latch": case_stop_latch,
    "kill-start": case_kill_start,
    "attach": case_attach,
    "auth": case_auth,
    "status": case_status,
}

ARGS = None


def main():
    global ARGS, grasp
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--types", required=True, help="the lcm-gen -p output directory")
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--key-file", default=os.environ.get("GRASP_STACK_KEY_FILE"))
    ap.add_argument("--executor-pid", type=int)
    ap.add_argument("--tmp", default="/tmp")
    ap.add_argument("case", choices=sorted(CASES))
    ap.add_argument("args", nargs="*")
    ARGS = ap.parse_args()
    sys.path.insert(0, ARGS.types)
    import grasp as generated
    grasp = generated
    if not ARGS.key_file:
        raise SystemExit("no key: give --key-file or set GRASP_STACK_KEY_FILE")
    peer = Peer(ARGS.lcm_url, lcm_auth.read_key(ARGS.key_file))
    try:
        CASES[ARGS.case](peer, ARGS.args)
    except Timeout as e:
        raise SystemExit("executor_attacks %s: %s" % (ARGS.case, e))


if __name__ == "__main__":
    main()
