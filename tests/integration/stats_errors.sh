#!/usr/bin/env bash
# A --stats file is written whole or its process says why and exits 1 (issue 12, D12): a full
# disk (/dev/full: the writes fail at the flush) and a folder that does not exist, for the plant
# and the controller; a good path still gives a whole JSON file and exit 0.
source "$(dirname "$0")/common.bash"
w=$(workdir stats_errors)
url=$(bus_url 7742)
plant() {   # plant STATS: a 0.1 s open-loop lockstep run of probe-r1
  "$bin/rig-plant" --config "$here/config/probe-r1.yaml" --lockstep --open-loop --lcm-url "$url" \
    --set plant.duration_s=0.1 --stats "$1" 2> "$w/plant.err"
}
plant "$w/good.json"; rc=$?
check "plant, a good path: exit 0 ($rc), whole JSON" \
  bash -c "[ $rc = 0 ] && python3 -c 'import json,sys; json.load(open(sys.argv[1]))' '$w/good.json'"
plant /dev/full; rc=$?
echo "# $(grep -- --stats "$w/plant.err")"
check "plant, a full disk: exit 1 ($rc), says so" \
  bash -c "[ $rc = 1 ] && grep -q 'rig-plant: --stats /dev/full: not written whole: No space left on device' '$w/plant.err'"
plant "$w/nowhere/s.json"; rc=$?
check "plant, no such folder: exit 1 ($rc), says so" \
  bash -c "[ $rc = 1 ] && grep -q 'rig-plant: --stats $w/nowhere/s.json: cannot create: No such file or directory' '$w/plant.err'"

"$bin/rig-controller" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --stats /dev/full 2> "$w/controller.err" &
ctl=$!
for _ in $(seq 100); do grep -q ": ready on" "$w/controller.err" && break; sleep 0.05; done
kill -TERM $ctl; wait $ctl; rc=$?
echo "# $(grep -- --stats "$w/controller.err")"
check "controller, a full disk: exit 1 ($rc), says so" \
  bash -c "[ $rc = 1 ] && grep -q 'rig-controller: --stats /dev/full: not written whole: No space left on device' '$w/controller.err'"
finish
