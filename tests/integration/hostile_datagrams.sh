#!/usr/bin/env bash
# One datagram must never crash the rig (issue 12, D1/D2): while probe-r1 runs in real time, a
# stranger on the bus sends RIG_OPERATOR and RIG_FORCE messages whose string and array lengths
# lcm-gen 1.3.1's decoders trust (-1, 2^31 - 1, a string without its NUL). Plant and controller
# live on to the end of the run, and count what they refused. Then (W2) a truncated RIG_COMMAND
# and a RIG_STATE of NaNs from the stranger: refused as another source's (foreign) by the plant
# bound to its controller and by the controller bound to its plant, which stays enabled (one
# stray datagram faulted it, fail-safe, but an attacker's packet must not stop a scan).
source "$(dirname "$0")/common.bash"
w=$(workdir hostile_datagrams)
port=$(sed -n 's|.*:\([0-9]*\)?.*|\1|p' <<<"$(bus_url 7741)")
url=$(bus_url 7741)
bash "$here/scripts/launch.sh" probe-r1 --no-teleop --lcm-url "$url" --duration 3 --out "$w/run" \
     --set controller.start_enabled=true > "$w/launch.out" 2>&1 & launch=$!
for _ in $(seq 100); do grep -q "ready" "$w/run/plant.log" 2>/dev/null && break; sleep 0.05; done
python3 - "$port" "$here/build/gen/python" > "$w/sent.txt" <<'PY'
import socket, struct, sys, time
sys.path.insert(0, sys.argv[2])
from rig import operator_t, force_t, command_t, state_t   # the fingerprints, from the generated types
port = int(sys.argv[1])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
seq = 0
def send(channel, payload):
    global seq
    s.sendto(struct.pack(">II", 0x4C433032, seq) + channel.encode() + b"\0" + payload, ("239.255.76.67", port))
    seq += 1
fp_op = struct.unpack(">q", operator_t._get_packed_fingerprint())[0]
fp_force = struct.unpack(">q", force_t._get_packed_fingerprint())[0]
head = struct.pack(">qqqb", fp_op, 0, 0, 5)
operators = [head + struct.pack(">i", -1) + b"prob",          # the 33 bytes of issue 12
             head + struct.pack(">i", 2**31 - 1) + b"x" * 8,
             head + struct.pack(">i", 5) + b"alpha"]           # no NUL
fhead = struct.pack(">qqq", fp_force, 0, 1)
forces = [fhead + struct.pack(">i", 1) + struct.pack(">i", -1) + b"\0" * 8,
          fhead + struct.pack(">i", 2**31 - 1) + b"\0" * 16,
          fhead + struct.pack(">i", 1) + struct.pack(">i", 5) + b"tip_x" + struct.pack(">d", 1e3)]
time.sleep(0.5)
for round in range(20):
    for p in operators: send("RIG_OPERATOR", p)
    for p in forces: send("RIG_FORCE", p)
    time.sleep(0.02)
fp_cmd = struct.unpack(">q", command_t._get_packed_fingerprint())[0]
nan_state = state_t()
nan_state.utime, nan_state.seq, nan_state.num_joints, nan_state.joint_name = 10**15, 10**6, 1, ["R1"]
for f in ("position", "velocity", "effort", "current", "applied"): setattr(nan_state, f, [float("nan")])
for _ in range(20):
    send("RIG_COMMAND", struct.pack(">q", fp_cmd) + b"\0" * 10)   # truncated
    send("RIG_STATE", nan_state.encode())
    time.sleep(0.02)
print(f"{20 * len(operators)} RIG_OPERATOR, {20 * len(forces)} RIG_FORCE, 20 RIG_COMMAND, 20 RIG_STATE")
PY
wait $launch; rc=$?
echo "# sent $(cat "$w/sent.txt"); launch: $(tail -1 "$w/launch.out")"
check "plant and controller live on to the end of the run (launch exit $rc)" test $rc = 0
states=$(sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$w/run/plant.json")
check "the plant ran every tick: 3001 ($states)" test "${states:-0}" = 3001
forces=$(sed -n 's/.*"rejected_forces":\([0-9]*\).*/\1/p' "$w/run/plant.json")
check "the plant counted the 60 force messages it refused (${forces:-none})" test "${forces:-0}" -ge 60
refused=$("$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS | awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "rejected_operator") f = i }
                                                                  NR > 1 { r = $f } END { print r + 0 }')
check "the controller counted the 60 operator messages it refused ($refused)" test "$refused" -ge 60
check "W2: the stray command and states are refused as foreign, counted, and the controller stays enabled" \
  python3 - "$w/run/log.lcm" "$here/build/gen/python" <<'PY'
import itertools, struct, sys
sys.path.insert(0, sys.argv[2])
from rig.state_t import state_t
from rig.status_t import status_t
blob, at, states, status = open(sys.argv[1], "rb").read(), 0, [], []
while at + 28 <= len(blob):
    _, _, _, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    channel, data = blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
    at += 28 + clen + dlen
    if data[-65:-61] != b"HRS1": continue   # the stranger's: no seal
    if channel == b"RIG_STATE": states.append(state_t.decode(data))
    if channel == b"RIG_STATUS": status.append(status_t.decode(data))
refused = lambda m, ch: next(r for r in m.refused if r.channel == ch)
plant, ctl = refused(states[-1], "RIG_COMMAND"), refused(status[-1], "RIG_STATE")
modes = [k for k, _ in itertools.groupby(s.mode for s in status)]
print(f"# plant: RIG_COMMAND foreign {plant.foreign}, malformed {plant.malformed}; controller: RIG_STATE foreign "
      f"{ctl.foreign}; second sources {states[-1].second_source!r} / {status[-1].second_source!r}; modes {modes}")
sys.exit(not (plant.foreign >= 20 and ctl.foreign >= 20 and modes == [1] and "anonymous" in status[-1].second_source))
PY
finish
