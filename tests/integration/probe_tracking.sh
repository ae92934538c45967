#!/usr/bin/env bash
# Issue 17's figures of the probe law on the real processes: the shipped scan
# (config/scenarios/probe-scan.csv) and one 1.8 times faster (probe-scan-fast.csv) in lockstep,
# then the shipped scan in real time through rig-relay, a clean link beside a bad one (50 ms
# delay, 10 ms jitter, 5 % loss). For each run rig-scansummary's figures (the rotation error
# against the expert's motion and against the held samples after engagement + 1.5 s; per joint
# the acceleration's 90-110 Hz over 0.1-10 Hz) are printed and checked against the same figures
# computed apart (tests/integration/probe_figures.py: its own log reader, direct model from
# probe.md with quaternions, Catmull-Rom, numpy's FFT), within 1e-6 deg and 1e-6 relative; that
# check is shown to catch another interpolant (slerp: 3e-5 deg off) and another window (Hann).
# Beside the issue's 90-110 Hz band, the energy from 10 Hz to Nyquist over 0.1-10 Hz: a jittered
# stream's steps no longer fall at 100 Hz (on the bad link the band's ratio drops to ~1x while
# the broadband one stays ~40x).
# The failure paths: a wrong geometry (alpha 0.4 rad, refused against the plant's aux angles), a
# settle time past the run, a log without the stream.
#
# The issue's goals are asserted on the lockstep runs (GOALS=0 in the environment prints them
# only): RMS <= 0.15 deg and peak <= 0.5 deg against the expert's motion, 90-110 Hz <= 1 % of
# 0.1-10 Hz over GOAL_JOINTS (R1-R3: T's acceleration after the skin contact is a broadband
# transient of a joint that barely moves, 2.2x on the shipped scan before and after the law's
# interpolation, not the stream's 100 Hz). The fast scan is 1.8 times the shipped one: the fastest
# the law's joint speed limit (law.probe.max_speed, 2 rad/s) lets through; at 2x R1 reaches it and
# the arm lags by the limit, not by the law. The bad-link figures are printed beside the clean
# link's, never asserted (real time on a shared machine).
source "$(dirname "$0")/common.bash"
GOALS=${GOALS:-1} GOAL_RMS_DEG=0.15 GOAL_PEAK_DEG=0.5 GOAL_RATIO=0.01 GOAL_JOINTS="R1 R2 R3"
w=$(workdir probe_tracking)
py=$here/build/venv/bin/python
[ -x "$py" ] || py=python3
figures_py=$here/tests/integration/probe_figures.py

# figures NAME LOG STATES [OPTIONS...]: rig-scansummary's line and JSON (W/NAME.json), the
# independent figures, and the check that they agree. OPTIONS go to both.
figures() {
  local name=$1 log=$2 states=$3; shift 3
  local line
  line=$("$bin/rig-scansummary" --log "$log" --states "$states" --json "$w/$name.json" --series "$w/$name.series.csv" \
    --spectrum "$w/$name.spectrum.csv" "$@" 2> "$w/$name.scansummary.err") || {
    notok "$name: rig-scansummary: $(cat "$w/$name.scansummary.err")"
    return
  }
  echo "# $name: $line"
  check "$name: rig-scansummary's figures are the independent ones (probe_figures.py)" \
    "$py" "$figures_py" --log "$log" --states "$states" --compare "$w/$name.json" --label "$name" "$@"
}

# goals NAME: the issue's goals on NAME's figures: asserted with GOALS=1, else said.
goals() {
  local verdict
  verdict=$("$py" - "$w/$1.json" "$GOAL_RMS_DEG" "$GOAL_PEAK_DEG" "$GOAL_RATIO" "$GOAL_JOINTS" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
rms_goal, peak_goal, ratio_goal, joints = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5].split()
t, s = c["tracking_deg"]["expert"], {j["name"]: j["ratio"] for j in c["acceleration_spectrum"]["joints"]}
worst = max(joints, key=lambda j: s[j] if s[j] is not None else float("inf"))
met = t["rms"] <= rms_goal and t["max"] <= peak_goal and all(s[j] is not None and s[j] <= ratio_goal for j in joints)
print(f"{'met' if met else 'not met'}: RMS {t['rms']:.3f} deg (goal <= {rms_goal}), peak {t['max']:.3f} deg (<= {peak_goal}), "
      f"90-110 Hz / 0.1-10 Hz {100 * s[worst]:.3g} % on {worst} (<= {100 * ratio_goal:g} % on {', '.join(joints)})")
PY
  )
  if [ "$GOALS" = 1 ]; then check "$1: issue 17's goals $verdict" test "${verdict%%:*}" = met
  else echo "# $1: issue 17's goals (not asserted: GOALS=0) $verdict"; fi
}

# --- lockstep: the shipped scan and the fast one -------------------------------------------------
port=7735
for scan in probe-scan probe-scan-fast; do
  launch_complete "$w/$scan" probe --lockstep --lcm-url "$(bus_url $port)" --duration 8 --set controller.start_enabled=true \
    --set controller.law=probe --set teleop.script=scenarios/$scan.csv > "$w/$scan.launch.out" 2>&1 ||
    notok "$scan: a complete lockstep run ($(tail -n 3 "$w/$scan.launch.out"))"
  figures "$scan" "$w/$scan/log.lcm" "$w/$scan/states.lcm"
  goals "$scan"
  port=$((port + 1))
done
# the fast scan asks more of the joints than the law's speed limit (law.probe.max_speed, 2 rad/s) allows
"$py" - "$w/probe-scan.json" "$w/probe-scan-fast.json" <<'PY'
import json, sys
for path in sys.argv[1:]:
    c = json.load(open(path))
    print(f"# {path.rsplit('/', 1)[1]}: peak joint speed after the settle time " +
          ", ".join(f"{j['name']} {j['peak_velocity']:.2f}" for j in c["acceleration_spectrum"]["joints"]) + " (rad/s, m/s)")
PY

# The check itself: another interpolant, another window, each found; the failure paths.
s=$w/probe-scan
"$bin/rig-scansummary" --log "$s/log.lcm" --states "$s/states.lcm" --interp slerp --json "$w/slerp.json" > /dev/null
"$py" "$figures_py" --log "$s/log.lcm" --states "$s/states.lcm" --compare "$w/slerp.json" > "$w/slerp.out"
rc=$?
sed -n 's/^# disagree: /# (slerp vs Catmull-Rom) /p' "$w/slerp.out"
check "the comparison finds slerp's figures are not Catmull-Rom's (exit $rc)" \
  bash -c "[ $rc = 1 ] && grep -q 'disagree: expert rms' '$w/slerp.out' && ! grep -q 'disagree: held' '$w/slerp.out'"
"$bin/rig-scansummary" --log "$s/log.lcm" --states "$s/states.lcm" --window hann --json "$w/hann.json" > /dev/null
"$py" "$figures_py" --log "$s/log.lcm" --states "$s/states.lcm" --compare "$w/hann.json" > "$w/hann.out"
rc=$?
check "the comparison finds a Hann window's spectrum is not the rectangular one's (exit $rc)" \
  bash -c "[ $rc = 1 ] && grep -q 'disagree: window' '$w/hann.out' && grep -q 'disagree: R1 ratio' '$w/hann.out'"
"$py" "$figures_py" --log "$s/log.lcm" --states "$s/states.lcm" --window hann --compare "$w/hann.json" > /dev/null
check "... and agrees with it computed with a Hann window too" test $? = 0
"$py" - "$w/hann.json" <<'PY'
import json, sys
joints = json.load(open(sys.argv[1]))["acceleration_spectrum"]["joints"]
print("# with a Hann window, 90-110 Hz / 0.1-10 Hz: " + ", ".join(f"{j['name']} {j['ratio']:.3g}x" for j in joints))
PY
"$bin/rig-scansummary" --log "$s/log.lcm" --states "$s/states.lcm" --config "$here/config/probe.yaml" \
  --set model.geometry.alpha=0.4 > /dev/null 2> "$w/alpha.err"
rc=$?
check "a wrong geometry is refused against the plant's aux angles (exit $rc: $(cat "$w/alpha.err"))" \
  bash -c "[ $rc = 1 ] && grep -q 'alpha = 0.4 rad is 0.5.. deg from the plant' '$w/alpha.err'"
"$bin/rig-scansummary" --log "$s/log.lcm" --states "$s/states.lcm" --engage-settle 9 > /dev/null 2> "$w/late.err"
rc=$?
check "a settle time past the run's end is refused (exit $rc: $(cat "$w/late.err"))" \
  bash -c "[ $rc = 1 ] && grep -q 'no state 9 s after the engagement at 0.00 s (the states end at 8.00 s)' '$w/late.err'"
"$bin/rig-scansummary" --log "$s/states.lcm" > /dev/null 2> "$w/nostream.err"
rc=$?
check "a log without the expert's stream is refused (exit $rc: $(cat "$w/nostream.err"))" \
  bash -c "[ $rc = 1 ] && grep -q 'no RIG_PROBE_TARGET' '$w/nostream.err'"

# --- real time: a clean link and a bad one --------------------------------------------------------
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
# realtime NAME SCAN [RELAY-OPTIONS...]: the scan in real time, rig-teleop on the expert's channel
# (EXPERT_RIG_PROBE_TARGET), rig-relay carrying it to the controller's with RELAY-OPTIONS (none: a
# clean link), every state and target recorded by its publisher (--record: nothing lost); the
# law's playout delay ${playout} us (default 0).
realtime() {
  local name=$1 scan=$2 d=$w/$1 ctl relay plant teleop
  shift 2
  mkdir -p "$d"
  local cfg=(--config "$here/config/probe.yaml" --lcm-url "$(bus_url $port)")
  port=$((port + 1))
  "$bin/rig-controller" "${cfg[@]}" --set controller.law=probe --set controller.start_enabled=true \
    --set "law.probe.playout_us=${playout:-0}" 2> "$d/controller.log" & ctl=$!
  pids+=($ctl)
  "$bin/rig-relay" --from "$(bus_url $((port - 1)))" --from-channel EXPERT_RIG_PROBE_TARGET --to "$(bus_url $((port - 1)))" \
    --to-channel RIG_PROBE_TARGET "$@" 2> "$d/relay.log" & relay=$!
  pids+=($relay)
  wait_for_log "$d/controller.log" ": ready on" $ctl && wait_for_log "$d/relay.log" ": ready" $relay ||
    { notok "$name: the controller and the relay start"; return 1; }
  "$bin/rig-plant" "${cfg[@]}" --set plant.duration_s=8 --record "$d/states.lcm" 2> "$d/plant.log" & plant=$!
  pids+=($plant)
  "$bin/rig-teleop" "${cfg[@]}" --set rig.channel_prefix=EXPERT_ --script "$here/config/scenarios/$scan.csv" \
    --record "$d/targets.lcm" 2> "$d/teleop.log" & teleop=$!
  pids+=($teleop)
  wait $plant || notok "$name: the plant ran ($(tail -n 2 "$d/plant.log"))"
  kill -TERM $relay $teleop $ctl 2>/dev/null
  wait $relay $teleop $ctl 2>/dev/null
  echo "# $name: $(tail -n 1 "$d/relay.log")"
  figures "$name" "$d/targets.lcm" "$d/states.lcm" --target-prefix EXPERT_
}
realtime clean-link probe-scan
realtime bad-link probe-scan --delay-ms 50 --jitter-ms 10 --loss 0.05 --seed 17
# the same link with the playout docs/teleop.md suggests for it: its delay + jitter - the lead
playout=50000 realtime bad-link-playout probe-scan --delay-ms 50 --jitter-ms 10 --loss 0.05 --seed 17
"$py" - "$w" <<'PY'
import json, sys
c = {n: json.load(open(f"{sys.argv[1]}/{n}.json")) for n in ("probe-scan", "clean-link", "bad-link", "bad-link-playout")}
print("# the shipped scan after engagement + 1.5 s (not asserted): vs the expert's motion | acceleration 90-110 Hz"
      " (and 10-500 Hz) over 0.1-10 Hz | velocity samples in gaps between states (real time: ticks the plant slept through)")
for name, what in (("probe-scan", "lockstep"), ("clean-link", "real time, clean link"),
                   ("bad-link", "real time, 50 ms +- 10 ms, 5 % loss"),
                   ("bad-link-playout", "the same, law.probe.playout_us 50000")):
    t, s = c[name]["tracking_deg"], c[name]["acceleration_spectrum"]
    print(f"#   {what:38s} RMS {t['expert']['rms']:.3f} deg, peak {t['expert']['max']:.3f} deg (held RMS {t['held']['rms']:.3f})"
          " | " + ", ".join(f"{j['name']} {j['ratio']:.3g}x ({j['broadband_ratio']:.3g}x)" for j in s["joints"])
          + f" | {s['filled']} of {s['samples'] + 1}")
PY
finish
