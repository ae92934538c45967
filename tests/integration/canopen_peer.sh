#!/usr/bin/env bash
# rig-candrive against an independent CANopen implementation: the Python `canopen` package
# (build/venv) reads and writes the virtual drive's dictionary by SDO (identity, 0x6060, 0x1017,
# the PDO mapping and its change procedure, refusals with their abort codes; by segmented SDO the
# strings 0x1008/0x1009/0x100A and the scratch domain 0x2110, a download beyond its 64 bytes
# refused with 0x06070012), follows NMT (reset
# communication -> boot-up -> pre-operational -> operational, by heartbeat) and walks the CiA 402
# state machine by SDO on 0x6040 / 0x6041 to Operation enabled and back (canopen_peer.py).
# Runs where vcan0 exists, through scripts/vcan-run.sh (natively or in a qemu guest).
source "$(dirname "$0")/common.bash"
if [ "${1:-}" = --inner ]; then
  w=$2
  "$bin/rig-candrive" --config "$here/config/probe-r1.yaml" --set plant.drive.speed.kp=0.551 \
    --set plant.drive.speed.ki=4.0 --set plant.drive.speed.limit=24 --iface vcan0 --stats "$w/drive.json" \
    2> "$w/drive.log" & drv=$!
  for _ in $(seq 100); do grep -q "ready on" "$w/drive.log" 2>/dev/null && break; sleep 0.1; done
  "$here/build/venv/bin/python" "$here/tests/integration/canopen_peer.py" vcan0 1; rc=$?
  kill -TERM $drv; wait $drv
  exit $rc
fi
w=$(workdir canopen_peer)
vcan_inner "CANopen peer (python canopen) against rig-candrive" 150 "$w"
rc=$?
cat "$w/inner.out"
grep -q "^ok - " "$w/inner.out" || notok "the peer ran (vcan-run exit $rc; see $w/vcan-run.err)"
fails=$((fails + $(grep -c "^not ok" "$w/inner.out")))
[ $rc = 0 ] || [ $fails -gt 0 ] || notok "vcan-run exit $rc"
finish
