#!/usr/bin/env bash
# One run, one log in lockstep too (issue 13): launch.sh merges the plant's states.lcm (stamped
# in sim time), the controller's and teleop's records (wall clock) and lcm-logger's log (kept as
# bus.lcm) into log.lcm with rig-logmerge --records, each record event placed by its seal's
# sent_us (the wall clock when it was published).
#  - probe-r1 with teleop and a logger: log.lcm holds every state of states.lcm (the same bytes),
#    every command of the controller's record (seq without a gap, one per state it answered),
#    every target of teleop's; its events are in time order, each state comes before the command
#    answering it and after the command answering the one before; record.json counts what
#    log.lcm holds;
#  - what the logger dropped (a burst of states, commands and targets cut out of bus.lcm) is in
#    the merge all the same; states the logger's socket took late (each after the command
#    answering it) are put back before it, from states.lcm;
#  - a starved logger that heard nothing but its self test: the records are merged all the same;
#  - without a logger (--no-logger, as scripts/digests.sh runs) the records are merged alone;
#    states.lcm stays the plant's own.
source "$(dirname "$0")/common.bash"
w=$(workdir record_lockstep)
url=$(bus_url 7783)
r=$w/run

# check_log LOG STATES CONTROLLER TELEOP [RECORD_JSON]: the checks above, one "ok"/"not ok" line each
check_log() {
  PYTHONPATH=$here/tests/integration python3 - "$@" << 'EOF'
import json, struct, sys
from lcmlog import events, Checks
SEAL = 65
log, states, controller, teleop = sys.argv[1:5]
ok = Checks()
ev = list(events(log))
name = log.split("/")[-1]
seq = lambda d: struct.unpack(">q", d[16:24])[0]
def on(path, channel): return [d for _, c, d in events(path) if c == channel]
rec_states, rec_commands = on(states, "RIG_STATE"), on(controller, "RIG_COMMAND")
rec_targets = [d for _, c, d in events(teleop) if c.endswith("_TARGET")]
log_states = [d for _, c, d in ev if c == "RIG_STATE"]
in_log = set(d for _, _, d in ev)
# every state of states.lcm, the same bytes (seal included), in its order (a resend of the logger's between)
it = iter(log_states)
ok(len(rec_states) > 1000 and all(any(d == e for e in it) for d in rec_states),
   f"{name}: every state of states.lcm, the same bytes, in order ({len(rec_states)}; {len(log_states)} in the log)")
cseq = [seq(d) for d in rec_commands]
answered = [struct.unpack(">q", d[24:32])[0] for d in rec_commands]
ok(cseq == list(range(len(cseq))) and answered == cseq and len(cseq) >= len(rec_states) - 1,
   f"{name}: the controller's record: {len(cseq)} commands, seq without a gap, one per state answered "
   f"(state_seq = seq; {len(rec_states)} states)")
ok(all(d in in_log for d in rec_commands), f"{name}: every command of the controller's record")
ok(len(rec_targets) > 10 and all(d in in_log for d in rec_targets),
   f"{name}: every target of teleop's record ({len(rec_targets)})")
stamps = [t for t, _, _ in ev]
back = sum(1 for a, b in zip(stamps, stamps[1:]) if b < a)
ok(back == 0, f"{name}: events in time order ({back} stamped before the one ahead)")
first_state, late = {}, 0
for i, (_, c, d) in enumerate(ev):
    if c == "RIG_STATE": first_state.setdefault(seq(d), i)
    elif c == "RIG_COMMAND": late += first_state.get(struct.unpack(">q", d[24:32])[0], len(ev)) > i
ok(late == 0, f"{name}: each state before the command answering it ({late} after)")
# and state k + 1 after command k: in lockstep the plant publishes it once it has taken that command
first_command, early = {}, 0
for i, (_, c, d) in enumerate(ev):
    if c == "RIG_COMMAND": first_command.setdefault(struct.unpack(">q", d[24:32])[0], i)
    elif c == "RIG_STATE" and seq(d) > 0: early += first_command.get(seq(d) - 1, -1) > i
ok(early == 0, f"{name}: each state after the command answering the one before ({early} before)")
sent = lambda d: struct.unpack(">q", d[-SEAL + 25:-SEAL + 33])[0]
# at their seal's sent_us, or a little after it where the bus log's order puts them after an
# event sealed later (a sender preempted between sealing and sending): never sim time
rec_set = set(rec_states)
off = [t - sent(d) for t, c, d in ev if c == "RIG_STATE" and d in rec_set]
wall = sum(1 for x in off if not 0 <= x <= 1000000)  # sim time is 10^15 us away
ok(wall == 0, f"{name}: the plant's states stamped with their seal's sent_us (0 to 1 s after it: "
              f"{sum(1 for x in off if x)} after, at most {max(off)} us), not sim time ({wall} not)")
if len(sys.argv) > 5:
    j = json.load(open(sys.argv[5]))
    counts = {}
    for _, c, _ in ev: counts[c] = counts.get(c, 0) + 1
    got = {c: v["events"] for c, v in j["channels"].items()}
    merged = {f["path"].split("/")[-1]: f["merged"] for f in j["files"]}
    # without a bus log every event comes from a record; with one, what it holds comes from it
    # (its order is the bus's) and a record gives what it missed, at most all of its own
    whole = {"states.lcm": len(rec_states), "teleop.lcm": len(rec_targets),
             "controller.lcm": len(on(controller, "RIG_COMMAND")) + len(on(controller, "RIG_STATUS"))}
    bus = [f for f in j["files"] if f["kind"] == "bus log"]
    taken = all(merged.get(k) == v for k, v in whole.items()) if not bus else \
        sum(merged.values()) == len(ev) and all(0 <= merged.get(k, -1) <= v for k, v in whole.items())
    ok(got == counts and taken and j["channels"]["RIG_COMMAND"]["seq_gaps"] == 0,
       f"record.json counts what {name} holds ({got}; merged {merged})")
sys.exit(ok.failed > 0)
EOF
}

bash "$here/scripts/launch.sh" probe-r1 --lockstep --duration 4 --lcm-url "$url" --out "$r" \
  --set controller.start_enabled=true > "$w/launch.out" 2>&1; rc=$?
check "lockstep: launch exit 0 ($rc)" test $rc = 0
check "lockstep: the logger's log kept as bus.lcm, the merge said" \
  bash -c "[ -s '$r/bus.lcm' ] && grep -q 'events from 4 files' '$r/logmerge.log'"
check_log "$r/log.lcm" "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" "$r/record.json" ||
  fails=$((fails + 1))
check "lockstep: states.lcm is the plant's own (sim time from 0)" bash -c \
  "'$bin/rig-logcsv' '$r/states.lcm' RIG_STATE > /dev/null && python3 -c '
import sys; sys.path.insert(0, \"$here/tests/integration\"); from lcmlog import events
t = [s for s, _, _ in events(\"$r/states.lcm\")]; sys.exit(not (t[0] == 0 and t[1] == 1000))'"
check "lockstep: rig-logcsv reads log.lcm whole" bash -c "'$bin/rig-logcsv' '$r/log.lcm' RIG_STATE > /dev/null"

# what the logger dropped: a burst of 150 events cut out of bus.lcm
python3 - "$r/bus.lcm" "$w/dropped.lcm" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); out = bytearray(); i = k = 0
while i + 28 <= len(b):
    cl, dl = struct.unpack(">II", b[i + 20:i + 28]); n = 28 + cl + dl
    if not 1000 <= k < 1150: out += b[i:i + n]
    i += n; k += 1
open(sys.argv[2], "wb").write(out)
EOF
"$bin/rig-logmerge" --records "$w/merged.lcm" --log "$w/dropped.lcm" --json "$w/merged.json" \
  "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" 2> "$w/merged.err"; rc=$?
check "a bus log missing a burst of 150 events: merged, exit 0 ($rc)" test $rc = 0
check_log "$w/merged.lcm" "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" "$w/merged.json" |
  sed 's/^\(not \)\{0,1\}ok - /&the logger dropped a burst: /' > "$w/merged.check"
cat "$w/merged.check"
grep -q "^not ok" "$w/merged.check" && fails=$((fails + 1))

# a logger whose socket took states late (seen in a loaded CI run: a state 2.4 ms after the
# command answering it): in bus.lcm ten states each moved after the command answering it and the
# event after that; the merge takes each from states.lcm at its seal's time, every state before
# its command, each once
python3 - "$r/bus.lcm" "$w/late.lcm" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); ev = []; i = 0
while i + 28 <= len(b):
    cl, dl = struct.unpack(">II", b[i + 20:i + 28]); n = 28 + cl + dl
    ev.append((b[i + 28:i + 28 + cl], b[i + 28 + cl:i + n], b[i:i + n])); i += n
seq = lambda d: struct.unpack(">q", d[16:24])[0]
for k in range(1000, 3000, 200):
    j = next(x for x, (c, d, _) in enumerate(ev) if c == b"RIG_STATE" and seq(d) == k)
    a = next(x for x in range(j + 1, len(ev))
             if ev[x][0] == b"RIG_COMMAND" and struct.unpack(">q", ev[x][1][24:32])[0] == k)
    ev.insert(a + 1, ev.pop(j))   # after the command (at a - 1 once popped) and the event after it
open(sys.argv[2], "wb").write(b"".join(e for _, _, e in ev))
EOF
"$bin/rig-logmerge" --records "$w/late-merged.lcm" --log "$w/late.lcm" --json "$w/late.json" \
  "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" 2> "$w/late.err"; rc=$?
check "a bus log that took ten states late: merged, exit 0 ($rc)" test $rc = 0
check_log "$w/late-merged.lcm" "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" "$w/late.json" |
  sed 's/^\(not \)\{0,1\}ok - /&states the logger took late: /' > "$w/late.check"
cat "$w/late.check"
grep -q "^not ok" "$w/late.check" && fails=$((fails + 1))

# a starved logger (seen beside a loaded host's other work: its file stopped growing, launch.sh
# stopped it, and it held its self test alone): the records are this run's all the same
python3 - "$r/bus.lcm" "$w/starved.lcm" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); cl, dl = struct.unpack(">II", b[20:28])
open(sys.argv[2], "wb").write(b[:28 + cl + dl])
EOF
"$bin/rig-logmerge" --records "$w/starved-merged.lcm" --log "$w/starved.lcm" --json "$w/starved.json" \
  "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" 2> "$w/starved.err"; rc=$?
sed 's/^/# /' "$w/starved.err"
check "a starved logger's log (its self test alone): merged, exit 0 ($rc), what it missed said for each record" \
  bash -c "[ $rc = 0 ] && [ \$(grep -c 'the logger missed them' '$w/starved.err') = 3 ]"
check_log "$w/starved-merged.lcm" "$r/states.lcm" "$r/records/controller.lcm" "$r/records/teleop.lcm" \
  "$w/starved.json" | sed 's/^\(not \)\{0,1\}ok - /&a starved logger: /' > "$w/starved.check"
cat "$w/starved.check"
grep -q "^not ok" "$w/starved.check" && fails=$((fails + 1))

# without a logger: the records alone
n=$w/nolog
bash "$here/scripts/launch.sh" probe-r1 --lockstep --duration 2 --lcm-url "$url" --out "$n" --no-logger \
  --set controller.start_enabled=true > "$w/nolog.out" 2>&1; rc=$?
check "lockstep, no logger: launch exit 0 ($rc), no bus.lcm" bash -c "[ $rc = 0 ] && ! [ -e '$n/bus.lcm' ]"
check_log "$n/log.lcm" "$n/states.lcm" "$n/records/controller.lcm" "$n/records/teleop.lcm" "$n/record.json" |
  sed 's/^\(not \)\{0,1\}ok - /&no logger: /' > "$w/nolog.check"
cat "$w/nolog.check"
grep -q "^not ok" "$w/nolog.check" && fails=$((fails + 1))
finish
