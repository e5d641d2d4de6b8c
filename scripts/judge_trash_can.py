#!/usr/bin/env python3
"""Judges a trash-can demo from its recorded log (decoded by `lcmtool log2json`) and prints a
summary with timings.

usage: judge_trash_can.py LOG.jsonl SCENE.toml PLANNER_BINARY

Success: both objects end inside the trash can (last motion-capture frame), each plan was
completed by the executor, each object was held by the hand from its attach step to its
release (every robot state in between names it), and the log passes `planner check-plans`
(robot states within the joint and velocity limits, each plan replayed collision-free and
within the limits from the log, against the scene before it and those during its execution).
"""
import sys
import tomllib

from demo_log import DemoLog, check_plans, nan3

log = DemoLog(sys.argv[1])
scene = tomllib.load(open(sys.argv[2], "rb"))
can = next(b for b in scene["bodies"] if b["kind"] == "container")
cx, cy, cz = can["position"]
# The shipped trash can: 0.30 x 0.30 x 0.40 m, frame on its floor, 1 cm walls.
half, height = 0.15, 0.40

ok, to_plan, to_motion = log.timings()
for p in log.plans:
    m = p["msg"]
    # Held throughout: between the attach and the detach step every state names the object.
    steps = m["steps"]
    att = next((i for i, s in enumerate(steps) if s["step"] == 3), None)
    det = next((i for i, s in enumerate(steps) if s["step"] == 4), None)
    if att is None or det is None:
        print("  plan %d has no attach/detach" % m["plan_id"])
        ok = False
        continue
    obj, hand = steps[att]["object"], steps[att]["hand"]
    during, dropped = log.held_between(m, att, det, hand, obj)
    print("        %s held in %d of %d robot states between attach and release"
          % (obj, len(during) - len(dropped), len(during)))
    if not during or dropped:
        ok = False

if not log.scenes:
    print("  no motion-capture frame in the log")
    sys.exit(1)
for obj in ("object1", "object2"):
    x, y, z = (log.final_pose(obj) or (nan3(), None))[0]
    inside = abs(x - cx) < half and abs(y - cy) < half and cz <= z < cz + height
    print("  %s ends at (%.3f, %.3f, %.3f): %s" % (obj, x, y, z, "inside the can" if inside else "NOT in the can"))
    ok &= inside
if len(log.plans) < 2:
    ok = False
ok &= check_plans(sys.argv[3], sys.argv[1])
log.summary(to_plan, to_motion)
print("  trash-can demo: %s" % ("SUCCESS" if ok else "FAILED"))
sys.exit(0 if ok else 1)
