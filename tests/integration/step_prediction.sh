#!/usr/bin/env bash
# The 10 degree step on the probe axis, real processes in lockstep with the amplifier
# unsaturated, against the independent linear prediction (predict_step.py): 5 % response time
# within 5 %, and the whole trajectory within 1 % of the step. Then the configured 24 V run:
# saturated, so slower than the linear loop, and the voltage stays within the supply.
source "$(dirname "$0")/common.bash"
w=$(workdir step_prediction)
url=$(bus_url 7711)
unsat=(--set model.motor.supply_voltage=1e6 --set controller.speed.limit=1e6 --set controller.position.limit=1e6)

"$bin/rig-plant" --config "$here/config/probe-r1.yaml" "${unsat[@]}" --print-config > "$w/config.txt"
python3 "$here/tests/integration/predict_step.py" < "$w/config.txt" > "$w/predicted.csv"
read -r pred_line < "$w/predicted.csv"
pred_t5=$(sed -n 's/^t5_s=\([^ ]*\).*/\1/p' <<<"$pred_line")
echo "# predicted: $pred_line"

bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/unsat" --lcm-url "$url" --duration 1.0 \
     --set controller.start_enabled=true "${unsat[@]}" \
  && ok "unsaturated run completes" || notok "unsaturated run completes"
"$bin/rig-summary" --log "$w/unsat/log.lcm" --states "$w/unsat/states.lcm" --json "$w/unsat.json" > "$w/unsat.txt"
echo "# rig: $(cat "$w/unsat.txt")"
rig_t5=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["step"]["t5_s"])' "$w/unsat.json")
check "t5 rig $rig_t5 s vs linear prediction $pred_t5 s within 5 %" \
  python3 -c 'import sys; r,p=map(float,sys.argv[1:]); sys.exit(abs(r-p) > 0.05*p)' "$rig_t5" "$pred_t5"

"$bin/rig-logcsv" "$w/unsat/states.lcm" RIG_STATE > "$w/unsat_states.csv"
check "trajectory within 1 % of the step of the prediction, every tick to 1 s" python3 - "$w/unsat_states.csv" "$w/predicted.csv" <<'PY'
import csv, math, sys
rig = {}
with open(sys.argv[1]) as f:
    for row in csv.DictReader(f):
        rig[int(row["utime"])] = float(row["R1.position"])
pred = {}
with open(sys.argv[2]) as f:
    next(f)
    for line in f:
        t, q = line.split(",")
        pred[round(float(t) * 1e6)] = float(q)
common = sorted(set(rig) & set(pred))
worst = max(abs(rig[t] - pred[t]) for t in common)
print(f"# {len(common)} ticks compared, worst |q_rig - q_pred| = {math.degrees(worst):.2e} deg")
sys.exit(not (len(common) >= 900 and worst < 0.01 * math.radians(10)))   # the logger may miss a few
PY

# the same loop with the speed PI in the drive (controller.speed_loop = drive: the controller
# sends speed references, the plant's drive closes the speed loop on the motor)
drive=(--set controller.speed_loop=drive --set plant.drive.speed.kp=0.551 --set plant.drive.speed.ki=4.0
       --set plant.drive.speed.limit=1e6)
launch_complete "$w/drive" probe-r1 --lockstep --lcm-url "$url" --duration 1.0 \
     --set controller.start_enabled=true "${unsat[@]}" "${drive[@]}" || notok "drive speed loop run completes"
"$bin/rig-summary" --log "$w/drive/log.lcm" --states "$w/drive/states.lcm" --json "$w/drive.json" > "$w/drive.txt"
echo "# speed loop in the drive: $(cat "$w/drive.txt")"
drive_t5=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["step"]["t5_s"])' "$w/drive.json")
check "speed loop in the drive: t5 $drive_t5 s within 5 % of the prediction, commands in MODE_VELOCITY" bash -c \
  "python3 -c 'import sys; r,p=map(float,sys.argv[1:]); sys.exit(abs(r-p) > 0.05*p)' $drive_t5 $pred_t5 && \
   '$bin/rig-logcsv' '$w/drive/log.lcm' RIG_COMMAND | awk -F, 'NR > 2 && \$4 != 4 { bad = 1 } END { exit bad }'"

bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/sat" --lcm-url "$url" --duration 1.0 \
     --set controller.start_enabled=true \
  && ok "configured (24 V) run completes" || notok "configured (24 V) run completes"
"$bin/rig-summary" --log "$w/sat/log.lcm" --states "$w/sat/states.lcm" --json "$w/sat.json" > "$w/sat.txt"
echo "# rig at 24 V: $(cat "$w/sat.txt")"
check "24 V: saturated, slower than the linear loop, |u| <= 24 V" python3 - "$w/sat.json" "$pred_t5" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
sys.exit(not (s["step"]["t5_s"] > 1.2 * float(sys.argv[2]) and abs(s["peak_voltage"] - 24.0) < 1e-9))
PY
finish
