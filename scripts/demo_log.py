"""Reading a demo's recorded log (decoded by `lcmtool log2json`): shared by the demo judges."""
import json
import math
import statistics

STEP_NAMES = ["trajectory", "close", "open", "attach", "detach"]

# The channels whose messages carry an `auth` field (docs/security.md).
SIGNED_CHANNELS = ["TASK_REQUEST", "PLAN", "MOCAP_SCENE", "ROBOT_STATE", "EXECUTOR_RESET"]


class DemoLog:
    """The messages of a log, by channel."""

    def __init__(self, path):
        self.entries = [json.loads(line) for line in open(path) if line.strip()]
        self.requests = {e["msg"]["task_id"]: e["utime"] for e in self.by("TASK_REQUEST")}
        self.plans = self.by("PLAN")
        self.states = self.by("ROBOT_STATE")
        self.statuses = self.by("EXECUTOR_STATUS")
        self.scenes = self.by("MOCAP_SCENE")

    def by(self, channel):
        return [e for e in self.entries if e.get("channel") == channel and "msg" in e]

    def timings(self):
        """Prints each plan's request -> plan and plan -> motion start; returns whether every
        plan was completed by the executor, and the two lists of milliseconds."""
        ok = True
        to_plan, to_motion = [], []
        print("\n  task  plan  request -> plan   plan -> motion start   steps")
        for p in self.plans:
            m = p["msg"]
            req = self.requests.get(m["task_id"])
            start = next((s["utime"] for s in self.states
                          if s["utime"] >= p["utime"] and s["msg"]["plan_id"] == m["plan_id"]
                          and s["msg"]["mode"] == 1), None)
            a = (p["utime"] - req) / 1e3 if req else float("nan")
            b = (start - p["utime"]) / 1e3 if start else float("nan")
            to_plan.append(a)
            to_motion.append(b)
            print("  %4d  %4d  %10.1f ms   %14.1f ms     %d"
                  % (m["task_id"], m["plan_id"], a, b, m["num_steps"]))
            if not self.completed(m["plan_id"]):
                print("  plan %d was not completed by the executor" % m["plan_id"])
                ok = False
        return ok, to_plan, to_motion

    def completed(self, plan_id):
        return any(s["msg"]["plan_id"] == plan_id and s["msg"]["state"] == 2
                   for s in self.statuses)

    def held_between(self, plan, first, last, hand, obj):
        """The robot states of `plan` while it ran steps first < i < last, and those of them
        in which `hand` did not hold `obj`."""
        during = [s["msg"] for s in self.states if s["msg"]["plan_id"] == plan["plan_id"]
                  and first < s["msg"]["step_index"] < last]
        dropped = [s for s in during if held_by(s, hand) != obj]
        return during, dropped

    def final_pose(self, name):
        """Position and (w, x, y, z) orientation of a body in the last scene frame."""
        if not self.scenes:
            return None
        for b in self.scenes[-1]["msg"]["bodies"]:
            if b["name"] == name:
                return b["pose"]["position"], b["pose"]["orientation"]
        return None

    def summary(self, to_plan, to_motion):
        if to_plan:
            print("  request -> plan: median %.1f ms; plan -> motion start: median %.1f ms"
                  % (statistics.median(to_plan), statistics.median(to_motion)))
        jit = [s["msg"]["jitter_p99_us"] for s in self.statuses]
        if jit:
            print("  executor period jitter p99: %.1f us (last status)" % jit[-1])
        for line in self.authentication():
            print("  " + line)

    def authentication(self):
        """Lines on the run's authentication: per channel whose messages carry `auth`, how
        many were signed (a non-zero tag) and by whom; what the planner and the executor
        refused (the counts of their last status) and whether one ran --insecure."""
        parts = []
        for channel in SIGNED_CHANNELS:
            msgs = [e["msg"] for e in self.by(channel) if "auth" in e["msg"]]
            if not msgs:
                continue
            signed = [m for m in msgs if any(m["auth"]["tag"])]
            senders = sorted({m["auth"]["sender"] for m in signed})
            parts.append("%s %d/%d%s" % (channel, len(signed), len(msgs),
                                         " (%s)" % ", ".join(senders) if senders else ""))
        lines = ["signed messages: " + ("; ".join(parts) if parts else "none in the log")]
        for channel, who in (("PLANNER_STATUS", "planner"), ("EXECUTOR_STATUS", "executor")):
            statuses = [e["msg"] for e in self.by(channel)]
            if not statuses or "refused_counts" not in statuses[-1]:
                continue
            last = statuses[-1]
            refused = ["%d %s" % (n, r) for r, n in
                       zip(last["refused_reasons"], last["refused_counts"]) if n]
            lines.append("%s refused: %s%s" % (who, ", ".join(refused) or "nothing",
                                               "; RUNNING INSECURE (no key)"
                                               if last.get("insecure") else ""))
        return lines


def held_by(state, hand):
    """What `hand` holds in a robot state ("" for nothing)."""
    for h, o in zip(state["hand_names"], state["held_objects"]):
        if h == hand:
            return o
    return ""


def z_axis(q):
    """The third column of the rotation of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))


def nan3():
    return [math.nan] * 3


def check_plans(planner, log_path):
    """Checks the whole log with `planner check-plans`, the one log checker (docs/stack.md):
    every robot state within the joint limits, the motion between consecutive ones within
    the velocity limits, and every plan replayed with the robots crate's collision queries
    from the robot state and scene received before it and against the fixed bodies of the
    scene frames received while it ran; prints its lines (one per problem, then its summary)
    and returns whether it found no problem."""
    import subprocess
    r = subprocess.run([planner, "check-plans", log_path], capture_output=True, text=True)
    for line in (r.stdout + r.stderr).splitlines():
        print("  " + line)
    return r.returncode == 0
