#!/usr/bin/env bash
# A lockstep plant whose controller is gone (issue 12, W7) says so on stderr and exits 1 after
# plant.lockstep_timeout_us (here 2 s), outside scripts/launch.sh: with no controller at all, and
# with one killed mid-run. A normal lockstep run with that short limit still ends 0 with every
# state (run this beside CPU hogs to see that it holds under load).
source "$(dirname "$0")/common.bash"
w=$(workdir lockstep_timeout)
url=$(bus_url 7772)
cfg=(--config "$here/config/probe-r1.yaml" --lcm-url "$url" --lockstep --set plant.lockstep_timeout_us=2000000)
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
said() { grep -q "rig-plant: lockstep: no command answering state $1 for 2.[0-9] s (plant.lockstep_timeout_us = 2000000): the controller is gone" "$2"; }

t0=$SECONDS
timeout 15 "$bin/rig-plant" "${cfg[@]}" 2> "$w/alone.err"; rc=$?
took=$((SECONDS - t0))
echo "# $(grep lockstep: "$w/alone.err")"
check "no controller: the plant exits 1 ($rc, after $took s; 124: still waiting at 15 s) and says why" \
  bash -c "[ $rc = 1 ] && [ $took -le 5 ] && grep -q 'lockstep: no command answering state 0 ' '$w/alone.err'"
check "no controller: the message names the state, the wait and the key" said 0 "$w/alone.err"

"$bin/rig-controller" "${cfg[@]}" --set controller.start_enabled=true 2> "$w/controller.err" & ctl=$!; pids+=($ctl)
for _ in $(seq 100); do grep -q ": ready on" "$w/controller.err" && break; sleep 0.05; done
timeout 20 "$bin/rig-plant" "${cfg[@]}" --set plant.duration_s=100000 2> "$w/killed.err" & plant=$!; pids+=($plant)
sleep 1
kill -KILL $ctl; wait $ctl 2>/dev/null
t0=$SECONDS
wait $plant; rc=$?
took=$((SECONDS - t0))
state=$(sed -n 's/.*no command answering state \([0-9]*\) .*/\1/p' "$w/killed.err")
echo "# $(grep lockstep: "$w/killed.err")"
check "controller killed mid-run: the plant exits 1 ($rc, $took s after the kill) at state ${state:-?}" \
  bash -c "[ $rc = 1 ] && [ $took -le 5 ] && [ '${state:-0}' -gt 100 ]"
check "controller killed mid-run: says why" said "$state" "$w/killed.err"

bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/run" --lcm-url "$url" --duration 2 --no-logger \
  --set controller.start_enabled=true --set plant.lockstep_timeout_us=2000000 2> "$w/launch.err"; rc=$?
states=$(sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$w/run/plant.json")
check "a normal lockstep run with the 2 s limit: exit 0 ($rc), every state ($states of 2001)" \
  bash -c "[ $rc = 0 ] && [ '$states' = 2001 ] && ! grep -q 'no command answering' '$w/run/plant.log'"
finish
