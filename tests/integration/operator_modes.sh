#!/usr/bin/env bash
# The mode machine through real processes in real time: the controller starts DISABLED; an
# operator enables, e-stops (the plant latches it too), tries to enable (refused), resets,
# enables; then the plant dies and the stale-state watchdog puts the controller in FAULT.
source "$(dirname "$0")/common.bash"
w=$(workdir operator_modes)
url=$(bus_url 7716)
cfg=(--config "$here/config/probe-r1.yaml" --lcm-url "$url")
op() { "$bin/rig-operator" --lcm-url "$url" "$@"; sleep 0.3; }
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT

lcm-logger --lcm-url="$url" --quiet --force "$w/log.lcm" > /dev/null 2>&1 & pids+=($!)
sleep 0.3
"$bin/rig-controller" "${cfg[@]}" 2> "$w/controller.log" & pids+=($!)
sleep 0.2
"$bin/rig-plant" "${cfg[@]}" 2> "$w/plant.log" & plant=$!; pids+=($plant)
sleep 0.4
op enable; op estop; op enable; op reset; op enable
kill -TERM $plant; wait $plant
sleep 0.3
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null

"$bin/rig-logcsv" "$w/log.lcm" RIG_STATUS > "$w/status.csv"
"$bin/rig-logcsv" "$w/log.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/log.lcm" RIG_COMMAND > "$w/commands.csv"
check "modes in order DISABLED, ENABLED, ESTOP, DISABLED, ENABLED, FAULT(stale state)" python3 - "$w" <<'PY'
import csv, sys
w = sys.argv[1]
status = list(csv.DictReader(open(f"{w}/status.csv")))
modes = []
for r in status:
    if not modes or modes[-1] != int(r["mode"]):
        modes.append(int(r["mode"]))
last = status[-1]
print(f"# modes seen: {modes}; last fault {last['fault']}, rejected_operator {last['rejected_operator']}")
ok = modes == [0, 1, 3, 0, 1, 2] and int(last["fault"]) & 1 and int(last["rejected_operator"]) >= 1
sys.exit(not ok)
PY
check "the plant latched the e-stop and released it on reset; commands were VOLTAGE only when enabled" python3 - "$w" <<'PY'
import csv, sys
w = sys.argv[1]
states = list(csv.DictReader(open(f"{w}/states.csv")))
flags = [int(r["fault"]) & 64 != 0 for r in states]
runs = [flags[0]] + [b for a, b in zip(flags, flags[1:]) if a != b]
cmds = list(csv.DictReader(open(f"{w}/commands.csv")))
modes = [int(r["mode"]) for r in cmds]
mruns = [modes[0]] + [b for a, b in zip(modes, modes[1:]) if a != b]
print(f"# plant e-stop flag runs: {runs}; command mode runs: {mruns}")
sys.exit(not (runs == [False, True, False] and mruns == [0, 2, 0, 2]))
PY
finish
