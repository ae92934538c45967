#!/usr/bin/env bash
# Lanes (bus.lanes, lib/core/bus.h; issue 14): the state and the command each on a port of their
# own beside the rig's URL, so that a state wakes neither the logger nor its sender and a command
# not teleop.
#  - probe-r1 with teleop and a logger in lockstep, with lanes: the plant's state digest equals
#    the run without (the same states, bit for bit); the logger on the rig's URL heard no state
#    and no command, loggers on the lanes heard states only and commands only; the run's log.lcm
#    (merged from the records) holds every state and every command all the same;
#  - real time, 3 s with lanes: the plant takes the controller's commands (from its lane), most
#    states answered (a count, not a time: under load some answers come after their tick),
#    none refused; junk datagrams sent to both lanes meanwhile are each refused and counted by
#    the lane that got it (core/lane.h: the loops read the lanes themselves);
#  - bad URLs: a provider that has no ports (tcpq://) and a port whose lanes pass 65535: each
#    process exits 2 with one line naming the URL, with the config's other faults (before it
#    opens anything).
source "$(dirname "$0")/common.bash"
w=$(workdir lanes)
url=$(bus_url 7801)
lane() { echo "$url" | sed "s/:\([0-9]*\)?/:$(($(echo "$url" | sed 's/.*:\([0-9]*\)?.*/\1/') + $1))?/"; }
state_url=$(lane 1) command_url=$(lane 2)
launch() { bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --set controller.start_enabled=true "$@"; }
digest() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["state_digest"])' "$1/plant.json"; }

launch --lockstep --duration 2 --out "$w/plain" > "$w/plain.out" 2>&1 || notok "lockstep without lanes: $(tail -1 "$w/plain.out")"
lcm-logger --lcm-url="$state_url" --quiet --force "$w/state_lane.lcm" > /dev/null 2>&1 & l1=$!
lcm-logger --lcm-url="$command_url" --quiet --force "$w/command_lane.lcm" > /dev/null 2>&1 & l2=$!
sleep 0.5
launch --lockstep --duration 2 --out "$w/lanes" --set bus.lanes=true > "$w/lanes.out" 2>&1; rc=$?
sleep 0.5
kill -INT $l1 $l2; wait $l1 $l2
check "lockstep with lanes: launch exits 0 ($rc: $(tail -1 "$w/lanes.out"))" test $rc = 0
check "lockstep with lanes: the state digest equals the run without ($(digest "$w/lanes") = $(digest "$w/plain"))" \
  test "$(digest "$w/lanes")" = "$(digest "$w/plain")"
PYTHONPATH=$here/tests/integration python3 - "$w" << 'EOF'
import collections, json, sys
from lcmlog import events, Checks
w = sys.argv[1]
ok = Checks()
def count(path): return collections.Counter(c for _, c, _ in events(path) if c != "LCM_SELF_TEST")  # the logger's own
bus, states, commands = count(f"{w}/lanes/bus.lcm"), count(f"{w}/state_lane.lcm"), count(f"{w}/command_lane.lcm")
ok(bus["RIG_STATE"] == 0 and bus["RIG_COMMAND"] == 0 and bus["RIG_STATUS"] > 0,
   f"the logger on the rig's URL heard no state and no command ({dict(bus)})")
ok(set(states) == {"RIG_STATE"} and states["RIG_STATE"] > 1000, f"the state's lane carried states only ({dict(states)})")
ok(set(commands) == {"RIG_COMMAND"} and commands["RIG_COMMAND"] > 1000,
   f"the command's lane carried commands only ({dict(commands)})")
ch = json.load(open(f"{w}/lanes/record.json"))["channels"]
st, cm = ch["RIG_STATE"], ch["RIG_COMMAND"]
ok(st["events"] == 2001 and st["seq_missing"] == 0 and cm["events"] == 2001 and cm["seq_missing"] == 0,
   f"log.lcm holds every state and every command from the records (states {st['events']}, commands {cm['events']})")
sys.exit(ok.failed > 0)
EOF
[ $? = 0 ] || fails=$((fails + 1))

# real time with lanes, and junk on both lanes once it runs (each lane is read by the loop itself,
# core/lane.h): LCM datagrams of another channel, bad magic, a fragment without its first, a
# length cut short, random bytes; each refused and counted by the lane that got it, the rig
# unmoved
lane_port() { echo "$1" | sed 's/.*:\([0-9]*\)?.*/\1/'; }
python3 - "$(lane_port "$state_url")" "$(lane_port "$command_url")" "$w/rt/plant.log" > "$w/junk.count" << 'EOF' &
import os, socket, struct, sys, time
for _ in range(600):  # once the plant is up (its lane, and the controller's, opened before it says so)
    try:
        if "ready on" in open(sys.argv[3]).read(): break
    except OSError: pass
    time.sleep(0.05)
time.sleep(0.3)
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
kinds = [struct.pack(">II", 0x4c433032, 1) + b"RIG_OTHER\0" + b"x" * 40,     # another channel
         struct.pack(">II", 0x12345678, 1) + os.urandom(60),                  # bad magic
         struct.pack(">IIIIHH", 0x4c433033, 5, 3000, 1400, 1, 3) + b"y" * 50,  # a fragment without its first
         struct.pack(">II", 0x4c433032, 1) + b"RIG_STA",                       # the channel cut short
         b"\x00\x01"]                                                          # shorter than a header
sent = {}
for port in map(int, sys.argv[1:3]):
    n = 0
    for i in range(200):
        s.sendto(kinds[i % len(kinds)], ("239.255.76.67", port)); n += 1
        if i % 20 == 0: time.sleep(0.01)
    sent[port] = n
print(sent[int(sys.argv[1])], sent[int(sys.argv[2])])
EOF
junk=$!
launch --duration 3 --out "$w/rt" --no-teleop --set bus.lanes=true > "$w/rt.out" 2>&1; rc=$?
wait $junk
read -r junk_state junk_command < "$w/junk.count"
lane_of() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["lane"][sys.argv[2]])' "$w/rt/$1.json" "$2"; }
stats() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d[sys.argv[2]])' "$w/rt/plant.json" "$1"; }
answered=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["command_latency"]["count"])' "$w/rt/plant.json")
check "real time with lanes: launch exits 0 ($rc), $(stats states) states, $answered answered, $(stats rejected) commands refused" \
  bash -c "[ $rc = 0 ] && [ $answered -gt $((($(stats states) - $(stats missed)) / 2)) ] && [ $(stats rejected) = 0 ]"
check "real time with lanes: the controller's state lane refused the ${junk_state:-?} junk datagrams, took $(lane_of controller received) states" \
  test "$(lane_of controller refused)" = "${junk_state:-x}"
check "real time with lanes: the plant's command lane refused the ${junk_command:-?} junk datagrams, took $(lane_of plant received) commands" \
  test "$(lane_of plant refused)" = "${junk_command:-x}"
check "real time with lanes: the plant took the controller's commands ($(grep -o 'commands from controller.*' "$w/rt/plant.log"))" \
  grep -q 'commands from controller pid' "$w/rt/plant.log"

# bad URLs: each process, one line naming the URL, exit 1
for bad in "tcpq://127.0.0.1:7700" "udpm://239.255.76.67:65534?ttl=0"; do
  for p in plant controller teleop; do
    "$bin/rig-$p" --config "$here/config/probe-r1.yaml" --lcm-url "$bad" --set bus.lanes=true --lockstep \
      > "$w/bad.out" 2>&1; rc=$?
    check "rig-$p, bus.lanes on $bad: exit 2 ($rc), one line naming the URL: $(head -1 "$w/bad.out")" \
      bash -c "[ $rc = 2 ] && grep -q 'bus.lanes: the URL .$bad' '$w/bad.out' && [ \$(wc -l < '$w/bad.out') = 1 ]"
  done
done
finish
