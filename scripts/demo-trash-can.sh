# The trash-can demo, sourced by scripts/demo after scripts/demo-stack.sh: objects 1 and 2
# are picked in turn and dropped into the trash can, then the log is judged. The requests name
# no hand: the planner chooses (and hands the object over when one hand cannot do it all).
task_id=0
for object in object1 object2; do
  task_id=$((task_id + 1))
  run_task $task_id \
    "{\"task_id\":$task_id,\"task\":1,\"object\":\"$object\",\"container\":\"trash_can\",\"hand\":\"\"}" \
    "drop $object into the trash can"
  sleep 1  # the dropped object falls
done
sleep 0.5
stop_stack
python3 scripts/judge_trash_can.py "$out/log.jsonl" "$scenario" "$BIN/planner" >"$out/summary.txt" && judged=0 || judged=$?
cat "$out/summary.txt"
if ((judged != 0)); then exit 1; fi
say "done in $(elapsed). Replay the scene with: sim_bridge replay $LOG   (watch: lcmtool echo, scripts/lcm-spy)"
