#!/usr/bin/env bash
# make demo [RIG=probe-r1|probe|flexarm]: one rig end to end, in lockstep.
#   probe-r1 (default): the probe axis R1 on the default scenario (a 10 degree step, then a
#     scan), twice: with the configured supply voltage, then with the amplifier unsaturated
#     (what the linear design predicts). Writes build/demo/{log.lcm,summary.json,plots/} and
#     prints the summary. REALTIME=1 runs the configured case at 1 kHz instead of lockstep.
#   probe: tele-echography: rig-teleop plays the expert's scan (config/scenarios/probe-scan.csv)
#     to the probe law; prints the orientation tracking error (RMS, max) and the contact-force
#     error. Writes build/demo/probe/.
#   flexarm: the flexible arm under the alpha law, rendered to video with the strain gauges
#     drawn over it (scripts/flexarm-video.sh). Writes build/demo/flexarm/.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${HILRIG_BIN:-$here/build/bin}   # make demo: the build it made (SAN=1: build/san/bin)
out=$here/build/demo
url=${DEMO_LCM_URL:-udpm://239.255.76.67:7670?ttl=0}
mode=--lockstep kind=lockstep
[ "${REALTIME:-0}" = 1 ] && mode= kind=realtime
duration=5.0
plot() {   # plot RIG RUN-DIR: the main plots, in the project's Python
  "$here/build/venv/bin/python" "$here/tools/plot/rig-plot.py" --config "$here/config/$1.yaml" "$2" --out "$2/plots" >/dev/null \
    || { echo "demo: the plots of $2 failed" >&2; exit 1; }
}

case "${RIG:-probe-r1}" in
  probe-r1) ;;
  probe)
    rm -rf "$out/probe"
    bash "$here/scripts/launch.sh" probe --lockstep --out "$out/probe" --lcm-url "$url" --duration 8 \
         --set controller.start_enabled=true --set controller.law=probe --set teleop.script=scenarios/probe-scan.csv \
      || { echo "demo: the probe run failed; logs in $out/probe" >&2; exit 1; }
    "$bin/rig-scansummary" --log "$out/probe/log.lcm" --states "$out/probe/states.lcm" --config "$here/config/probe.yaml" \
      --json "$out/probe/summary.json"
    plot probe "$out/probe"
    echo "demo: logs in $out/probe, summary $out/probe/summary.json, plots $out/probe/plots/"
    exit 0 ;;
  flexarm)
    bash "$here/scripts/flexarm-video.sh" "$out/flexarm" --lcm-url "$url"
    echo "demo: $out/flexarm: annotated.avi (the overlay), arm.avi (rendered), snapshot.png, plots/"
    exit 0 ;;
  *) echo "demo: RIG=${RIG}: no demo for it (known: probe-r1 probe flexarm)" >&2; exit 2 ;;
esac

run() {   # run NAME EXTRA-ARGS...: one launch into $out/NAME
  local name=$1; shift
  bash "$here/scripts/launch.sh" probe-r1 $mode --out "$out/$name" --lcm-url "$url" --duration $duration \
       --set controller.start_enabled=true "$@" \
    || { echo "demo: the $name run failed; logs in $out/$name" >&2; exit 1; }
  local states=()   # in lockstep the plant's own record of every state (lossless)
  [ -f "$out/$name/states.lcm" ] && states=(--states "$out/$name/states.lcm")
  "$bin/rig-summary" --log "$out/$name/log.lcm" "${states[@]}" --label "$name" --json "$out/$name/summary.json"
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
plot probe-r1 "$out/configured"
mv "$out/configured/plots" "$out/plots"
echo "$line_cfg"
echo "$line_lin"
echo "demo: log $out/log.lcm, summary $out/summary.json, plots $out/plots/"
