#!/usr/bin/env bash
# Co-manipulation on the real processes in lockstep (twolink, controller.law = comanip): a human
# pushes the tip with F_x = 5 N from 0.5 s to 3 s. From the logged joint states (tip kinematics
# X = l1 u(q1) + l2 u(q2), written here): the tip speed never exceeds V0 (target 15), it moves
# along the force in cruise (colinearity, target 5), the automaton starts and stops once each
# (no chattering) at the filtered force's threshold crossings (target 3: 1 N up, 0.75 N down,
# 20 Hz first-order filter, computed here), and the path is V0 (t_fall - t_rise).
source "$(dirname "$0")/common.bash"
w=$(workdir comanip)
url=$(bus_url 7723)
launch_complete "$w/run" twolink --lockstep --no-teleop --lcm-url "$url" --duration 5 \
  --set controller.start_enabled=true --set plant.scenario=scenarios/twolink-human.csv || notok "a complete run"
"$bin/rig-logcsv" "$w/run/states.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS > "$w/status.csv"
check "speed <= V0, colinear with F, one rise and one fall at the predicted times, path V0 (tf - tr)" python3 - "$w" <<'PY'
import csv, math, sys
w = sys.argv[1]
l1, l2, V0, fth, fth_minus, hz = 5.0, 4.0, 0.1, 1.0, 0.75, 20.0
rows = list(csv.DictReader(open(f"{w}/states.csv")))
status = list(csv.DictReader(open(f"{w}/status.csv")))
def tip(r):
    q1, q2 = float(r["q1.position"]), float(r["q2.position"])
    return (l1 * math.cos(q1) + l2 * math.cos(q2), l1 * math.sin(q1) + l2 * math.sin(q2))
def vel(r):
    q1, q2, d1, d2 = (float(r[k]) for k in ("q1.position", "q2.position", "q1.velocity", "q2.velocity"))
    return (-l1 * math.sin(q1) * d1 - l2 * math.sin(q2) * d2, l1 * math.cos(q1) * d1 + l2 * math.cos(q2) * d2)
t = [int(r["utime"]) * 1e-6 for r in rows]
v = [vel(r) for r in rows]
speed = [math.hypot(*x) for x in v]
tau = 1 / (2 * math.pi * hz)
t_rise = 0.5 + tau * math.log(5 / (5 - fth))      # filtered F = 5 (1 - e^(-t/tau))
t_fall = 3.0 + tau * math.log(5 / fth_minus)       # filtered F = 5 e^(-t/tau)
cruise = [i for i in range(len(t)) if t_rise + 0.35 < t[i] < t_fall - 0.05]
angle = max(abs(math.atan2(v[i][1], v[i][0])) for i in cruise)
# the generator's profile from the events (the first tick at or after each crossing):
# V0 b(s) in the rise, V0 (1 - b(s)) in the fall, b(s) = 10 s^3 - 15 s^4 + 6 s^5, 0.3 s each
tr = math.ceil(t_rise * 1000 - 1e-9) / 1000
tf = math.ceil(t_fall * 1000 - 1e-9) / 1000
b = lambda x: 10 * x**3 - 15 * x**4 + 6 * x**5
def profile(x):
    if x < tr: return 0.0
    if x < tr + 0.3: return V0 * b((x - tr) / 0.3)
    if x < tf: return V0
    if x < tf + 0.3: return V0 * (1 - b((x - tf) / 0.3))
    return 0.0
track = max(abs(speed[i] - profile(t[i])) for i in range(len(t)))
path = math.hypot(tip(rows[-1])[0] - tip(rows[0])[0], tip(rows[-1])[1] - tip(rows[0])[1])
s = status[-1]
print(f"# max tip speed {max(speed):.6f} m/s (V0 {V0}); direction in cruise within {angle:.2e} rad of F")
print(f"# events predicted at {t_rise:.4f} s and {t_fall:.4f} s: the tip speed follows the profile from them within {track:.2e} m/s;"
      f" rises {s['rises']}, falls {s['falls']}; path {path:.5f} m vs V0 (tf - tr) = {V0 * (t_fall - t_rise):.5f} m")
ok = max(speed) <= V0 * (1 + 1e-3) and angle < 1e-3
ok &= track < 0.05 * V0
ok &= s["rises"] == "1" and s["falls"] == "1" and s["speed_violations"] == "0"
ok &= abs(path - V0 * (t_fall - t_rise)) < 0.002
sys.exit(not ok)
PY
"$bin/rig-controller" --config "$here/config/twolink.yaml" --set law.rttg.V0=0.3 > /dev/null 2> "$w/err.txt"; rc=$?
echo "# $(cat "$w/err.txt")"
check "V0 = 0.3 m/s (over the ISO 10218 0.25 m/s) is refused, naming the key" bash -c "test $rc = 2 && grep -q 'law.rttg.V0 = 0.3' '$w/err.txt'"
finish
