#!/usr/bin/env bash
# Issue 12, D11: the watchdog's limit holds in sim time too. probe-r1's plant runs in real time,
# answered each state by a stand-in controller with 3 V; 0.5 s in, the plant is stopped (SIGSTOP)
# for 200 ms. When it resumes it integrates the ticks it slept through: the 3 V may act only up
# to the last answered state's time + plant.watchdog_us (5 ms), zero from there on, so the axis
# comes out of the stall slower than it went in (the motor brakes on its back-EMF: tau_m =
# J R / (k_e k_c) = 138 ms). Before the fix it came out faster: 200 ms more at 3 V.
source "$(dirname "$0")/common.bash"
w=$(workdir stall_watchdog)
url=$(bus_url 7745)
port=$(sed -n 's|.*:\([0-9]*\)?.*|\1|p' <<<"$url")
pids=()
trap 'kill -CONT "${pids[@]}" 2>/dev/null; kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
python3 - "$port" "$here/build/gen/python" "$w/states.csv" > "$w/controller.out" 2>&1 <<'PY' & pids+=($!)
import socket, struct, sys, time
sys.path.insert(0, sys.argv[2])
from rig import state_t, command_t
port = int(sys.argv[1])
rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
rx.bind(("", port))
rx.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton("239.255.76.67") + socket.inet_aton("0.0.0.0"))
rx.settimeout(3.0)
tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
tx.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
out = open(sys.argv[3], "w")
out.write("seq,utime,velocity,applied,fault\n")
n = 0
print("listening", flush=True)
while True:
    try:
        data = rx.recv(65536)
    except socket.timeout:
        break
    if data[:4] != b"LC02":
        continue
    end = data.index(b"\0", 8)
    if data[8:end] != b"RIG_STATE":
        continue
    s = state_t.decode(data[end + 1:])
    out.write(f"{s.seq},{s.utime},{s.velocity[0]!r},{s.applied[0]!r},{s.fault}\n")
    c = command_t()
    c.utime, c.seq, c.state_seq, c.mode, c.num_joints, c.value = s.utime, n, s.seq, command_t.MODE_VOLTAGE, 1, [3.0]
    tx.sendto(struct.pack(">II", 0x4C433032, n) + b"RIG_COMMAND\0" + c.encode(), ("239.255.76.67", port))
    n += 1
out.close()
PY
for _ in $(seq 100); do grep -q listening "$w/controller.out" 2>/dev/null && break; sleep 0.05; done
"$bin/rig-plant" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --set plant.duration_s=1.2 \
  --stats "$w/plant.json" 2> "$w/plant.log" & plant=$!; pids+=($plant)
for _ in $(seq 100); do grep -q ": ready on" "$w/plant.log" 2>/dev/null && break; sleep 0.05; done
sleep 0.5
kill -STOP $plant; sleep 0.2; kill -CONT $plant
wait $plant; rc=$?
check "plant ran (status $rc)" test "$rc" = 0
sleep 0.2
check "the 3 V acts up to 5 ms after its state, zero after: the axis leaves the stall slower than it entered" \
  python3 - "$w/states.csv" <<'PY'
import csv, sys
rows = [(int(r["seq"]), int(r["utime"]), float(r["velocity"]), float(r["applied"]), int(r["fault"]))
        for r in csv.DictReader(open(sys.argv[1]))]
gaps = [i for i in range(1, len(rows)) if rows[i][1] - rows[i - 1][1] >= 150000]
if not gaps:
    sys.exit(f"no stall of 150 ms or more in {len(rows)} states")
i = gaps[0]
before, after = rows[i - 1], rows[i]
print(f"# stall: state {before[0]} -> {after[0]} ({(after[1] - before[1]) / 1e3:.0f} ms); joint rate "
      f"{before[2]:.4f} -> {after[2]:.4f} rad/s; applied {before[3]:g} V -> {after[3]:g} V, fault {after[4]}")
sys.exit(not (before[3] == 3.0 and abs(before[2]) > 0.05 and abs(after[2]) < 0.6 * abs(before[2])))
PY
finish
