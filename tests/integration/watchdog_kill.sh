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

# the processes' own records (lib/core/record.h), not lcm-logger's: a logger starved beside two
# CPU hogs held no state after the kill
"$bin/rig-controller" "${cfg[@]}" --set controller.start_enabled=true --record "$w/commands.lcm" \
  2> "$w/controller.log" & ctl=$!; pids+=($ctl)
"$bin/rig-teleop" "${cfg[@]}" 2> "$w/teleop.log" & pids+=($!)
sleep 0.2
"$bin/rig-plant" "${cfg[@]}" --record "$w/states.lcm" 2> "$w/plant.log" & plant=$!; pids+=($plant)
# into the scan: wait until the logged states show the axis moving (a fixed sleep was not always
# enough on a loaded machine: the test then killed a controller whose axis had not yet moved)
moving() {
  PYTHONPATH=$here/build/gen/python python3 - "$w/states.lcm" << 'EOF'
import struct, sys
from rig import state_t
b = open(sys.argv[1], "rb").read(); i = 0; last = None
while i + 28 <= len(b):
    cl, dl = struct.unpack(">II", b[i + 20:i + 28])
    if i + 28 + cl + dl > len(b): break  # the plant's writer is writing it
    if b[i + 28:i + 28 + cl] == b"RIG_STATE": last = b[i + 28 + cl:i + 28 + cl + dl]
    i += 28 + cl + dl
sys.exit(not (last and abs(state_t.decode(last).velocity[0]) > 0.2))
EOF
}
for _ in $(seq 100); do sleep 0.1; moving && break; done
t_kill=${EPOCHREALTIME/./}     # wall-clock us, taken by bash itself right before the kill
kill -KILL $ctl; wait $ctl 2>/dev/null
sleep 0.3
kill -TERM $plant; wait $plant; plant_rc=$?
sleep 0.2
kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null
check "plant ends cleanly on SIGTERM (status $plant_rc)" test "$plant_rc" = 0

"$bin/rig-logcsv" "$w/states.lcm" RIG_STATE > "$w/states.csv" || notok "states in the plant's record"
# the controller's record ends where SIGKILL found its writer: its last commands may be missing,
# which only makes the reference time the kill's
"$bin/rig-logcsv" "$w/commands.lcm" RIG_COMMAND > "$w/commands.csv" 2> /dev/null ||
  [ -s "$w/commands.csv" ] || notok "commands in the controller's record"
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
