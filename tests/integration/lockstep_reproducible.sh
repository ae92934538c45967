#!/usr/bin/env bash
# Lockstep is deterministic: two runs of the demo scenario on separate buses give the same
# state stream, bit for bit (positions, velocities, currents, applied voltages, faults).
source "$(dirname "$0")/common.bash"
w=$(workdir lockstep_reproducible)
for run in a b; do
  port=$([ $run = a ] && echo 7713 || echo 7714)
  bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/$run" --lcm-url "$(bus_url $port)" --duration 2.0 \
       --set controller.start_enabled=true || notok "run $run completes"
  # the plant republishes a state it is still waiting on: keep the first copy of each seq
  "$bin/rig-logcsv" "$w/$run/log.lcm" RIG_STATE | awk -F, '!seen[$2]++' > "$w/$run.csv"
done
rows=$(wc -l < "$w/a.csv")
echo "# $rows state rows per run"
check "2.0 s of sim time: 2001 states" test "$rows" = 2002
check "the two runs' state streams are identical" cmp -s "$w/a.csv" "$w/b.csv" \
  || { diff "$w/a.csv" "$w/b.csv" | head -3 | sed 's/^/# /'
       for run in a b; do echo "# $run: $("$bin/rig-logcsv" "$w/$run/log.lcm" RIG_STATUS | tail -1)"; done; }
finish
