#!/usr/bin/env bash
# One controller and one plant (issue 12, W3/W4): a second controller on the bus mixed its
# commands in (a step's rise time went from 85 to 124 ms, no fault), and a second plant's states
# confused the controller (missed_states 3 165 013, no diagnosis). Lockstep probe-r1 step runs,
# each against the same run alone (reference: its states, bit for bit in position and velocity):
#   a second controller (other gains, enabled) joins once the plant has bound the rig's: the
#   plant refuses and counts its commands and names it (stderr, RIG_STATE), and the run's
#   states are those of the run alone;
#   a second plant joins once the controller has answered the rig's: the controller names it
#   (stderr, RIG_STATUS) within a second, refuses its states, misses none of its own plant's,
#   and the run's states are again those of the run alone.
source "$(dirname "$0")/common.bash"
w=$(workdir one_source)
url=$(bus_url 7796)
logged=(--lockstep --duration 3 --set controller.start_enabled=true) run=("${logged[@]}" --no-logger)
bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --out "$w/alone" "${run[@]}" > "$w/alone.out" 2>&1
check "the run alone (exit $?)" test -s "$w/alone/states.lcm"

# join WHAT LOG PATTERN ARGS...: once LOG says PATTERN, start rig-WHAT ARGS on the bus (it runs
# until the run ends); its pid in $joined. bus.claim_us=0: past the start's check for another
# process of its role under the prefix (rig/peers.h, tested at the end), to test the defence at run time
join() {
  local what=$1 log=$2 pattern=$3; shift 3
  for _ in $(seq 200); do grep -q "$pattern" "$log" 2>/dev/null && break; sleep 0.01; done
  "$bin/rig-$what" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --lockstep --set bus.claim_us=0 "$@" \
    > "$w/second-$what.log" 2>&1 &
  joined=$!
}

# a second controller, its own gains, enabled
bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --out "$w/two-controllers" "${run[@]}" --duration 6 \
  > "$w/two-controllers.out" 2>&1 & rig=$!
join controller "$w/two-controllers/plant.log" "commands from" --set controller.start_enabled=true \
  --set controller.position.kp=20
wait $rig; rc=$?
kill -INT $joined 2>/dev/null; wait $joined 2>/dev/null
check "the run with a second controller (exit $rc)" test $rc = 0
check "the plant names the second controller on stderr" grep -q "a second source of RIG_COMMAND, controller pid $joined " \
  "$w/two-controllers/plant.log"

# a second plant
bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --out "$w/two-plants" "${logged[@]}" --duration 6 \
  > "$w/two-plants.out" 2>&1 & rig=$!
join plant "$w/two-plants/plant.log" "commands from" --set plant.duration_s=1
second_plant=$joined
wait $rig; rc=$?
kill -INT $second_plant 2>/dev/null; wait $second_plant 2>/dev/null
check "the run with a second plant (exit $rc)" test $rc = 0
check "the controller names the second plant on stderr" grep -q "a second plant, plant pid $second_plant " \
  "$w/two-plants/controller.log"

check "both runs' states are the run alone's; the intruders were named in RIG_STATE and RIG_STATUS and refused" \
  python3 - "$w" "$here/build/gen/python" "$second_plant" <<'PY'
import struct, sys
w, second_plant = sys.argv[1], int(sys.argv[3])
sys.path.insert(0, sys.argv[2])
from rig.state_t import state_t
from rig.status_t import status_t
def events(path):
    blob, at = open(path, "rb").read(), 0
    while at + 28 <= len(blob):
        _, _, _, clen, dlen = struct.unpack_from(">IqqII", blob, at)
        yield blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
        at += 28 + clen + dlen
states = lambda run: [state_t.decode(d) for c, d in events(f"{w}/{run}/states.lcm")][:3001]
alone = states("alone")
ok = len(alone) == 3001
for run in ("two-controllers", "two-plants"):
    s = states(run)
    same = len(s) == len(alone) and all(a.position == b.position and a.velocity == b.velocity for a, b in zip(alone, s))
    moved = max(abs(x.position[0] - alone[0].position[0]) for x in alone)
    print(f"# {run}: {len(s)} states, {'the same as' if same else 'NOT the same as'} the run alone's (which moves {moved:.3f} rad)")
    ok &= same and moved > 0.01
last = states("two-controllers")[-1]
r = next(r for r in last.refused if r.channel == "RIG_COMMAND")
print(f"# the plant: second source {last.second_source!r}, {r.foreign} of its commands refused as foreign")
ok &= last.second_source.startswith("controller pid ") and r.foreign > 100
# the controller's status (the run's log): the second plant named within a second of its first
# state (by its seal's pid), no state of its own plant missed
first_state, named_at, last_status = None, None, None
blob, at = open(f"{w}/two-plants/log.lcm", "rb").read(), 0
while at + 28 <= len(blob):
    _, _, stamp, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    channel, data = blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
    at += 28 + clen + dlen
    if channel == b"RIG_STATE" and first_state is None and struct.unpack(">I", data[-60:-56])[0] == second_plant:
        first_state = stamp
    if channel == b"RIG_STATUS":
        last_status = status_t.decode(data)
        if named_at is None and last_status.second_source.startswith(f"plant pid {second_plant} "): named_at = stamp
delay = (named_at - first_state) * 1e-6 if named_at and first_state else None
print(f"# the controller named the second plant on RIG_STATUS {delay} s after its first state; missed_states "
      f"{last_status.missed_states}, states refused {last_status.rejected_state}")
ok &= delay is not None and 0 <= delay < 1 and last_status.missed_states == 0 and last_status.rejected_state >= 1
status_named = open(f"{w}/two-plants/controller.log").read().count(f"a second plant, plant pid {second_plant} ")
print(f"# the controller said so {status_named} time(s) on stderr")
sys.exit(not (ok and status_named == 1))
PY
# At start a second controller or plant under the rig's prefix refuses to run, naming the prefix
# and the process already there (rig/peers.h), within bus.claim_us
for what in controller plant; do
  bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --out "$w/refused-$what" "${run[@]}" --duration 12 \
    > "$w/refused-$what.out" 2>&1 & rig=$!
  for _ in $(seq 300); do grep -q "commands from" "$w/refused-$what/plant.log" 2>/dev/null && break; sleep 0.01; done
  # a claim of 1.2 s: whatever the load, the rig's processes' hellos of once a second are heard in
  # it (their answer to the newcomer's hello comes at once, and is what 100 ms counts on)
  "$bin/rig-$what" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --lockstep --set bus.claim_us=1200000 \
    > "$w/refused-$what.log" 2>&1
  rc=$?
  wait $rig
  sed 's/^/# /' "$w/refused-$what.log" | tail -n 1
  check "a second $what at start: exit 1, naming the prefix and the $what already there (pid, rig)" bash -c \
    "[ $rc = 1 ] && grep -q \"prefix '' on $url is taken: the $what of rig 'probe-r1' (host $(hostname), pid \" '$w/refused-$what.log'"
done
# One that started all the same (a claim of 1 us hears nothing) is evicted once it hears the
# older's hello (at once, or its once-a-second one), and ends
bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --out "$w/evicted" "${run[@]}" --duration 12 \
  > "$w/evicted.out" 2>&1 & rig=$!
for _ in $(seq 300); do grep -q "commands from" "$w/evicted/plant.log" 2>/dev/null && break; sleep 0.01; done
timeout 20 "$bin/rig-controller" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --lockstep --set bus.claim_us=1 \
  > "$w/evicted.log" 2>&1
rc=$?
wait $rig; rig_rc=$?
sed 's/^/# /' "$w/evicted.log" | grep stopping
check "a second controller past its claim: evicted (exit $rc), naming the one there; the rig's run unharmed (exit $rig_rc)" \
  bash -c "[ $rc = 1 ] && [ $rig_rc = 0 ] && grep -q \"rig-controller: stopping: prefix '' on $url is taken: the controller of rig 'probe-r1'\" '$w/evicted.log'"
finish
