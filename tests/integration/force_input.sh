#!/usr/bin/env bash
# A patient force reaches a simulated exo2 through RIG_FORCE (rig-force), real time, open loop
# at the holding torques: before it the arm holds still, from it the plant reports the force at
# B and the arm yields the way the model's force gain says (Z_F < 0 with q0 = (0.6, 0.7)).
# A force the model does not have is refused.
source "$(dirname "$0")/common.bash"
w=$(workdir force_input)
url=$(bus_url 7719)
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
lcm-logger --lcm-url="$url" --quiet --force "$w/log.lcm" > /dev/null 2>&1 & pids+=($!)
sleep 0.3
"$bin/rig-plant" --config "$here/config/exo2.yaml" --open-loop --lcm-url "$url" --set plant.duration_s=1.5 \
  --set plant.scenario=scenarios/exo2-hold.csv --set model.initial.gamma=0.6 --set model.initial.delta=0.7 \
  --stats "$w/plant.json" 2> "$w/plant.log" & plant=$!; pids+=($plant)
sleep 0.3
"$bin/rig-force" --lcm-url "$url" Z_F=-20
"$bin/rig-force" --lcm-url "$url" NOT_A_FORCE=1
wait $plant; rc=$?
sleep 0.5
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null
check "plant ran (status $rc)" test "$rc" = 0
"$bin/rig-logcsv" "$w/log.lcm" RIG_STATE > "$w/states.csv"
check "the force appears at B and the arm moves under it" python3 - "$w/states.csv" "$w/plant.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
stats = json.load(open(sys.argv[2]))
applied = [r for r in rows if float(r["force1"]) != 0]
if not applied:
    sys.exit("no state shows the force")
t0 = int(applied[0]["utime"])
before = [r for r in rows if int(r["utime"]) < t0]
after = [r for r in rows if int(r["utime"]) >= t0 + 200000]
# model: q'' = A^-1 (C_a - B q' - C - Q F): at the holding torques only the force moves the arm;
# Z_F = -20 N: delta'' = H~(z_F)[1] * (-20) = +908 rad/s^2 at first (H~(z_F) = (3.86, -45.42) per N)
still = max(abs(float(r["delta.velocity"])) for r in before)
moved = float(after[0]["delta.velocity"]) if after else 0.0
print(f"# force from utime {t0}: {applied[0]['force1']} N on Z_F; |delta rate| before <= {still:.2e}, 0.2 s after {moved:.3f} rad/s;"
      f" plant refused {stats['rejected_forces']} RIG_FORCE (one named NOT_A_FORCE)")
ok = stats["rejected_forces"] == 1 and all(float(r["force1"]) == -20 for r in rows if int(r["utime"]) >= t0) and still < 0.05 and moved > 0.5
sys.exit(not ok)
PY
finish
