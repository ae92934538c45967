#!/usr/bin/env bash
# RIG_OPERATOR switches between the laws a rig allows (controller.law + controller.laws) only
# while disabled or at rest: real processes, exo2 in real time. Disabled: "law cascade" is
# taken; a law the rig does not allow is refused; in e-stop a switch is refused.
source "$(dirname "$0")/common.bash"
w=$(workdir law_select)
url=$(bus_url 7725)
cfg=(--config "$here/config/exo2.yaml" --lcm-url "$url" --set controller.laws=cascade)
op() { "$bin/rig-operator" --lcm-url "$url" "$@"; sleep 0.3; }
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
lcm-logger --lcm-url="$url" --quiet --force "$w/log.lcm" > /dev/null 2>&1 & pids+=($!)
sleep 0.3
"$bin/rig-controller" "${cfg[@]}" 2> "$w/controller.log" & pids+=($!)
sleep 0.2
"$bin/rig-plant" "${cfg[@]}" 2> "$w/plant.log" & pids+=($!)
sleep 0.4
op law cascade; op law alpha; op estop; op law stiffness; op reset
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null
"$bin/rig-logcsv" "$w/log.lcm" RIG_STATUS > "$w/status.csv"
check "stiffness, then cascade (disabled); alpha (not allowed) and a switch in e-stop refused" python3 - "$w/status.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
laws = []
for r in rows:
    if not laws or laws[-1] != r["law"]:
        laws.append(r["law"])
refused = int(rows[-1]["rejected_operator"])
print(f"# laws in effect: {laws}; operator actions refused: {refused}")
sys.exit(not (laws == ["stiffness", "cascade"] and refused == 2))
PY
finish
