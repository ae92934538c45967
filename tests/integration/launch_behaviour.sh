#!/usr/bin/env bash
# scripts/launch.sh: a child that fails is reported by name and the launch exits non-zero;
# SIGTERM to the launch stops every child it started, leaving none behind.
source "$(dirname "$0")/common.bash"
w=$(workdir launch_behaviour)
url=$(bus_url 7715)

bash "$here/scripts/launch.sh" probe-r1 --out "$w/bad" --lcm-url "$url" --set plant.watchdog_us=-1 2> "$w/bad.txt"; rc=$?
echo "# $(head -1 "$w/bad.txt")"
check "a child with a bad config: launch exits non-zero ($rc) and names it" \
  bash -c "test $rc -ne 0 && grep -q 'controller (pid [0-9]*) failed with status 2' '$w/bad.txt'"

bash "$here/scripts/launch.sh" nosuchrig 2> "$w/norig.txt"; rc=$?
check "an unknown rig: exit 2" test "$rc" = 2

bash "$here/scripts/launch.sh" probe-r1 --out "$w/run" --lcm-url "$url" --set controller.start_enabled=true &
launch=$!
for _ in $(seq 50); do grep -q "ready" "$w/run/plant.log" 2>/dev/null && break; sleep 0.1; done
children=$(pgrep -P $launch | tr '\n' ' ')
sleep 0.5
kill -TERM $launch; wait $launch; rc=$?
sleep 0.3
left=""
for pid in $children; do kill -0 "$pid" 2>/dev/null && left+=" $pid"; done
echo "# children were: $children"
check "SIGTERM: launch exits 0 ($rc)" test "$rc" = 0
check "SIGTERM: no child left running" test -z "$left" -a -n "$children"
check "the run left a log with states" bash -c "'$bin/rig-logcsv' '$w/run/log.lcm' RIG_STATE | wc -l | awk '{exit !(\$1 > 100)}'"
# Every shipped rig launches with its own defaults (most have no teleop.script: no stream).
for cfg in "$here"/config/*.yaml; do
  rig=$(basename "$cfg" .yaml)
  bash "$here/scripts/launch.sh" "$rig" --lockstep --out "$w/rig-$rig" --lcm-url "$url" --duration 0.2 --no-logger \
    2> "$w/rig-$rig.txt"; rc=$?
  [ $rc = 0 ] || sed 's/^/# /' "$w/rig-$rig.txt"
  check "launch $rig --lockstep with its shipped file: exit 0 ($rc)" test "$rc" = 0
done
check "a rig without a script says it has no teleop stream" \
  grep -q "launch: no teleop stream: no script" "$w/rig-probe.txt"
finish
