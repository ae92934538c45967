#!/usr/bin/env bash
# Real processes in real time on udpm: while the probe axis moves, the controller is killed
# with SIGKILL. The plant must apply zero voltage (with FAULT_COMMAND_STALE) within the watchdog
# limit plus one tick of the last state answered, and keep it at zero: no state dated past the
# limit carries a voltage (a plant stalled by a loaded machine publishes none for the ticks it
# slept through; the first it publishes must then be zero). That state is the later
# of the kill and the state of the last command logged: a signal takes effect when the kernel
# delivers it, and a controller may still answer a state or two after bash sent it.
source "$(dirname "$0")/common.bash"
w=$(workdir watchdog_kill)
url=$(bus_url 7712)
cfg=(--config "$here/config/probe-r1.yaml" --lcm-url "$url")
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT

lcm-logger --lcm-url="$url" --quiet --force "$w/log.lcm" > /dev/null 2>&1 & pids+=($!)
sleep 0.3
"$bin/rig-controller" "${cfg[@]}" --set controller.start_enabled=true 2> "$w/controller.log" & ctl=$!; pids+=($ctl)
"$bin/rig-teleop" "${cfg[@]}" 2> "$w/teleop.log" & pids+=($!)
sleep 0.2
"$bin/rig-plant" "${cfg[@]}" 2> "$w/plant.log" & plant=$!; pids+=($plant)
sleep 1.5                      # into the scan: the axis is moving
t_kill=${EPOCHREALTIME/./}     # wall-clock us, taken by bash itself right before the kill
kill -KILL $ctl; wait $ctl 2>/dev/null
sleep 0.3
kill -TERM $plant; wait $plant; plant_rc=$?
sleep 0.2
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null
check "plant ends cleanly on SIGTERM (status $plant_rc)" test "$plant_rc" = 0

"$bin/rig-logcsv" "$w/log.lcm" RIG_STATE > "$w/states.csv" || notok "states in the log"
"$bin/rig-logcsv" "$w/log.lcm" RIG_COMMAND > "$w/commands.csv" || notok "commands in the log"
check "watchdog: no voltage in a state dated past 5 ms + 1 tick of the last state answered, zero from then on" python3 - "$w/states.csv" "$t_kill" "$w/commands.csv" <<'PY'
import csv, sys
t_kill = int(sys.argv[2])
rows = [r for r in csv.DictReader(open(sys.argv[1]))]
utime_of = {int(r["seq"]): int(r["utime"]) for r in rows}
answered = [int(c["state_seq"]) for c in csv.DictReader(open(sys.argv[3]))]
last = utime_of.get(max(answered), 0) if answered else 0
print(f"# the last command logged answers the state at kill {last - t_kill:+d} us")
t_ref = max(t_kill, last)
before = [r for r in rows if int(r["utime"]) <= t_kill]
after = [r for r in rows if int(r["utime"]) > t_kill]
moving = before[-1]
print(f"# last state before the kill: |velocity| {abs(float(moving['R1.velocity'])):.3f} rad/s, "
      f"applied {float(moving['R1.applied']):.3f} V, {len(after)} states after")
zero = next((r for r in after if float(r["R1.applied"]) == 0.0 and int(r["fault"]) & 1), None)
if zero is None:
    sys.exit("no zero-voltage state after the kill")
# A loaded machine can stall the plant past the limit: the ticks it slept through are not
# published, and the first state after the stall is the first one seen. What must hold is that
# no state dated past the limit carries a voltage, and that zero holds from the first one on.
limit_us = 5000 + 1000
late_voltage = [r for r in after if int(r["utime"]) - t_ref > limit_us and float(r["R1.applied"]) != 0.0]
unpublished = int(zero["seq"]) - int(after[0]["seq"]) - after.index(zero)
delay = int(zero["utime"]) - t_ref
held = all(float(r["R1.applied"]) == 0.0 for r in after if int(r["utime"]) >= int(zero["utime"]))
print(f"# first zero-voltage state {int(zero['utime']) - t_kill} us after the kill, {delay} us after the last state "
      f"answered (limit {limit_us} us; {unpublished} ticks before it not published); "
      f"states with a voltage past the limit: {len(late_voltage)}; zero from then on: {held}")
sys.exit(not (abs(float(moving["R1.velocity"])) > 0.05 and not late_voltage and held))
PY
finish
