# The running stack of the task demos, sourced by scripts/demo after the logger and lcmtool
# echo are running (uses its RUN, URL, LCMTOOL, BIN_DIR, out, scenario, pids, say and
# elapsed, and the key it exported in GRASP_STACK_KEY_FILE, which every process here reads:
# they sign their MOCAP_SCENE, ROBOT_STATE and PLAN and refuse unsigned ones; `lcmtool pub`
# signs the task requests). Starts sim_bridge, executor and planner, waits until they are
# ready, and defines
#   run_task ID JSON WHAT   publish a task request, follow it on TASK_STATUS to its plan and
#                           its end (SUCCEEDED once the executor completed the plan)
#   stop_stack              stop every process and decode the log into $out/log.jsonl
BIN=$BIN_DIR
say "$(elapsed)  starting sim_bridge (plays $scenario at 100 Hz), executor (500 Hz), planner"
"${RUN[@]}" "$BIN/sim_bridge" play "$scenario" --lcm-url "$URL" >"$out/sim_bridge.out" 2>"$out/sim_bridge.err" &
pids+=($!)
# A state file of this run's own: the robot starts at home, as the scenario does, not where
# another run's executor left it.
rm -f "$out/executor-state.toml"
# The executor holds the robot in FAULT when its control loop is late by more than
# --late-margin periods (default 5, 10 ms). The virtual machines this demo is run on take their
# CPUs away for tens of milliseconds now and then, even from a real-time thread, so the demo
# allows 100 periods (200 ms); the robot never catches up by a jump either way (a tick advances
# it by one period at most). Set EXECUTOR_LATE_MARGIN to choose another.
export EXECUTOR_LATE_MARGIN=${EXECUTOR_LATE_MARGIN:-100}
"${RUN[@]}" "$BIN/executor" serve --lcm-url "$URL" --robot hrp2 --state-file "$out/executor-state.toml" >"$out/executor.out" 2>"$out/executor.err" &
pids+=($!)
# The planner's state file (plan ids, tasks in flight) is this run's own too.
rm -f "$out/planner-state.toml"
"${RUN[@]}" "$BIN/planner" serve --lcm-url "$URL" --robot hrp2 --state-file "$out/planner-state.toml" >"$out/planner.out" 2>"$out/planner.err" &
pids+=($!)

# wait_for PYTHON_CONDITION TIMEOUT_S: until a line of echo.jsonl (as `m`, with `ch`) matches.
wait_for() {
  python3 - "$out/echo.jsonl" "$1" "$2" <<'PY'
import json, sys, time
path, cond, timeout = sys.argv[1], sys.argv[2], float(sys.argv[3])
end = time.time() + timeout
seen = 0
while time.time() < end:
    lines = open(path).read().splitlines()
    for line in lines[seen:]:
        try:
            e = json.loads(line)
        except ValueError:
            continue
        ch, m = e.get("channel"), e.get("msg") or {}
        if eval(cond):
            print(json.dumps(m))
            sys.exit(0)
    seen = len(lines)
    time.sleep(0.05)
sys.exit(1)
PY
}

if ! wait_for 'ch == "PLANNER_STATUS" and m["state"] == 2' 60 >/dev/null; then
  echo "scripts/demo: the planner did not become ready (see $out/planner.err)" >&2; exit 1
fi
if ! wait_for 'ch == "ROBOT_STATE"' 10 >/dev/null || ! wait_for 'ch == "MOCAP_SCENE"' 10 >/dev/null; then
  echo "scripts/demo: no robot state or scene (see $out/executor.err, $out/sim_bridge.err)" >&2; exit 1
fi
say "$(elapsed)  planner ready; robot state and scene frames arriving"

# refusals STATUS_JSON: "; the planner refused N unsigned, …" when a PLANNER_STATUS counts
# refused messages (a process without the key), else nothing.
refusals() {
  python3 -c "
import json, sys
m = json.loads(sys.argv[1])
r = [f'{n} {k}' for k, n in zip(m.get('refused_reasons', []), m.get('refused_counts', [])) if n]
print('; the planner refused ' + ', '.join(r) + ' messages (is every process given the key?)' if r else '', end='')
" "$1"
}

# task_entry ID STATES TIMEOUT: the entry of task ID (this run's lcmtool requester) in the
# first TASK_STATUS that reports it in one of STATES (a Python tuple of task_state_t codes).
task_entry() {
  local m
  m=$(wait_for "ch == 'TASK_STATUS' and any(t['task_id'] == $1 and t['requester'] == 'lcmtool' and t['state'] in $2 for t in m['tasks'])" "$3") || return 1
  python3 -c "
import json, sys
m = json.loads(sys.argv[1])
print(json.dumps([t for t in m['tasks'] if t['task_id'] == $1 and t['state'] in $2][-1]))" "$m"
}

run_task() {  # ID JSON WHAT
  local task_id=$1 entry plan_id state reason
  say "$(elapsed)  TASK_REQUEST <- task $task_id: $3"
  # Signed by lcmtool with $GRASP_STACK_KEY_FILE.
  "${RUN[@]}" "$LCMTOOL" pub --lcm-url "$URL" TASK_REQUEST task_request_t "$2"
  # TASK_STATUS follows it: PLANNED (3) with its plan, or an end (6 rejected, 7 failed, 8 cancelled).
  if ! entry=$(task_entry "$task_id" "(3, 6, 7, 8)" 60); then
    echo "scripts/demo: no answer to task $task_id" >&2; exit 1
  fi
  read -r plan_id state reason < <(python3 -c "import json,sys; t=json.loads(sys.argv[1]); print(t['plan_id'], t['state'], t['reason'])" "$entry")
  if [[ $state != 3 ]]; then
    status=$(wait_for "ch == 'PLANNER_STATUS'" 5 || echo '{}')
    echo "scripts/demo: task $task_id ended in state $state: $reason$(refusals "$status")" >&2; exit 1
  fi
  say "$(elapsed)  PLAN -> plan $plan_id: $reason"
  # Then its end: SUCCEEDED (5) once the executor reports the plan DONE, else why not.
  if ! entry=$(task_entry "$task_id" "(5, 6, 7, 8)" 180); then
    echo "scripts/demo: task $task_id did not end (plan $plan_id)" >&2; exit 1
  fi
  read -r state reason < <(python3 -c "import json,sys; t=json.loads(sys.argv[1]); print(t['state'], t['reason'])" "$entry")
  if [[ $state != 5 ]]; then
    echo "scripts/demo: task $task_id (plan $plan_id) ended in state $state: $reason" >&2; exit 1
  fi
  say "$(elapsed)  TASK_STATUS -> task $task_id succeeded (the executor completed plan $plan_id)"
}

stop_stack() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  pids=()
  "$LCMTOOL" log2json "$LOG" >"$out/log.jsonl"
  say "recorded $LOG; decoded with lcmtool log2json into $out/log.jsonl"
}
