#!/usr/bin/env python3
"""Judges a regrasp demo from its recorded log (decoded by `lcmtool log2json`) and prints a
summary with timings.

usage: judge_regrasp.py LOG.jsonl SCENE.toml PLANNER_BINARY

Success: the plan was completed by the executor; its steps attach the object to the right
hand, then to the left hand, then detach it from the right hand, then from the left; the
robot states show that order (right only, both, left only, neither) and the object held
throughout by the hand that holds it; in the last motion-capture frame the object is upside
down (its z axis within 10 degrees of straight down) with its frame inside the scenario's
target rectangle, resting at the place height (within 1 cm); the log passes `planner
check-plans` (robot states within the joint and velocity limits, the plan replayed
collision-free and within the limits, against the scene before it and those during its
execution).
"""
import math
import sys
import tomllib

from demo_log import DemoLog, check_plans, STEP_NAMES, held_by, nan3, z_axis

log = DemoLog(sys.argv[1])
scene = tomllib.load(open(sys.argv[2], "rb"))
target = scene["place_target"]
tx, ty, tz = target["position"]
hx, hy = target["half_size"]
obj = "object2"

ok, to_plan, to_motion = log.timings()
if len(log.plans) != 1:
    print("  expected one plan, got %d" % len(log.plans))
    sys.exit(1)
plan = log.plans[0]["msg"]
steps = plan["steps"]
hand_steps = [(i, STEP_NAMES[s["step"]], s["hand"]) for i, s in enumerate(steps)
              if s["step"] in (3, 4) and s["object"] == obj]
order = [(kind, hand) for _, kind, hand in hand_steps]
expected = [("attach", "right"), ("attach", "left"), ("detach", "right"), ("detach", "left")]
print("  plan steps on %s: %s" % (obj, ", ".join("%s %s" % o for o in order)))
if order != expected:
    print("  expected %s" % ", ".join("%s %s" % o for o in expected))
    ok = False
else:
    (ar, _, _), (al, _, _), (dr, _, _), (dl, _, _) = hand_steps
    for hand, first, last in (("right", ar, dr), ("left", al, dl)):
        during, dropped = log.held_between(plan, first, last, hand, obj)
        print("        held by the %s hand in %d of %d robot states between its attach and release"
              % (hand, len(during) - len(dropped), len(during)))
        if not during or dropped:
            ok = False
# Who held it, as the robot states of the plan tell it, without repeats.
phases = []
for s in log.states:
    m = s["msg"]
    if m["plan_id"] != plan["plan_id"]:
        continue
    who = tuple(h for h in ("right", "left") if held_by(m, h) == obj)
    if not phases or phases[-1] != who:
        phases.append(who)
names = [" + ".join(w) or "neither" for w in phases]
print("  robot states: held by %s" % " -> ".join(names))
if phases[-4:] != [("right",), ("right", "left"), ("left",), ()] or ("right",) not in phases[:2]:
    print("  expected: held by right -> right + left -> left -> neither")
    ok = False

final = log.final_pose(obj)
if final is None:
    print("  no motion-capture frame with %s in the log" % obj)
    sys.exit(1)
(x, y, z), q = final
down = -z_axis(q)[2]
tilt = math.degrees(math.acos(max(-1.0, min(1.0, down))))
inside = abs(x - tx) <= hx and abs(y - ty) <= hy
resting = abs(z - tz) <= 0.01
print("  %s ends at (%.3f, %.3f, %.3f), %.1f degrees from upside down: %s, %s, %s"
      % (obj, x, y, z, tilt, "inside the target rectangle" if inside else "OUTSIDE the target rectangle",
         "upside down" if tilt <= 10 else "NOT upside down",
         "resting at the place height" if resting else "NOT at the place height"))
ok &= inside and tilt <= 10 and resting
ok &= check_plans(sys.argv[3], sys.argv[1])
log.summary(to_plan, to_motion)
print("  regrasp demo: %s" % ("SUCCESS" if ok else "FAILED"))
sys.exit(0 if ok else 1)
