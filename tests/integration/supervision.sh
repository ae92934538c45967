#!/usr/bin/env bash
# Supervision (issue 12, item 4), real processes in real time on udpm, probe-r1 with its teleop
# stream and the controller enabled at start:
#  D4: the plant killed (SIGKILL) while the teleop streams: within 100 ms the controller says
#      FAULT (STATE_STALE) on RIG_STATUS and stderr, and reports at its period from then on; the
#      teleop says so on stderr and holds (no target sent after that).
#  W6: the controller frozen (SIGSTOP) for 300 ms, then resumed: the plant latches
#      FAULT_CONTROLLER_LOST, holds zero and keeps publishing the fault after the controller is
#      back; the controller comes back FAULT, never ENABLED.
# Times: bash's own clock (EPOCHREALTIME) at the signal, the logger's receive time of each
# message, and each stderr line stamped as it comes (a relay here: a loaded machine only makes
# the measured delays longer).
source "$(dirname "$0")/common.bash"
w=$(workdir supervision)
url=$(bus_url 7770)
cfg=(--config "$here/config/probe-r1.yaml" --lcm-url "$url")
pids=()
source "$here/scripts/rig-lib.sh"
trap 'kill -CONT "${pids[@]}" 2>/dev/null; kill -TERM "${pids[@]}" $logger 2>/dev/null; wait 2>/dev/null' EXIT
logger=
stamp() { local l; while IFS= read -r l; do printf '%s %s\n' "${EPOCHREALTIME/./}" "$l"; done; }

# rig RUN: logger, controller (enabled at start), teleop, plant; their pids in ctl, tel, plant
rig() {
  mkdir -p "$w/$1"
  lcm-logger --lcm-url="$url" --quiet --force "$w/$1/log.lcm" > /dev/null 2>&1 & logger=$!
  sleep 0.3
  "$bin/rig-controller" "${cfg[@]}" --set controller.start_enabled=true 2> >(stamp > "$w/$1/controller.log") &
  ctl=$!; pids+=($ctl)
  "$bin/rig-teleop" "${cfg[@]}" 2> >(stamp > "$w/$1/teleop.log") & tel=$!; pids+=($tel)
  sleep 0.2
  "$bin/rig-plant" "${cfg[@]}" 2> >(stamp > "$w/$1/plant.log") & plant=$!; pids+=($plant)
}
# stop LOG: every process, then the logger once LOG has stopped growing (it drops what it has not
# written on SIGTERM, and a loaded machine keeps it behind)
stop() {
  kill -CONT "${pids[@]}" 2>/dev/null; kill -TERM "${pids[@]}" 2>/dev/null; wait "${pids[@]}" 2>/dev/null; pids=()
  file_settled "$1"
  kill -TERM $logger; wait $logger 2>/dev/null
}

# A loaded machine can stall the plant past the state timeout before the event (the controller
# then faults for that): such a run proves nothing, and is run again (up to 3 times; exit 3).
tries() {   # tries NAME: runs NAME until it is a valid run
  local try rc
  for try in 1 2 3; do
    "$1"; rc=$?
    [ $rc = 3 ] || return $rc
    echo "# $1: the controller was not enabled and moving before the event, or the log lost it (a loaded machine?); running again"
  done
  notok "$1: no valid run in 3 tries"
}

# ---- D4: a dead plant
d4() {
rig d4
sleep 1.0                      # the axis follows the stream
t_kill=${EPOCHREALTIME/./}
kill -KILL $plant; wait $plant 2>/dev/null
sleep 0.6
kill -0 $tel 2>/dev/null; teleop_alive=$?
stop "$w/d4/log.lcm"
python3 - "$here/tests/integration" "$w/d4" "$t_kill" "$teleop_alive" <<'PY'
import re, sys
sys.path.insert(0, sys.argv[1])
import lcmlog
d, t_kill = sys.argv[2], int(sys.argv[3])
status = [(ts, lcmlog.status(data)) for ts, ch, data in lcmlog.events(d + "/log.lcm") if ch == "RIG_STATUS"]
if not [s for ts, s in status if ts <= t_kill] or [s for ts, s in status if ts <= t_kill][-1][2] != 1:
    sys.exit(3)
if status[-1][0] < t_kill + 550000:  # the log misses the end of the run (a starved logger)
    sys.exit(3)
targets = [ts for ts, ch, _ in lcmlog.events(d + "/log.lcm") if ch in ("RIG_JOINT_TARGET", "RIG_PROBE_TARGET")]
fault = next((ts for ts, s in status if ts > t_kill and s[2] == 2 and s[4] & 1), None)
after = [ts for ts, s in status if t_kill + 100000 < ts <= t_kill + 600000]
enabled_late = [ts for ts, s in status if ts > t_kill + 100000 and s[2] == 1]
def said(name, pattern):
    for line in open(f"{d}/{name}.log"):
        stamp, _, text = line.rstrip("\n").partition(" ")
        if re.search(pattern, text) and int(stamp) > t_kill:
            return int(stamp) - t_kill, text
    return None, None
ctl_ms, ctl_line = said("controller", r"FAULT: state stale")
tel_ms, tel_line = said("teleop", r"no state from the plant")
late_targets = [ts for ts in targets if ts > t_kill + 100000]
print(f"# RIG_STATUS FAULT/STATE_STALE {None if fault is None else (fault - t_kill) / 1000} ms after the kill; "
      f"{len(after)} statuses in the 500 ms after the first 100 ms (50 Hz: 25), {len(enabled_late)} of them ENABLED")
print(f"# controller stderr {None if ctl_ms is None else ctl_ms / 1000} ms after: {ctl_line}")
print(f"# teleop stderr {None if tel_ms is None else tel_ms / 1000} ms after: {tel_line}")
print(f"# targets: {len([t for t in targets if t <= t_kill])} before the kill, {len(late_targets)} sent later than 100 ms after it")
line = lcmlog.Checks()
line(fault is not None and fault - t_kill <= 100000, "D4: RIG_STATUS says FAULT (STATE_STALE) within 100 ms of the plant's death")
line(len(after) >= 20 and not enabled_late, "D4: RIG_STATUS goes on at its rate (at least 20 in 500 ms), none ENABLED")
line(sys.argv[4] == "0", "D4: the teleop holds, it does not end")
line(ctl_ms is not None and ctl_ms <= 100000, "D4: the controller says so on stderr within 100 ms")
line(tel_ms is not None and tel_ms <= 100000, "D4: the teleop says so on stderr within 100 ms")
line(len(targets) > 50 and not late_targets, "D4: the teleop holds: no target sent later than 100 ms after the death")
sys.exit(line.failed > 0)
PY
}
tries d4 || fails=$((fails + 1))

# ---- W6: a frozen controller
w6() {
rig w6
sleep 1.0
t_stop=${EPOCHREALTIME/./}
kill -STOP $ctl
sleep 0.3
t_cont=${EPOCHREALTIME/./}
kill -CONT $ctl
sleep 0.5
stop "$w/w6/log.lcm"
"$bin/rig-logcsv" "$w/w6/log.lcm" RIG_STATE > "$w/w6/states.csv" || { notok "W6: states in the log"; return 1; }
python3 - "$here/tests/integration" "$w/w6" "$t_stop" "$t_cont" <<'PY'
import csv, re, sys
sys.path.insert(0, sys.argv[1])
import lcmlog
d, t_stop, t_cont = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
LOST = 128
rows = list(csv.DictReader(open(d + "/states.csv")))
status = [(ts, lcmlog.status(data)) for ts, ch, data in lcmlog.events(d + "/log.lcm") if ch == "RIG_STATUS"]
before = [r for r in rows if int(r["utime"]) <= t_stop]
# the latch comes after 50 ms of states published unanswered; on a loaded machine the plant itself
# may sleep through ticks, which do not count: it must come during the freeze, and hold from then on
first = next((r for r in rows if int(r["fault"]) & LOST), None)
after = [r for r in rows if first and int(r["seq"]) >= int(first["seq"])]
resumed = [r for r in rows if int(r["utime"]) > t_cont + 20000]
latched = first is not None and int(first["utime"]) < t_cont and all(int(r["fault"]) & LOST for r in after)
zero = all(float(r["R1.applied"]) == 0.0 for r in after)
if first:
    print(f"# FAULT_CONTROLLER_LOST from state {first['seq']}, {(int(first['utime']) - t_stop) / 1000} ms after the SIGSTOP")
moving = before and abs(float(before[-1]["R1.velocity"])) > 0.05
back = [s for ts, s in status if ts > t_cont + 50000]
last = [s for ts, s in status if ts <= t_stop]
if not before or not last or last[-1][2] != 1 or abs(float(before[-1]["R1.velocity"])) <= 0.05:
    sys.exit(3)
if int(rows[-1]["utime"]) < t_cont + 400000:  # the log misses the end of the run (a starved logger)
    sys.exit(3)
plant_said = any("controller lost" in l for l in open(d + "/plant.log"))
ctl_said = next((l.split(" ", 1)[1].strip() for l in open(d + "/controller.log") if "FAULT" in l), None)
print(f"# before the freeze |velocity| {abs(float(before[-1]['R1.velocity'])):.3f} rad/s; {len(after)} states from the latch on, "
      f"{len(resumed)} after the resume; all FAULT_CONTROLLER_LOST: {latched}, all zero: {zero}")
print(f"# RIG_STATUS after the resume: modes {sorted(set(s[2] for s in back))}, faults {sorted(set(s[4] for s in back))}")
print(f"# controller: {ctl_said}")
line = lcmlog.Checks()
line(moving and after and resumed and latched and zero,
     "W6: the plant latches FAULT_CONTROLLER_LOST and holds zero, through and after the resume")
line(plant_said, "W6: the plant says the controller is lost on stderr")
line(back and all(s[2] == 2 for s in back), "W6: the resumed controller reports FAULT, never ENABLED")
line(ctl_said is not None, "W6: the controller says its fault on stderr")
sys.exit(line.failed > 0)
PY
}
tries w6 || fails=$((fails + 1))
finish
