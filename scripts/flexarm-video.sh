#!/usr/bin/env bash
# The strain-gauge overlay end to end, without a camera: runs the flexarm rig (lockstep, or real time)
# with a hub step (1 rad, ramped over 1 s from t = 0.5 s: the alpha law's passive filter
# differentiates the reference, and a bare step kicks the hub with ~800 N m, which the nonlinear
# model cannot follow), renders the run from the simulator's true state (rig-render), draws the
# gauges over it (rig-overlay), writes a snapshot and the plots (tools/plot/rig-plot.py), and
# prints one line.
#
#   scripts/flexarm-video.sh OUT_DIR [--real-time] [--lcm-url URL] [--duration S] [--size WxH]
#                                    [--start-ms MS] [--snapshot T] [--set KEY=VALUE]...
# --real-time: the run paced by the wall clock (launch.sh without --lockstep); the video is made
# from lcm-logger's log.lcm instead of the plant's own states.lcm.
# --set goes to the run and the renderer (the "true" arm, e.g. model.modes=4: a beam richer than
# the 3-mode model the overlay's estimator uses); the overlay uses config/flexarm.yaml as shipped.
# --start-ms: the video starts this much after the log (the overlay finds it with --auto-offset).
# OUT_DIR gets run/ (the logs), arm.avi (+ .csv, .mapping.yaml), annotated.avi, snapshot.png,
# tips.csv and plots/.
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${HILRIG_BIN:-$here/build/bin}
usage() { sed -n '9,17s/^# \{0,1\}//p' "$0"; exit "${1:-2}"; }
[ $# -ge 1 ] || usage 2
case "$1" in -h|--help) usage 0 ;; esac
out=$1; shift
url=${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0} duration=3 size=480x400 start=0 snapshot=0.6 sets=()
pacing=(--lockstep) states=states.lcm
while [ $# -gt 0 ]; do
  case "$1" in
    --real-time) pacing=() states=log.lcm ;;
    --lcm-url) url=$2; shift ;;
    --duration) duration=$2; shift ;;
    --size) size=$2; shift ;;
    --start-ms) start=$2; shift ;;
    --snapshot) snapshot=$2; shift ;;
    --set) sets+=(--set "$2"); shift ;;
    -h|--help) usage 0 ;;
    *) echo "flexarm-video: unknown option '$1'" >&2; usage 2 ;;
  esac
  shift
done
config=$here/config/flexarm.yaml
mkdir -p "$out" || exit 1
step() { echo "flexarm-video: $1 failed; see above${2:+ and $2}" >&2; exit 1; }

printf 'time,hub\n0,0\n0.5,0\n1.5,1.0\n1000,1.0\n' > "$out/hub-step.csv"
bash "$here/scripts/launch.sh" flexarm "${pacing[@]}" --out "$out/run" --lcm-url "$url" --duration "$duration" \
  --set controller.start_enabled=true --set teleop.script="$out/hub-step.csv" "${sets[@]}" || step "the run" "$out/run/*.log"
"$bin/rig-render" --config "$config" "${sets[@]}" --log "$out/run/$states" --out "$out/arm.avi" --size "$size" \
  --start-ms "$start" 2> "$out/render.log" || { cat "$out/render.log" >&2; step "rig-render"; }
offset=(--offset-ms 0)
[ "$start" != 0 ] && offset=(--auto-offset)
"$bin/rig-overlay" --config "$config" --video "$out/arm.avi" --log "$out/run/$states" \
  --mapping "$out/arm.avi.mapping.yaml" "${offset[@]}" --out "$out/annotated.avi" --snapshot "$snapshot" \
  --png "$out/snapshot.png" --tips "$out/tips.csv" 2> "$out/overlay.log" || { cat "$out/overlay.log" >&2; step "rig-overlay"; }
python=$here/build/venv/bin/python
[ -x "$python" ] || python=python3
"$python" "$here/tools/plot/rig-plot.py" "$out/run" --config "$config" "${sets[@]}" --set teleop.script="$out/hub-step.csv" \
  --out "$out/plots" > "$out/plot.log" 2>&1 || { cat "$out/plot.log" >&2; step "rig-plot"; }

# how far the gauges' tip is from the true one, in the frames both have
python3 - "$out" <<'PY'
import csv, math, sys
out = sys.argv[1]
true = {r["frame"]: r for r in csv.DictReader(open(f"{out}/arm.avi.csv"))}
est = [r for r in csv.DictReader(open(f"{out}/tips.csv")) if r["tip_u"]]
err = [math.hypot(float(r["tip_u"]) - float(true[r["frame"]]["tip_u"]), float(r["tip_v"]) - float(true[r["frame"]]["tip_v"]))
       for r in est if r["frame"] in true]
within = 100 * sum(e <= 3 for e in err) / len(err)
print(f"flexarm-video: {out}/annotated.avi ({len(est)} frames), {out}/snapshot.png, {out}/plots/*.png; "
      f"gauge tip vs true tip: max {max(err):.2f} px, {within:.1f} % of frames within 3 px")
PY
