#!/usr/bin/env bash
# The cascade on the probe holder's three rotary axes (config/probe.yaml, real processes in
# lockstep): a 10 degree step on R1, R2 and R3 at once. Unsaturated, each axis' 5 % response
# time matches the independent linear prediction of predict_step.py for its motor and gains
# (within 5 %); at the configured 24 V each is saturated, slower, with no overshoot.
source "$(dirname "$0")/common.bash"
w=$(workdir probe_cascade)
url=$(bus_url 7721)
unsat=(--set model.motor.supply_voltage=1e6 --set controller.speed.limit=1e6 --set controller.position.limit=1e6)
# the axes share axis 1's motor, reducer and J_eq in config/probe.yaml: probe-r1's prediction is theirs
"$bin/rig-plant" --config "$here/config/probe-r1.yaml" "${unsat[@]}" --print-config > "$w/config.txt"
python3 "$here/tests/integration/predict_step.py" < "$w/config.txt" > "$w/predicted.csv"
pred=$(sed -n '1s/^t5_s=\([^ ]*\).*/\1/p' "$w/predicted.csv")
echo "# predicted t5 $pred s"
for run in unsat sat; do
  extra=(); [ $run = unsat ] && extra=("${unsat[@]}")
  launch_complete "$w/$run" probe --lockstep --lcm-url "$url" --duration 1 --set controller.start_enabled=true \
    --set teleop.script=scenarios/probe-steps.csv "${extra[@]}" || notok "$run: a complete run"
  for j in 0 1 2; do
    "$bin/rig-summary" --log "$w/$run/log.lcm" --states "$w/$run/states.lcm" --joint $j --json "$w/$run-$j.json" | sed 's/^/# /'
  done
done
check "unsaturated: each axis' t5 within 5 % of the prediction" python3 - "$w" "$pred" <<'PY'
import json, sys
w, pred = sys.argv[1], float(sys.argv[2])
t5 = [json.load(open(f"{w}/unsat-{j}.json"))["step"]["t5_s"] for j in range(3)]
print(f"# t5 R1 R2 R3 = {t5}")
sys.exit(not all(abs(t - pred) <= 0.05 * pred for t in t5))
PY
check "24 V: saturated (slower than linear, |u| = 24 V), no overshoot, the three axes alike" python3 - "$w" "$pred" <<'PY'
import json, sys
w, pred = sys.argv[1], float(sys.argv[2])
s = [json.load(open(f"{w}/sat-{j}.json")) for j in range(3)]
t5 = [x["step"]["t5_s"] for x in s]
print(f"# t5 R1 R2 R3 = {t5}, overshoot {[x['step']['overshoot_pct'] for x in s]}")
sys.exit(not (all(t > 1.2 * pred for t in t5) and max(t5) - min(t5) < 0.002
              and all(x["step"]["overshoot_pct"] < 0.5 and abs(x["peak_voltage"] - 24) < 1e-9 for x in s)))
PY
finish
