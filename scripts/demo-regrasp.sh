# The regrasp demo, sourced by scripts/demo after scripts/demo-stack.sh: object 2 is picked
# with the right hand, handed over to the left one at the hand-over point, and placed by the
# left hand at the scenario's place_target (upside down), then the log is judged.
place=$(python3 - "$scenario" <<'PY'
import json, sys, tomllib
t = tomllib.load(open(sys.argv[1], "rb")).get("place_target")
if t is None:
    sys.exit("scripts/demo: %s has no [place_target]" % sys.argv[1])
print(json.dumps({"position": t["position"], "orientation": t["orientation"]}))
PY
)
run_task 1 \
  "{\"task_id\":1,\"task\":3,\"object\":\"object2\",\"hand\":\"right\",\"to_hand\":\"left\",\"place_pose\":$place}" \
  "object2 from the right hand to the left, placed at $place"
sleep 1
stop_stack
python3 scripts/judge_regrasp.py "$out/log.jsonl" "$scenario" "$BIN/planner" >"$out/summary.txt" && judged=0 || judged=$?
cat "$out/summary.txt"
if ((judged != 0)); then exit 1; fi
say "done in $(elapsed). Replay the scene with: sim_bridge replay $LOG   (watch: lcmtool echo, scripts/lcm-spy)"
