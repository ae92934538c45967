#!/usr/bin/env bash
# The alpha-output law through the real processes (flexarm, linear model as in flexarm.md target
# 14b, lockstep): a pi/2 step of the
# reference; with the hub friction of TAB 7.1 the hub settles at 1.563 rad, the digest's value
# (flexarm.md: friction leaves a static error; the frictionless runs are in test_alpha_law); RIG_STATUS
# reports alpha, the model's alpha_c and the gauge-estimated tip deflection, which matches the
# plant's own tip deflection; an alpha at or above alpha_c - margin is refused by the controller.
source "$(dirname "$0")/common.bash"
w=$(workdir alpha_law)
url=$(bus_url 7722)
launch_complete "$w/run" flexarm --lockstep --lcm-url "$url" --duration 5 --set controller.start_enabled=true \
  --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear || notok "a complete run"
"$bin/rig-logcsv" "$w/run/states.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS > "$w/status.csv"
check "hub at 1.563 rad (1e-3) after 5 s; status: alpha 0.8 < alpha_c 0.8804; estimated tip = plant's (1e-4 m)" python3 - "$w" <<'PY'
import csv, math, sys
w = sys.argv[1]
st = list(csv.DictReader(open(f"{w}/states.csv")))
status = list(csv.DictReader(open(f"{w}/status.csv")))
last, s = st[-1], status[-1]
hub, tip = float(last["hub.position"]), float(last["aux0"])
est = float(s["tip_deflection"])
# the status is published at the state it answers: compare with that state's tip deflection
at = next(r for r in reversed(st) if r["utime"] == s["utime"])
print(f"# hub {hub:.5f} rad; alpha {float(s['alpha'])}, alpha_c {float(s['alpha_c']):.5f}; "
      f"tip deflection estimated {est:.3e} m, plant {float(at['aux0']):.3e} m")
sys.exit(not (abs(hub - 1.563) < 1e-3 and float(s["alpha"]) == 0.8 and abs(float(s["alpha_c"]) - 0.8804) < 1e-3
              and abs(est - float(at["aux0"])) < 1e-4))
PY
"$bin/rig-controller" --config "$here/config/flexarm.yaml" --lcm-url "$url" --set law.alpha.alpha=0.9 > /dev/null 2> "$w/err.txt"; rc=$?
echo "# $(head -1 "$w/err.txt")"
check "alpha = 0.9 >= alpha_c - margin: the controller refuses it (exit 2, names the key)" \
  bash -c "test $rc = 2 && grep -q 'law.alpha.alpha = 0.9' '$w/err.txt'"
finish
