#!/usr/bin/env bash
# Every rig's model runs in the plant, in lockstep and open loop (actuators from the rig's
# config/scenarios/<rig>-open-loop.csv), and two runs in a row publish bit-identical state
# streams (the plant's FNV-1a digest of every state it published).
source "$(dirname "$0")/common.bash"
w=$(workdir models_lockstep)
url=$(bus_url 7718)
for cfg in "$here"/config/*.yaml; do
  rig=$(basename "$cfg" .yaml)
  sets=(--set plant.duration_s=2)
  [ -f "$here/config/scenarios/$rig-open-loop.csv" ] && sets+=(--set "plant.scenario=scenarios/$rig-open-loop.csv")
  for run in a b; do
    "$bin/rig-plant" --config "$cfg" --lockstep --open-loop --lcm-url "$url" "${sets[@]}" \
      --stats "$w/$rig-$run.json" 2> "$w/$rig-$run.log" || notok "$rig: plant run $run (see $w/$rig-$run.log)"
  done
  check "$rig: 2001 states, the same digest twice ($(sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$w/$rig-a.json" 2>/dev/null))" \
    python3 - "$w/$rig-a.json" "$w/$rig-b.json" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
sys.exit(not (a["states"] == 2001 and a["state_digest"] == b["state_digest"]))
PY
done
finish
