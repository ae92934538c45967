#!/usr/bin/env bash
# teleop.loop: a 0.8 s script played three times over in lockstep; every target equals the one
# a cycle earlier (bit for bit), the stream never ends or jumps, and the axis tracks each cycle
# alike (its position a cycle apart agrees to 1e-3 rad once the first cycle's start is past).
source "$(dirname "$0")/common.bash"
w=$(workdir teleop_loop)
launch_complete "$w/run" probe-r1 --lockstep --lcm-url "$(bus_url 7730)" --duration 2.4 \
  --set controller.start_enabled=true --set teleop.script=scenarios/probe-r1-loop.csv --set teleop.loop=true \
  || notok "a complete run"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_JOINT_TARGET > "$w/targets.csv"
"$bin/rig-logcsv" "$w/run/states.lcm" RIG_STATE > "$w/states.csv"
check "targets repeat every 0.8 s exactly; states a cycle apart within 1e-3 rad" python3 - "$w" <<'PY'
import csv, sys
w = sys.argv[1]
cycle = 800000
t = {int(r["utime"]): float(r["R1.position"]) for r in csv.DictReader(open(f"{w}/targets.csv"))}
pairs = [(u, u - cycle) for u in t if u - cycle in t]
worst = max(abs(t[a] - t[b]) for a, b in pairs)
last = max(t)
s = {int(r["utime"]): float(r["R1.position"]) for r in csv.DictReader(open(f"{w}/states.csv"))}
sp = [(u, u - cycle) for u in s if u - cycle in s and u - cycle >= 100000]
sworst = max(abs(s[a] - s[b]) for a, b in sp)
print(f"# {len(t)} targets up to {last / 1e6:.2f} s; {len(pairs)} a cycle apart, largest difference {worst:.3g}; "
      f"states a cycle apart: largest difference {sworst:.3g} rad")
sys.exit(not (worst == 0 and len(pairs) > 150 and last >= 2.3e6 and sworst < 1e-3))
PY
finish
