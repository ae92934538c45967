#!/usr/bin/env bash
# make demo: the probe axis R1 on the default scenario (a 10 degree step, then a scan), in
# lockstep, twice: with the configured supply voltage, then with the amplifier unsaturated
# (what the linear design predicts). Writes build/demo/{log.lcm,summary.json} and prints the
# summary. REALTIME=1 runs the configured case at 1 kHz instead of lockstep.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
out=$here/build/demo
url=${DEMO_LCM_URL:-udpm://239.255.76.67:7670?ttl=0}
mode=--lockstep kind=lockstep
[ "${REALTIME:-0}" = 1 ] && mode= kind=realtime
duration=5.0

run() {   # run NAME EXTRA-ARGS...: one launch into $out/NAME
  local name=$1; shift
  bash "$here/scripts/launch.sh" probe-r1 $mode --out "$out/$name" --lcm-url "$url" --duration $duration \
       --set controller.start_enabled=true "$@" \
    || { echo "demo: the $name run failed; logs in $out/$name" >&2; exit 1; }
  local states=()   # in lockstep the plant's own record of every state (lossless)
  [ -f "$out/$name/states.lcm" ] && states=(--states "$out/$name/states.lcm")
  "$here/build/bin/rig-summary" --log "$out/$name/log.lcm" "${states[@]}" --label "$name" --json "$out/$name/summary.json"
}

rm -rf "$out"; mkdir -p "$out"
line_cfg=$(run configured)
mode=--lockstep   # the unsaturated reference is always the deterministic one
line_lin=$(run unsaturated --set model.motor.supply_voltage=1e6 --set controller.speed.limit=1e6 \
                           --set controller.position.limit=1e6)
cp "$out/configured/log.lcm" "$out/log.lcm"
[ -f "$out/configured/states.lcm" ] && cp "$out/configured/states.lcm" "$out/states.lcm"
{
  printf '{"rig":"probe-r1","mode":"%s","log":"build/demo/log.lcm",\n' "$kind"
  printf ' "configured":%s,\n' "$(cat "$out/configured/summary.json")"
  printf ' "unsaturated":%s}\n' "$(cat "$out/unsaturated/summary.json")"
} > "$out/summary.json"
echo "$line_cfg"
echo "$line_lin"
echo "demo: log $out/log.lcm, summary $out/summary.json"
