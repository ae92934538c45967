#!/usr/bin/env bash
# The expert's stream over a bad link, real time: rig-teleop (on the expert's channels) ->
# rig-relay (50 ms delay, 10 ms jitter, 5 % loss, and the link cut from 3 s to 4 s) -> the
# controller's probe law on the probe holder. During the cut the law holds (the stream goes
# stale, the arm keeps still); after it the arm resumes following, rate-limited (no joint faster
# than the law's 2 rad/s set-point limit allows through the cascade), and catches up with the scan; the duplicates and reorderings the
# jitter causes are dropped and counted.
source "$(dirname "$0")/common.bash"
w=$(workdir probe_link)
url=$(bus_url 7727)
cfg=(--config "$here/config/probe.yaml" --lcm-url "$url")
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
lcm-logger --lcm-url="$url" --quiet --force "$w/log.lcm" > /dev/null 2>&1 & pids+=($!)
sleep 0.3
"$bin/rig-controller" "${cfg[@]}" --set controller.law=probe --set controller.start_enabled=true 2> "$w/controller.log" & pids+=($!)
"$bin/rig-relay" --from "$url" --from-channel EXPERT_RIG_PROBE_TARGET --to "$url" --to-channel RIG_PROBE_TARGET \
  --delay-ms 50 --jitter-ms 10 --loss 0.05 --cut-from 3 --cut-to 4 --duration 9 2> "$w/relay.log" & relay=$!; pids+=($relay)
sleep 0.3
"$bin/rig-plant" "${cfg[@]}" --set plant.duration_s=8 2> "$w/plant.log" & plant=$!; pids+=($plant)
"$bin/rig-teleop" "${cfg[@]}" --set rig.channel_prefix=EXPERT_ --script "$here/config/scenarios/probe-scan.csv" 2> "$w/teleop.log" & pids+=($!)
wait $plant
kill -TERM $relay; wait $relay 2>/dev/null
sleep 0.3
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null
echo "# $(tail -n 1 "$w/relay.log")"
"$bin/rig-logcsv" "$w/log.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/log.lcm" RIG_STATUS > "$w/status.csv"
check "holds through the cut, resumes after it, joints within the 2 rad/s set-point limit (+25 % tracking)" python3 - "$w" <<'PY'
import csv, sys
w = sys.argv[1]
st = list(csv.DictReader(open(f"{w}/states.csv")))
status = list(csv.DictReader(open(f"{w}/status.csv")))
t0 = int(st[0]["utime"])
rel = lambda r: (int(r["utime"]) - t0) * 1e-6
# the relay started about 0.3 s before the plant (plus the processes' start-up, which varies): its
# cut [3, 4] s is about [2.6, 3.7] s of plant time. The stream goes stale a stream timeout (0.1 s)
# after the last target and comes back with the first after the cut: the stale span of the
# status, taken from the status themselves, must lie in the cut and last its 1 s less the timeout
stale_t = [rel(r) for r in status if float(r["stale"]) == 1 and 2.0 < rel(r) < 4.5]
lo, hi = (min(stale_t), max(stale_t)) if stale_t else (0, 0)
cut = [r for r in status if lo + 0.1 < rel(r) < hi - 0.05]
after = [r for r in status if rel(r) > 5.0]
held = bool(stale_t) and 0.8 <= hi - lo <= 1.05 and 2.4 < lo < 3.0 and all(float(r["stale"]) == 1 for r in cut)
back = bool(after) and all(float(r["stale"]) == 0 and float(r["engaged"]) == 1 for r in after) \
       and float(after[-1]["angle_deg"]) < 3
during = [r for r in st if lo + 0.1 < rel(r) < hi - 0.05]   # the arm has braked (0.1 s) and not yet resumed
still = max(abs(float(r[f"{j}.velocity"])) for r in during for j in ("R1", "R2", "R3")) if during else 1
fastest = max(abs(float(r[f"{j}.velocity"])) for r in st for j in ("R1", "R2", "R3"))
print(f"# stale from {lo:.3f} to {hi:.3f} s of plant time; during it: {len(cut)} status, all stale: {held}; |joint rate| <= {still:.2e} rad/s;"
      f" following again after, within {float(after[-1]['angle_deg']) if after else -1:.2f} deg at the end: {back};"
      f" fastest joint {fastest:.3f} rad/s; targets refused (duplicate/reordered) {status[-1]['rejected_target']}")
# the law limits its set-points to 2 rad/s; the joints follow them through the cascade, a little over
sys.exit(not (cut and held and still < 0.01 and back and fastest <= 2.5))
PY
finish
