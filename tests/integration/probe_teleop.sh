#!/usr/bin/env bash
# Tele-echography end to end in lockstep: rig-teleop streams an expert's probe scan
# (config/scenarios/probe-scan.csv: psi, theta, phi, force, engage) on RIG_PROBE_TARGET; the
# controller's probe law maps it through the inverse geometric model onto R1-R3 and presses T
# to the force set-point. From the plant's own record: the orientation tracking error (rotation
# angle between the scan's and the achieved probe frame, computed here from the ZXZ angles) and
# the contact-force error, reported; bounded at 1 deg RMS / 3 deg max and 0.1 N.
source "$(dirname "$0")/common.bash"
w=$(workdir probe_teleop)
url=$(bus_url 7726)
launch_complete "$w/run" probe --lockstep --lcm-url "$url" --duration 8 --set controller.start_enabled=true \
  --set controller.law=probe --set teleop.script=scenarios/probe-scan.csv || notok "a complete run"
"$bin/rig-logcsv" "$w/run/states.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS > "$w/status.csv"
check "orientation error RMS < 1 deg, max < 3 deg after engagement; contact force within 0.1 N of 3 N" \
  python3 - "$w" "$here/config/scenarios/probe-scan.csv" <<'PY'
import bisect, csv, math, sys
w, scan = sys.argv[1], sys.argv[2]
rows = [l.strip().split(",") for l in open(scan) if l[0].isdigit()]
ts = [float(r[0]) for r in rows]
def at(t):   # the scan, linearly interpolated, as the teleop samples it
    i = min(max(bisect.bisect_right(ts, t) - 1, 0), len(ts) - 2)
    f = min(max((t - ts[i]) / (ts[i + 1] - ts[i]), 0), 1)
    return [float(rows[i][k]) + f * (float(rows[i + 1][k]) - float(rows[i][k])) for k in range(1, 5)]
def rot(p, t, f):
    cp, sp, ct, st, cf, sf = math.cos(p), math.sin(p), math.cos(t), math.sin(t), math.cos(f), math.sin(f)
    return [[cp * cf - sp * ct * sf, -cp * sf - sp * ct * cf, sp * st],
            [sp * cf + cp * ct * sf, -sp * sf + cp * ct * cf, -cp * st],
            [st * sf, st * cf, ct]]
errs, ferr = [], []
for r in csv.DictReader(open(f"{w}/states.csv")):
    t = int(r["utime"]) * 1e-6
    if t < 1.0:
        continue
    p, th, ph, force = at(t)
    a, b = rot(p, th, ph), rot(float(r["aux0"]), float(r["aux1"]), float(r["aux2"]))
    tr = sum(a[k][i] * b[k][i] for i in range(3) for k in range(3))
    errs.append(math.degrees(math.acos(max(-1, min(1, (tr - 1) / 2)))))
    if t > 6.5:   # T first travels 10 mm to the skin at force_gain * 3 N = 6 mm/s, then tau = 0.5 s
        ferr.append(abs(float(r["force0"]) - force))
rms = math.sqrt(sum(e * e for e in errs) / len(errs))
s = list(csv.DictReader(open(f"{w}/status.csv")))[-1]
print(f"# orientation error after 1 s: RMS {rms:.3f} deg, max {max(errs):.3f} deg; contact force error max {max(ferr):.4f} N "
      f"(after 6.5 s); engaged {s['engaged']}")
sys.exit(not (rms < 1 and max(errs) < 3 and max(ferr) < 0.1 and float(s["engaged"]) == 1))
PY
# lockstep is deterministic with a probe stream too: the stream promises its next target and the
# law takes the one in effect at the state's time, whatever the scheduling
bash "$here/scripts/launch.sh" probe --lockstep --lcm-url "$url" --duration 8 --out "$w/again" --no-logger \
  --set controller.start_enabled=true --set controller.law=probe --set teleop.script=scenarios/probe-scan.csv >/dev/null 2>&1
digest() { grep -o '"state_digest":"[^"]*"' "$1/plant.json"; }
echo "# state digests: $(digest "$w/run") and $(digest "$w/again")"
check "two lockstep runs of the scan: identical state digests" bash -c "[ -n \"$(digest "$w/run")\" ] && [ \"$(digest "$w/run")\" = \"$(digest "$w/again")\" ]"
finish
