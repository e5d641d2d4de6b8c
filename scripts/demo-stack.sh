# The running stack of the task demos, sourced by scripts/demo after the logger and lcmtool
# echo are running (uses its RUN, URL, LCMTOOL, BIN_DIR, out, scenario, pids, say and
# elapsed, and the key it exported in GRASP_STACK_KEY_FILE, which every process here reads:
# they sign their MOCAP_SCENE, ROBOT_STATE and PLAN and refuse unsigned ones; `lcmtool pub`
# signs the task requests). Starts sim_bridge, executor and planner, waits until they are
# ready, and defines
#   run_task ID JSON WHAT   publish a task request, wait for its plan and its execution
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
"${RUN[@]}" "$BIN/planner" serve --lcm-url "$URL" --robot hrp2 >"$out/planner.out" 2>"$out/planner.err" &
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

run_task() {  # ID JSON WHAT
  local task_id=$1 answer plan_id done_msg state
  say "$(elapsed)  TASK_REQUEST <- task $task_id: $3"
  # Signed by lcmtool with $GRASP_STACK_KEY_FILE.
  "${RUN[@]}" "$LCMTOOL" pub --lcm-url "$URL" TASK_REQUEST task_request_t "$2"
  if ! answer=$(wait_for "(ch == 'PLAN' and m['task_id'] == $task_id) or (ch == 'PLANNER_STATUS' and m['state'] == 4 and m['task_id'] == $task_id)" 60); then
    echo "scripts/demo: no answer to task $task_id" >&2; exit 1
  fi
  plan_id=$(python3 -c "import json,sys; m=json.loads(sys.argv[1]); print(m.get('plan_id', 0) if 'steps' in m else 0)" "$answer")
  if [[ $plan_id == 0 ]]; then
    echo "scripts/demo: task $task_id failed: $(python3 -c "import json,sys; print(json.loads(sys.argv[1])['reason'])" "$answer")$(refusals "$answer")" >&2; exit 1
  fi
  say "$(elapsed)  PLAN -> plan $plan_id: $(python3 -c "import json,sys; print(', '.join(s['label'] or ('%s %s' % (['', 'close', 'open', 'attach', 'detach'][s['step']], s['hand'])) for s in json.loads(sys.argv[1])['steps']))" "$answer")"
  if ! done_msg=$(wait_for "ch == 'EXECUTOR_STATUS' and m['plan_id'] == $plan_id and m['state'] in (2, 3, 4, 5)" 180); then
    echo "scripts/demo: the executor did not finish plan $plan_id" >&2; exit 1
  fi
  state=$(python3 -c "import json,sys; m=json.loads(sys.argv[1]); print(m['state'], m['reason'])" "$done_msg")
  if [[ ${state%% *} != 2 ]]; then
    echo "scripts/demo: plan $plan_id was not completed: state $state" >&2; exit 1
  fi
  say "$(elapsed)  EXECUTOR_STATUS -> plan $plan_id done"
}

stop_stack() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  pids=()
  "$LCMTOOL" log2json "$LOG" >"$out/log.jsonl"
  say "recorded $LOG; decoded with lcmtool log2json into $out/log.jsonl"
}
