#!/usr/bin/env bash
# The project's CAN master against drives it did not write: python canopen's LocalNode built from
# the rig file's EDS (config/eds/hilrig-drive.eds) plays probe-r1's drive (canopen_drive.py), on
# the UDP multicast bus; rig-plant --backend can boots it (NMT reset communication, boot-up),
# configures it by SDO, starts it, enables it through CiA 402 and runs the demo's step with
# rig-controller and rig-teleop, in CAN lockstep (each SYNC waits for the drive's TPDOs: python's
# pace is no part of the result). Checked against what docs/can.md says the master writes and
# against the drive's own record:
#   - the device name 0x1008 the master reads at start (segmented upload): the EDS's default;
#   - the SDO writes the drive received: mode 9 (CSV), RPDO1 0x201 with 0x6040 + 0x60FF, TPDO1
#     0x181 with 0x6041 + 0x6064, TPDO2 0x281 with 0x606C + 0x6077, heartbeat 0x1017, SYNC
#     period 0x1006 = the rig's period;
#   - NMT pre-operational -> operational; CiA 402 Switch on disabled -> Ready to switch on ->
#     Switched on -> Operation enabled;
#   - every SYNC answered (python's SYNCs = the plant's, 2 TPDOs each once operational), and the
#     plant's last position = the drive's integrated counts;
#   - the step: the controller's loop through python's drive settles at 10 deg (0.1 deg).
# Before it: a bus that cannot be opened, and a drive that aborts a segmented transfer midway
# (canopen_abort.py, on python-can's raw frames): each ends the start-up with its cause named.
source "$(dirname "$0")/common.bash"
w=$(workdir canopen_master)
url=$(bus_url 7893)
bus="udpmc://239.74.163.2:$((7894 + ${HILRIG_TEST_PORT_OFFSET:-0}))?ttl=0"
cfg=$here/config/probe-r1.yaml
eds=${CANOPEN_MASTER_EDS:-$here/config/eds/hilrig-drive.eds}
sets=(--set controller.speed_loop=drive --set controller.start_enabled=true --set can.heartbeat_timeout_ms=1000)
pids=()
trap 'kill -TERM "${pids[@]}" 2> /dev/null; wait 2> /dev/null' EXIT

# A bus that cannot be opened: each program ends at start, non-zero, with one line naming it
drv_sets=(--set plant.drive.speed.kp=0.551 --set plant.drive.speed.ki=4.0 --set plant.drive.speed.limit=24)
for bad in "udpmc://10.0.0.1:43113|10.0.0.1 is not a multicast group (224.0.0.0/4)" \
  "udpmc://239.74.163.2:0|port '0' is not 1..65535" "udpmc://[ff15::1]:43113|IPv6 groups are not supported" \
  "udpmc://239.74.163.2?ttl=300|'?ttl=300' is not an option" "nocan7|CAN interface nocan7: "; do
  b=${bad%%|*} why=${bad#*|}
  timeout 20 "$bin/rig-plant" --config "$cfg" "${sets[@]}" --backend can --iface "$b" --lcm-url "$url" \
    > /dev/null 2> "$w/bad.plant"
  p_rc=$?
  timeout 20 "$bin/rig-candrive" --config "$cfg" "${drv_sets[@]}" --iface "$b" 2> "$w/bad.drive"
  d_rc=$?
  "$bin/rig-can" dump "$b" 2> "$w/bad.can"
  c_rc=$?
  check "bus '$b': rig-plant (exit $p_rc), rig-candrive (exit $d_rc), rig-can (exit $c_rc) refuse it at start: '$why'" \
    eval '[ $p_rc != 0 ] && [ $p_rc != 124 ] && [ $d_rc != 0 ] && [ $d_rc != 124 ] && [ $c_rc = 2 ] &&
      grep -qF -- "$why" "$w/bad.plant" && grep -qF -- "$why" "$w/bad.drive" && grep -qF -- "$why" "$w/bad.can"'
done

# A drive that breaks off the segmented upload of its device name (canopen_abort.py): the
# master's start-up fails at once, non-zero, naming the node, the object, where and the code
"$here/build/venv/bin/python" "$here/tests/integration/canopen_abort.py" "$bus" 1 2> "$w/abort.log" & ab=$!
pids=($ab)
for _ in $(seq 100); do grep -q "ready on" "$w/abort.log" 2> /dev/null && break; sleep 0.05; done
timeout 60 "$bin/rig-plant" --config "$cfg" "${sets[@]}" --backend can --iface "$bus" --lcm-url "$url" \
  --set plant.duration_s=1 > /dev/null 2> "$w/abort.plant"
rc=$?
kill -TERM $ab 2> /dev/null
wait $ab 2> /dev/null
pids=()
why="identification (device name): node 1: SDO upload 0x1008:00 (manufacturer device name): segment 1 after 0 of 28 bytes"
check "a drive that aborts the segmented upload of 0x1008 midway: rig-plant ends at start (exit $rc): $(grep -o 'identification.*' "$w/abort.plant")" \
  eval '[ $rc != 0 ] && [ $rc != 124 ] && grep -qF "$why" "$w/abort.plant" && grep -q "aborted by the drive: 0x08000020" "$w/abort.plant" &&
    grep -q "aborted at the first segment" "$w/abort.log"'

"$here/build/venv/bin/python" "$here/tests/integration/canopen_drive.py" "$bus" "$eds" 1 --stats "$w/drive.json" \
  2> "$w/drive.log" & drv=$!
"$bin/rig-controller" --config "$cfg" "${sets[@]}" --lockstep --lcm-url "$url" 2> "$w/controller.log" & ctl=$!
"$bin/rig-teleop" --config "$cfg" "${sets[@]}" --lockstep --lcm-url "$url" 2> "$w/teleop.log" & tel=$!
pids=($drv $ctl $tel)
for _ in $(seq 200); do
  [ "$(grep -l "ready on" "$w/controller.log" "$w/teleop.log" "$w/drive.log" 2> /dev/null | wc -l)" = 3 ] && break
  sleep 0.05
done
timeout 120 "$bin/rig-plant" --config "$cfg" "${sets[@]}" --lockstep --backend can --iface "$bus" --lcm-url "$url" \
  --set plant.duration_s=2 --stats "$w/plant.json" --record "$w/states.lcm" 2> "$w/plant.log"
rc=$?
kill -TERM $drv $ctl $tel 2> /dev/null
wait $drv $ctl $tel 2> /dev/null
pids=()
check "rig-plant ran python canopen's drive for 2 s and ended well (exit $rc: $(tail -n 1 "$w/plant.log"))" test $rc = 0
check "the master says the node is configured, operational and enabled" \
  grep -q "1 node configured, operational, drives enabled" "$w/plant.log"
# 0x1008 from the EDS's DefaultValue, served by python's SDO server in segments (28 bytes)
name=$(sed -n 's/^ParameterName=Manufacturer device name$//;/^\[1008\]/,/^\[/s/^DefaultValue=//p' "$eds" | head -1)
check "the master read the drive's device name by segmented upload from python's SDO server: '$name' (the EDS's)" \
  grep -qF "node 1 \"$name\"" "$w/plant.log"

python3 - "$w" "$here" > "$w/checks.out" 2>&1 << 'PY'
import json, math, struct, sys
w, here = sys.argv[1], sys.argv[2]
sys.path.insert(0, f"{here}/build/gen/python")
from rig import state_t
out = []
def check(ok, what): out.append(("ok - " if ok else "not ok - ") + what)
try: d = json.load(open(f"{w}/drive.json"))["1"]
except Exception as e: d = {}; check(False, f"the drive's record: {e}")
try: pj = json.load(open(f"{w}/plant.json"))
except Exception: pj = {}
wr = d.get("writes", {})
want = {"0x6060:00": 9, "0x1400:01": 0x201, "0x1600:00": 2, "0x1600:01": 0x60400010, "0x1600:02": 0x60FF0020,
        "0x1800:01": 0x181, "0x1A00:00": 2, "0x1A00:01": 0x60410010, "0x1A00:02": 0x60640020,
        "0x1801:01": 0x281, "0x1A01:00": 2, "0x1A01:01": 0x606C0020, "0x1A01:02": 0x60770010, "0x1006:00": 1000}
bad = {k: (hex(wr[k]) if k in wr else None, hex(v)) for k, v in want.items() if wr.get(k) != v}
check(not bad, f"the drive received the master's configuration by SDO ({len(wr)} writes; differences {bad or 'none'})")
check(wr.get("0x1017:00", 0) > 0, f"and its heartbeat period 0x1017 = {wr.get('0x1017:00')} ms")
check(d.get("nmt", [])[-1:] == ["OPERATIONAL"] and "PRE-OPERATIONAL" in d.get("nmt", []),
      f"NMT through python's slave: {d.get('nmt')}")
check(d.get("states") == ["Switch on disabled", "Ready to switch on", "Switched on", "Operation enabled"],
      f"CiA 402 walked by the master's controlword: {d.get('states')}")

blob, at, H, st = open(f"{w}/states.lcm", "rb").read(), 0, struct.Struct(">IqqII"), []
while at + H.size <= len(blob):
    sync, _, _, cl, dl = H.unpack_from(blob, at)
    if sync != 0xEDA1DA01: break
    if blob[at + H.size:at + H.size + cl] == b"RIG_STATE": st.append(state_t.decode(blob[at + H.size + cl:at + H.size + cl + dl]))
    at += H.size + cl + dl
st = [s for s in st if s.backend == 1]
syncs = pj.get("syncs", -1)
check(syncs > 2000 and d.get("syncs") == syncs and d.get("tpdos", 0) >= 2 * (len(st) - 1) and d.get("rpdos", 0) >= len(st) - 1,
      f"every SYNC answered: plant {syncs} SYNCs, the drive {d.get('syncs')}, {d.get('tpdos')} TPDOs, {d.get('rpdos')} RPDOs; "
      f"{len(st)} states")
RATIO = -0.013 / 0.042 / 30.7      # probe-r1's joint / motor speed: -(D1/D0) r (config/probe-r1.yaml)
rad_per_count = 2 * math.pi * RATIO / 4096
last = st[-1].position[0] / rad_per_count if st else None
check(last is not None and abs(last - d.get("position", 1e9)) <= 1,
      f"the plant's last position {last:.1f} counts = the drive's {d.get('position')} (1 count: the last SYNC's)" if last is not None
      else "the plant's states")
at_09 = [s.position[0] for s in st if abs(s.utime - 900000) < 500]
err = abs(math.degrees(at_09[0]) - 10) if at_09 else float("inf")
check(err <= 0.1, f"the step through python's drive: {math.degrees(at_09[0]) if at_09 else float('nan'):.4f} deg at 0.9 s "
      f"(10 deg, 0.1 deg)")
print("\n".join(out))
PY
cat "$w/checks.out"
fails=$((fails + $(grep -c "^not ok" "$w/checks.out")))
grep -q "^ok - " "$w/checks.out" || notok "the analysis ran"
finish
