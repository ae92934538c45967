#!/usr/bin/env bash
# The thesis' nominal penducobot run on the real processes in lockstep (comanipulation.md
# target 9): the RTTG at omega0 = 0.2 rad/s (V0 = 1 m/s at L = 5 m: over the ISO bound, so this
# reproduction raises law.rttg.speed_limit explicitly), thresholds +-4.475 N, eps 0.6 / 0.3 s, a
# CCW push for t in [1, 6] s; model inversion + pole placement. The final angle is
# -45 deg + omega0 (eps_r/2 + (6 - 1 - eps_r) + eps_f/2) = 10.577 deg (closed form, here), with
# one rise, one fall, and the pendulum left hanging still.
source "$(dirname "$0")/common.bash"
w=$(workdir penducobot_rttg)
url=$(bus_url 7724)
launch_complete "$w/run" penducobot --lockstep --no-teleop --lcm-url "$url" --duration 9 \
  --set controller.start_enabled=true --set plant.scenario=scenarios/penducobot-ccw.csv \
  --set law.rttg.V0=1.0 --set law.rttg.speed_limit=1.0 --set law.rttg.filter_hz=0 || notok "a complete run"
"$bin/rig-logcsv" "$w/run/states.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS > "$w/status.csv"
check "final theta 10.577 deg (1e-3 deg), one rise and one fall, the arm at rest" python3 - "$w" <<'PY'
import csv, math, sys
w = sys.argv[1]
omega0, er, ef = 0.2, 0.6, 0.3
expected = -45 + math.degrees(omega0 * (er / 2 + (6 - 1 - er) + ef / 2))
rows = list(csv.DictReader(open(f"{w}/states.csv")))
s = list(csv.DictReader(open(f"{w}/status.csv")))[-1]
theta = math.degrees(float(rows[-1]["theta.position"]))
rate = float(rows[-1]["theta.velocity"])
print(f"# final theta {theta:.5f} deg (closed form {expected:.5f}); rate {rate:.2e} rad/s; rises {s['rises']}, falls {s['falls']}")
sys.exit(not (abs(theta - expected) < 1e-3 and s["rises"] == "1" and s["falls"] == "1" and abs(rate) < 1e-4))
PY
finish
