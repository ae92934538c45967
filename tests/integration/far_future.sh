#!/usr/bin/env bash
# Issue 12, D5/D6/D7: messages dated in the far future, or with an absurd value, from a stranger
# on the bus. Each is refused and counted; nothing after it is held back; no process exits.
#  1. exo2's plant in real time, open loop at the holding torques: a RIG_FORCE dated INT64_MAX
#     (D5: it held the head of the force queue, every later force waited behind it), then
#     Z_F = -20 N now, which must take effect. Another run: X_F = 1e300 N (D7: CVODE failed, the
#     plant exited): refused, the plant runs to its end, the force after it is taken.
#  2. probe-r1 closed loop in real time with its teleop stream: 80 RIG_JOINT_TARGETs dated
#     INT64_MAX, 0.6 s in (D6: they filled the controller's target queue and the stream was refused
#     from then on): the 80 are refused and counted on RIG_STATUS, the stream is not.
source "$(dirname "$0")/common.bash"
w=$(workdir far_future)
url=$(bus_url 7747)
trap 'kill -TERM $(jobs -p) 2>/dev/null; wait 2>/dev/null' EXIT
# exo2_run NAME FORCE...: exo2's plant for 1.5 s, logged; each FORCE (rig-force arguments) 0.3 s apart
exo2_run() {
  local name=$1; shift
  lcm-logger --lcm-url="$url" --quiet --force "$w/$name.lcm" > /dev/null 2>&1 & local logger=$!
  sleep 0.3
  "$bin/rig-plant" --config "$here/config/exo2.yaml" --open-loop --lcm-url "$url" --set plant.duration_s=1.5 \
    --set plant.scenario=scenarios/exo2-hold.csv --set model.initial.gamma=0.6 --set model.initial.delta=0.7 \
    --stats "$w/$name.json" 2> "$w/$name.log" & local plant=$!
  for force in "$@"; do sleep 0.3; eval "\"$bin/rig-force\" --lcm-url \"$url\" $force"; done
  wait $plant; rc=$?
  sleep 0.3
  kill -TERM $logger; wait $logger 2>/dev/null
  "$bin/rig-logcsv" "$w/$name.lcm" RIG_STATE > "$w/$name.csv"
  return $rc
}
exo2_run d5 "--utime 9223372036854775807 Z_F=-5" "Z_F=-20"; rc=$?
check "D5: the plant runs (status $rc)" test "$rc" = 0
check "D5: the force sent after one dated INT64_MAX takes effect; the far one refused, counted" \
  python3 - "$w/d5.csv" "$w/d5.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
stats = json.load(open(sys.argv[2]))
applied = [r for r in rows if float(r["force1"]) != 0]
print(f"# {len(applied)} of {len(rows)} states show Z_F (first {applied[0]['force1'] if applied else '-'} N);"
      f" plant refused {stats['rejected_forces']} RIG_FORCE")
sys.exit(not (applied and float(applied[0]["force1"]) == -20 and stats["rejected_forces"] == 1))
PY
exo2_run d7 "X_F=1e300" "Z_F=-20"; rc=$?
check "D7: the plant runs to its end through a 1e300 N force (status $rc: $(tail -1 "$w/d7.log"))" test "$rc" = 0
check "D7: the 1e300 N refused, counted; the force after it taken" python3 - "$w/d7.csv" "$w/d7.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1])))
stats = json.load(open(sys.argv[2]))
print(f"# X_F at most {max(abs(float(r['force0'])) for r in rows):g} N, Z_F in {sum(float(r['force1']) == -20 for r in rows)}"
      f" of {len(rows)} states; plant refused {stats['rejected_forces']} RIG_FORCE")
sys.exit(not (all(float(r["force0"]) == 0 for r in rows) and float(rows[-1]["force1"]) == -20
              and stats["rejected_forces"] == 1))
PY

out=$w/run
bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --duration 2.5 --out "$out" \
     --set controller.start_enabled=true > "$w/launch.out" 2>&1 & launch=$!
for _ in $(seq 100); do grep -q "ready" "$out/plant.log" 2>/dev/null && break; sleep 0.05; done
sleep 0.6
port=$(sed -n 's|.*:\([0-9]*\)?.*|\1|p' <<<"$url")
python3 - "$port" "$here/build/gen/python" <<'PY'
import socket, struct, sys, time
sys.path.insert(0, sys.argv[2])
from rig import joint_target_t
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
t = joint_target_t()
t.utime, t.next_utime, t.num_joints = 2**63 - 1, -1, 1
t.position, t.velocity, t.acceleration = [0.5], [0.0], [0.0]
for seq in range(80):
    t.seq = seq
    s.sendto(struct.pack(">II", 0x4C433032, seq) + b"RIG_JOINT_TARGET\0" + t.encode(), ("239.255.76.67", int(sys.argv[1])))
    time.sleep(0.002)  # a burst over 160 ms: LCM's receive queue (30) would drop some of one at once
PY
wait $launch; rc=$?
check "probe-r1 runs to its end (launch exit $rc)" test $rc = 0
refused=$("$bin/rig-logcsv" "$out/log.lcm" RIG_STATUS | awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "rejected_target") f = i }
                                                              NR > 1 { r = $f } END { print r + 0 }')
check "D6: the 80 far-future targets refused and counted, the stream's taken ($refused refused in all)" \
  test "$refused" -ge 80 -a "$refused" -le 85
finish
