#!/usr/bin/env bash
# Two rigs on one bus (issue 15): probe-r1 (prefix R1_, with its teleop stream) and exo2 (prefix
# EXO_) on the SAME udpm URL, in real time, together for 5 s, each through scripts/launch.sh with
# its own --out. Each rig's records (plant, controller, teleop) and its log.lcm hold only its own
# prefix's channels, and every state its plant published (seq 0 to the last, the gaps exactly
# the ticks the plant says it missed); an lcm-logger of our own on the URL hears both prefixes;
# no process of one rig counted a message of the other (the plant's RIG_STATE and the
# controller's RIG_STATUS: second_source empty, no refusal on any channel; plant.json rejected 0;
# nobody named a second source on stderr); neither controller faulted (RIG_STATUS mode and
# fault). Each rig's timing figures, together and alone just before, are printed, not asserted.
# Port: BASE (7891) for every run.
source "$(dirname "$0")/common.bash"
w=$(workdir two_rigs)
url=$(bus_url 7891)
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT
rigs=(probe-r1 exo2)
declare -A prefix=([probe-r1]=R1_ [exo2]=EXO_)
launch() { # launch RIG OUT: 5 s in real time on the shared URL under the rig's prefix
  bash "$here/scripts/launch.sh" "$1" --out "$2" --lcm-url "$url" --duration 5 --set "rig.channel_prefix=${prefix[$1]}" \
    --set controller.start_enabled=true > "$2.out" 2>&1
}
timing() { # timing OUT: the run's timing figures, one line
  python3 - "$1" <<'PY'
import json, sys
d = sys.argv[1]
p, c = (json.load(open(f"{d}/{n}.json")) for n in ("plant", "controller"))
print(f"tick lateness p99 {p['lateness']['p99']} us, state->command p50 {p['command_latency']['p50']} "
      f"p99 {p['command_latency']['p99']} us (plant), state transit p50 {c['state_transit']['p50']} "
      f"p99 {c['state_transit']['p99']} us (controller), {p['missed']} ticks missed")
PY
}

# each alone first: the timing figures to compare with
for rig in "${rigs[@]}"; do
  launch "$rig" "$w/$rig.alone" || notok "$rig alone: launch.sh (see $w/$rig.alone.out)"
done

# then together, with a logger of our own on the URL
lcm-logger --lcm-url="$url&recv_buf_size=4194304" --quiet --force "$w/shared.lcm" > /dev/null 2>&1 & logger=$!
pids+=($logger)
source "$here/scripts/rig-lib.sh"
bus_listening "$url" $logger || notok "lcm-logger listens on $url"
rig_pids=()
for rig in "${rigs[@]}"; do
  launch "$rig" "$w/$rig" & rig_pids+=($!)
done
pids+=("${rig_pids[@]}")

# A rig refuses to start under a prefix another rig already publishes on (rig/peers.h): exo2's
# plant under R1_, once probe-r1's is ticking, ends at once naming the prefix and the rig there
for _ in $(seq 300); do grep -q "commands from" "$w/probe-r1/plant.log" 2>/dev/null && break; sleep 0.02; done
# (a claim of 1.2 s: the rig's hellos of once a second are heard in it whatever the load)
"$bin/rig-plant" --config "$here/config/exo2.yaml" --lcm-url "$url" --set rig.channel_prefix=R1_ --set bus.claim_us=1200000 \
  --set plant.duration_s=1 > "$w/intruder.log" 2>&1
intruder=$?
sed 's/^/# intruder: /' "$w/intruder.log" | tail -n 1
check "exo2's plant under R1_ refuses to start (exit $intruder), naming the prefix and probe-r1" bash -c \
  "[ $intruder = 1 ] && grep -q \"prefix 'R1_' on .* is taken: the [a-z]* of rig 'probe-r1' (host \" '$w/intruder.log'"

# A rig that runs is never ended by a datagram: 3 s in (past the 2.5 s in which an older process
# may still evict a newcomer), 40 forged hellos on R1_RIG_HELLO, unsealed, from an "older" rig of
# every role (started_us 1), 5 ms apart: probe-r1's plant counts them and runs on to its end
# (checked below: exit 0, every state)
sleep 3
PYTHONPATH=$here/build/gen/python python3 - "$url" <<'PY'
import socket, struct, sys, time
from rig.hello_t import hello_t
group, port = sys.argv[1].split("//")[1].split("?")[0].split(":")
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
for k in range(40):
    h = hello_t()
    h.utime, h.seq, h.role, h.rig, h.host, h.pid, h.started_us = 1, k, 1 + k % 3, "forged", "nowhere", 1, 1
    h.lockstep, h.heard, h.stream, h.stream_from_us = False, 0, 0, -1
    s.sendto(struct.pack(">II", 0x4C433032, k) + b"R1_RIG_HELLO\0" + h.encode(), (group, int(port)))
    time.sleep(0.005)  # a subscription's queue is bounded (LCM's 30): a burst would lose some
PY
for i in "${!rigs[@]}"; do
  wait "${rig_pids[$i]}"
  check "${rigs[$i]}: launch.sh together with the other rig (exit 0)" test $? = 0
done
others=$(grep -o '"others":[0-9]*' "$w/probe-r1/plant.json" | cut -d: -f2)
check "probe-r1 ran on past 40 forged hellos of an older rig (its plant counted ${others:-?} hellos not of its rig, and no process says it is stopping)" \
  bash -c "[ '${others:-0}' -ge 40 ] && ! grep -h 'stopping: prefix' '$w/probe-r1/'*.log"
file_settled "$w/shared.lcm"
kill -TERM $logger; wait $logger 2>/dev/null

for rig in "${rigs[@]}"; do
  echo "# $rig alone:    $(timing "$w/$rig.alone")"
  echo "# $rig together: $(timing "$w/$rig")"
done

read_log_py='
import struct, sys
sys.path.insert(0, sys.argv[1])
def events(path):
    """(channel, data) of every event of an LCM log (lib/core/logread.h: stops at the first damaged one)"""
    b, i = open(path, "rb").read(), 0
    while i + 28 <= len(b):
        sync, num, t, cl, dl = struct.unpack(">IqqII", b[i:i + 28])
        if sync != 0xEDA1DA01 or i + 28 + cl + dl > len(b): break
        yield b[i + 28:i + 28 + cl].decode(errors="replace"), b[i + 28 + cl:i + 28 + cl + dl]
        i += 28 + cl + dl
'

for rig in "${rigs[@]}"; do
  p=${prefix[$rig]} d=$w/$rig
  mapfile -t files < <(ls "$d"/records/*.lcm)
  check "$rig: its records (${#files[@]}: $(cd "$d/records" && echo *.lcm)) hold only ${p}RIG_* channels" \
    python3 - "$here/build/gen/python" "$p" "${files[@]}" <<PY
$read_log_py
import collections
prefix, ok = sys.argv[2], True
for f in sys.argv[3:]:
    seen = collections.Counter(ch for ch, _ in events(f))
    other = {ch: n for ch, n in seen.items() if not ch.startswith(prefix + "RIG_")}
    print(f"#   {f.split('/')[-1]}: {dict(seen) or 'empty'}")
    ok &= not other and (bool(seen) or f.endswith("/teleop.lcm"))   # (a rig without a stream: teleop sent nothing)
sys.exit(not ok)
PY
  check "$rig: its log.lcm holds only ${p}RIG_* channels (the logger's LCM_SELF_TEST aside)" \
    python3 - "$here/build/gen/python" "$p" "$d/log.lcm" <<PY
$read_log_py
import collections
prefix = sys.argv[2]
seen = collections.Counter(ch for ch, _ in events(sys.argv[3]))
other = {ch: n for ch, n in seen.items() if not ch.startswith(prefix + "RIG_") and ch != "LCM_SELF_TEST"}
print(f"#   log.lcm: {sum(seen.values())} events; of other channels: {other or 'none'}")
sys.exit(bool(other) or not seen)
PY
  check "$rig: log.lcm and the plant's record hold every state the plant published (from 0, gaps = its missed ticks)" \
    python3 - "$here/build/gen/python" "$p" "$d" <<PY
$read_log_py
import json
from rig import state_t
prefix, d = sys.argv[2], sys.argv[3]
stats = json.load(open(f"{d}/plant.json"))
published = stats["states"] - stats["missed"]   # the ticks it slept through are not published
ok = True
for f in (f"{d}/log.lcm", f"{d}/records/plant.lcm"):
    seqs = [state_t.decode(data).seq for ch, data in events(f) if ch == prefix + "RIG_STATE"]
    distinct = sorted(set(seqs))
    fine = (bool(seqs) and distinct[0] == 0 and distinct[-1] == stats["states"] - 1 and len(distinct) == published
            and seqs == sorted(seqs))
    print(f"#   {f.split('/')[-1]}: {len(seqs)} states, seq {distinct[0] if seqs else '-'}..{distinct[-1] if seqs else '-'},"
          f" {len(distinct)} distinct; the plant: {stats['states']} ticks, {stats['missed']} missed, {published} published")
    ok &= fine
sys.exit(not ok)
PY
  check "$rig: no process counted a message of the other rig (second sources, refusals), its controller never faulted" \
    python3 - "$here/build/gen/python" "$p" "$d" <<PY
$read_log_py
import json
from rig import state_t, status_t
prefix, d = sys.argv[2], sys.argv[3]
ok, why = True, []
states = [state_t.decode(data) for ch, data in events(f"{d}/records/plant.lcm") if ch == prefix + "RIG_STATE"]
status = [status_t.decode(data) for ch, data in events(f"{d}/records/controller.lcm") if ch == prefix + "RIG_STATUS"]
def refused(msg):
    return {r.channel: (r.unauthenticated, r.forged, r.replayed, r.malformed, r.foreign) for r in msg.refused
            if (r.unauthenticated, r.forged, r.replayed, r.malformed, r.foreign) != (0, 0, 0, 0, 0)}
second = {m.second_source for m in states + status if m.second_source}
plant_refused = [refused(s) for s in states if refused(s)]
ctl_refused = [refused(s) for s in status if refused(s)]
ctl_rejected = [(s.rejected_state, s.rejected_target, s.rejected_operator) for s in status
                if (s.rejected_state, s.rejected_target, s.rejected_operator) != (0, 0, 0)]
faulted = [(s.seq, s.mode, s.fault) for s in status if s.mode == status_t.MODE_FAULT or s.fault]
rejected = json.load(open(f"{d}/plant.json"))["rejected"]
said = [l.strip() for n in ("plant", "controller", "teleop") for l in open(f"{d}/{n}.log") if "a second " in l]
print(f"#   {len(states)} states, {len(status)} status: second sources {second or 'none'}; refusals: plant"
      f" {plant_refused[-1] if plant_refused else 'none'}, controller {ctl_refused[-1] if ctl_refused else 'none'};"
      f" controller rejected (state, target, operator) {ctl_rejected[-1] if ctl_rejected else 'none'};"
      f" plant.json rejected {rejected}; faults {faulted[:3] or 'none'}; said: {said or 'nothing'}")
sys.exit(not (states and status and not second and not plant_refused and not ctl_refused and not ctl_rejected
              and not faulted and rejected == 0 and not said))
PY
done

check "our logger on the shared URL heard both rigs (R1_ and EXO_: states, commands, status; R1_ targets)" \
  python3 - "$here/build/gen/python" "$w/shared.lcm" <<PY
$read_log_py
import collections
seen = collections.Counter(ch for ch, _ in events(sys.argv[2]))
print(f"#   shared.lcm: {dict(seen)}")
need = [p + c for p in ("R1_", "EXO_") for c in ("RIG_STATE", "RIG_COMMAND", "RIG_STATUS")] + ["R1_RIG_JOINT_TARGET"]
sys.exit(not all(seen[c] > 0 for c in need))
PY
finish
