#!/usr/bin/env bash
# Lockstep is deterministic: two runs of the demo scenario (plant, controller, teleop on
# separate buses) publish the same state stream, bit for bit: the plant's digest of every
# state it published is the same, and so are the logs wherever both logged a state (the logger
# is a UDP subscriber like any other: on a loaded machine it may miss some, which is reported).
source "$(dirname "$0")/common.bash"
w=$(workdir lockstep_reproducible)
for run in a b; do
  port=$([ $run = a ] && echo 7713 || echo 7714)
  bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/$run" --lcm-url "$(bus_url $port)" --duration 2.0 \
       --set controller.start_enabled=true || notok "run $run completes"
  # the plant republishes a state it is still waiting on: keep the first copy of each seq
  "$bin/rig-logcsv" "$w/$run/states.lcm" RIG_STATE | awk -F, '!seen[$2]++' > "$w/$run.csv"
done
digest() { sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$1"; }
states() { sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$1"; }
echo "# logged: $(($(wc -l < "$w/a.csv") - 1)) and $(($(wc -l < "$w/b.csv") - 1)) of 2001 states"
check "2.0 s of sim time: 2001 states published" test "$(states "$w/a/plant.json")" = 2001 -a "$(states "$w/b/plant.json")" = 2001
check "the same state digest ($(digest "$w/a/plant.json"))" test -n "$(digest "$w/a/plant.json")" -a "$(digest "$w/a/plant.json")" = "$(digest "$w/b/plant.json")"
check "the states both logs hold are identical" python3 - "$w/a.csv" "$w/b.csv" <<'PY'
import sys
a, b = ({line.split(",")[1]: line for line in open(f)} for f in sys.argv[1:])
common = set(a) & set(b)
diff = [k for k in common if a[k] != b[k]]
print(f"# {len(common)} states in both logs, {len(diff)} differ")
sys.exit(len(common) < 1000 or bool(diff))
PY
finish
