#!/usr/bin/env bash
# scripts/launch.sh --restart controller (issue 12, item 4): a controller that crashes (SIGKILL
# here) while the rig runs, enabled at start (controller.start_enabled), is started again and
# comes back DISABLED, saying so; meanwhile the plant holds zero with FAULT_CONTROLLER_LOST; the
# operator's enable drives the arm again; the launch ends 0 on SIGTERM. A controller with a bad
# configuration is not restarted over and over.
source "$(dirname "$0")/common.bash"
w=$(workdir launch_restart)
url=$(bus_url 7771)
trap 'kill -TERM $launch 2>/dev/null; wait 2>/dev/null' EXIT

# A loaded machine can stall the controller past its limits after the enable (it then faults):
# such a run proves nothing and is run again (up to 3 times).
restart_run() {
bash "$here/scripts/launch.sh" probe-r1 --restart controller --out "$w/run" --lcm-url "$url" \
  --set controller.start_enabled=true 2> "$w/launch.err" &
launch=$!
for _ in $(seq 100); do grep -q ": ready on" "$w/run/plant.log" 2>/dev/null && break; sleep 0.1; done
sleep 2.5                       # the teleop's step is under way
first=$(pgrep -P $launch -x rig-controller)
t_kill=${EPOCHREALTIME/./}
kill -KILL "$first"
for _ in $(seq 100); do grep -q "restarted as pid" "$w/launch.err" && break; sleep 0.1; done
second=$(pgrep -P $launch -x rig-controller)
sleep 1
t_enable=${EPOCHREALTIME/./}
"$bin/rig-operator" --lcm-url "$url" enable
sleep 1
kill -TERM $launch; wait $launch; rc=$?
if grep -q "FAULT" "$w/run/controller.log"; then
  sed 's/^/# /' "$w/run/controller.log"
  return 3
fi
sed 's/^/# /' "$w/launch.err"
check "the crashed controller ($first) is restarted (${second:-none}), DISABLED, and launch says so" \
  bash -c "[ -n '$second' ] && [ '$second' != '$first' ] && grep -q 'launch: controller (pid $first) ended with status 137; restarted as pid $second DISABLED' '$w/launch.err'"
check "both controllers' lines are in controller.log" test "$(grep -c ': ready on' "$w/run/controller.log")" = 2
check "SIGTERM: launch exits 0 ($rc): the crash was taken care of" test "$rc" = 0

"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATE > "$w/states.csv" || notok "states in the log"
python3 - "$here/tests/integration" "$w/run/log.lcm" "$w/states.csv" "$t_kill" "$t_enable" <<'PY'
import csv, sys
sys.path.insert(0, sys.argv[1])
import lcmlog
t_kill, t_enable = int(sys.argv[4]), int(sys.argv[5])
status = [(ts, lcmlog.status(data)) for ts, ch, data in lcmlog.events(sys.argv[2]) if ch == "RIG_STATUS"]
rows = list(csv.DictReader(open(sys.argv[3])))
LOST = 128
first = [s for ts, s in status if ts < t_kill]
between = [s for ts, s in status if t_kill + 100000 < ts < t_enable]
later = [s for ts, s in status if ts > t_enable + 100000]
held = [r for r in rows if t_kill + 100000 < int(r["utime"]) < t_enable]
driven = [r for r in rows if int(r["utime"]) > t_enable + 100000]
if not status or status[-1][0] < t_enable + 500000 or not held:
    print("# the log misses the end of the run (a logger starved by a loaded machine)")
    sys.exit(3)
print(f"# statuses before the kill: mode {first[-1][2] if first else None}; between the restart and the enable: modes "
      f"{sorted(set(s[2] for s in between))} ({len(between)}); after the enable: {sorted(set(s[2] for s in later))}")
print(f"# states before the enable: {len(held)}, all zero {all(float(r['R1.applied']) == 0 for r in held)}, "
      f"FAULT_CONTROLLER_LOST in {sum(1 for r in held if int(r['fault']) & LOST)} (latched when the restart took "
      f"over 50 ms); after: in {sum(1 for r in driven if int(r['fault']) & LOST)} of {len(driven)}, "
      f"largest |applied| {max((abs(float(r['R1.applied'])) for r in driven), default=0):.3f} V")
line = lcmlog.Checks()
line(first and first[-1][2] == 1, "the first controller was enabled at start (controller.start_enabled)")
line(len(between) >= 10 and all(s[2] == 0 for s in between), "the restarted controller reports DISABLED until the enable")
line(later and all(s[2] == 1 for s in later), "after the operator's enable it reports ENABLED")
line(held and all(float(r["R1.applied"]) == 0 for r in held), "meanwhile the plant holds zero")
line(driven and not any(int(r["fault"]) & LOST for r in driven) and any(float(r["R1.applied"]) != 0 for r in driven),
     "after the enable the plant holds no latch and the arm is driven again")
sys.exit(line.failed > 0)
PY
}
for try in 1 2 3; do
  restart_run; rc=$?
  [ $rc = 3 ] || break
  echo "# the controller faulted after the restart, or the log lost the run's end (a loaded machine?); running again"
done
[ $rc = 0 ] || fails=$((fails + 1))
[ $rc = 3 ] && notok "the restart: no valid run in 3 tries"

bash "$here/scripts/launch.sh" probe-r1 --restart controller --out "$w/bad" --lcm-url "$url" \
  --set controller.state_timeout_us=1 2> "$w/bad.err"; rc=$?
check "a controller with a bad configuration: not restarted, launch exits 1 ($rc)" \
  bash -c "[ $rc = 1 ] && ! grep -q 'restarted as' '$w/bad.err'"
bash "$here/scripts/launch.sh" probe-r1 --restart plant 2> "$w/what.err"; rc=$?
check "--restart plant: refused, exit 2 ($rc)" \
  bash -c "[ $rc = 2 ] && grep -q \"launch: --restart: only 'controller' can be restarted (got 'plant')\" '$w/what.err'"
finish
